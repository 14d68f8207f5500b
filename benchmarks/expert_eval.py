"""Expert agent on every SkyGrip env: success table (5 cm metric) and control-step time.

    python benchmarks/expert_eval.py [--episodes 200] [--seed 200000] [--envs SkyGrip-Align-v0 ...]
        [--env-kwargs obs_mode=rgbd] [--json benchmarks/results/expert_eval.json]

Episodes use seeds seed..seed+N-1 (default: the report seeds from 200,000, which
nobody tunes on) with default env settings (wind on). Success is the episode
outcome (``info["is_success"]`` at the last step). The control-step time is the
wall time of ``ExpertAgent.act`` (FSM + MPPI + IK), one process pinned to one core.
The expert is evaluate.py's (:func:`build_expert`: the task preset, with only
``--solve-every`` and ``--feedback`` replaced).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
    # Imported by a process that already loaded numba (the tests): its thread count is set; changing
    # NUMBA_NUM_THREADS now makes numba's next compilation refuse it once its threads are running.
    if _var != "NUMBA_NUM_THREADS" or "numba" not in sys.modules:
        os.environ.setdefault(_var, "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import dataclasses  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents import classical_expert, settings_for_env  # noqa: E402
from skygrip_agents.common import (  # noqa: E402
    REPORT_SEEDS,
    ArgumentParser,
    exit_on_error,
    parse_env_kwargs,
    positive_int,
    write_result,
)
from skygrip_agents.evaluation import run_episode, summarize  # noqa: E402
from skygrip_agents.perception import DETECTOR_KINDS  # noqa: E402


def build_expert(env: gym.Env, solve_every: int = 1, feedback: bool = False, perception: str = "classical",
                 **overrides):
    """The expert evaluate.py flies on ``env`` (its task preset, the env's standoff), with
    ``solve_every``, MPPI's ``feedback`` and ``overrides`` replaced, nothing else."""
    preset = settings_for_env(env.spec.id if env.spec else "")
    mppi = dataclasses.replace(preset.mppi, feedback=feedback)
    return classical_expert(env, perception, solve_every=solve_every, mppi=mppi, **overrides)


class _TimedAgent:
    """Wraps an agent and records the wall time of every ``act`` call."""

    def __init__(self, agent) -> None:
        self.agent = agent
        self.times: list[float] = []

    def reset(self, seed=None) -> None:
        self.agent.reset(seed)

    @property
    def fsm_state(self) -> str:
        return self.agent.fsm_state

    @property
    def target_estimate(self):
        return self.agent.target_estimate

    def act(self, obs):
        start = time.perf_counter()
        action = self.agent.act(obs)
        self.times.append(time.perf_counter() - start)
        return action


def run(env_id: str, episodes: int, env_kwargs: dict, solve_every: int = 1, feedback: bool = False,
        perception: str = "classical", seed: int = REPORT_SEEDS, **overrides) -> dict:
    env = gym.make(env_id, **env_kwargs)
    u = env.unwrapped
    agent = _TimedAgent(build_expert(env, solve_every, feedback, perception, **overrides))
    results = []
    start = time.perf_counter()
    for episode_seed in range(seed, seed + episodes):
        result, _ = run_episode(env, agent, episode_seed)
        results.append(result)
    wall = time.perf_counter() - start
    summary = summarize(env_id, "expert", seed, results, wall)
    step_ms = 1e3 * np.array(agent.times)
    summary["control_step_ms_median"] = float(np.median(step_ms))
    summary["control_step_ms_p90"] = float(np.percentile(step_ms, 90))
    summary["env_kwargs"] = env_kwargs
    summary["solve_every"], summary["feedback"] = solve_every, feedback
    summary["perception"] = perception if u.obs_mode == "rgbd" else None
    return summary


def main() -> None:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=positive_int, default=200)
    p.add_argument("--seed", type=int, default=REPORT_SEEDS, help="first seed (report seeds: 200000 up)")
    p.add_argument("--envs", nargs="*", default=list(skygrip_env.ENV_IDS), choices=list(skygrip_env.ENV_IDS))
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    p.add_argument("--solve-every", type=int, default=1, help="MPPI solves every N agent steps")
    p.add_argument("--feedback", action="store_true", help="Feedback-MPPI between solves (else plan rows)")
    p.add_argument("--perception", default="classical", choices=DETECTOR_KINDS, help="detector in obs_mode=rgbd")
    p.add_argument("--json", type=Path, default=Path("benchmarks/results/expert_eval.json"))
    args = p.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    with exit_on_error():
        kwargs = parse_env_kwargs(args.env_kwargs)
        rows = [run(env_id, args.episodes, kwargs, args.solve_every, args.feedback, args.perception,
                    args.seed) for env_id in args.envs]
    print(f"seeds {args.seed}..{args.seed + args.episodes - 1}, env kwargs {kwargs or 'default'}, "
          f"MPPI solve every {args.solve_every} step(s), feedback={'on' if args.feedback else 'off'}, "
          f"perception={args.perception} (rgbd only)")
    header = ("env", "obs", "episodes", "success", "Wilson 95%", "final err med", "p90", "t_success med",
              "contact", "crash", "min clearance", "target est err med", "step ms med", "step ms p90",
              "x real time")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for s in rows:
        lo, hi = s["success_ci95"]
        tts = s["time_to_success_median_s"]
        est = s["target_estimate_error_median_m"]
        est = "-" if est is None else f"{100 * est:.2f} cm"
        cells = [
            s["env"], s["env_kwargs"].get("obs_mode", "state"), s["episodes"],
            f"{100 * s['success_rate']:.1f}%", f"{100 * lo:.1f}-{100 * hi:.1f}%",
            f"{100 * s['ee_error_final_median_m']:.2f} cm", f"{100 * s['ee_error_final_p90_m']:.2f} cm",
            "-" if tts is None else f"{tts:.2f} s", f"{100 * s['flower_contact_rate']:.1f}%",
            f"{100 * s['crash_rate']:.1f}%", f"{100 * s['ee_clearance_min_m']:.2f} cm", est,
            f"{s['control_step_ms_median']:.2f}",
            f"{s['control_step_ms_p90']:.2f}", f"{s['sim_seconds'] / s['wall_seconds']:.1f}",
        ]
        print("| " + " | ".join(str(c) for c in cells) + " |")
    targets = {"success_rate": 0.99, "ee_error_final_median_m": 0.015, "control_step_ms_median": 3.0}
    if kwargs.get("obs_mode") == "rgbd":
        targets = {"success_rate": 0.95, "target_estimate_error_median_m": 0.02}
    write_result(args.json, {"targets": targets, "results": rows},
                 seeds={"first": args.seed, "episodes": args.episodes})
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
