"""The README's usage example runs as written and its env table names every registered id."""

from __future__ import annotations

import re
from pathlib import Path

import skygrip_env

README = (Path(__file__).resolve().parents[1] / "README.md").read_text()


def test_usage_example_runs(capsys):
    code = re.search(r"```python\n(.*?)```", README, re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out.split()
    assert printed[0] == "True" and printed[-1] in ("HOLD", "DONE")  # is_success, fsm_state


def test_env_table_lists_every_id():
    for env_id in skygrip_env.ENV_IDS:
        assert f"`{env_id}`" in README
