"""Why an off-policy run (SAC, TQC) learns or not: its critic's values against the returns it gets.

    python benchmarks/offpolicy_diagnostics.py RUN [RUN ...] [--episodes 5] [--seed 150000]
        [--json results/offpolicy_diagnostics.json]

For each run folder (``train.py --algo sac|tqc``) and each of its checkpoints
(``checkpoints/rl_model_<steps>_steps.zip``, then ``model.zip``), ``--episodes``
episodes on development seeds from ``--seed`` are flown with the policy's deterministic
action, in the run's training env (its recipe's ``env_kwargs`` and observation
transforms, so the rewards are the ones the critic learned). Per checkpoint:

* **Q overestimation**: the critic's value of the state-action pairs flown (SAC: the least
  of its Q networks; TQC: the mean of its kept quantiles) against the discounted return
  that actually followed (the model's ``gamma``) on the same steps. Steps whose discounted
  tail is cut by the episode's end by more than 1% of its weight (``gamma ** (T - t)`` >
  0.01) are left out unless the episode ended in a termination (then nothing follows).
  ``q_bias`` is the mean of Q minus return; a critic that diverges shows a bias that grows
  with the steps;
* **entropy**: the entropy coefficient (``ent_coef``) and the policy's mean log standard
  deviation per action dimension on the states flown (entropy collapse: the log std at its
  floor while the return is still low);
* **reward scale**: the return's and the step reward's magnitudes, and the episodes' success.

The TensorBoard scalars of the run (``train/ent_coef``, ``train/critic_loss``,
``train/actor_loss``, ``eval/mean_reward``, ``eval/success_rate``) are summarised beside
(first, last, least and largest value with their steps). Prints a table; writes JSON.
Development seeds only.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import time  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
import yaml  # noqa: E402

import skygrip_env  # noqa: E402, F401  (registers the ids)
from skygrip_agents.common import (
    ArgumentParser,
    check_development_seeds,
    exit_on_error,
    positive_int,
    write_result,  # noqa: E402
)
from skygrip_agents.learning import algo_class, checkpoints  # noqa: E402
from skygrip_env import ConfigError, check_obs_frame, wrap_observations  # noqa: E402

SCALARS = ("train/ent_coef", "train/critic_loss", "train/actor_loss", "eval/mean_reward", "eval/success_rate",
           "rollout/ep_rew_mean")
TAIL_WEIGHT = 0.01  # a step's return is kept when the cut-off tail weighs at most this (gamma ** steps left)


def run_models(run: Path) -> list[tuple[str, Path]]:
    """The run's checkpoints as (env steps, path), in step order, then ``("final", model.zip)``."""
    labelled = [(str(steps), path) for steps, path, _ in checkpoints(run)]
    if (run / "model.zip").is_file():
        labelled.append(("final", run / "model.zip"))
    return labelled


def critic_value(model, obs: np.ndarray, action: np.ndarray) -> float:
    """The critic's value of (obs, action): SAC the least Q, TQC the mean of the kept quantiles."""
    with torch.no_grad():
        o = torch.as_tensor(obs, dtype=torch.float32).reshape(1, -1)
        a = torch.as_tensor(model.policy.scale_action(action), dtype=torch.float32).reshape(1, -1)
        out = model.critic(o, a)
        if isinstance(out, torch.Tensor):  # TQC: (1, n_critics, n_quantiles)
            quantiles = torch.sort(out.reshape(1, -1))[0]
            kept = quantiles.shape[1] - model.top_quantiles_to_drop_per_net * model.critic.n_critics
            return float(quantiles[:, :kept].mean())
        return float(torch.min(torch.cat(out, dim=1)))


def log_std(model, obs: np.ndarray) -> float:
    """The policy's mean log standard deviation over the action dimensions at ``obs``."""
    with torch.no_grad():
        o = torch.as_tensor(obs, dtype=torch.float32).reshape(1, -1)
        _, value, _ = model.actor.get_action_dist_params(o)
        return float(value.mean())


def discounted_returns(rewards: list[float], gamma: float, terminated: bool) -> tuple[np.ndarray, np.ndarray]:
    """Each step's discounted return of ``rewards`` and which steps it is compared on: all of them
    after a termination (nothing follows), else those whose cut tail weighs at most :data:`TAIL_WEIGHT`."""
    returns = np.zeros(len(rewards))
    running = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * running
        returns[t] = running
    steps_left = len(rewards) - np.arange(len(rewards))
    keep = np.ones(len(rewards), bool) if terminated else gamma ** steps_left <= TAIL_WEIGHT
    return returns, keep


def fly(model, env: gym.Env, seed: int, gamma: float) -> dict:
    """One deterministic episode: per-step Q, return, log std and reward."""
    obs, _ = env.reset(seed=seed)
    qs, stds, rewards = [], [], []
    terminated = truncated = False
    info: dict = {}
    while not (terminated or truncated):
        action, _ = model.predict(obs, deterministic=True)
        qs.append(critic_value(model, obs, action))
        stds.append(log_std(model, obs))
        obs, reward, terminated, truncated, info = env.step(action)
        rewards.append(float(reward))
    returns, keep = discounted_returns(rewards, gamma, terminated)
    return {"q": np.asarray(qs)[keep], "g": returns[keep], "log_std": float(np.mean(stds)),
            "reward_abs_mean": float(np.mean(np.abs(rewards))), "success": bool(info.get("is_success", False)),
            "contact": bool(info.get("flower_contact", False)), "steps": len(rewards)}


def diagnose_checkpoint(model, env: gym.Env, episodes: int, seed: int, gamma: float) -> dict:
    flights = [fly(model, env, seed + i, gamma) for i in range(episodes)]
    q = np.concatenate([f["q"] for f in flights])
    g = np.concatenate([f["g"] for f in flights])
    ent = getattr(model, "log_ent_coef", None)
    return {"q_mean": float(q.mean()) if q.size else None, "return_mean": float(g.mean()) if g.size else None,
            "q_bias": float((q - g).mean()) if q.size else None, "steps_compared": int(q.size),
            "ent_coef": float(torch.exp(ent).item()) if ent is not None else None,
            "log_std_mean": float(np.mean([f["log_std"] for f in flights])),
            "reward_abs_mean": float(np.mean([f["reward_abs_mean"] for f in flights])),
            "success_rate": float(np.mean([f["success"] for f in flights])),
            "contact_rate": float(np.mean([f["contact"] for f in flights])),
            "episode_steps_mean": float(np.mean([f["steps"] for f in flights]))}


def scalars(run: Path) -> dict:
    """First, last, least and largest value (with steps) of each of :data:`SCALARS` in the run's tb logs."""
    try:
        from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    except ImportError:
        return {}
    out: dict = {}
    for events in sorted((run / "tb").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(events), size_guidance={"scalars": 0})
        acc.Reload()
        for tag in SCALARS:
            if tag not in acc.Tags().get("scalars", []):
                continue
            points = [(e.step, e.value) for e in acc.Scalars(tag)]
            out.setdefault(tag, []).extend(points)
    summary = {}
    for tag, points in out.items():
        points.sort()
        steps, values = zip(*points, strict=True)
        values = np.asarray(values)
        summary[tag] = {"first": [steps[0], float(values[0])], "last": [steps[-1], float(values[-1])],
                        "min": [steps[int(values.argmin())], float(values.min())],
                        "max": [steps[int(values.argmax())], float(values.max())], "points": len(values)}
    return summary


def training_env(run: Path) -> tuple[gym.Env, str]:
    """The run's training env (recipe env_kwargs and observation transforms) and its algo."""
    params = yaml.safe_load((run / "config.yml").read_text())
    args = yaml.safe_load((run / "args.yml").read_text())
    algo, env_id = str(args["algo"]), str(args["env"])
    if algo not in ("sac", "tqc", "td3"):
        raise ConfigError(f"run {run}: algo {algo!r} is not off-policy (sac, tqc, td3)")
    env = gym.make(env_id, **(params.get("env_kwargs") or {}))
    env = wrap_observations(env, check_obs_frame(str(params.get("obs_frame", "world"))),
                            bool(params.get("fine_features", False)))
    return env, algo


def main(argv: list[str] | None = None) -> None:
    parser = ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders of train.py --algo sac|tqc|td3")
    parser.add_argument("--episodes", type=positive_int, default=5)
    parser.add_argument("--seed", type=int, default=150_000, help="the first development seed")
    parser.add_argument("--json", type=Path, default=Path("results/offpolicy_diagnostics.json"))
    args = parser.parse_args(argv)
    with exit_on_error():
        check_development_seeds(args.seed, args.episodes)
        began = time.perf_counter()
        torch.set_num_threads(1)
        report = {"meta": {"episodes": args.episodes, "seed": args.seed}, "runs": {}}
        rows = []
        for run in args.runs:
            env, algo = training_env(run)
            entry = {"algo": algo, "gamma": None, "checkpoints": {}, "tensorboard": scalars(run)}
            for steps, path in run_models(run):
                model = algo_class(algo).load(path, device="cpu")
                entry["gamma"] = gamma = float(model.gamma)  # the model's own (the recipe may leave SB3's default)
                result = diagnose_checkpoint(model, env, args.episodes, args.seed, gamma)
                entry["checkpoints"][str(steps)] = result
                rows.append((run.name, steps, result))
                print(f"  {run} {steps}: {result}", flush=True)
            env.close()
            report["runs"][str(run)] = entry
        report["meta"]["wall_seconds"] = round(time.perf_counter() - began, 1)
        print("| run | env steps | Q mean | return mean | Q - return | ent_coef | log std | |r| per step | "
              "success | contact |")
        print("|---|---|---|---|---|---|---|---|---|---|")

        def f(x, fmt=".3g"):
            return "-" if x is None else format(x, fmt)

        for name, steps, r in rows:
            print(f"| {name} | {steps} | {f(r['q_mean'])} | {f(r['return_mean'])} | {f(r['q_bias'])} | "
                  f"{f(r['ent_coef'])} | {f(r['log_std_mean'])} | {f(r['reward_abs_mean'])} | "
                  f"{r['success_rate']:.0%} | {r['contact_rate']:.0%} |")
        write_result(args.json, report, seeds={"first": args.seed, "episodes": args.episodes},
                     wall_seconds=report["meta"]["wall_seconds"])
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
