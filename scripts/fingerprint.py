"""Behaviour fingerprint: hashes of the expert's actions and of evaluate.py's JSON on fixed seeds.

    python scripts/fingerprint.py [--out fingerprint.json]

Run it before and after a refactoring that must not change behaviour: equal
hashes mean bit-identical actions (every env x obs mode, both detectors) and
identical evaluation figures (the JSON, less its wall time, is kept for a diff
of the keys both runs have).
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

try:
    from skygrip_agents import ExpertAgent  # noqa: E402
except ImportError:  # before the package was installed as skygrip_agents
    from agents import ExpertAgent  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASES = [(env_id, {}, "classical") for env_id in skygrip_env.TASK_IDS] + [
    ("SkyGrip-Align-v0", {"obs_mode": "goal"}, "classical"),
    ("SkyGrip-Approach-v0", {"obs_mode": "rgbd"}, "classical"),
    ("SkyGrip-Align-v0", {"obs_mode": "rgbd"}, "learned"),
    ("SkyGrip-Align-v0", {"wind_speed": 1.0, "gust_std": 0.8, "state_noise_std": 0.005}, "classical"),
]
_WALL_KEYS = {"wall_seconds"}


def action_hash(env_id: str, kwargs: dict, perception: str, seed: int, steps: int) -> str:
    env = gym.make(env_id, **kwargs)
    u = env.unwrapped
    agent = ExpertAgent.for_env(env_id, u.obs_mode, u.action_mode, u.control_dt, u.image_size,
                                standoff=u.standoff, perception=perception)
    digest = hashlib.sha256()
    obs, _ = env.reset(seed=seed)
    agent.reset(seed=seed)
    for _ in range(steps):
        action = agent.act(obs)
        digest.update(np.ascontiguousarray(action).tobytes())
        obs, reward, terminated, truncated, info = env.step(action)
        digest.update(np.float64(reward).tobytes())
        if terminated or truncated:
            obs, _ = env.reset(seed=seed + 1)
            agent.reset(seed=seed + 1)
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
    args = p.parse_args()
    report = {}
    for env_id, kwargs, perception in CASES:
        key = f"actions {env_id} {kwargs or ''} {perception}".strip()
        report[key] = action_hash(env_id, kwargs, perception, seed=11, steps=args.steps)
        print(key, report[key], flush=True)
    for env_id in skygrip_env.TASK_IDS:
        key = f"evaluate.py {env_id} 3 episodes from seed 100000"
        summary = json_summary(["--env", env_id, "--episodes", "3", "--seed", "100000"])
        report[key] = hashlib.sha256(json.dumps(summary, sort_keys=True).encode()).hexdigest()[:16]
        report[key + " (JSON)"] = summary
        print(key, report[key], flush=True)
    if args.out:
        args.out.write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
