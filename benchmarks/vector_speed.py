"""Env steps per second of N envs in one process and in many, against the physics floor.

    python benchmarks/vector_speed.py [--envs SkyGrip-Approach-v0] [--num-envs 1 8 32 128]
        [--steps 4000] [--repeats 3] [--max-processes 32] [--json benchmarks/results/vector_speed.json]

For each id and N, in one run side by side: :class:`skygrip_env.SkyGripVectorEnv` on one
thread and on two (``gym.make_vec(id, N)``), Gymnasium's ``SyncVectorEnv`` and
``AsyncVectorEnv``, stable-baselines3's ``DummyVecEnv`` and ``SubprocVecEnv`` (the process
paths only up to ``--max-processes`` envs: one process per env on this machine's cores), all
stepped with the same seeded near-hover actions (state observations, rates mode). The
**floor** is bare ``mj_step``: the controls the batched env applied at every substep of the
same episodes, recorded, then replayed into the same N models with ``mj_step`` in a Python
loop (each env step's start state restored, untimed), N envs one after another. Every
figure is the median over ``--repeats``; ``vs floor`` is the path's time per env step over
the floor's. The machine's cores are named in the JSON.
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

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents.common import write_result  # noqa: E402
from skygrip_env import robot_spec as spec  # noqa: E402

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def actions(n_envs: int, steps: int, seed: int = 0) -> np.ndarray:
    """Seeded near-hover rates-mode actions, (steps, N, 6)."""
    a = np.random.default_rng(seed).uniform(-0.05, 0.05, (steps, n_envs, 6)).astype(np.float32)
    a[..., 0] += spec.thrust_to_action(spec.HOVER_THRUST)
    return a


def _time_vector(env, acts: np.ndarray, seed: int, step_fn=None) -> float:
    """Wall s per env step of a vector env through ``acts`` (its autoreset)."""
    env.reset(seed=seed)
    step = step_fn or env.step
    for a in acts[:5]:
        step(a)
    start = time.perf_counter()
    for a in acts:
        step(a)
    return (time.perf_counter() - start) / (acts.shape[0] * acts.shape[1])


def skygrip(env_id: str, n: int, acts: np.ndarray, threads: int, seed: int) -> float:
    env = gym.make_vec(env_id, num_envs=n, threads=threads)
    try:
        return _time_vector(env, acts, seed)
    finally:
        env.close()


def gymnasium_path(env_id: str, n: int, acts: np.ndarray, mode: str, seed: int) -> float:
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode=mode,
                       **({"vector_kwargs": {"context": "spawn"}} if mode == "async" else {}))
    try:
        return _time_vector(env, acts, seed)
    finally:
        env.close()


def sb3_path(env_id: str, n: int, acts: np.ndarray, subprocess: bool, seed: int) -> float:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls, kwargs = (SubprocVecEnv, {"start_method": "forkserver"}) if subprocess else (DummyVecEnv, {})
    env = make_vec_env(f"skygrip_env:{env_id}", n_envs=n, seed=seed, vec_env_cls=cls, vec_env_kwargs=kwargs)
    try:
        env.reset()
        for a in acts[:5]:
            env.step(a)
        start = time.perf_counter()
        for a in acts:
            env.step(a)
        return (time.perf_counter() - start) / (len(acts) * n)
    finally:
        env.close()


def floor(env_id: str, n: int, acts: np.ndarray, seed: int) -> float:
    """Bare mj_step of the batched env's own episodes: per env step, the start state restored
    (untimed), then each substep's recorded controls written and ``mj_step`` called."""
    env = gym.make_vec(env_id, num_envs=n, threads=1)
    envs = env.envs
    size = mujoco.mj_stateSize(envs[0].model, _STATE)
    n_sub = envs[0].n_substeps
    starts = np.empty((len(acts), n, size))
    ctrls = np.zeros((len(acts), n, n_sub, envs[0].model.nu))
    env.reset(seed=seed)
    for t, a in enumerate(acts):
        for i, e in enumerate(envs):
            mujoco.mj_getState(e.model, e.data, starts[t, i], _STATE)
        env.physics.record = ctrls[t]  # the controls of every mj_step of this env step
        env.step(a)
    env.physics.record = None
    mj_step, set_state, clock = mujoco.mj_step, mujoco.mj_setState, time.perf_counter
    pairs = [(e.model, e.data) for e in envs]
    total = 0.0
    for t in range(len(acts)):
        for i, (m, d) in enumerate(pairs):
            set_state(m, d, starts[t, i], _STATE)
            ctrl, rows = d.ctrl, ctrls[t, i]
            begin = clock()
            for k in range(n_sub):
                ctrl[:] = rows[k]
                mj_step(m, d)
            total += clock() - begin
    env.close()
    return total / (len(acts) * n)


PATHS = ("floor", "skygrip_1thread", "skygrip_2threads", "gym_sync", "gym_async", "sb3_dummy", "sb3_subproc")


def measure(path: str, env_id: str, n: int, steps: int, seed: int) -> float:
    acts = actions(n, max(steps // n, 20), seed)
    if path == "floor":
        return floor(env_id, n, acts, seed)
    if path.startswith("skygrip"):
        return skygrip(env_id, n, acts, 1 if path.endswith("1thread") else 2, seed)
    if path.startswith("gym"):
        return gymnasium_path(env_id, n, acts, path.split("_")[1], seed)
    return sb3_path(env_id, n, acts, path.endswith("subproc"), seed)


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", nargs="+", default=["SkyGrip-Approach-v0"], choices=list(skygrip_env.TASK_IDS))
    p.add_argument("--num-envs", nargs="+", type=int, default=[1, 8, 32, 128])
    p.add_argument("--paths", nargs="+", default=list(PATHS), choices=PATHS)
    p.add_argument("--steps", type=int, default=4000, help="env steps per measurement (N envs x vector steps)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--max-processes", type=int, default=32, help="largest N for the one-process-per-env paths")
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/vector_speed.json"))
    args = p.parse_args(argv)
    report = {"machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                          "python": platform.python_version(), "mujoco": mujoco.__version__},
              "steps": args.steps, "repeats": args.repeats, "rows": []}
    start = time.perf_counter()
    for env_id in args.envs:
        for n in args.num_envs:
            row = {"env": env_id, "num_envs": n}
            for path in args.paths:
                if path in ("gym_async", "sb3_subproc") and n > args.max_processes:
                    row[path] = None
                    continue
                times = [measure(path, env_id, n, args.steps, seed=100 + r) for r in range(args.repeats)]
                row[path] = {"us_per_env_step": 1e6 * statistics.median(times),
                             "env_steps_per_s": 1.0 / statistics.median(times),
                             "repeats_us": [1e6 * t for t in times]}
                print(f"  {env_id} N={n} {path}: {1e6 * statistics.median(times):.1f} us/env step", flush=True)
            report["rows"].append(row)
    report["wall_seconds"] = time.perf_counter() - start
    header = ["env", "N", *[f"{p} steps/s" for p in args.paths], "1 thread vs floor", "2 threads vs 1",
              "1 thread vs best other", "2 threads vs best other"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in report["rows"]:
        cells = [row["env"], row["num_envs"]]
        cells += ["-" if row.get(p) is None else f"{row[p]['env_steps_per_s']:.0f}" for p in args.paths]
        one, two, fl = (row.get(k) for k in ("skygrip_1thread", "skygrip_2threads", "floor"))
        others = [row[k]["env_steps_per_s"] for k in ("gym_sync", "gym_async", "sb3_dummy", "sb3_subproc")
                  if row.get(k)]
        ratios = {
            "one_vs_floor": one["us_per_env_step"] / fl["us_per_env_step"] if one and fl else None,
            "two_vs_one": one["us_per_env_step"] / two["us_per_env_step"] if one and two else None,
            "one_vs_best_other": one["env_steps_per_s"] / max(others) if one and others else None,
            "two_vs_best_other": two["env_steps_per_s"] / max(others) if two and others else None,
        }
        row["ratios"] = ratios
        cells += ["-" if v is None else f"{v:.2f}x" for v in ratios.values()]
        print("| " + " | ".join(str(c) for c in cells) + " |")
    write_result(args.json, report, seeds={"first": 100, "repeats": args.repeats},
                 wall_seconds=report["wall_seconds"])
    print(f"wrote {args.json} ({report['wall_seconds']:.0f} s)")
    return report


if __name__ == "__main__":
    main()
