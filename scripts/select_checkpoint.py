"""Pick a trained SB3 run's model on development seeds (``skygrip_agents.selection``).

    python scripts/select_checkpoint.py RUN [--episodes 100] [--seed 7000] [--workers 2]
        [--env-kwargs K=V ...]

Plays ``RUN/best_model.zip`` and every ``RUN/checkpoints/rl_model_*_steps.zip`` on the same
development seeds (never the report seeds, 200,000 up) with the run's env at its default
settings (updated with ``--env-kwargs``, e.g. ``randomize_faults=True`` for a robust run: the
conditions the candidates are compared in), and copies the one with the highest success rate less flower-contact rate to
``RUN/selected/`` (``best_model.zip``, its ``vecnormalize.pkl``, the run's ``config.yml`` and
``args.yml``, and ``selection.json`` with every candidate's figures). Score it with
``python evaluate.py --env ENV --agent sb3:RUN/selected/best_model.zip``; ship it with
``python scripts/ship_policy.py RUN/selected``.
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from skygrip_agents import common
from skygrip_agents.evaluation import default_workers
from skygrip_agents.learning import select_checkpoint


def main(argv: list[str] | None = None) -> dict:
    p = common.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, help="a train.py run folder of an SB3 algorithm")
    p.add_argument("--episodes", type=common.positive_int, default=100)
    p.add_argument("--seed", type=int, default=7000, help="first development seed (episodes use seed + i)")
    p.add_argument("--workers", type=common.positive_int, default=default_workers())
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V",
                   help="env arguments the candidates are scored in (default: the env's defaults)")
    p.add_argument("--no-progress", action="store_true")
    args = p.parse_args(argv)
    with common.exit_on_error():
        record = select_checkpoint(args.run, args.episodes, args.seed, args.workers,
                                   progress=not args.no_progress, env_kwargs=common.parse_env_kwargs(args.env_kwargs))
    for c in record["candidates"]:
        mark = "  <- selected" if c["name"] == record["selected"] else ""
        print(f"{c['name']:>20}: success {100 * c['success_rate']:.1f}%, contacts "
              f"{100 * c['flower_contact_rate']:.1f}%, score {100 * c['score']:.1f}{mark}")
    print(f"wrote {args.run / 'selected'}")
    return record


if __name__ == "__main__":
    main()
