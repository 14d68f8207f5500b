"""Score any agent on any SkyGrip env with the 5 cm end-effector metric.

    python evaluate.py --env SkyGrip-Align-v0 --agent expert --episodes 100 --seed 0 \
        [--env-kwargs obs_mode=rgbd wind_speed=1.0] [--json out.json] [--plot DIR] [--video DIR]

``--agent`` is ``expert``, ``random``, ``zero`` or ``sb3:PATH`` (a saved
stable-baselines3 model; ``sb3:ALGO:PATH`` names the algorithm, default PPO).
Episode i uses seed ``seed + i``. An episode's outcome is ``info["is_success"]``
at its last step, as stable-baselines3 and rl-zoo read it: the end-effector
stayed within ``success_threshold`` for the env's ``hold_time`` with no flower
contact, and the episode did not fail afterwards. A truncated episode that ends
inside the 5 cm ball before the hold completes is not a success. The JSON keys
are the contract of DESIGN.md.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: E402,F401  (registers the ids)


# ---------------------------------------------------------------- agents
class RandomAgent:
    """Uniform random actions from the env's action space (seeded per episode)."""

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def reset(self, seed: int | None = None) -> None:
        self.action_space.seed(seed)

    def act(self, obs) -> np.ndarray:
        return self.action_space.sample()


class ZeroAgent:
    """All-zero actions (in rates mode: 14 N thrust, zero rates, arm centred)."""

    def __init__(self, action_space: gym.spaces.Box) -> None:
        self.action_space = action_space

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        return np.zeros(self.action_space.shape, dtype=np.float32)


class SB3Agent:
    """A saved stable-baselines3 model, with the VecNormalize statistics saved beside it.

    ``spec`` is ``PATH`` or ``ALGO:PATH``; without ALGO it is read from the run
    folder's ``args.yml`` (written by train.py), else PPO is assumed.
    """

    def __init__(self, spec: str) -> None:
        import stable_baselines3 as sb3

        algo, sep, path = spec.partition(":")
        if not sep or not hasattr(sb3, algo.upper()):
            if sep and not Path(spec).exists():
                raise SystemExit(f"--agent sb3:{spec}: unknown algorithm {algo!r}; use ppo, sac, td3, ...")
            algo, path = self._algo_from_run(Path(spec)), spec
        self.model = getattr(sb3, algo.upper()).load(path, device="cpu")
        self._normalize = None
        name = "vecnormalize_final.pkl" if Path(path).stem == "model" else "vecnormalize.pkl"
        stats = Path(path).with_name(name)
        if stats.is_file():
            import pickle

            with open(stats, "rb") as f:
                self._normalize = pickle.load(f)

    @staticmethod
    def _algo_from_run(path: Path) -> str:
        args = path.with_name("args.yml")
        if args.is_file():
            import yaml

            return str(yaml.safe_load(args.read_text()).get("algo", "ppo"))
        return "ppo"

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs) -> np.ndarray:
        if self._normalize is not None:
            obs = self._normalize.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=True)
        return action


def make_agent(name: str, env: gym.Env):
    if name == "random":
        return RandomAgent(env.action_space)
    if name == "zero":
        return ZeroAgent(env.action_space)
    if name == "expert":
        from skygrip_agents import ExpertAgent

        unwrapped = env.unwrapped
        return ExpertAgent.for_env(env.spec.id if env.spec else "", unwrapped.obs_mode, unwrapped.action_mode,
                                   control_dt=unwrapped.control_dt, image_size=unwrapped.image_size,
                                   standoff=unwrapped.standoff)
    if name.startswith("sb3:"):
        return SB3Agent(name[4:])
    raise SystemExit(f"--agent {name!r}: use expert, random, zero or sb3:PATH")


# ---------------------------------------------------------------- episodes
@dataclass
class EpisodeLog:
    seed: int
    time: list[float] = field(default_factory=list)
    uav_pos: list[list[float]] = field(default_factory=list)
    uav_quat: list[list[float]] = field(default_factory=list)
    arm_q: list[list[float]] = field(default_factory=list)
    ee_pos: list[list[float]] = field(default_factory=list)
    target: list[list[float]] = field(default_factory=list)
    ee_error: list[float] = field(default_factory=list)
    fsm_state: list[str] = field(default_factory=list)
    action: list[list[float]] = field(default_factory=list)

    def record(self, info: dict, action, fsm_state: str | None) -> None:
        self.time.append(float(info["time"]))
        for key in ("uav_pos", "uav_quat", "arm_q", "ee_pos"):
            getattr(self, key).append(np.asarray(info[key], dtype=float).round(5).tolist())
        self.target.append(np.asarray(info["target_pos"], dtype=float).round(5).tolist())
        self.ee_error.append(round(float(info["ee_error"]), 5))
        self.fsm_state.append(fsm_state or "")
        self.action.append(np.asarray(action, dtype=float).round(4).tolist())


def run_episode(env: gym.Env, agent, seed: int, frames: list | None = None) -> tuple[dict, EpisodeLog]:
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    log = EpisodeLog(seed=seed)
    success_time = None
    contact = crash = False
    reason = None
    min_clearance = math.inf
    while True:
        action = agent.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        log.record(info, action, getattr(agent, "fsm_state", None))
        if frames is not None:
            frames.append(_video_frame(env, obs))
        contact |= bool(info["flower_contact"])
        min_clearance = min(min_clearance, float(info["ee_clearance"]))
        if info["is_success"] and success_time is None:
            success_time = float(info["time"])
        reason = info["termination_reason"]
        crash |= reason in ("crash", "out_of_room", "non_finite")
        if terminated or truncated:
            break
    estimate = getattr(agent, "target_estimate", None)
    success = bool(info["is_success"])  # the episode's outcome, as SB3 / rl-zoo read it
    result = {
        "seed": seed,
        "success": success,
        "ee_error_final_m": float(info["ee_error"]),
        "time_to_success_s": success_time if success else None,
        "termination_reason": reason if terminated else "truncated",
        "flower_contact": contact,
        "crash": crash,
        "ee_clearance_min_m": min_clearance,
        "sim_seconds": float(info["time"]),
        # Distance (m) of the agent's final target estimate to the true target, if it has one.
        "target_estimate_error_m": None if estimate is None
        else float(np.linalg.norm(np.asarray(estimate) - info["target_pos"])),
    }
    return result, log


def _video_frame(env: gym.Env, obs) -> np.ndarray:
    """Chase camera + the arm camera's RGB and depth side by side."""
    import cv2

    chase = env.render()
    rgb, depth = env.unwrapped.render_camera(noise=False)  # no RNG draws: the episode is unchanged
    height = chase.shape[0]
    scale = height / rgb.shape[0]
    size = (int(rgb.shape[1] * scale), height)
    rgb = cv2.resize(rgb, size, interpolation=cv2.INTER_NEAREST)
    depth_u8 = (np.clip(depth / 3.0, 0.0, 1.0) * 255).astype(np.uint8)
    depth_rgb = cv2.applyColorMap(cv2.resize(depth_u8, size, interpolation=cv2.INTER_NEAREST),
                                  cv2.COLORMAP_VIRIDIS)[..., ::-1]
    return np.concatenate([chase, rgb, depth_rgb], axis=1)


# ---------------------------------------------------------------- statistics
def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score 95% interval of a binomial proportion."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarize(env_id: str, agent: str, seed: int, results: list[dict], wall: float) -> dict[str, Any]:
    n = len(results)
    successes = sum(r["success"] for r in results)
    errors = np.array([r["ee_error_final_m"] for r in results])
    times = [r["time_to_success_s"] for r in results if r["time_to_success_s"] is not None]
    return {
        "env": env_id,
        "agent": agent,
        "episodes": n,
        "seed": seed,
        "success_rate": successes / n if n else 0.0,
        "success_ci95": list(wilson_interval(successes, n)),
        "ee_error_final_median_m": float(np.median(errors)) if n else None,
        "ee_error_final_p90_m": float(np.percentile(errors, 90)) if n else None,
        "time_to_success_median_s": float(np.median(times)) if times else None,
        "flower_contact_rate": sum(r["flower_contact"] for r in results) / n if n else 0.0,
        "crash_rate": sum(r["crash"] for r in results) / n if n else 0.0,
        "sim_seconds": float(sum(r["sim_seconds"] for r in results)),
        "wall_seconds": wall,
        # Over every episode whose agent ended with an estimate (success or not).
        "target_estimate_error_median_m": _median_or_none(
            [r["target_estimate_error_m"] for r in results if r["target_estimate_error_m"] is not None]),
        "target_estimate_missing": sum(r["target_estimate_error_m"] is None for r in results),
        "ee_clearance_min_m": float(min(r["ee_clearance_min_m"] for r in results)) if n else None,
        "per_episode": results,
    }


def _median_or_none(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def format_table(s: dict[str, Any]) -> str:
    def cm(x):
        return "-" if x is None else f"{100 * x:.2f} cm"

    lo, hi = s["success_ci95"]
    tts = s["time_to_success_median_s"]
    rows = [
        ("env", s["env"]),
        ("agent", s["agent"]),
        ("episodes", f"{s['episodes']} (seeds {s['seed']}..{s['seed'] + s['episodes'] - 1})"),
        ("success rate", f"{100 * s['success_rate']:.1f}%  (Wilson 95%: {100 * lo:.1f}-{100 * hi:.1f}%)"),
        ("final ee error median", cm(s["ee_error_final_median_m"])),
        ("final ee error p90", cm(s["ee_error_final_p90_m"])),
        ("time to success median", "-" if tts is None else f"{tts:.2f} s"),
        ("flower contact rate", f"{100 * s['flower_contact_rate']:.1f}%"),
        ("crash rate", f"{100 * s['crash_rate']:.1f}%"),
        ("min end-effector clearance", cm(s["ee_clearance_min_m"])),
        ("target estimate error median (all episodes)", cm(s["target_estimate_error_median_m"])
         + (f", {s['target_estimate_missing']} without an estimate"
            if s["target_estimate_missing"] and s["target_estimate_error_median_m"] is not None else "")),
        ("sim / wall seconds", f"{s['sim_seconds']:.1f} / {s['wall_seconds']:.1f} "
                               f"({s['sim_seconds'] / max(s['wall_seconds'], 1e-9):.1f}x real time)"),
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"| {'metric'.ljust(width)} | value", f"|{'-' * (width + 2)}|{'-' * 40}"]
    lines += [f"| {k.ljust(width)} | {v}" for k, v in rows]
    return "\n".join(lines)


# ---------------------------------------------------------------- plots
def plot_episodes(logs: list[EpisodeLog], results: list[dict], out: Path, threshold: float,
                  max_episodes: int = 10) -> list[Path]:
    """Per-episode 3D end-effector trajectory and error vs time (paper Fig. 6 C/D); error histogram."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for log, result in list(zip(logs, results, strict=True))[:max_episodes]:
        ee, target = np.array(log.ee_pos), np.array(log.target)
        fig = plt.figure(figsize=(10, 4.2))
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        ax.plot(*ee.T, lw=1.5, label="end-effector")
        ax.scatter(*ee[0], c="tab:green", s=30, label="start")
        ax.scatter(*target[-1], c="tab:red", marker="*", s=120, label="target")
        ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title=f"seed {log.seed}: trajectory")
        ax.legend(loc="upper left", fontsize=8)
        ax2 = fig.add_subplot(1, 2, 2)
        ax2.plot(log.time, 100 * np.array(log.ee_error), lw=1.5)
        ax2.axhline(100 * threshold, color="tab:red", ls="--", label=f"{100 * threshold:.0f} cm")
        ax2.set(xlabel="time [s]", ylabel="end-effector error [cm]", yscale="log",
                title="success" if result["success"] else f"failed: {result['termination_reason']}")
        ax2.legend()
        fig.tight_layout()
        path = out / f"episode_{log.seed}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.hist([100 * r["ee_error_final_m"] for r in results], bins=30)
    ax.axvline(100 * threshold, color="tab:red", ls="--", label=f"{100 * threshold:.0f} cm")
    ax.set(xlabel="final end-effector error [cm]", ylabel="episodes", title="final errors")
    ax.legend()
    fig.tight_layout()
    path = out / "final_error_hist.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return paths + [path]


# ---------------------------------------------------------------- CLI
def parse_env_kwargs(pairs: list[str]) -> dict[str, Any]:
    """``k=v`` pairs to Python values (literal_eval, else the raw string)."""
    kwargs = {}
    for pair in pairs:
        key, sep, raw = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"--env-kwargs: {pair!r} is not key=value")
        try:
            kwargs[key] = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            kwargs[key] = raw
    return kwargs


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="SkyGrip-Align-v0", choices=list(skygrip_env.ENV_IDS))
    p.add_argument("--agent", default="expert", help="expert | random | zero | sb3:PATH")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    p.add_argument("--json", type=Path, help="write the summary JSON here")
    p.add_argument("--plot", type=Path, help="write trajectory / error plots to this folder")
    p.add_argument("--video", type=Path, help="write a video of the first episode to this folder")
    p.add_argument("--logs", type=Path, help="write per-episode logs (JSON) to this folder")
    p.add_argument("--no-progress", action="store_true")
    return p


def main(argv: list[str] | None = None) -> dict[str, Any]:
    args = build_parser().parse_args(argv)
    if args.episodes < 1:
        raise SystemExit("--episodes must be >= 1")
    kwargs = parse_env_kwargs(args.env_kwargs)
    if args.video:
        kwargs.setdefault("render_mode", "rgb_array")
    env = gym.make(args.env, **kwargs)
    agent = make_agent(args.agent, env)
    results, logs = [], []
    frames: list | None = [] if args.video else None
    iterator = range(args.episodes)
    if not args.no_progress:
        try:
            from tqdm import tqdm

            iterator = tqdm(iterator, desc=f"{args.agent} on {args.env}", unit="ep", file=sys.stderr)
        except ImportError:
            pass
    start = time.perf_counter()
    for i in iterator:
        result, log = run_episode(env, agent, args.seed + i, frames if i == 0 else None)
        results.append(result)
        logs.append(log)
    wall = time.perf_counter() - start
    env.close()
    summary = summarize(args.env, args.agent, args.seed, results, wall)
    print(format_table(summary))
    log_dir = args.logs or (args.plot / "logs" if args.plot else None)
    if log_dir:
        log_dir.mkdir(parents=True, exist_ok=True)
        for log in logs:
            (log_dir / f"episode_{log.seed}.json").write_text(json.dumps(log.__dict__))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=2))
        print(f"wrote {args.json}")
    if args.plot:
        for path in plot_episodes(logs, results, args.plot, threshold=env.unwrapped.success_threshold):
            print(f"wrote {path}")
    if args.video and frames:
        import imageio

        args.video.mkdir(parents=True, exist_ok=True)
        path = args.video / f"{args.env}_{args.agent.replace(':', '_').replace('/', '_')}_seed{args.seed}.mp4"
        imageio.mimwrite(path, frames, fps=env.unwrapped.metadata["render_fps"], macro_block_size=1)
        print(f"wrote {path}")
    return summary


if __name__ == "__main__":
    main()
