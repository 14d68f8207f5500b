"""Resident memory over many rgbd reset + render cycles (a leak shows as steady growth).

    python benchmarks/memory.py [--cycles 500] [--env SkyGrip-Align-v0] [--json PATH]

Each cycle resets an ``obs_mode="rgbd"`` env with a new seed (which renders the
first observation) and renders the chase view too. RSS is read from
/proc/self/statm after a warm-up of 20 cycles and every 50 cycles after it; the
script prints the growth and writes JSON (target: <= 20 MB over 500 cycles).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402

import skygrip_env  # noqa: E402,F401
from skygrip_agents.common import write_result  # noqa: E402

_PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * _PAGE / 2**20


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cycles", type=int, default=500)
    p.add_argument("--env", default="SkyGrip-Align-v0", choices=list(skygrip_env.ENV_IDS))
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/memory.json"))
    args = p.parse_args()
    env = gym.make(args.env, obs_mode="rgbd", render_mode="rgb_array")
    start = time.perf_counter()
    for seed in range(20):
        env.reset(seed=seed)
        env.render()
    base = rss_mb()
    samples = [(0, base)]
    for cycle in range(1, args.cycles + 1):
        env.reset(seed=1000 + cycle)
        env.render()
        if cycle % 50 == 0:
            samples.append((cycle, rss_mb()))
    env.close()
    growth = samples[-1][1] - base
    wall = time.perf_counter() - start
    print(f"{args.env} rgbd: RSS {base:.1f} MB after warm-up, {samples[-1][1]:.1f} MB after "
          f"{args.cycles} reset + render cycles: growth {growth:+.1f} MB (target <= 20 MB) "
          f"in {wall:.0f} s")
    print("cycle, RSS MB: " + ", ".join(f"{c}: {m:.1f}" for c, m in samples))
    write_result(args.json, {"env": args.env, "cycles": args.cycles, "rss_mb": samples, "growth_mb": growth},
                 seeds={"warm_up_first": 0, "warm_up": 20, "first": 1001, "cycles": args.cycles}, wall_seconds=wall)


if __name__ == "__main__":
    main()
