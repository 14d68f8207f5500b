"""Render each env's picture and GIF for its docs page (``docs/envs/media/<slug>.png`` / ``.gif``).

    python scripts/render_env_media.py [--envs SkyGrip-Align-v0 ...] [--seed 1000] [--size 200 150]
        [--fps 5] [--seconds 6] [--out docs/envs/media]

The picture is the chase camera at the episode's reset; the GIF is the expert (from the state)
flying the same episode, one frame in ``50 / fps`` control steps, at most ``--seconds`` of
simulated time (the mission: its first flowers). Development seeds only (the report seeds are
refused: these are outputs made for looking at single episodes).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import imageio.v3 as iio  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents import make_agent  # noqa: E402
from skygrip_agents.common import check_development_seeds, exit_on_error  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def slug(env_id: str) -> str:
    return env_id.split("-")[1].lower()


def render(env_id: str, seed: int, size: tuple[int, int], fps: int, seconds: float, out: Path) -> list[Path]:
    env = gym.make(env_id, render_mode="rgb_array", render_width=size[0], render_height=size[1])
    agent = make_agent("expert", env)
    obs, _ = env.reset(seed=seed)
    agent.reset(seed)
    first = env.render()
    every = max(1, int(round(env.unwrapped.metadata["render_fps"] / fps)))
    frames, steps = [first], int(seconds * env.unwrapped.metadata["render_fps"])
    for step in range(1, steps + 1):
        obs, _, terminated, truncated, _ = env.step(agent.act(obs))
        if step % every == 0:
            frames.append(env.render())
        if terminated or truncated:
            break
    env.close()
    out.mkdir(parents=True, exist_ok=True)
    picture, gif = out / f"{slug(env_id)}.png", out / f"{slug(env_id)}.gif"
    iio.imwrite(picture, first)
    iio.imwrite(gif, np.stack(frames), duration=1000 / fps, loop=0)
    return [picture, gif]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--envs", nargs="*", default=list(skygrip_env.ENV_IDS), choices=list(skygrip_env.ENV_IDS))
    p.add_argument("--seed", type=int, default=1000, help="a development seed (default 1000)")
    p.add_argument("--size", type=int, nargs=2, default=(200, 150), metavar=("W", "H"))
    p.add_argument("--fps", type=int, default=5, help="GIF frames per simulated second (1-50)")
    p.add_argument("--seconds", type=float, default=6.0, help="simulated seconds at most per GIF")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "envs" / "media")
    args = p.parse_args(argv)
    with exit_on_error():
        check_development_seeds(args.seed, 1, "the docs' pictures")
        if not 1 <= args.fps <= 50:
            p.error(f"--fps={args.fps} must be within 1-50")
        if not 0 < args.seconds <= 60:
            p.error(f"--seconds={args.seconds} must be within (0, 60]")
        for env_id in args.envs:
            start = time.perf_counter()
            written = render(env_id, args.seed, tuple(args.size), args.fps, args.seconds, args.out)
            sizes = ", ".join(f"{w.name} {w.stat().st_size / 1024:.0f} KiB" for w in written)
            print(f"{env_id}: {sizes} in {time.perf_counter() - start:.0f} s", flush=True)


if __name__ == "__main__":
    main()
