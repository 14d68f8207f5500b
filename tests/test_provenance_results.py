"""Result files carry their provenance: write_result, the command line, the git state, and one benchmark end to end."""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from skygrip_agents.common import provenance, write_result

ROOT = Path(__file__).resolve().parents[1]
KEYS = {"command", "git", "packages", "python", "machine", "date"}


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, check=True,
                          timeout=30).stdout.strip()


@pytest.fixture
def no_parent_repo(tmp_path, monkeypatch):
    """git looks for no repository above ``tmp_path`` (a temporary folder inside a checkout stays outside it)."""
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))
    return tmp_path


def test_write_result_writes_the_dict_and_its_provenance(tmp_path):
    result = {"env": "SkyGrip-Align-v0", "rows": [{"a": 1, "b": [0.5, None]}], "machine": {"cores": 99}}
    path = tmp_path / "new" / "folder" / "result.json"
    assert write_result(path, result, seeds={"first": 200_000, "episodes": 3}, wall_seconds=12.345) == path
    written = json.loads(path.read_text())
    assert {k: v for k, v in written.items() if k != "provenance"} == result  # the result's own keys, as they were
    assert "provenance" not in result  # the caller's dict is not changed
    record = written["provenance"]
    assert KEYS <= record.keys()
    assert set(record["git"]) == {"commit", "dirty"}
    assert "mujoco" in record["packages"] and all(isinstance(v, str) for v in record["packages"].values())
    assert re.fullmatch(r"\d+\.\d+\.\d+\w*", record["python"])
    assert record["machine"]["cpu"] and record["machine"]["cores"] >= 1
    assert re.match(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d", record["date"])
    assert record["seeds"] == {"first": 200_000, "episodes": 3}
    assert record["wall_seconds"] == 12.3
    assert sorted(p.name for p in path.parent.iterdir()) == ["result.json"]  # no temporary file left


def test_seeds_and_wall_time_are_left_out_unless_given(tmp_path):
    record = json.loads(write_result(tmp_path / "r.json", {"x": 1}).read_text())["provenance"]
    assert KEYS <= record.keys() and "seeds" not in record and "wall_seconds" not in record


def test_the_command_is_the_one_to_run_again():
    assert provenance(argv=["benchmarks/x.py", "--seed", "5"])["command"] == "python benchmarks/x.py --seed 5"
    absolute = provenance(argv=[str(ROOT / "benchmarks" / "x.py"), "--json", "a b.json"])["command"]
    assert absolute == "python benchmarks/x.py --json 'a b.json'"  # relative to the checkout, quoted


def test_no_repository_gives_no_commit(no_parent_repo):
    # provenance(root=...)["git"] is git_state(root) (git_state is not among skygrip_agents.common's public names)
    assert provenance(argv=[], root=no_parent_repo)["git"] == {"commit": None, "dirty": None}


def test_the_commit_and_whether_tracked_files_differ_from_it(no_parent_repo):
    repo = no_parent_repo
    _git(repo, "init", "-q")
    _git(repo, "config", "user.email", "test@example.com")
    _git(repo, "config", "user.name", "Test")
    (repo / "tracked.txt").write_text("one\n")
    _git(repo, "add", "tracked.txt")
    _git(repo, "-c", "commit.gpgsign=false", "commit", "-q", "-m", "first")
    commit = _git(repo, "rev-parse", "HEAD")
    assert re.fullmatch(r"[0-9a-f]{40}", commit)
    assert provenance(argv=[], root=repo)["git"] == {"commit": commit, "dirty": False}
    (repo / "untracked.txt").write_text("not part of the commit\n")
    assert provenance(argv=[], root=repo)["git"] == {"commit": commit, "dirty": False}  # untracked files don't count
    (repo / "tracked.txt").write_text("two\n")
    assert provenance(argv=[], root=repo)["git"] == {"commit": commit, "dirty": True}


def test_a_benchmark_writes_its_provenance(tmp_path):
    out = tmp_path / "results" / "fuzz.json"
    argv = [str(ROOT / "benchmarks" / "fuzz.py"), "--steps", "5", "--seed", "0", "--json", str(out)]
    done = subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(out.read_text())
    assert set(report) == {"steps_per_case", "wall_seconds", "results", "provenance"}
    assert report["steps_per_case"] == 5 and all(r["steps"] == 5 for r in report["results"])
    record = report["provenance"]
    assert record["command"] == shlex.join(["python", "benchmarks/fuzz.py", *argv[1:]])
    assert record["seeds"] == {"first": 0, "cases": len(report["results"])}
    assert record["wall_seconds"] == round(report["wall_seconds"], 1)
    commit = record["git"]["commit"]
    assert commit is None or re.fullmatch(r"[0-9a-f]{40}", commit)
    assert "mujoco" in record["packages"]
