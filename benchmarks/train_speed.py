"""PPO end to end: env steps per second, rollout against update time, on the old path and the new.

    python benchmarks/train_speed.py [--env SkyGrip-Approach-v0] [--steps 65536] [--repeats 1]
        [--paths subproc dummy batched batched_recipe] [--json benchmarks/results/train_speed.json]

Every path runs ``PPO.learn`` for ``--steps`` env steps from scratch, side by side in one
run, with the observation transforms and env kwargs of the id's packaged PPO recipe and
``VecNormalize`` as ``train.py`` builds them:

* ``subproc``: stable-baselines3's ``SubprocVecEnv`` (forkserver), one torch thread, the
  *former* recipe (8 envs, ``n_steps`` 256, batch 512, 10 epochs, 256 x 256 nets; the
  figures quoted in the issue that asked for the batched path);
* ``dummy``: ``DummyVecEnv`` (one process), one torch thread, the former recipe;
* ``batched``: :class:`skygrip_env.SkyGripVectorEnv` through
  :class:`skygrip_agents.learning.SB3VectorEnv` (physics on both cores), the former recipe;
* ``batched_recipe``: the batched path with the packaged recipe as it is now (its number of
  envs, rollout, batch, epochs, nets and ``torch_threads``).

The rollout time is measured from SB3's rollout start to its end (env steps, the policy's
forward passes and the buffer), the update time is the rest. Medians over ``--repeats``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import torch  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents.common import write_result  # noqa: E402
from skygrip_agents.learning import build_model, load_hyperparams, make_training_env  # noqa: E402
from skygrip_env import wrap_observations  # noqa: E402

#: The PPO recipe before the batched path (8 envs in subprocesses); the figures of the issue.
FORMER = {"n_envs": 8, "n_steps": 256, "batch_size": 512, "n_epochs": 10, "torch_threads": 1,
          "policy_kwargs": "dict(net_arch=dict(pi=[256, 256], vf=[256, 256]), log_std_init=-1.0)"}
PATHS = ("subproc", "dummy", "batched", "batched_recipe")


class RolloutClock(BaseCallback):
    """Wall seconds spent collecting rollouts."""

    def __init__(self) -> None:
        super().__init__()
        self.rollout = 0.0
        self._start = 0.0

    def _on_rollout_start(self) -> None:
        self._start = time.perf_counter()

    def _on_rollout_end(self) -> None:
        self.rollout += time.perf_counter() - self._start

    def _on_step(self) -> bool:
        return True


def params_for(path: str, env_id: str) -> dict:
    params = load_hyperparams("ppo", env_id)
    if path != "batched_recipe":
        params.update(FORMER)
    return params


def build_env(path: str, env_id: str, params: dict, seed: int):
    kwargs = dict(params.get("env_kwargs") or {})
    frame, fine = str(params.get("obs_frame", "world")), bool(params.get("fine_features", False))
    n = int(params["n_envs"])
    if path.startswith("batched"):
        env = make_training_env(env_id, n, seed, kwargs, obs_frame=frame, fine_features=fine)
    else:
        cls, cls_kwargs = (SubprocVecEnv, {"start_method": "forkserver"}) if path == "subproc" else (DummyVecEnv, {})
        env = make_vec_env(f"skygrip_env:{env_id}", n_envs=n, seed=seed, env_kwargs=kwargs, vec_env_cls=cls,
                           vec_env_kwargs=cls_kwargs, wrapper_class=wrap_observations,
                           wrapper_kwargs={"obs_frame": frame, "fine_features": fine})
    return VecNormalize(env, norm_obs=True, norm_reward=True, gamma=params.get("gamma", 0.99))


def measure(path: str, env_id: str, steps: int, seed: int) -> dict:
    params = params_for(path, env_id)
    env = build_env(path, env_id, params, seed)
    threads = torch.get_num_threads()
    torch.set_num_threads(int(params.get("torch_threads", 1)))
    try:
        model = build_model("ppo", env, params, seed, her=False, verbose=0)
        clock = RolloutClock()
        start = time.perf_counter()
        model.learn(total_timesteps=steps, callback=clock)
        wall = time.perf_counter() - start
        done = int(model.num_timesteps)
    finally:
        torch.set_num_threads(threads)
        env.close()
    return {"env_steps": done, "wall_s": wall, "steps_per_s": done / wall, "rollout_s": clock.rollout,
            "update_s": wall - clock.rollout, "n_envs": int(params["n_envs"]), "n_steps": int(params["n_steps"]),
            "batch_size": int(params["batch_size"]), "n_epochs": int(params["n_epochs"]),
            "torch_threads": int(params.get("torch_threads", 1)), "policy_kwargs": params.get("policy_kwargs")}


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="SkyGrip-Approach-v0", choices=list(skygrip_env.TASK_IDS))
    p.add_argument("--steps", type=int, default=65_536, help="env steps of PPO.learn per path")
    p.add_argument("--paths", nargs="+", default=list(PATHS), choices=PATHS)
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/train_speed.json"))
    args = p.parse_args(argv)
    began = time.perf_counter()
    runs: dict[str, list[dict]] = {path: [] for path in args.paths}
    for _ in range(args.repeats):  # interleaved: every path once per repeat
        for path in args.paths:
            runs[path].append(measure(path, args.env, args.steps, args.seed))
            r = runs[path][-1]
            print(f"  {path}: {r['steps_per_s']:.0f} env steps/s (rollout {r['rollout_s']:.1f} s, "
                  f"update {r['update_s']:.1f} s)", flush=True)
    rows = {}
    for path, results in runs.items():
        row = {k: statistics.median(r[k] for r in results) for k in ("steps_per_s", "wall_s", "rollout_s",
                                                                       "update_s", "env_steps")}
        row.update({k: results[0][k] for k in ("n_envs", "n_steps", "batch_size", "n_epochs", "torch_threads",
                                               "policy_kwargs")})
        rows[path] = row
    base = rows.get("subproc", {}).get("steps_per_s")
    print(f"\nPPO on {args.env}, {args.steps} env steps per path, median of {args.repeats}")
    print("| path | envs | n_steps | batch | epochs | torch threads | env steps/s | rollout s | update s "
          "| vs subproc |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for path, r in rows.items():
        ratio = f"{r['steps_per_s'] / base:.2f}x" if base else "-"
        print(f"| {path} | {r['n_envs']} | {r['n_steps']} | {r['batch_size']} | {r['n_epochs']} | "
              f"{r['torch_threads']} | {r['steps_per_s']:.0f} | {r['rollout_s']:.1f} | {r['update_s']:.1f} | {ratio} |")
    out = {"env": args.env, "steps": args.steps, "repeats": args.repeats, "rows": rows, "runs": runs,
           "machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                       "python": platform.python_version(), "torch": torch.__version__},
           "seconds": round(time.perf_counter() - began, 1)}
    write_result(args.json, out, seeds={"first": args.seed}, wall_seconds=out["seconds"])
    print(f"wrote {args.json}")
    return out


if __name__ == "__main__":
    main()
