"""The RL baselines table: train each recipe on several seeds, score it on the report seeds beside the expert.

    python benchmarks/rl_baselines.py [--recipes ppo:SkyGrip-Hover-v0 ...] [--seeds 0 1 2]
        [--timesteps N] [--episodes 100] [--out runs/rl_baselines] [--from-runs DIR]
        [--workers N] [--no-expert] [--json benchmarks/results/rl_baselines.json]

For each recipe (``ALGO:ENV``: the packaged recipe ``<algo>.yml``'s section for the env)
and seed, ``skygrip_agents.learning.train`` trains a run folder under ``--out``
(``--timesteps`` overrides the recipe's budget: a smoke run); ``--from-runs DIR``
trains nothing and takes the newest run folder under DIR whose ``args.yml`` has
that algo, env and seed (and, with ``--timesteps``, that budget). Each run's
``selected/best_model.zip`` (a recipe's ``select_checkpoint``: the model picked on development
seeds, ``skygrip_agents.selection``), else ``best_model.zip`` (its ``model.zip`` if no
evaluation during training saved one)
is scored on ``--episodes`` report seeds from 200000, which training never sees,
and so is the expert, both in the env's default settings: of the recipe's
``env_kwargs`` only the policy's interface (:data:`INTERFACE_KWARGS`: observation,
action, rates, image size) carries over, not its training conditions
(``terminate_on_success``, wind, noise, reward). The table gives per recipe: the success rate (mean +- sample
std over seeds), the final end-effector error (median over seeds of each run's
median, cm), the flower-contact rate (mean over seeds), the training wall time per
run (s), the training env steps per second (mean over runs) and each seed's time to target
(:data:`TARGETS`: the wall time from train.py's start until the scored model existed, its
evaluations during training and any checkpoint selection counted, where that model meets the
env's target on the report seeds; "not met" where it does not). The JSON is
rewritten (atomically) after every run, so an interrupted benchmark keeps what it
measured.
"""

from __future__ import annotations

import json
import os
import time
import zipfile
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import yaml  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents import evaluate, learning  # noqa: E402
from skygrip_agents.common import REPORT_SEEDS, ArgumentParser, exit_on_error, positive_int, write_result  # noqa: E402
from skygrip_agents.evaluation import default_workers  # noqa: E402
from skygrip_env import ConfigError  # noqa: E402

#: The recipes of the RL table: (algorithm, env id), trained from scratch with the packaged recipes/<algo>.yml.
#: ``<algo>_her`` is ``<algo>`` with the recipe ``<algo>_her.yml`` (HER on ``obs_mode=goal``);
#: ``<algo>_curriculum`` with the recipe ``<algo>_curriculum.yml`` (a start-spread curriculum).
RECIPES: tuple[tuple[str, str], ...] = (
    ("ppo", "SkyGrip-Hover-v0"), ("sac", "SkyGrip-Hover-v0"), ("td3", "SkyGrip-Hover-v0"),
    ("tqc", "SkyGrip-Hover-v0"), ("tqc_her", "SkyGrip-Hover-v0"),
    ("ppo", "SkyGrip-Align-v0"), ("sac", "SkyGrip-Align-v0"), ("td3", "SkyGrip-Align-v0"),
    ("tqc", "SkyGrip-Align-v0"),
    ("ppo", "SkyGrip-Approach-v0"), ("ppo_curriculum", "SkyGrip-Approach-v0"), ("sac", "SkyGrip-Approach-v0"),
)
CURRICULUM_SUFFIX = "_curriculum"
#: The env arguments a policy depends on; evaluation keeps them from the training env_kwargs.
INTERFACE_KWARGS = ("obs_mode", "action_mode", "control_rate", "physics_rate", "image_width", "image_height")
REPORT_SEED = REPORT_SEEDS  # the first report seed: no training run or tuning uses it or later ones
#: Time-to-target targets per env: (least success, largest final-error median (m), largest contact
#: rate, most wall seconds from train.py's start to the scored model); None: not a condition.
TARGETS: dict[str, tuple[float, float | None, float | None, float]] = {
    "SkyGrip-Hover-v0": (0.99, 0.01, None, 180.0),
    "SkyGrip-Align-v0": (0.90, 0.02, 0.02, 600.0),
    "SkyGrip-Approach-v0": (0.90, None, 0.02, 900.0),
}
SUMMARY_KEYS = ("success_rate", "success_ci95", "ee_error_final_median_m", "ee_error_final_p90_m",
                "time_to_success_median_s", "flower_contact_rate", "crash_rate", "sim_seconds",
                "wall_seconds")


def parse_recipe(text: str) -> tuple[str, str]:
    """``ALGO:ENV`` to (algo, env id); ConfigError for an unknown env id or a malformed pair."""
    algo, sep, env_id = text.partition(":")
    if not sep or not algo:
        raise ConfigError(f"--recipes: {text!r} is not ALGO:ENV (e.g. ppo:SkyGrip-Hover-v0)")
    if env_id not in skygrip_env.ENV_IDS:
        raise ConfigError(f"--recipes {text}: env {env_id!r} is unknown; use one of "
                          f"{', '.join(skygrip_env.ENV_IDS)}")
    return algo.lower(), env_id


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        return {}
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from exc
    return data if isinstance(data, dict) else {}


def _run_number(run: Path) -> int:
    suffix = run.name.rsplit("_", 1)[-1]
    return int(suffix) if suffix.isdigit() else -1


def split_recipe_algo(algo: str) -> tuple[str, bool]:
    """(the SB3 algorithm, HER or not) of a recipe's algo name: ``tqc_her`` -> ("tqc", True),
    ``ppo_curriculum`` -> ("ppo", False)."""
    algo = algo.removesuffix(CURRICULUM_SUFFIX)
    base, her = (algo[:-4], True) if algo.endswith("_her") else (algo, False)
    return base, her


def find_run(runs_dir: Path, algo: str, env_id: str, seed: int, timesteps: int | None = None) -> Path:
    """The newest run folder under ``runs_dir`` trained with ``algo``, ``env_id`` and ``seed`` (args.yml;
    ``<algo>_her``: with HER, from its config.yml).

    With ``timesteps`` the run's ``config.yml`` budget must equal it. None found: ConfigError.
    """
    base, her = split_recipe_algo(algo)
    found = []
    for args_file in Path(runs_dir).glob("*/*/args.yml"):
        args = _read_yaml(args_file)
        if str(args.get("algo", "")).lower() != base or args.get("env") != env_id:
            continue
        config = _read_yaml(args_file.parent / "config.yml")
        if bool(config.get("her", False) or args.get("her", False)) != her:
            continue
        if bool(config.get("curriculum")) != algo.endswith(CURRICULUM_SUFFIX):
            continue
        if timesteps is not None and config.get("total_timesteps") != timesteps:
            continue
        found.append((args.get("seed"), args_file.parent))
    matching = [run for s, run in found if s == seed]
    if not matching:
        seeds = sorted({str(s) for s, _ in found})
        budget = f" and total_timesteps {timesteps}" if timesteps is not None else ""
        raise ConfigError(f"no run of {algo} on {env_id} with seed {seed}{budget} under {runs_dir} "
                          f"(seeds found: {', '.join(seeds) or 'none'})")
    return max(matching, key=lambda run: (_run_number(run), str(run)))


def run_facts(run: Path) -> dict[str, Any]:
    """What a run folder says: model to score, env kwargs (training's; evaluation's), env steps,
    training wall time (s) and env steps/s."""
    args, config = _read_yaml(run / "args.yml"), _read_yaml(run / "config.yml")
    timing = _read_yaml(run / "timing.yml")  # train()'s wall time and env steps, when it writes them
    best, selected = run / "best_model.zip", run / "selected" / "best_model.zip"
    model = selected if selected.is_file() else best if best.is_file() else run / "model.zip"
    if not model.is_file():
        raise ConfigError(f"run {run} has neither best_model.zip nor model.zip (still training?)")
    steps = timing.get("env_steps") or _num_timesteps(run / "model.zip") or config.get("total_timesteps")
    wall = timing.get("wall_seconds")
    if wall is None and (run / "model.zip").is_file():  # from the file times: args.yml first, model last
        wall = (run / "model.zip").stat().st_mtime - (run / "args.yml").stat().st_mtime
    env_kwargs = config.get("env_kwargs") or args.get("env_kwargs") or {}
    kind = "selected" if model == selected else "best" if model == best else "final"
    total = timing.get("total_wall_seconds")
    ready = None  # s from train.py's start until the scored model existed (selection counted)
    if total is not None and (run / "timing.yml").is_file():
        began = (run / "timing.yml").stat().st_mtime - float(total)
        ready = float(total) if kind != "best" else min(float(total), model.stat().st_mtime - began)
    return {"run": str(run), "model": kind, "model_path": str(model),
            "total_wall_seconds": None if total is None else float(total), "model_ready_seconds": ready,
            "train_env_kwargs": env_kwargs,
            "env_kwargs": {k: v for k, v in env_kwargs.items() if k in INTERFACE_KWARGS},
            "env_steps": None if steps is None else int(steps),
            "train_wall_seconds": None if wall is None else float(wall),
            "env_steps_per_second": float(steps) / wall if steps and wall else None}


def _num_timesteps(model_zip: Path) -> int | None:
    """``num_timesteps`` in a saved stable-baselines3 model's ``data`` record, if readable."""
    try:
        with zipfile.ZipFile(model_zip) as z:
            return int(json.loads(z.read("data"))["num_timesteps"])
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, TypeError):
        return None


def score(env_id: str, agent: str, episodes: int, env_kwargs: dict, workers: int) -> dict[str, Any]:
    """The evaluation summary of ``agent`` on the report seeds, less its per-episode list."""
    summary = evaluate(env_id, agent, episodes, REPORT_SEED, env_kwargs, workers=workers).summary()
    failed = [r["seed"] for r in summary["per_episode"] if not r["success"]]
    return {**{k: summary[k] for k in SUMMARY_KEYS}, "episodes": summary["episodes"], "failed_seeds": failed}


def time_to_target(env_id: str, result: dict) -> float | None:
    """The run's time to target (s): when its scored model existed, if that model meets
    :data:`TARGETS` on the report seeds; None if it does not (or the env has no target)."""
    target = TARGETS.get(env_id)
    if target is None or result.get("model_ready_seconds") is None:
        return None
    success, error, contacts, seconds = target
    met = (result["success_rate"] >= success and (error is None or result["ee_error_final_median_m"] <= error)
           and (contacts is None or result["flower_contact_rate"] <= contacts)
           and result["model_ready_seconds"] <= seconds)
    return result["model_ready_seconds"] if met else None


def aggregate(runs: list[dict]) -> dict[str, Any]:
    """One table row from a recipe's runs: means, sample std and medians over seeds."""
    success = np.array([r["success_rate"] for r in runs])

    def mean_of(key):
        values = [r[key] for r in runs if r.get(key) is not None]
        return float(np.mean(values)) if values else None

    return {"seeds": [r["seed"] for r in runs], "success_mean": float(success.mean()),
            "success_std": float(success.std(ddof=1)) if len(runs) > 1 else 0.0,
            "success_per_seed": success.tolist(),
            "ee_error_final_median_m": float(np.median([r["ee_error_final_median_m"] for r in runs])),
            "flower_contact_rate_mean": mean_of("flower_contact_rate"),
            "flower_contact_rate_per_seed": [r.get("flower_contact_rate") for r in runs],
            "crash_rate_mean": mean_of("crash_rate"),
            "train_wall_seconds_mean": mean_of("train_wall_seconds"),
            "env_steps_per_second_mean": mean_of("env_steps_per_second"),
            "env_steps_mean": mean_of("env_steps"), "models": sorted({r["model"] for r in runs}),
            "model_ready_seconds_per_seed": [r.get("model_ready_seconds") for r in runs],
            "time_to_target_per_seed": [r.get("time_to_target_seconds") for r in runs],
            "target_met_every_seed": all(r.get("time_to_target_seconds") is not None for r in runs)}


def _per_seed(rates: list | None) -> str:
    """`` (a / b / c%)`` for more than one seed's rates, else nothing."""
    if not rates or len(rates) < 2 or any(x is None for x in rates):
        return ""
    return " (" + " / ".join(f"{100 * x:.0f}" for x in rates) + "%)"


def format_table(rows: list[dict]) -> str:
    """The markdown table of the aggregated rows (expert rows included)."""
    header = ("env", "algo", "seeds", "success (mean +- std)", "final err med", "contact", "train wall / run",
              "env steps/s", "env steps", "model", "time to target per seed")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]

    def num(x, fmt):
        return "-" if x is None else format(x, fmt)

    for r in rows:
        expert = r["algo"] == "expert"
        cells = [r["env"], r["algo"], "-" if expert else len(r["seeds"]),
                 f"{100 * r['success_mean']:.1f}%" + ("" if expert else f" +- {100 * r['success_std']:.1f}%"),
                 f"{100 * r['ee_error_final_median_m']:.2f} cm",
                 f"{100 * r['flower_contact_rate_mean']:.1f}%"
                 + _per_seed(r.get("flower_contact_rate_per_seed")),
                 "-" if expert else f"{num(r['train_wall_seconds_mean'], '.0f')} s",
                 "-" if expert else num(r["env_steps_per_second_mean"], ".0f"),
                 "-" if expert else num(r["env_steps_mean"], ".0f"), "-" if expert else "/".join(r["models"]),
                 "-" if expert else " / ".join("not met" if t is None else f"{t:.0f} s"
                                               for t in r.get("time_to_target_per_seed", []))]
        lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(lines)


def build_parser() -> ArgumentParser:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--recipes", nargs="+", metavar="ALGO:ENV", default=[f"{a}:{e}" for a, e in RECIPES],
                   help="recipes to run (default: the module's RECIPES table)")
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="training seeds")
    p.add_argument("--timesteps", type=positive_int, help="override every recipe's budget (a smoke run)")
    p.add_argument("--eval-freq", type=positive_int,
                   help="env steps between the evaluations during training (default: the recipe's, else 20000)")
    p.add_argument("--episodes", type=positive_int, default=100, help=f"report seeds from {REPORT_SEED}")
    p.add_argument("--out", type=Path, default=Path("runs/rl_baselines"), help="where training writes runs")
    p.add_argument("--from-runs", type=Path, metavar="DIR", help="train nothing: score the run folders here")
    p.add_argument("--workers", type=positive_int, default=default_workers(),
                   help="evaluation processes (default: the cores)")
    p.add_argument("--no-expert", action="store_true", help="do not score the expert")
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/rl_baselines.json"))
    return p


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    seeds = {"training": args.seeds, "report_first": REPORT_SEED, "episodes": args.episodes}

    def save(wall: float) -> None:  # the report so far (complete: False) or the whole of it
        write_result(args.json, report, seeds=seeds, wall_seconds=wall)

    with exit_on_error():
        recipes = list(dict.fromkeys(parse_recipe(r) for r in args.recipes))
        if args.from_runs is not None:  # every run must be there before anything is scored
            chosen = {(a, e, s): find_run(args.from_runs, a, e, s, args.timesteps)
                      for a, e in recipes for s in args.seeds}
        else:
            for algo, env_id in recipes:
                if split_recipe_algo(algo)[0] not in learning.ALGOS:
                    raise ConfigError(f"--recipes {algo}:{env_id}: algo {algo!r} is not one of "
                                      f"{', '.join(learning.ALGOS)} (or <algo>_her, <algo>_curriculum)")
                if not learning.recipe_path(algo).is_file():
                    raise ConfigError(f"--recipes {algo}:{env_id}: no packaged recipe {algo}.yml")
        report = {"meta": {"recipes": [f"{a}:{e}" for a, e in recipes], "seeds": args.seeds,
                           "timesteps": args.timesteps, "episodes": args.episodes, "report_seed": REPORT_SEED,
                           "from_runs": None if args.from_runs is None else str(args.from_runs),
                           "workers": args.workers, "cpu_count": default_workers(),
                           "time": time.strftime("%Y-%m-%dT%H:%M:%S"), "complete": False},
                  "rows": [], "runs": [], "expert": []}
        experts: dict[tuple, dict] = {}
        for algo, env_id in recipes:
            runs = []
            for seed in args.seeds:
                if args.from_runs is not None:
                    run = chosen[algo, env_id, seed]
                    measured = None
                else:
                    t0 = time.perf_counter()
                    base, _ = split_recipe_algo(algo)  # <algo>_her: HER comes from its recipe file
                    run = learning.train(base, env_id, seed=seed, out=args.out, timesteps=args.timesteps,
                                         eval_freq=args.eval_freq, hyperparams=learning.recipe_path(algo))
                    measured = time.perf_counter() - t0
                facts = run_facts(run)
                if measured is not None and not (run / "timing.yml").is_file():
                    facts["train_wall_seconds"] = measured
                    facts["env_steps_per_second"] = (facts["env_steps"] or 0) / measured or None
                agent = f"sb3:{split_recipe_algo(algo)[0]}:{facts['model_path']}"
                result = {"algo": algo, "env": env_id, "seed": seed, **facts,
                          **score(env_id, agent, args.episodes, facts["env_kwargs"], args.workers)}
                result["time_to_target_seconds"] = time_to_target(env_id, result)
                runs.append(result)
                report["runs"].append(result)
                print(f"{algo} {env_id} seed {seed}: {100 * result['success_rate']:.1f}% success "
                      f"({result['model']} model of {run})", flush=True)
                save(time.perf_counter() - start)
            report["rows"].append({"env": env_id, "algo": algo, **aggregate(runs)})
            key = (env_id, json.dumps(runs[0]["env_kwargs"], sort_keys=True))
            if not args.no_expert and key not in experts:
                experts[key] = {"env": env_id, "algo": "expert", "env_kwargs": runs[0]["env_kwargs"],
                                **score(env_id, "expert", args.episodes, runs[0]["env_kwargs"], args.workers)}
                report["expert"].append(experts[key])
                save(time.perf_counter() - start)
        rows = []
        for env_id in dict.fromkeys(e for _, e in recipes):
            rows += [r for r in report["rows"] if r["env"] == env_id]
            rows += [_expert_row(x) for x in report["expert"] if x["env"] == env_id]
        total = time.perf_counter() - start
        report["meta"].update(complete=True, total_wall_seconds=total)
        save(total)
    print(f"report seeds {REPORT_SEED}..{REPORT_SEED + args.episodes - 1}, training seeds {args.seeds}, "
          f"budget {args.timesteps or 'from the recipes'}")
    print(format_table(rows))
    print(f"wrote {args.json}")
    print(f"total wall time {total:.1f} s")
    return report


def _expert_row(x: dict) -> dict:
    return {"env": x["env"], "algo": "expert", "seeds": [], "success_mean": x["success_rate"],
            "success_std": 0.0,
            "ee_error_final_median_m": x["ee_error_final_median_m"],
            "flower_contact_rate_mean": x["flower_contact_rate"]}


if __name__ == "__main__":
    main()
