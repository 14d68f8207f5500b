"""Copy a trained run's model into the package as a shipped policy (``pretrained:ALGO``).

    python scripts/ship_policy.py runs/ppo/SkyGrip-Hover-v0_2 [--rl] [--result summary.json]

Copies ``best_model.zip`` (as ``model.zip``; SB3's loader needs the optimizer state
it holds, ~1.8 MB for the PPO recipes) and its ``vecnormalize.pkl`` into
``agents/policies/<env>/<algo>/`` with the run's
``config.yml`` and ``args.yml``, writes ``command.txt`` (the train.py command that
made the run) and, with ``--result``, the evaluate.py summary as ``result.json``.
``--rl`` makes it the env's ``pretrained:rl`` in ``agents/policies/index.yml``.
A BC / DAgger run (``policy.pt``) ships its ``policy.pt`` with the same records.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import yaml

from skygrip_agents import cli
from skygrip_agents.pretrained import POLICIES
from skygrip_agents.training import algo_class
from skygrip_env import ConfigError

_FLAGS = ("env_kwargs", "timesteps", "n_envs", "hyperparams", "eval_freq", "eval_episodes", "her",
          "dataset", "rounds", "episodes_per_round", "epochs", "fine_features", "beta", "controller",
          "near_weight", "scan", "perception_steps")
_IMITATION_DEFAULTS = {"epochs": 60, "rounds": 6, "episodes_per_round": 40}


def train_command(args: dict) -> str:
    """The train.py command line recorded in a run's ``args.yml``."""
    parts = ["python train.py", f"--algo {args['algo']}", f"--env {args['env']}", f"--seed {args['seed']}"]
    for key in _FLAGS:
        value = args.get(key)
        if value in (None, False, [], {}) or (key == "eval_freq" and value == 20000) \
                or (key == "eval_episodes" and value == 10) or _IMITATION_DEFAULTS.get(key) == value \
                or (args["algo"] in ("bc", "dagger", "student") and key in ("eval_freq", "eval_episodes")):
            continue
        flag = "--" + key.replace("_", "-")
        if key == "env_kwargs":
            parts.append(flag + " " + " ".join(value if isinstance(value, list) else
                                               [f"{k}={v}" for k, v in value.items()]))
        elif value is True:
            parts.append(flag)
        else:
            parts.append(f"{flag} {value}")
    return " ".join(parts)


def ship(run: Path, rl: bool, result: Path | None) -> Path:
    args = yaml.safe_load((run / "args.yml").read_text())
    algo, env_id = str(args["algo"]), str(args["env"])
    out = POLICIES / env_id / algo
    out.mkdir(parents=True, exist_ok=True)
    if (run / "policy.pt").is_file():
        from skygrip_agents.imitation import load_policy

        load_policy(run / "policy.pt")  # it loads
        shutil.copyfile(run / "policy.pt", out / "policy.pt")
    else:
        algo_class(algo).load(run / "best_model.zip", device="cpu")  # it loads
        shutil.copyfile(run / "best_model.zip", out / "model.zip")
    for name in ("config.yml", "args.yml", "vecnormalize.pkl"):
        if (run / name).is_file():
            shutil.copyfile(run / name, out / name)
    (out / "command.txt").write_text(train_command(args) + "\n")
    if result is not None:
        shutil.copyfile(result, out / "result.json")
    if rl:
        index_path = POLICIES / "index.yml"
        index = yaml.safe_load(index_path.read_text()) or {}
        index[env_id] = {"rl": algo}
        header = "".join(line for line in index_path.read_text().splitlines(keepends=True)
                         if line.startswith("#") and "No policies" not in line)
        index_path.write_text(header + yaml.safe_dump(index))
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path)
    p.add_argument("--rl", action="store_true", help="make it the env's pretrained:rl")
    p.add_argument("--result", type=Path, help="evaluate.py JSON of this model on the report seeds")
    args = p.parse_args(argv)
    with cli.exit_on_error():
        if not ((args.run / "best_model.zip").is_file() or (args.run / "policy.pt").is_file()):
            raise ConfigError(f"{args.run} has no best_model.zip or policy.pt")
        print(f"wrote {ship(args.run, args.rl, args.result)}")


if __name__ == "__main__":
    main()
