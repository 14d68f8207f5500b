"""The generated pages (env pages, results, the README's headline) match their sources, and the site builds."""

from __future__ import annotations

import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

from skygrip_agents import headline_tables

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("make_docs", ROOT / "scripts" / "make_docs.py")
make_docs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_docs)


def test_generated_pages_match_their_sources():
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "make_docs.py"), "--check"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr


def test_a_changed_result_file_changes_the_headline(tmp_path):
    """Copy the result files, change one figure: the table rendered from them changes with it."""
    shutil.copytree(ROOT / "results", tmp_path / "results")
    before = headline_tables(tmp_path)
    path = tmp_path / "results" / "rl_baselines_ppo_batched.json"
    report = json.loads(path.read_text())
    align = next(r for r in report["runs"] if r["env"] == "SkyGrip-Align-v0")
    assert f"{100 * align['ee_error_final_median_m']:.2f} cm" in before
    align["ee_error_final_median_m"] = 0.0421
    path.write_text(json.dumps(report))
    after = headline_tables(tmp_path)
    assert after != before and "4.21 cm" in after


def test_env_pages_come_from_the_docstrings():
    import re

    import gymnasium as gym

    import skygrip_env

    for env_id in skygrip_env.ENV_IDS:
        page = make_docs.env_page(env_id)
        assert page.startswith(f"# {env_id}\n")
        for section in ("## Action space", "## Observation space", "## Version history"):
            assert section in page, (env_id, section)
        assert not re.search(r"(?<!`)``[^`\n]+``(?!`)", page)  # RST literals became Markdown ones
        assert gym.spec(env_id) is not None


def test_readme_is_short_and_keeps_the_headline_markers():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250
    assert make_docs.START in readme and make_docs.END in readme


def test_every_docs_path_in_backticks_exists():
    """A file path named in the docs or the README (`scripts/x.py`, `skygrip_env/config.py`, ...)
    exists in the repository (generated run folders and placeholders aside)."""
    import re

    pattern = re.compile(r"`((?:skygrip_env|skygrip_agents|scripts|benchmarks|tests|results|docs)/[\w./-]+\.\w+)`")
    missing = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for path in pattern.findall(page.read_text()):
            if any(c in path for c in "<>*") or path.startswith("benchmarks/results/"):
                continue
            if not (ROOT / path).exists():
                missing.append(f"{page.relative_to(ROOT)}: {path}")
    assert not missing, "\n".join(missing)


def test_site_builds_strict(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]


def test_fault_tables_render_each_row_of_a_fault_file(tmp_path):
    from skygrip_agents import fault_tables

    (tmp_path / "results").mkdir()
    row = {"condition": "action latency 40 ms", "env": "SkyGrip-Align-v0", "success_rate": 0.93,
           "success_ci95": [0.86, 0.97], "flower_contact_rate": 0.01, "crash_rate": 0.0,
           "ee_error_final_median_m": 0.0188, "ee_clearance_min_m": 0.0054, "shield_override_rate": 0.028,
           "shield_override_episodes": 0.2}
    (tmp_path / "results" / "faults_x.json").write_text(json.dumps(
        {"agent": "shielded:pretrained:rl_robust", "episodes": 100, "seed": 200000, "rows": [row]}))
    table = fault_tables(tmp_path)
    assert "| action latency 40 ms | Align | 93% (86–97%) | 1% | 0% | 1.88 cm | 0.54 cm | 2.8%, 20% |" in table
    assert "200,000–200,099 (report)" in table and "`shielded:pretrained:rl_robust`" in table


def test_every_table_has_a_header_row():
    """A Markdown table's separator row (|---|) follows its header row, in the README and every page."""
    problems = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        lines = page.read_text().splitlines()
        for i, line in enumerate(lines):
            if line.startswith("|---") or line.startswith("|-"):
                before = lines[i - 1] if i else ""
                if not before.startswith("|") or before.startswith("|-"):
                    problems.append(f"{page.relative_to(ROOT)}:{i + 1}")
    assert not problems, "tables without a header row: " + ", ".join(problems)
