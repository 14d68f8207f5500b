"""Learning curves of train.py's runs: evaluation success rate vs env steps, one figure per env id.

    python scripts/plot_curves.py RUNS_DIR [--out DIR] [--band minmax|std] [--x steps|wall]

Reads every ``RUNS_DIR/<algo>/<env>_<n>/evaluations.npz`` (written by the
EvalCallback during training: ``timesteps``, and ``successes``, one row of 0/1 per
evaluation) with the run's ``args.yml`` (algo, env, seed) and ``config.yml`` (runs of one
algorithm with another observation frame or budget are separate lines). A run's curve is the
success rate of each evaluation (the mean of its row) against env steps; each
algorithm's line is the mean over its runs (seeds) on the env steps of its
shortest run, with a shaded min-max band (``--band std``: mean +- one standard
deviation). ``--x wall`` puts the wall time since train.py's start on the x axis instead (each
run's ``walltime.csv``, written by train.py: env steps and wall seconds at each evaluation; runs
without one are skipped). Writes ``<out>/<env_id>_success.png`` (``_success_wall.png`` for
``--x wall``; default out: ``RUNS_DIR/plots``)
and prints the final success rate per algorithm and env (mean +- std over seeds of
each run's last evaluation).

The README's figures: ``python scripts/plot_curves.py docs/curves/data --out docs/curves``
(``docs/curves/data`` keeps each run's ``evaluations.npz``, ``args.yml``, ``config.yml`` and
``timing.yml``; the models are not kept).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from skygrip_agents.common import ArgumentParser, exit_on_error
from skygrip_env import ConfigError

__all__ = ["Curve", "load_runs", "group_curves", "plot_env", "final_table", "format_final_table", "main"]


@dataclass
class Curve:
    """One run's evaluations: ``timesteps`` (env steps) and ``success`` (rate in [0, 1]) per evaluation."""

    algo: str
    env_id: str
    seed: int | None
    run: Path
    timesteps: np.ndarray
    success: np.ndarray
    wall: np.ndarray | None = None  # s since train.py's start at each evaluation (walltime.csv), if known


def load_runs(runs_dir: Path) -> tuple[list[Curve], list[str]]:
    """Every run under ``runs_dir`` with evaluations; and notes on the runs skipped (no successes, ...).

    A missing folder, or no ``evaluations.npz`` at all, raises :class:`skygrip_env.ConfigError`.
    """
    import yaml

    runs_dir = Path(runs_dir)
    if not runs_dir.is_dir():
        raise ConfigError(f"runs folder {runs_dir} does not exist")
    files = sorted(runs_dir.glob("*/*/evaluations.npz"))
    if not files:
        raise ConfigError(f"no {runs_dir}/<algo>/<env>_<n>/evaluations.npz found")
    curves, skipped = [], []
    for path in files:
        run = path.parent
        record = {}
        if (run / "args.yml").is_file():
            try:
                record = yaml.safe_load((run / "args.yml").read_text()) or {}
            except yaml.YAMLError as exc:
                raise ConfigError(f"cannot read {run / 'args.yml'}: {exc}") from exc
        algo = str(record.get("algo") or run.parent.name) + _recipe_label(run)
        env_id = str(record.get("env") or run.name.rsplit("_", 1)[0])
        seed = record.get("seed")
        try:
            with np.load(path) as data:
                timesteps = np.asarray(data["timesteps"], dtype=float)
                successes = np.asarray(data["successes"], dtype=float) if "successes" in data else None
        except Exception as exc:  # truncated, not an npz, no timesteps
            raise ConfigError(f"cannot read {path}: {type(exc).__name__}: {exc}") from exc
        if successes is None or successes.size == 0:
            skipped.append(f"{run}: no successes recorded (the env reports no info['is_success'])")
            continue
        n = min(len(timesteps), len(successes))
        if n == 0:
            skipped.append(f"{run}: no evaluations yet")
            continue
        curves.append(Curve(algo, env_id, None if seed is None else int(seed), run, timesteps[:n],
                            successes[:n].reshape(n, -1).mean(axis=1), _wall_at(run, timesteps[:n])))
    return curves, skipped


def _wall_at(run: Path, timesteps: np.ndarray) -> np.ndarray | None:
    """Wall seconds since train.py's start at ``timesteps`` (interpolated in ``walltime.csv``), or None."""
    path = run / "walltime.csv"
    if not path.is_file():
        return None
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from exc
    if table.shape[0] == 0:
        return None
    return np.interp(timesteps, table[:, 0], table[:, 1])


def _recipe_label(run: Path) -> str:
    """", heading frame, fine features, 400k steps" from the run's config.yml (empty without one; also
    HER, the clearance, facing, approach and closing rewards and a curriculum): runs of one algorithm under
    different recipes are different lines, not seeds of one."""
    import yaml

    path = run / "config.yml"
    if not path.is_file():
        return ""
    try:
        config = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from exc
    label = ", heading frame" if config.get("obs_frame") == "heading" else ""
    label += ", fine features" if config.get("fine_features") else ""
    label += ", HER" if config.get("her") else ""
    env_kwargs = config.get("env_kwargs") or {}
    for key in ("clearance_reward", "facing_reward", "approach_reward", "closing_reward"):
        weight = env_kwargs.get(key)
        label += f", {key.replace('_', ' ')} {float(weight):g}" if weight else ""
    label += ", curriculum" if config.get("curriculum") else ""
    steps = config.get("total_timesteps")
    return label + (f", {int(steps) / 1e3:g}k steps" if steps else "")


def group_curves(curves: list[Curve]) -> dict[str, dict[str, list[Curve]]]:
    """env id -> algo -> its runs, both sorted by name, runs by seed."""
    groups: dict[str, dict[str, list[Curve]]] = {}
    for c in curves:
        groups.setdefault(c.env_id, {}).setdefault(c.algo, []).append(c)
    return {env: {algo: sorted(runs, key=lambda c: (c.seed is None, c.seed or 0, str(c.run)))
                  for algo, runs in sorted(algos.items())} for env, algos in sorted(groups.items())}


def _aligned(runs: list[Curve], x: str = "steps") -> tuple[np.ndarray, np.ndarray]:
    """The x values (env steps, or wall seconds) of the shortest run and every run's success
    interpolated there (runs x points)."""
    xs = [c.timesteps if x == "steps" else c.wall for c in runs]
    grid = min(xs, key=lambda t: t[-1])
    return grid, np.stack([np.interp(grid, xi, c.success) for xi, c in zip(xs, runs, strict=True)])


def plot_env(env_id: str, algos: dict[str, list[Curve]], path: Path, band: str = "minmax",
             x: str = "steps") -> Path:
    """Write the figure of one env: mean success per algorithm with a min-max (or +-std) band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    try:
        for algo, runs in algos.items():
            grid, rates = _aligned(runs, x)
            if x == "wall":
                grid = grid / 60.0
            mean = rates.mean(axis=0)
            if band == "std":
                lo, hi = np.clip(mean - rates.std(axis=0), 0, 1), np.clip(mean + rates.std(axis=0), 0, 1)
            else:
                lo, hi = rates.min(axis=0), rates.max(axis=0)
            n = len(runs)
            (line,) = ax.plot(grid, mean, label=f"{algo} ({n} seed{'s' if n != 1 else ''})")
            ax.fill_between(grid, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
        ax.set(xlabel="env steps" if x == "steps" else "wall time since train.py's start (min)",
               ylabel="success rate (evaluation episodes)", ylim=(-0.02, 1.02),
               title=f"{env_id}: mean over seeds, {'min-max' if band != 'std' else '+-1 std'} band")
        ax.grid(alpha=0.3)
        # Below the axes: the recipes' labels are long, and inside they would hide the curves.
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.13), fontsize=8, frameon=False)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def final_table(groups: dict[str, dict[str, list[Curve]]]) -> list[dict]:
    """Per env and algo: seeds, env steps of the last evaluation, final success mean / std over seeds."""
    rows = []
    for env_id, algos in groups.items():
        for algo, runs in algos.items():
            finals = np.array([c.success[-1] for c in runs])
            rows.append({"env": env_id, "algo": algo, "seeds": [c.seed for c in runs],
                         "final_steps": [int(c.timesteps[-1]) for c in runs],
                         "final_success_mean": float(finals.mean()), "final_success_std": float(finals.std()),
                         "best_success_mean": float(_aligned(runs)[1].mean(axis=0).max())})
    return rows


def format_final_table(rows: list[dict]) -> str:
    """A markdown table of :func:`final_table`."""
    lines = ["| env | algo | seeds | env steps (last eval) | final success | best mean success |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        steps = sorted(set(r["final_steps"]))
        steps_text = str(steps[0]) if len(steps) == 1 else f"{steps[0]}-{steps[-1]}"
        seeds = ",".join("?" if s is None else str(s) for s in r["seeds"])
        lines.append(f"| {r['env']} | {r['algo']} | {len(r['seeds'])} ({seeds}) | {steps_text} | "
                     f"{100 * r['final_success_mean']:.1f}% +- {100 * r['final_success_std']:.1f}% | "
                     f"{100 * r['best_success_mean']:.1f}% |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> list[dict]:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", type=Path, metavar="RUNS_DIR", help="train.py's --out folder (runs/)")
    p.add_argument("--out", type=Path, help="folder for the figures (default: RUNS_DIR/plots)")
    p.add_argument("--band", choices=("minmax", "std"), default="minmax", help="the shaded band over seeds")
    p.add_argument("--x", choices=("steps", "wall"), default="steps",
                   help="x axis: env steps, or wall time since train.py's start (walltime.csv)")
    args = p.parse_args(argv)
    with exit_on_error():
        curves, skipped = load_runs(args.runs)
        if args.x == "wall":
            skipped += [f"{c.run}: no walltime.csv (--x wall)" for c in curves if c.wall is None]
            curves = [c for c in curves if c.wall is not None]
        for note in skipped:
            print(f"skipped {note}", file=sys.stderr)
        if not curves:
            raise ConfigError(f"no run under {args.runs} recorded successes")
        groups = group_curves(curves)
        out = args.out or args.runs / "plots"
        for env_id, algos in groups.items():
            name = f"{env_id}_success{'_wall' if args.x == 'wall' else ''}.png"
            print(f"wrote {plot_env(env_id, algos, out / name, args.band, args.x)}")
        rows = final_table(groups)
        print(format_final_table(rows))
    return rows


if __name__ == "__main__":
    main()
