"""Train stable-baselines3 baselines and imitation policies on the SkyGrip envs.

    python train.py --algo ppo|sac|td3|tqc --env SkyGrip-Align-v0 [--timesteps N] [--seed 0] [--n-envs 8]
        [--env-kwargs obs_mode=goal] [--her] [--hyperparams hyperparams/ppo.yml] [--out runs]
        [--resume runs/ppo/SkyGrip-Align-v0_1] [--no-progress]
    python train.py --algo bc --env SkyGrip-Align-v0 --dataset skygrip/align/expert-v0 [--epochs 60]
    python train.py --algo dagger --env SkyGrip-Align-v0 [--rounds 6] [--episodes-per-round 40] [--beta 0.5]
        [--fine-features] [--dataset skygrip/align/expert-v0]
    python train.py --algo student --env SkyGrip-Align-v0 [--rounds 8] [--episodes-per-round 30]
        [--controller pretrained:dagger] [--near-weight 1] [--scan]

``bc`` and ``dagger`` (plain torch, state observations, :mod:`skygrip_agents.imitation`)
and ``student`` (a CNN on the rgbd observation, DAgger with the state expert as a
privileged teacher, :mod:`skygrip_agents.student`) write
``runs/<algo>/<env>_<n>/policy.pt``, scored with ``--agent torch:PATH/policy.pt``.

Hyperparameters come from ``hyperparams/<algo>.yml`` keyed by env id (``default``
first, then the id's overrides, then the command line). Each run writes
``runs/<algo>/<env>_<n>/``: ``model.zip`` (final) with ``vecnormalize_final.pkl``,
``best_model.zip`` with ``vecnormalize.pkl`` (saved together at each new best, when
observations are normalized), ``config.yml`` (the merged hyperparameters) and
``args.yml``, plus ``checkpoints/`` (``--resume RUN`` continues from the newest),
TensorBoard logs in ``tb/`` and ``timing.yml`` (wall time, env steps/s). Several
envs step in subprocesses (both cores). The recipe's ``env_kwargs`` come from the
YAML; ``--env-kwargs`` updates them. The evaluations during training use seeds from ``seed + 10000``
(``--seed`` must stay below 90000: the report seeds start at 100000). Score the
result with the same metric as the expert::

    python evaluate.py --env SkyGrip-Align-v0 --agent sb3:ppo:runs/ppo/SkyGrip-Align-v0_1/best_model.zip

The logic lives in ``skygrip_agents.training``.
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from skygrip_agents import cli
from skygrip_agents.training import ALGOS, train

IMITATION_ALGOS = ("bc", "dagger", "student")


def build_parser() -> cli.ArgumentParser:
    p = cli.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", default="ppo", choices=ALGOS + IMITATION_ALGOS)
    cli.add_env_arguments(p)
    p.add_argument("--timesteps", type=cli.positive_int, help="override total_timesteps")
    p.add_argument("--n-envs", type=cli.positive_int, help="override n_envs")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--her", action="store_true", help="HER replay (sac/td3 with obs_mode=goal)")
    p.add_argument("--hyperparams", type=Path)
    p.add_argument("--eval-freq", type=cli.positive_int, default=20000, help="env steps between evaluations")
    p.add_argument("--eval-episodes", type=cli.positive_int, default=10)
    p.add_argument("--out", type=Path, default=Path("runs"))
    p.add_argument("--resume", type=Path, metavar="RUN",
                   help="continue a run folder from its newest checkpoint (--timesteps extends it)")
    p.add_argument("--checkpoint-freq", type=cli.positive_int, help="env steps between checkpoints")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--dataset", help="bc: the Minari dataset id (scripts/collect_demos.py); dagger: start "
                                     "the aggregate from it instead of round 0's expert flights")
    p.add_argument("--epochs", type=cli.positive_int,
                   help="bc / dagger: epochs per fit (60)")
    p.add_argument("--rounds", type=cli.positive_int, help="dagger: rounds (6); student: rounds (8)")
    p.add_argument("--beta", type=float, help="dagger / student: the expert flies round r with probability "
                   "beta ** r (0.5)")
    p.add_argument("--fine-features", action="store_true",
                   help="bc / dagger: also feed tanh(target_rel / 0.1 m) and tanh(uav_vel / 0.2 m/s)")
    p.add_argument("--controller", metavar="POLICY",
                   help="student: control by this state policy (a BC / DAgger policy.pt, or "
                        "pretrained:bc|dagger) fed perception's estimate; only perception is trained")
    p.add_argument("--near-weight", type=float,
                   help="student: weight of perception's loss on tanh(target_rel / 0.1 m), the last "
                        "centimetres (0)")
    p.add_argument("--perception-steps", type=cli.positive_int,
                   help="student: perception's Adam steps per round (600)")
    p.add_argument("--scan", action="store_true",
                   help="student: look around (hover and turn) until the flower is first seen")
    p.add_argument("--episodes-per-round", type=cli.positive_int,
                   help="dagger: episodes per round (40); student: (30)")
    return p


def _controller_path(args) -> Path | None:
    """The student's ``--controller``: a policy.pt path, or ``pretrained:NAME`` of the env's shipped ones."""
    if args.controller is None:
        return None
    if args.controller.startswith("pretrained:"):
        from skygrip_agents.pretrained import TORCH_MODEL, policy_dir

        return policy_dir(args.env, args.controller.split(":", 1)[1]) / TORCH_MODEL
    return Path(args.controller)


def _imitation(args) -> Path:
    from skygrip_agents.imitation import train_bc, train_dagger
    from skygrip_env import ConfigError

    kwargs = cli.parse_env_kwargs(args.env_kwargs)
    if args.algo == "student":
        from skygrip_agents.student import train_student

        if args.fine_features:
            raise ConfigError("--fine-features is for bc and dagger (the student reads the camera)")
        if args.epochs is not None:
            raise ConfigError("--epochs is for bc and dagger; the student fits a fixed number of "
                              "steps per round")
        options = {k: v for k, v in (("rounds", args.rounds), ("episodes_per_round", args.episodes_per_round),
                                     ("beta", args.beta), ("controller", _controller_path(args)),
                                     ("near_weight", args.near_weight), ("scan", args.scan or None),
                                     ("steps_per_round", args.perception_steps))
                   if v is not None}
        return train_student(args.env, seed=args.seed, env_kwargs=kwargs, out=args.out, record=vars(args),
                             progress=not args.no_progress, **options)
    for flag, value in (("--controller", args.controller), ("--near-weight", args.near_weight),
                        ("--scan", args.scan or None), ("--perception-steps", args.perception_steps)):
        if value is not None:
            raise ConfigError(f"{flag} is for the student (--algo student)")
    args.epochs = 60 if args.epochs is None else args.epochs
    args.rounds = 6 if args.rounds is None else args.rounds
    args.episodes_per_round = 40 if args.episodes_per_round is None else args.episodes_per_round
    if args.algo == "bc":
        if args.beta is not None:
            raise ConfigError("--beta is for dagger and student")
        if not args.dataset:
            raise ConfigError("--algo bc needs --dataset ID (record one with scripts/collect_demos.py)")
        if kwargs:
            raise ConfigError("--algo bc trains on the dataset's own env settings; drop --env-kwargs")
        return train_bc(args.env, args.dataset, seed=args.seed, out=args.out, record=vars(args),
                        epochs=args.epochs, fine_features=args.fine_features)
    return train_dagger(args.env, rounds=args.rounds, episodes_per_round=args.episodes_per_round,
                        beta=0.5 if args.beta is None else args.beta,
                        seed=args.seed, env_kwargs=kwargs, out=args.out, record=vars(args),
                        progress=not args.no_progress, epochs=args.epochs, fine_features=args.fine_features,
                        dataset_id=args.dataset)


def main(argv: list[str] | None = None) -> Path:
    args = build_parser().parse_args(argv)
    with cli.exit_on_error():
        if args.algo in IMITATION_ALGOS:
            run = _imitation(args)
        else:
            run = train(args.algo, args.env, env_kwargs=cli.parse_env_kwargs(args.env_kwargs),
                        timesteps=args.timesteps, n_envs=args.n_envs, seed=args.seed, her=args.her,
                        hyperparams=args.hyperparams, eval_freq=args.eval_freq,
                        eval_episodes=args.eval_episodes, out=args.out, record=vars(args),
                        resume=args.resume, progress=not args.no_progress,
                        checkpoint_freq=args.checkpoint_freq)
    timing = (run / "timing.yml").read_text().replace("\n", ", ").strip(", ")
    print(f"wrote {run} ({timing})")
    return run


if __name__ == "__main__":
    main()
