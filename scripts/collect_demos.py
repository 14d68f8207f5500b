"""Record the expert's demonstrations into a Minari dataset (needs the ``data`` extra).

    python scripts/collect_demos.py --env SkyGrip-Align-v0 --episodes 200 \
        --dataset-id skygrip/align/expert-v0 [--seed 0] [--env-kwargs obs_mode=rgbd ...] [--agent expert]

Episode i is reset with seed ``seed + i`` (development seeds: the report seeds are
refused). The dataset goes under ``MINARI_DATASETS_PATH`` (Minari's default folder
otherwise); see :mod:`skygrip_agents.learning.demos` for what it holds.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from skygrip_agents import AgentSpec, check_agent_name, common  # noqa: E402
from skygrip_agents.learning import collect_demos  # noqa: E402
from skygrip_env import ENV_IDS  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, choices=ENV_IDS)
    parser.add_argument("--episodes", type=common.positive_int, required=True)
    parser.add_argument("--dataset-id", required=True, help="e.g. skygrip/align/expert-v0")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    parser.add_argument("--agent", default="expert", help="expert (default) or any evaluate.py agent name")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    args = parser.parse_args(argv)
    with common.exit_on_error():
        kwargs = common.parse_env_kwargs(args.env_kwargs)
        agent = AgentSpec(check_agent_name(args.agent, args.env))
        dataset = collect_demos(args.env, args.episodes, args.dataset_id, seed=args.seed, env_kwargs=kwargs,
                                agent=agent, progress=not args.no_progress)
    print(f"wrote {args.dataset_id}: {dataset.total_episodes} episodes, {dataset.total_steps} steps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
