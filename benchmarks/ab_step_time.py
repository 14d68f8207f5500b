"""Env step and expert step times of two checkouts, interleaved: is a refactoring free?

    python benchmarks/ab_step_time.py --a PATH --b PATH [--repeats 5] [--env SkyGrip-Align-v0]
        [--json benchmarks/results/ab_step_time.json]

``PATH`` is a folder that imports as the code to time (``skygrip_env`` and ``skygrip_agents``
found there first, e.g. a worktree of another commit with ``skygrip_agents`` linked to its
agents' folder); ``--a`` and ``--b`` may be the same folder (an A/A run: the spread the machine
alone gives). Each repeat runs A then B in fresh processes pinned to one CPU, one thread each:
the median time of ``env.step`` (zero actions in rates mode, 3000 steps, resets included) and of
the expert's ``act`` (state observations, 400 steps after a warm-up). Prints the medians over the
repeats, their spread (max - min) and the ratio B / A; writes JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from skygrip_agents.common import write_result

_CHILD = r"""
import json, os, sys, time
sys.path.insert(0, sys.argv[1])
os.environ["MUJOCO_GL"] = "egl"
import gymnasium as gym
import numpy as np
import skygrip_env
from skygrip_agents import ExpertAgent
env_id = sys.argv[2]
env = gym.make(env_id)
zero = np.zeros(6, np.float32)
env.reset(seed=0)
step_times = []
for i in range(3000):
    t = time.perf_counter()
    _, _, term, trunc, _ = env.step(zero)
    step_times.append(time.perf_counter() - t)
    if term or trunc:
        env.reset(seed=i)
u = env.unwrapped
agent = ExpertAgent.for_env(env_id, u.obs_mode, u.action_mode, u.control_dt, u.image_size, standoff=u.standoff)
obs, _ = env.reset(seed=1)
agent.reset(seed=1)
agent.act(obs)
act_times, seed = [], 1
while len(act_times) < 400:
    t = time.perf_counter()
    action = agent.act(obs)
    act_times.append(time.perf_counter() - t)
    obs, _, term, trunc, _ = env.step(action)
    if term or trunc:
        seed += 1
        obs, _ = env.reset(seed=seed)
        agent.reset(seed=seed)
print(json.dumps({"env_step_us": 1e6 * float(np.median(step_times)),
                  "expert_act_ms": 1e3 * float(np.median(act_times)),
                  "agents_file": sys.modules["skygrip_agents"].__file__}))
"""


def _one(root: Path, env_id: str, cpu: int) -> dict:
    env = {**os.environ, **{v: "1" for v in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                              "NUMBA_NUM_THREADS")}}
    env.pop("PYTHONPATH", None)
    command = [sys.executable, "-c", _CHILD, str(root), env_id]
    if hasattr(os, "sched_setaffinity"):
        command = ["taskset", "-c", str(cpu), *command]
    out = subprocess.run(command, capture_output=True, text=True, env=env, cwd=root, check=True, timeout=900)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--a", type=Path, required=True, help="import root of the first checkout")
    p.add_argument("--b", type=Path, required=True, help="import root of the second checkout")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--env", default="SkyGrip-Align-v0")
    p.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: the last allowed)")
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/ab_step_time.json"))
    args = p.parse_args(argv)
    if args.repeats < 1:
        p.error("--repeats must be >= 1")
    cpu = args.cpu if args.cpu is not None else (sorted(os.sched_getaffinity(0))[-1]
                                                 if hasattr(os, "sched_getaffinity") else 0)
    runs: dict[str, list[dict]] = {"a": [], "b": []}
    start = time.perf_counter()
    for _ in range(args.repeats):
        for key in ("a", "b"):
            runs[key].append(_one(getattr(args, key).resolve(), args.env, cpu))
    report = {"env": args.env, "repeats": args.repeats, "cpu": cpu, "a": str(args.a), "b": str(args.b),
              "wall_seconds": time.perf_counter() - start, "runs": runs, "figures": {}}
    print(f"{args.env}, {args.repeats} interleaved repeats, CPU {cpu}, one thread")
    print("| figure | A median | A spread | B median | B spread | B / A |")
    print("|---|---|---|---|---|---|")
    for figure, unit in (("env_step_us", "us"), ("expert_act_ms", "ms")):
        a = [r[figure] for r in runs["a"]]
        b = [r[figure] for r in runs["b"]]
        row = {"a_median": statistics.median(a), "a_spread": max(a) - min(a), "b_median": statistics.median(b),
               "b_spread": max(b) - min(b)}
        row["ratio"] = row["b_median"] / row["a_median"]
        report["figures"][figure] = row
        print(f"| {figure} | {row['a_median']:.2f} {unit} | {row['a_spread']:.2f} | {row['b_median']:.2f} {unit} "
              f"| {row['b_spread']:.2f} | {row['ratio']:.3f} |")
    write_result(args.json, report, seeds={"env_first": 0, "expert_first": 1}, wall_seconds=report["wall_seconds"])
    return report


if __name__ == "__main__":
    main()
