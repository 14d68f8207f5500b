"""Per-step decision time of each agent on one core: the comparison table's "step time".

    python benchmarks/agent_step.py [--env SkyGrip-Align-v0] [--steps 300] [--json PATH]
        [--agents expert pretrained:bc pretrained:dagger pretrained:rl pretrained:student]

Each agent flies one episode after another (seeds 0 up) in its own obs mode (the
student and the camera expert in ``obs_mode=rgbd``, the others in state), and the
time of ``agent.act(obs)`` is recorded for ``--steps`` steps (the env's step and
rendering are not counted). One process, OMP/MKL/OPENBLAS/NUMBA threads = 1 and
torch on one thread. Prints the median and 90th percentile per agent and writes JSON.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: F401, E402
from skygrip_agents import make_agent  # noqa: E402
from skygrip_agents.common import write_result  # noqa: E402

DEFAULT_AGENTS = ("expert", "expert-rgbd", "pretrained:bc", "pretrained:dagger", "pretrained:rl",
                  "pretrained:student")


def _obs_mode(name: str) -> str:
    if name.startswith("torch:"):  # a policy.pt says which observations it reads
        from skygrip_agents.learning import load_policy

        return str(load_policy(Path(name[6:]))[1].get("obs_mode", "state"))
    return "rgbd" if name in ("expert-rgbd", "pretrained:student") else "state"


def time_agent(env_id: str, name: str, steps: int) -> dict:
    import torch

    torch.set_num_threads(1)
    env = gym.make(env_id, obs_mode=_obs_mode(name))
    agent = make_agent("expert" if name == "expert-rgbd" else name, env)
    times, seed = [], 0
    obs, _ = env.reset(seed=seed)
    if hasattr(agent, "reset"):
        agent.reset(seed)
    agent.act(obs)  # first call: compilation and caches
    while len(times) < steps:
        start = time.perf_counter()
        action = agent.act(obs)
        times.append(time.perf_counter() - start)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            seed += 1
            obs, _ = env.reset(seed=seed)
            if hasattr(agent, "reset"):
                agent.reset(seed)
    env.close()
    ms = 1e3 * np.array(times)
    return {"agent": name, "env": env_id, "obs_mode": _obs_mode(name), "steps": steps,
            "median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90))}


def main(argv=None) -> list[dict]:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="SkyGrip-Align-v0")
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--agents", nargs="+", default=list(DEFAULT_AGENTS))
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/agent_step.json"))
    args = p.parse_args(argv)
    if args.steps < 1:
        p.error(f"--steps {args.steps}: must be >= 1")
    start = time.perf_counter()
    rows = []
    print(f"| agent | obs | step time median | p90 |  ({args.env}, {args.steps} steps, one thread)")
    print("|---|---|---|---|")
    for name in args.agents:
        row = time_agent(args.env, name, args.steps)
        rows.append(row)
        print(f"| {name} | {row['obs_mode']} | {row['median_ms']:.2f} ms | {row['p90_ms']:.2f} ms |",
              flush=True)
    wall = time.perf_counter() - start
    print(f"ran {wall:.0f} s")
    write_result(args.json, {"env": args.env, "steps": args.steps, "wall_seconds": wall, "rows": rows},
                 seeds={"first": 0}, wall_seconds=wall)
    return rows


if __name__ == "__main__":
    main()
