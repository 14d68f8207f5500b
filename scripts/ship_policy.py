"""Copy a trained run's model into the package as a shipped policy (``pretrained:ALGO``).

    python scripts/ship_policy.py runs/ppo/SkyGrip-Hover-v0_2 [--rl] [--result summary.json]

Copies ``best_model.zip`` (as ``model.zip``; SB3's loader needs the optimizer state
it holds, ~1.8 MB for the PPO recipes) and its ``vecnormalize.pkl`` into
``skygrip_agents/learning/policies/<env>/<algo>/`` with the run's
``config.yml`` and ``args.yml``, writes ``command.txt`` (the train.py command that
made the run) and, with ``--result``, the evaluate.py summary as ``result.json``.
``--rl`` makes it the env's ``pretrained:rl`` in ``skygrip_agents/learning/policies/index.yml``;
``--name NAME`` ships it as ``pretrained:NAME`` (folder ``<env>/<NAME>/``, e.g. ``rl_robust``).
A BC / DAgger / student run (``policy.pt``) ships its ``policy.pt`` with the same records;
``--hold-margin M`` (m, 0-0.05) sets the shipped copy's ``hold_margin`` (in ``policy.pt``, and
in ``config.yml``, where an SB3 agent reads it; state-observation runs, not HER's): the agent
moves the target it feeds the network ``M`` out along the flower's facing normal, so it holds
that much clear of the flower (the weights are the run's; ``command.txt`` records this command too);
``--clearance-reflex M`` (m, 0-0.1) sets a camera-only student's ``clearance_reflex``: it climbs,
level, when its depth image shows something within ``M`` of the end-effector plate or closing
on it within 0.15 s (``skygrip_agents.learning.student.StudentAgent``); ``--track-check`` sets its
``track_check``: it brakes, level, while its depth image contradicts its track of the flower.

Every shipped folder gets ``provenance.yml`` (:func:`write_provenance`): the run's own
``provenance.yml`` (the training command, commit and machine; null for runs older than it),
the train.py command, the selection rule (a run's ``selected/selection.json``; ship ``RUN/selected``
to ship the model it picked), the result
file, this command's provenance and the sha256 of every file shipped, by name
(``tests/test_ship_policy.py`` checks them).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import yaml

from skygrip_agents import common
from skygrip_agents.common import file_hashes, provenance
from skygrip_agents.learning import (
    MAX_HOLD_MARGIN,
    POLICIES,
    DaggerSettings,
    FitSettings,
    algo_class,
    load_policy,
    set_settings,
)
from skygrip_agents.learning.student import MAX_CLEARANCE_REFLEX
from skygrip_env import ConfigError

_FLAGS = ("env_kwargs", "timesteps", "n_envs", "hyperparams", "recipe", "eval_freq", "eval_episodes", "her",
          "dataset", "rounds", "episodes_per_round", "epochs", "fine_features", "beta", "controller",
          "near_weight", "scan", "perception_steps", "history")
# What train.py records for BC / DAgger when a flag was not given (their settings' defaults).
_IMITATION_DEFAULTS = {"epochs": FitSettings().epochs, "rounds": DaggerSettings().rounds,
                       "episodes_per_round": DaggerSettings().episodes_per_round, "history": 0}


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


def ship(run: Path, rl: bool, result: Path | None, hold_margin: float | None = None,
         clearance_reflex: float | None = None, track_check: bool = False, name: str | None = None) -> Path:
    args = yaml.safe_load((run / "args.yml").read_text())
    algo, env_id = str(args["algo"]), str(args["env"])
    if name is not None and (not name.replace("_", "").isalnum() or name in ("rl", "index")):
        raise ConfigError(f"--name={name!r} must be letters, digits and '_' (e.g. rl_robust), not 'rl'")
    has_pt = (run / "policy.pt").is_file()
    settings = load_policy(run / "policy.pt")[1] if has_pt else {}  # it loads
    if clearance_reflex is not None:
        if algo != "student":
            raise ConfigError(f"--clearance-reflex applies to camera-only student runs; {run} is {algo}")
        if not 0.0 <= clearance_reflex <= MAX_CLEARANCE_REFLEX:
            raise ConfigError(f"--clearance-reflex={clearance_reflex} must be within "
                              f"[0, {MAX_CLEARANCE_REFLEX}] m")
    if track_check:
        if algo != "student":
            raise ConfigError(f"--track-check applies to camera-only student runs; {run} is {algo}")
        if not settings.get("track"):
            raise ConfigError(f"--track-check needs a student that keeps a track; {run}'s does not")
    if hold_margin is not None:
        if not has_pt and args.get("her"):
            raise ConfigError(f"--hold-margin applies to state observations; {run} is a HER (goal) run")
        if not 0.0 <= hold_margin <= MAX_HOLD_MARGIN:
            raise ConfigError(f"--hold-margin={hold_margin} must be within [0, {MAX_HOLD_MARGIN}] m")
    # settings of the shipped policy.pt beyond the run's (its weights stay the run's)
    given = {"hold_margin": hold_margin, "clearance_reflex": clearance_reflex}
    values: dict = {key: float(value) for key, value in given.items() if value is not None}
    if track_check:
        values["track_check"] = True
    out = POLICIES / env_id / (name or algo)
    out.mkdir(parents=True, exist_ok=True)
    if has_pt:
        if values:
            set_settings(run / "policy.pt", out / "policy.pt", **values)
        elif (run / "policy.pt").resolve() != (out / "policy.pt").resolve():
            shutil.copyfile(run / "policy.pt", out / "policy.pt")
    else:
        algo_class(algo).load(run / "best_model.zip", device="cpu")  # it loads
        shutil.copyfile(run / "best_model.zip", out / "model.zip")
    for record in ("config.yml", "args.yml", "vecnormalize.pkl"):
        if (run / record).is_file() and (run / record).resolve() != (out / record).resolve():
            shutil.copyfile(run / record, out / record)
    command = train_command(args) + "\n"
    if values:
        config = yaml.safe_load((out / "config.yml").read_text()) if (out / "config.yml").is_file() else {}
        config.update(values)
        (out / "config.yml").write_text(yaml.safe_dump(config))
        command += "python scripts/ship_policy.py RUN" + "".join(
            f" --{k.replace('_', '-')}" + ("" if v is True else f" {v:g}") for k, v in values.items()) + "\n"
    (out / "command.txt").write_text(command)
    if result is not None:
        shutil.copyfile(result, out / "result.json")
    # a run's checkpoint picked on development seeds ships from RUN/selected/ (select_checkpoint)
    trained = run.parent if run.name == "selected" else run
    selection = trained / "selected" / "selection.json"
    write_provenance(out, training=_run_provenance(trained), command=command.strip().splitlines(),
                     selection=_selection_rule(selection) if selection.is_file() else None,
                     result=str(result) if result is not None else None)
    if rl:
        index_path = POLICIES / "index.yml"
        index = yaml.safe_load(index_path.read_text()) or {}
        index[env_id] = {"rl": name or algo}
        header = "".join(line for line in index_path.read_text().splitlines(keepends=True)
                         if line.startswith("#") and "No policies" not in line)
        index_path.write_text(header + yaml.safe_dump(index))
    return out


def _run_provenance(run: Path) -> dict | None:
    """The run's provenance.yml, with its wall time (train.py's whole call: ``timing.yml``) added."""
    path = run / "provenance.yml"
    if not path.is_file():
        return None
    record = yaml.safe_load(path.read_text())
    timing = yaml.safe_load((run / "timing.yml").read_text()) if (run / "timing.yml").is_file() else {}
    wall = (timing or {}).get("total_wall_seconds", (timing or {}).get("wall_seconds"))
    if wall is not None:
        record["wall_seconds"] = float(wall)
    return record


def _selection_rule(path: Path) -> dict:
    """What picked the shipped model among a run's checkpoints (scripts/select_checkpoint.py)."""
    import json

    chosen = json.loads(path.read_text())
    return {k: chosen[k] for k in ("rule", "selected", "env", "seed", "episodes", "env_kwargs") if k in chosen}


def write_provenance(folder: Path, *, training: dict | None, command: list[str], selection: dict | None,
                     result: str | None, shipped_by: dict | None = None) -> Path:
    """``folder/provenance.yml``: where the shipped policy came from and the sha256 of its files."""
    record = {"training": training, "command": command, "selection": selection, "result": result,
              "shipped_by": shipped_by if shipped_by is not None else provenance(),
              "files": file_hashes(folder)}
    path = folder / "provenance.yml"
    path.write_text(yaml.safe_dump(record, sort_keys=False))
    return path


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path)
    p.add_argument("--rl", action="store_true", help="make it the env's pretrained:rl")
    p.add_argument("--result", type=Path, help="evaluate.py JSON of this model on the report seeds")
    p.add_argument("--name", help="ship as pretrained:NAME (default: the run's algorithm), e.g. rl_robust")
    p.add_argument("--hold-margin", type=float, metavar="M",
                   help="m: the shipped BC / DAgger / student policy holds M out along the flower's normal")
    p.add_argument("--clearance-reflex", type=float, metavar="M",
                   help="m: the shipped student climbs when its depth shows something within M of the plate")
    p.add_argument("--track-check", action="store_true",
                   help="the shipped student brakes while its depth contradicts its track of the flower")
    args = p.parse_args(argv)
    with common.exit_on_error():
        if not ((args.run / "best_model.zip").is_file() or (args.run / "policy.pt").is_file()):
            raise ConfigError(f"{args.run} has no best_model.zip or policy.pt")
        out = ship(args.run, args.rl, args.result, args.hold_margin, args.clearance_reflex, args.track_check,
                   args.name)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
