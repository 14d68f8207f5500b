"""Train stable-baselines3 baselines and imitation policies on the SkyGrip envs (``skygrip-train``, ``train.py``).

    skygrip-train --algo ppo|sac|td3|tqc --env SkyGrip-Align-v0 [--timesteps N] [--seed 0] [--n-envs 8]
        [--env-kwargs obs_mode=goal] [--her] [--recipe ppo_curriculum | --hyperparams my_ppo.yml] [--out runs]
        [--resume runs/ppo/SkyGrip-Align-v0_1] [--no-progress]
    skygrip-train --algo bc --env SkyGrip-Align-v0 --dataset skygrip/align/expert-v0 [--epochs 60]
    skygrip-train --algo dagger --env SkyGrip-Align-v0 [--rounds 6] [--episodes-per-round 40] [--beta 0.5]
        [--fine-features] [--history 4] [--dataset skygrip/align/expert-v0]
    skygrip-train --algo student --env SkyGrip-Align-v0 [--rounds 8] [--episodes-per-round 30]
        [--controller pretrained:dagger] [--near-weight 1] [--scan]

``bc`` and ``dagger`` (plain torch, state observations, :mod:`skygrip_agents.learning.cloning`)
and ``student`` (a CNN on the rgbd observation, DAgger with the state expert as a
privileged teacher, :mod:`skygrip_agents.learning.student`) write
``runs/<algo>/<env>_<n>/policy.pt``, scored with ``--agent torch:PATH/policy.pt``.

Hyperparameters come from the packaged recipe ``skygrip_agents/learning/recipes/<algo>.yml``
keyed by env id (``default`` first, then the id's overrides, then the command line;
``--hyperparams PATH`` reads another file). Each run writes
``runs/<algo>/<env>_<n>/``: ``model.zip`` (final) with ``vecnormalize_final.pkl``,
``best_model.zip`` with ``vecnormalize.pkl`` (saved together at each new best, when
observations are normalized), ``config.yml`` (the merged hyperparameters) and
``args.yml``, plus ``checkpoints/`` (``--resume RUN`` continues from the newest),
TensorBoard logs in ``tb/`` and ``timing.yml`` (wall time, env steps/s). Several
envs step in subprocesses (both cores). The recipe's ``env_kwargs`` come from the
YAML; ``--env-kwargs`` updates them. The evaluations during training use seeds from ``seed + 10000``
(development seeds: the report seeds are refused). Score the result with the same metric
as the expert::

    skygrip-evaluate --env SkyGrip-Align-v0 --agent sb3:ppo:runs/ppo/SkyGrip-Align-v0_1/best_model.zip

The logic lives in :mod:`skygrip_agents.learning`.
"""

from __future__ import annotations

from pathlib import Path

from skygrip_agents.common import arguments as cli
from skygrip_agents.learning import (
    ALGOS,
    MAX_HISTORY,
    RECIPES,
    TORCH_MODEL,
    VEC_ENVS,
    DaggerSettings,
    FitSettings,
    policy_dir,
    recipe_path,
    train,
    train_bc,
    train_dagger,
)
from skygrip_agents.learning.student import StudentTraining, train_student
from skygrip_env import ConfigError

IMITATION_ALGOS = ("bc", "dagger", "student")
_FIT, _DAGGER, _STUDENT = FitSettings(), DaggerSettings(), StudentTraining()


def build_parser() -> cli.ArgumentParser:
    p = cli.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", default="ppo", choices=ALGOS + IMITATION_ALGOS)
    cli.add_env_arguments(p)
    p.add_argument("--timesteps", type=cli.positive_int, help="override total_timesteps")
    p.add_argument("--n-envs", type=cli.positive_int, help="override n_envs")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--her", action="store_true", help="HER replay (sac/td3 with obs_mode=goal)")
    p.add_argument("--hyperparams", type=Path, help="a recipe file (YAML keyed by env id)")
    p.add_argument("--recipe", metavar="NAME", help="a packaged recipe, e.g. ppo_curriculum or tqc_her "
                                                    "(default: the --algo's own)")
    p.add_argument("--eval-freq", type=cli.positive_int,
                   help="env steps between evaluations (default: the recipe's eval_freq, else 20000)")
    p.add_argument("--eval-episodes", type=cli.positive_int, default=10)
    p.add_argument("--out", type=Path, default=Path("runs"))
    p.add_argument("--resume", type=Path, metavar="RUN",
                   help="continue a run folder from its newest checkpoint (--timesteps extends it)")
    p.add_argument("--checkpoint-freq", type=cli.positive_int, help="env steps between checkpoints")
    p.add_argument("--vec-env", default="batched", choices=VEC_ENVS,
                   help="RL: batched (the envs in this process, SkyGripVectorEnv; default), subproc or dummy "
                        "(stable-baselines3's SubprocVecEnv / DummyVecEnv)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    p.add_argument("--dataset", help="bc: the Minari dataset id (scripts/collect_demos.py); dagger: start "
                                     "the aggregate from it instead of round 0's expert flights")
    p.add_argument("--epochs", type=cli.positive_int,
                   help=f"bc / dagger: epochs per fit ({_FIT.epochs})")
    p.add_argument("--rounds", type=cli.positive_int,
                   help=f"dagger: rounds ({_DAGGER.rounds}); student: rounds ({_STUDENT.rounds})")
    p.add_argument("--beta", type=float, help="dagger / student: the expert flies round r with probability "
                   f"beta ** r ({_DAGGER.beta})")
    p.add_argument("--fine-features", action="store_true",
                   help="bc / dagger: also feed tanh(target_rel / 0.1 m) and tanh(uav_vel / 0.2 m/s)")
    p.add_argument("--history", type=int,
                   help="bc / dagger: the policy also reads this many past observations (0; at most "
                        f"{MAX_HISTORY})")
    p.add_argument("--controller", metavar="POLICY",
                   help="student: control by this state policy (a BC / DAgger policy.pt, or "
                        "pretrained:bc|dagger) fed perception's estimate; only perception is trained")
    p.add_argument("--near-weight", type=float,
                   help="student: weight of perception's loss on tanh(target_rel / 0.1 m), the last "
                        f"centimetres ({_STUDENT.near_weight:g})")
    p.add_argument("--perception-steps", type=cli.positive_int,
                   help=f"student: perception's Adam steps per round ({_STUDENT.steps_per_round})")
    p.add_argument("--scan", action="store_true",
                   help="student: look around (hover and turn) until the flower is first seen")
    p.add_argument("--episodes-per-round", type=cli.positive_int,
                   help=f"dagger: episodes per round ({_DAGGER.episodes_per_round}); student: "
                        f"({_STUDENT.episodes_per_round})")
    return p


def _controller_path(args) -> Path | None:
    """The student's ``--controller``: a policy.pt path, or ``pretrained:NAME`` of the env's shipped ones."""
    if args.controller is None:
        return None
    if args.controller.startswith("pretrained:"):
        return policy_dir(args.env, args.controller.split(":", 1)[1]) / TORCH_MODEL
    return Path(args.controller)


def _recipe(args) -> Path | None:
    """The recipe file: ``--hyperparams``, or the packaged ``--recipe`` (None: the algorithm's own)."""
    if args.recipe is None:
        return args.hyperparams
    if args.hyperparams is not None:
        raise ConfigError("give --hyperparams PATH or --recipe NAME, not both")
    path = recipe_path(args.recipe)
    if not path.is_file():
        packaged = sorted(p.name[:-4] for p in RECIPES.iterdir() if p.name.endswith(".yml"))
        raise ConfigError(f"--recipe {args.recipe}: no packaged recipe of that name; packaged: {', '.join(packaged)}")
    return path


def _imitation(args) -> Path:
    kwargs = cli.parse_env_kwargs(args.env_kwargs)
    if args.algo == "student":
        if args.fine_features:
            raise ConfigError("--fine-features is for bc and dagger (the student reads the camera)")
        if args.history is not None:
            raise ConfigError("--history is for bc and dagger (the student reads the camera)")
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
    if args.recipe is not None or args.hyperparams is not None:
        raise ConfigError("--recipe and --hyperparams are for the RL algorithms (ppo, sac, td3, tqc)")
    for flag, value in (("--controller", args.controller), ("--near-weight", args.near_weight),
                        ("--scan", args.scan or None), ("--perception-steps", args.perception_steps)):
        if value is not None:
            raise ConfigError(f"{flag} is for the student (--algo student)")
    # The record (args.yml) holds the values flown: the settings' defaults where none was given.
    args.epochs = _FIT.epochs if args.epochs is None else args.epochs
    args.history = 0 if args.history is None else args.history
    args.rounds = _DAGGER.rounds if args.rounds is None else args.rounds
    args.episodes_per_round = _DAGGER.episodes_per_round if args.episodes_per_round is None \
        else args.episodes_per_round
    if args.algo == "bc":
        if args.beta is not None:
            raise ConfigError("--beta is for dagger and student")
        if not args.dataset:
            raise ConfigError("--algo bc needs --dataset ID (record one with scripts/collect_demos.py)")
        if kwargs:
            raise ConfigError("--algo bc trains on the dataset's own env settings; drop --env-kwargs")
        return train_bc(args.env, args.dataset, seed=args.seed, out=args.out, record=vars(args),
                        epochs=args.epochs, fine_features=args.fine_features, history=args.history)
    return train_dagger(args.env, rounds=args.rounds, episodes_per_round=args.episodes_per_round,
                        beta=_DAGGER.beta if args.beta is None else args.beta,
                        seed=args.seed, env_kwargs=kwargs, out=args.out, record=vars(args),
                        progress=not args.no_progress, epochs=args.epochs, fine_features=args.fine_features,
                        dataset_id=args.dataset, history=args.history)


def _refuse_imitation_flags(args) -> None:
    """An RL algorithm given a flag of BC / DAgger / the student: refused, not ignored."""
    for flag in ("dataset", "epochs", "rounds", "beta", "history", "controller", "near_weight",
                 "perception_steps", "episodes_per_round"):
        if getattr(args, flag) is not None:
            raise ConfigError(f"--{flag.replace('_', '-')} is for the imitation algorithms "
                              f"({', '.join(IMITATION_ALGOS)}), not --algo {args.algo}")
    for flag in ("fine_features", "scan"):
        if getattr(args, flag):
            raise ConfigError(f"--{flag.replace('_', '-')} is for the imitation algorithms "
                              f"({', '.join(IMITATION_ALGOS)}), not --algo {args.algo}")


def main(argv: list[str] | None = None) -> Path:
    args = build_parser().parse_args(argv)
    with cli.exit_on_error():
        if args.algo in IMITATION_ALGOS:
            run = _imitation(args)
        else:
            _refuse_imitation_flags(args)
            run = train(args.algo, args.env, env_kwargs=cli.parse_env_kwargs(args.env_kwargs),
                        timesteps=args.timesteps, n_envs=args.n_envs, seed=args.seed, her=args.her,
                        hyperparams=_recipe(args), eval_freq=args.eval_freq,
                        eval_episodes=args.eval_episodes, out=args.out, record=vars(args),
                        resume=args.resume, progress=not args.no_progress,
                        checkpoint_freq=args.checkpoint_freq, vec_env=args.vec_env)
    timing = (run / "timing.yml").read_text().replace("\n", ", ").strip(", ")
    print(f"wrote {run} ({timing})")
    return run


if __name__ == "__main__":
    main()
