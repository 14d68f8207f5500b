"""Behaviour fingerprint: hashes of every agent kind's actions and of evaluate.py's JSON, development seeds.

    python scripts/fingerprint.py [--out fingerprint.json] [--steps 150] [--only SUBSTRING]

Run it before and after a refactoring that must not change behaviour: equal
hashes mean bit-identical actions and rewards, and identical evaluation figures
(the JSON, less its wall time and provenance, is kept for a diff of the keys both runs have).

The action cases cover every agent kind the registry builds: the expert in every
obs mode (it flies the rates interface only), both detectors and a faulty env;
the zero and random agents in the velocity and motors action modes (the env's
other flight stacks); the mission expert on both layouts (state) and on the farm
(rgbd); the shipped BC and DAgger policies; the camera-only students; the shipped
SB3 (PPO) policies. Every seed here is a development seed (below 200,000).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents import make_agent  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SEED = 11  # action cases: episodes from this seed (a new episode on seed + 1 after one ends)
EVAL_SEED = 5000  # evaluate.py cases: development seeds
ALIGN, APPROACH, HOVER, MISSION = (skygrip_env.ENV_IDS[i] for i in (2, 1, 0, 3))

#: (env id, env kwargs, agent name, perception)
CASES = [(env_id, {}, "expert", "classical") for env_id in skygrip_env.TASK_IDS] + [
    (ALIGN, {"obs_mode": "goal"}, "expert", "classical"),
    (APPROACH, {"obs_mode": "rgbd"}, "expert", "classical"),
    (HOVER, {"obs_mode": "rgbd"}, "expert", "classical"),
    (ALIGN, {"obs_mode": "rgbd"}, "expert", "learned"),
    (ALIGN, {"wind_speed": 1.0, "gust_std": 0.8, "state_noise_std": 0.005}, "expert", "classical"),
    (ALIGN, {"action_latency": 0.04, "mass_scale": 1.2}, "expert", "classical"),
    (ALIGN, {"action_mode": "velocity"}, "zero", "classical"),
    (ALIGN, {"action_mode": "motors"}, "random", "classical"),
    (APPROACH, {"action_mode": "velocity"}, "random", "classical"),
    (MISSION, {}, "expert", "classical"),
    (MISSION, {"layout": "random"}, "expert", "classical"),
    (MISSION, {"obs_mode": "rgbd"}, "expert", "classical"),
    *[(env_id, {}, f"pretrained:{name}", "classical")
      for env_id in skygrip_env.TASK_IDS for name in ("bc", "dagger", "rl")],
    (ALIGN, {"obs_mode": "rgbd"}, "pretrained:student", "classical"),
    (APPROACH, {"obs_mode": "rgbd"}, "pretrained:student", "classical"),
]
#: evaluate.py command lines (each with --episodes 3 --seed EVAL_SEED)
EVALUATIONS = [["--env", env_id] for env_id in skygrip_env.TASK_IDS] + [
    ["--env", ALIGN, "--agent", "pretrained:rl"],
    ["--env", APPROACH, "--agent", "pretrained:dagger"],
    ["--env", ALIGN, "--agent", "pretrained:student", "--env-kwargs", "obs_mode=rgbd"],
    ["--env", ALIGN, "--agent", "expert:solve_every=2", "--env-kwargs", "wind_speed=2.0", "gust_std=1.5"],
    ["--env", MISSION, "--env-kwargs", "num_flowers=2"],
]
# what differs between two runs of the same code: wall times and the provenance (date, command, commit)
_WALL_KEYS = {"wall_seconds", "provenance"}


def action_hash(env_id: str, kwargs: dict, agent_name: str, perception: str, seed: int, steps: int) -> str:
    """sha256 (16 hex digits) of ``steps`` actions and rewards of ``agent_name`` from ``seed``."""
    env = gym.make(env_id, **kwargs)
    agent = make_agent(agent_name, env, perception=perception)
    digest = hashlib.sha256()
    obs, _ = env.reset(seed=seed)
    agent.reset(seed=seed)
    episode_seed = seed
    for _ in range(steps):
        action = np.asarray(agent.act(obs), dtype=np.float32)
        digest.update(np.ascontiguousarray(action).tobytes())
        obs, reward, terminated, truncated, info = env.step(action)
        digest.update(np.float64(reward).tobytes())
        if terminated or truncated:
            episode_seed += 1
            obs, _ = env.reset(seed=episode_seed)
            agent.reset(seed=episode_seed)
    env.close()
    return digest.hexdigest()[:16]


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in _WALL_KEYS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def json_summary(args: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "s.json"
        command = [sys.executable, str(ROOT / "evaluate.py"), *args, "--json", str(out), "--no-progress"]
        subprocess.run(command, check=True, capture_output=True, cwd=ROOT)
        return _strip(json.loads(out.read_text()))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path)
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--only", help="run only the cases whose key contains this text")
    args = p.parse_args()
    report = {}
    for env_id, kwargs, agent, perception in CASES:
        key = f"actions {env_id} {kwargs or ''} {agent} {perception}"
        if args.only and args.only not in key:
            continue
        report[key] = action_hash(env_id, kwargs, agent, perception, seed=SEED, steps=args.steps)
        print(key, report[key], flush=True)
    for command in EVALUATIONS:
        command = [*command, "--episodes", "3", "--seed", str(EVAL_SEED)]
        key = "evaluate.py " + " ".join(command)
        if args.only and args.only not in key:
            continue
        summary = json_summary(command)
        report[key] = hashlib.sha256(json.dumps(summary, sort_keys=True).encode()).hexdigest()[:16]
        report[key + " (JSON)"] = summary
        print(key, report[key], flush=True)
    if args.out:
        args.out.write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
