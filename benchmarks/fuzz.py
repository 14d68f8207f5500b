"""Fuzz the envs: random actions under random valid kwargs; count exceptions and non-finite outputs.

    python benchmarks/fuzz.py [--steps 100000] [--seed 0] [--json benchmarks/results/fuzz.json]

For every env id x action mode it plays ``--steps`` uniformly random actions
(plus, one step in 50, an action at the box's corners), resetting on episode end
with a fresh env every 20 episodes whose kwargs are drawn from their valid ranges
(wind, gusts, sensor noise, faults, rates; the one-flower tasks' start spread). It counts
exceptions and non-finite observations, rewards or info values, prints a table and writes JSON.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import traceback
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents.common import write_result  # noqa: E402

ACTION_MODES = ("rates", "velocity", "motors")


def random_kwargs(rng: np.random.Generator, action_mode: str, env_id: str | None = None) -> dict:
    """Env kwargs drawn from their documented valid ranges (state observations); a one-flower
    task's also draw ``start_spread``."""
    physics = float(rng.choice([250.0, 500.0, 1000.0]))
    spread = {"start_spread": float(rng.uniform(0.0, 1.0))} if env_id in skygrip_env.TASK_IDS else {}
    return spread | dict(
        action_mode=action_mode, physics_rate=physics, control_rate=physics / float(rng.choice([5, 10, 20])),
        wind_speed=rng.uniform(0.0, 5.0), gust_std=rng.uniform(0.0, 3.0),
        gust_time_constant=rng.uniform(0.05, 60.0), state_noise_std=rng.uniform(0.0, 0.5) ** 2,
        num_flowers=int(rng.integers(1, 5)), standoff=rng.uniform(0.0, 0.3),
        success_threshold=rng.uniform(0.001, 1.0), hold_time=rng.uniform(0.0, 3.0),
        terminate_on_success=bool(rng.integers(2)), reward_type=str(rng.choice(["dense", "sparse"])),
        rotor_efficiency=tuple(rng.uniform(0.3, 1.0, 4)), rotor_fault_time=rng.uniform(0.0, 5.0),
        action_latency=rng.uniform(0.0, 0.2), mass_scale=rng.uniform(0.5, 2.0),
    )


def _finite(value) -> bool:
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    if isinstance(value, (str, bool, type(None))):
        return True
    array = np.asarray(value)
    return not np.issubdtype(array.dtype, np.number) or bool(np.all(np.isfinite(array)))


def fuzz(env_id: str, action_mode: str, steps: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    counts = {"steps": 0, "episodes": 0, "exceptions": 0, "non_finite": 0, "envs": 0}
    first_error = None
    env = None
    while counts["steps"] < steps:
        if env is None or counts["episodes"] % 20 == 0:
            if env is not None:
                env.close()
            env = gym.make(env_id, **random_kwargs(rng, action_mode, env_id))
            counts["envs"] += 1
        try:
            obs, _ = env.reset(seed=int(rng.integers(0, 2**31)))
            counts["episodes"] += 1
            done = False
            while not done and counts["steps"] < steps:
                if rng.random() < 0.02:
                    action = rng.choice([-1.0, 1.0], 6).astype(np.float32)
                else:
                    action = rng.uniform(-1.0, 1.0, 6).astype(np.float32)
                obs, reward, terminated, truncated, info = env.step(action)
                counts["steps"] += 1
                if not (_finite(obs) and math.isfinite(reward) and _finite(info)):
                    counts["non_finite"] += 1
                done = terminated or truncated
        except Exception:  # noqa: BLE001 - counting them is the point
            counts["exceptions"] += 1
            first_error = first_error or traceback.format_exc(limit=3)
            env = None
    if env is not None:
        env.close()
    return {"env": env_id, "action_mode": action_mode, **counts, "first_error": first_error}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=100_000, help="random-action steps per env x action mode")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/fuzz.json"))
    args = p.parse_args()
    start = time.perf_counter()
    rows = [fuzz(env_id, mode, args.steps, args.seed + k)
            for k, (env_id, mode) in enumerate((e, m) for e in skygrip_env.ENV_IDS for m in ACTION_MODES)]
    wall = time.perf_counter() - start
    print("| env | action mode | steps | episodes | envs (random kwargs) | exceptions | non-finite |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['env']} | {r['action_mode']} | {r['steps']} | {r['episodes']} | {r['envs']} | "
              f"{r['exceptions']} | {r['non_finite']} |")
    for r in rows:
        if r["first_error"]:
            print(f"first error in {r['env']} {r['action_mode']}:\n{r['first_error']}", file=sys.stderr)
    print(f"wall time {wall:.0f} s")
    report = {"steps_per_case": args.steps, "wall_seconds": wall, "results": rows}
    write_result(args.json, report, seeds={"first": args.seed, "cases": len(rows)}, wall_seconds=wall)
    return 1 if any(r["exceptions"] or r["non_finite"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
