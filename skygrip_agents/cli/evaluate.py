"""Score any agent on any SkyGrip env with the 5 cm end-effector metric (``skygrip-evaluate``, ``evaluate.py``).

    skygrip-evaluate --env SkyGrip-Align-v0 --agent expert --episodes 100 --seed 0 \
        [--env-kwargs obs_mode=rgbd wind_speed=1.0] [--perception classical|learned] [--workers N] \
        [--json out.json] [--plot DIR] [--video DIR] [--logs DIR]

``--agent`` is a spec of the agent registry (:mod:`skygrip_agents.registry`): ``expert``
(``expert:K=V,K=V`` sets ExpertSettings fields, e.g. ``expert:camera_margin=0``), ``random``,
``zero``, ``sb3:PATH`` (a saved stable-baselines3 model; ``sb3:ALGO:PATH`` names the algorithm,
default PPO), ``torch:PATH`` (a BC / DAgger / student ``policy.pt``), ``pretrained:NAME`` (a
policy shipped for ``--env``: ``rl``, the best RL one, or an algorithm such as ``ppo``; an
unknown NAME lists the shipped ones) or ``py:MODULE:FACTORY`` (your own agent).
Episode i uses seed ``seed + i``; ``--workers`` processes (default: the cores) play
them with the same results as one. An episode's outcome is ``info["is_success"]``
at its last step, as stable-baselines3 and rl-zoo read it: the end-effector
stayed within ``success_threshold`` for the env's ``hold_time`` with no flower
contact, and the episode did not fail afterwards. A truncated episode that ends
inside the 5 cm ball before the hold completes is not a success. The JSON keys
are the contract of DESIGN.md. ``--plot``, ``--video`` and ``--logs`` (what one looks into
single episodes with) refuse the report seeds (200,000 up): a report run writes its table only.
The episodes are played by :mod:`skygrip_agents.evaluation`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skygrip_agents.common import arguments as cli
from skygrip_agents.common.seeds import check_development_seeds
from skygrip_agents.evaluation import default_workers, format_table
from skygrip_agents.outputs import save_outputs
from skygrip_agents.perception import DETECTOR_KINDS
from skygrip_agents.registry import evaluate


def build_parser() -> cli.ArgumentParser:
    p = cli.ArgumentParser(description=__doc__.split("\n\n")[0])
    cli.add_env_arguments(p)
    p.add_argument("--agent", default="expert", help="expert | expert:K=V,... (ExpertSettings fields, e.g. "
                   "expert:camera_margin=0) | random | zero | sb3:PATH | torch:PATH | pretrained:NAME "
                   "(a shipped policy for --env: rl, ppo, ...) | py:MODULE:FACTORY (your own agent)")
    p.add_argument("--episodes", type=cli.positive_int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--perception", default="classical", choices=list(DETECTOR_KINDS),
                   help="the expert's detector in obs_mode=rgbd")
    p.add_argument("--workers", type=cli.positive_int, default=default_workers(),
                   help="processes playing the episodes (default: the cores; 1: this process only)")
    p.add_argument("--json", type=Path, help="write the summary JSON here")
    p.add_argument("--plot", type=Path, help="write trajectory / error plots to this folder (development seeds)")
    p.add_argument("--video", type=Path, help="write a video of the first episode to this folder (development "
                                              "seeds)")
    p.add_argument("--logs", type=Path, help="write per-episode logs (JSON) to this folder (development seeds)")
    p.add_argument("--no-progress", action="store_true")
    return p


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = build_parser().parse_args(argv)
    with cli.exit_on_error():
        looks = [flag for flag, value in (("--plot", args.plot), ("--video", args.video), ("--logs", args.logs))
                 if value is not None]
        if looks:  # a report run writes its table's figures, nothing to replay an episode from
            check_development_seeds(args.seed, args.episodes, " and ".join(looks))
        run = evaluate(args.env, args.agent, args.episodes, args.seed, cli.parse_env_kwargs(args.env_kwargs),
                       perception=args.perception, workers=args.workers, video=args.video is not None,
                       progress=not args.no_progress)
        summary = run.summary()
        print(format_table(summary))
        for path in save_outputs(run, summary, args.json, args.plot, args.video, args.logs):
            print(f"wrote {path}")
    return summary


if __name__ == "__main__":
    main()
