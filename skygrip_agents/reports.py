"""The published tables, rendered from result files (never typed): the README's headline and ``docs/results.md``.

Sources, all committed:

* the shipped policies' ``result.json`` (``skygrip_agents/learning/policies/<env>/<name>/``:
  evaluate.py's summary of that policy, with the seeds it was scored on);
* ``results/rl_baselines_*.json`` (``benchmarks/rl_baselines.py``: the three-seed recipe rows
  and, beside them, the expert from the state on the same seeds);
* ``results/expert_<obs>_<env>.json`` (evaluate.py's summary of the expert; optional);
* ``results/faults_*.json`` (``benchmarks/faults.py``: an agent's fault table);
* ``results/vector_speed*.json`` and ``results/train_speed*.json`` (the speed benchmarks).

Each table names the file of every row and the seeds it was played on, so a reader can
trace a figure to its command (the file's ``provenance`` or the command named beside it).
``scripts/make_docs.py`` writes the pages; ``tests/test_docs.py`` fails when a page differs
from what its files give.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

from skygrip_agents.common import REPORT_SEEDS
from skygrip_agents.learning import available, policy_dir
from skygrip_env import ENV_IDS

__all__ = ["fault_tables", "headline_tables", "results_page"]

#: the one-flower envs of the headline table, and the learned agents shown per env (shipped name, label).
HEADLINE_ENVS = tuple(e for e in ENV_IDS if "Pollinate" not in e)
LEARNED = (("rl", "best RL (`pretrained:rl`)"), ("rl_robust", "RL under random faults (`pretrained:rl_robust`)"),
           ("bc", "BC (`pretrained:bc`)"),
           ("dagger", "DAgger (`pretrained:dagger`)"), ("student", "camera-only student (`pretrained:student`)"))


def _load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.0f}%"


def _cm(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.2f} cm"


def _ci(ci: Iterable[float] | None) -> str:
    if not ci:
        return ""
    lo, hi = ci
    return f" ({100 * lo:.0f}–{100 * hi:.0f}%)"


def _figures(summary: dict[str, Any]) -> tuple[str, str, str]:
    """(success with its interval, final error median, contact rate) of an evaluation summary."""
    return (f"{_pct(summary['success_rate'])}{_ci(summary.get('success_ci95'))}",
            _cm(summary["ee_error_final_median_m"]), _pct(summary["flower_contact_rate"]))


def _block(first_seed: int | None, episodes: int | None) -> str:
    """The seeds a row was played on, and which block they belong to."""
    if first_seed is None:
        return "–"
    last = first_seed + (episodes or 1) - 1
    block = "report" if first_seed >= REPORT_SEEDS else "former report block" if first_seed >= 100_000 \
        else "development"
    return f"{first_seed:,}–{last:,} ({block})"


def _rel(path: Path, root: Path) -> str:
    """``path`` as the repository names it (a shipped file: from ``skygrip_agents/`` on)."""
    path = path.resolve()
    if path.is_relative_to(root):
        return str(path.relative_to(root))
    parts = path.parts
    return str(Path(*parts[parts.index("skygrip_agents"):])) if "skygrip_agents" in parts else str(path)


def _expert_row(root: Path, env_id: str, obs: str) -> tuple[str, ...] | None:
    """The expert's row: ``results/expert_<obs>_<env>.json``, else (state) the expert beside
    the RL baselines in ``results/rl_baselines_*.json``."""
    short = env_id.split("-")[1]
    path = root / "results" / f"expert_{obs}_{short}.json"
    summary = _load(path)
    if summary is not None:
        return (f"expert ({obs})", *_figures(summary), "–", _block(summary.get("seed"), summary.get("episodes")),
                f"`{_rel(path, root)}`")
    if obs != "state":
        return None
    for path in sorted((root / "results").glob("rl_baselines_*.json")):
        report = _load(path) or {}
        for row in report.get("expert", []):
            if row["env"] == env_id and not row.get("env_kwargs"):
                seed = report.get("meta", {}).get("report_seed")
                return (f"expert ({obs})", *_figures(row), "–", _block(seed, row.get("episodes")),
                        f"`{_rel(path, root)}` (`expert`)")
    return None


def _training_time(folder: Path) -> str:
    """The shipped policy's training wall time, from its provenance.yml when the run recorded it."""
    record = yaml.safe_load((folder / "provenance.yml").read_text()) if (folder / "provenance.yml").is_file() else {}
    seconds = ((record or {}).get("training") or {}).get("wall_seconds")
    return "not recorded" if seconds is None else f"{seconds / 60:.1f} min"


def _learned_rows(root: Path, env_id: str) -> list[tuple[str, ...]]:
    rows = []
    shipped = available(env_id).get(env_id, [])
    for name, label in LEARNED:
        if name not in shipped:
            continue
        folder = policy_dir(env_id, name)
        summary = _load(folder / "result.json")
        if summary is None:
            continue
        obs = "rgbd" if name == "student" else "state"
        rows.append((f"{label}, {obs}", *_figures(summary), _training_time(folder),
                     _block(summary.get("seed"), summary.get("episodes")), f"`{_rel(folder / 'result.json', root)}`"))
    return rows


def _recipe_rows(root: Path, env_id: str) -> list[tuple[str, ...]]:
    """The three-seed recipe rows for ``env_id``: of the newest ``results/rl_baselines_*.json``
    that trained it (by its ``meta.time``; the rows it superseded are history)."""
    newest: tuple[str, Path, dict] | None = None
    for path in sorted((root / "results").glob("rl_baselines_*.json")):
        report = _load(path) or {}
        if any(r["env"] == env_id for r in report.get("runs", [])):
            when = str(report.get("meta", {}).get("time", ""))
            if newest is None or when > newest[0]:
                newest = (when, path, report)
    rows = []
    if newest is not None:
        _, path, report = newest
        meta = report.get("meta", {})
        runs = [r for r in report.get("runs", []) if r["env"] == env_id]
        algo = runs[0]["algo"].upper()
        success = " / ".join(_pct(r["success_rate"]) for r in runs)
        error = " / ".join(_cm(r["ee_error_final_median_m"]) for r in runs)
        contact = " / ".join(_pct(r["flower_contact_rate"]) for r in runs)
        ready = " / ".join("–" if r.get("model_ready_seconds") is None else f"{r['model_ready_seconds'] / 60:.1f}"
                           for r in runs)
        seeds = ", ".join(str(r["seed"]) for r in runs)
        rows.append((f"{algo} recipe, training seeds {seeds} (per seed)", success, error, contact,
                     f"{ready} min", _block(meta.get("report_seed"), meta.get("episodes")),
                     f"`{_rel(path, root)}`"))
    return rows


_HEADER = ("| agent | success (Wilson 95%) | final EE error median | flower contact | training time | "
           "seeds | result file |\n|---|---|---|---|---|---|---|")


def _table(rows: list[tuple[str, ...]]) -> str:
    return "\n".join([_HEADER, *("| " + " | ".join(r) + " |" for r in rows)])


def headline_tables(root: Path) -> str:
    """One table per one-flower env: the expert (state, rgbd), the shipped learned policies and
    the RL recipe's three seeds, each row from its result file."""
    root = Path(root).resolve()
    parts = []
    for env_id in HEADLINE_ENVS:
        rows = [_expert_row(root, env_id, obs) or (f"expert ({obs})", "–", "–", "–", "–", "–",
                                                   "not measured on the report block yet")
                for obs in ("state", "rgbd") if obs == "state" or "Hover" not in env_id]
        rows += _learned_rows(root, env_id) + _recipe_rows(root, env_id)
        parts.append(f"**{env_id}**\n\n{_table(rows)}")
    return "\n\n".join(parts) + "\n"


def fault_tables(root: Path) -> str:
    """One table per ``results/faults_*.json``: the agent's rows of the fault table."""
    root = Path(root).resolve()
    parts = []
    for path in sorted((root / "results").glob("faults_*.json")):
        report = _load(path) or {}
        rows = report.get("rows", [])
        shielded = any("shield_override_rate" in r for r in rows)
        header = ("| condition | env | success (Wilson 95%) | flower contact | crash | final EE error median | "
                  "min clearance |" + (" shield flew (steps, episodes) |" if shielded else ""))
        lines = [header, "|" + "---|" * (7 + shielded)]
        for r in rows:
            line = (f"| {r['condition']} | {r['env'].split('-')[1]} | {_pct(r['success_rate'])}"
                    f"{_ci(r.get('success_ci95'))} | {_pct(r['flower_contact_rate'])} | {_pct(r['crash_rate'])} | "
                    f"{_cm(r['ee_error_final_median_m'])} | {_cm(r['ee_clearance_min_m'])} |")
            if shielded:
                line += (f" {100 * r.get('shield_override_rate', 0):.1f}%, "
                         f"{_pct(r.get('shield_override_episodes'))} |")
            lines.append(line)
        seeds = _block(report.get("seed"), report.get("episodes"))
        parts.append(f"`{report.get('agent')}` — `{_rel(path, root)}`, {report.get('episodes')} episodes per row, "
                     f"seeds {seeds}:\n\n" + "\n".join(lines))
    return "\n\n".join(parts)


def _speed_tables(root: Path) -> str:
    parts = []
    for path in sorted((root / "results").glob("vector_speed*.json")):
        report = _load(path) or {}
        lines = ["| envs | path | env steps/s | µs per env step |", "|---|---|---|---|"]
        for row in report.get("rows", []):
            for key, value in row.items():
                if isinstance(value, dict) and "env_steps_per_s" in value:
                    lines.append(f"| {row['num_envs']} | `{key}` | {value['env_steps_per_s']:,.0f} | "
                                 f"{value['us_per_env_step']:.1f} |")
        parts.append(f"`{_rel(path, root)}` ({report.get('repeats', 1)} repeats, medians):\n\n" + "\n".join(lines))
    for path in sorted((root / "results").glob("train_speed*.json")):
        report = _load(path) or {}
        lines = ["| path | env steps/s | rollout | update | envs | n_steps | batch | epochs |",
                 "|---|---|---|---|---|---|---|---|"]
        for key, row in (report.get("rows") or {}).items():
            lines.append(f"| `{key}` | {row['steps_per_s']:,.0f} | {row['rollout_s']:.1f} s | {row['update_s']:.1f} s "
                         f"| {row['n_envs']} | {row['n_steps']} | {row['batch_size']} | {row['n_epochs']} |")
        parts.append(f"`{_rel(path, root)}` ({report.get('env')}, {report.get('steps'):,} PPO steps, "
                     f"{report.get('repeats', 1)} repeats, medians):\n\n" + "\n".join(lines))
    return "\n\n".join(parts)


def results_page(root: Path) -> str:
    """``docs/results.md``: the headline tables and the speed tables."""
    root = Path(root).resolve()
    return "\n".join([
        "# Results",
        "",
        "<!-- generated by scripts/make_docs.py from the result files named in each row: do not edit -->",
        "",
        f"Report seeds are {REPORT_SEEDS:,} and up; each row names the seeds it was played on (rows on the "
        "former report block, 100,000 up, predate the move of the block and are re-measured on the "
        "current one). Success with its Wilson 95% interval, the median final end-effector error and "
        "the share of episodes that touched the flower, 100 episodes per row unless its seeds say "
        "otherwise. Training time is the run's wall time on this project's 2-core machine (a recipe's "
        "rows: to the scored model; a shipped policy: train.py's whole call, selection included), where "
        "the run recorded it.",
        "",
        "## Headline",
        "",
        headline_tables(root),
        "## Faults",
        "",
        "Each agent's rows of the fault table (`python benchmarks/faults.py --agent SPEC --envs ID "
        "--episodes 100 --seed 200000 --json results/faults_NAME.json`): the env's default settings plus "
        "the fault named in the row. A contactless pollinator may fail to pollinate; it must not touch.",
        "",
        fault_tables(root) or "No fault table in `results/` yet.",
        "",
        "## Speed",
        "",
        "Measured on this project's 2-core machine, every path side by side in one run "
        "(`python benchmarks/vector_speed.py`, `python benchmarks/train_speed.py`; the command of each "
        "file is in its `provenance`, or, for files older than that, in the performance page).",
        "",
        _speed_tables(root),
        "",
    ])
