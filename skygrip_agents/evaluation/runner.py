"""Play an agent on a SkyGrip env and score it with the 5 cm end-effector metric: one episode or N.

:func:`run_episode` plays one seeded episode with an agent object (anything that satisfies
:class:`~skygrip_agents.common.Agent`) and returns its result dict and step log.
:func:`run_episodes` plays episodes ``seed .. seed + episodes - 1`` of agents made by an
:class:`AgentFactory` (a picklable callable ``env -> agent`` with a ``name``), serially or in
worker processes (``workers``); the results are the same either way, in seed order, since
an episode depends only on its seed. The runner knows no agent names: the registry
(:mod:`skygrip_agents.registry`) turns ``--agent`` specs into factories. An episode's outcome is ``info["is_success"]``
at its last step, as stable-baselines3 and rl-zoo read it: the end-effector stayed
within ``success_threshold`` for the env's ``hold_time`` with no flower contact, and
the episode did not fail afterwards.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_agents.common.agent import Agent, ReportsMode, ReportsOverrides, ReportsTarget
from skygrip_agents.evaluation.metrics import summarize
from skygrip_agents.evaluation.video import video_frame
from skygrip_env import ConfigError

__all__ = ["AgentFactory", "EpisodeLog", "Evaluation", "default_workers", "run_episode", "run_episodes"]


class AgentFactory(Protocol):
    """What :func:`run_episodes` builds agents with: ``factory(env) -> agent`` and the ``name`` its
    figures are reported under. Worker processes receive it pickled: keep it a small frozen value."""

    name: str

    def __call__(self, env: gym.Env) -> Agent: ...


# ---------------------------------------------------------------- one episode
@dataclass
class EpisodeLog:
    """Per-step record of one episode (rounded, JSON-ready)."""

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
    #: Missions only: per-episode figures and the flowers' targets (for the top-down plot).
    mission: dict[str, Any] = field(default_factory=dict)

    def record(self, info: dict, action, fsm_state: str | None) -> None:
        if "flower_done" in info:  # a mission: note when each flower was done
            times = self.mission.setdefault("_done_times", {})
            for i in info["pollinated_order"]:
                times.setdefault(int(i), round(float(info["time"]), 3))
        self.time.append(float(info["time"]))
        for key in ("uav_pos", "uav_quat", "arm_q", "ee_pos"):
            getattr(self, key).append(np.asarray(info[key], dtype=float).round(5).tolist())
        self.target.append(np.asarray(info["target_pos"], dtype=float).round(5).tolist())
        self.ee_error.append(round(float(info["ee_error"]), 5))
        self.fsm_state.append(fsm_state or "")
        self.action.append(np.asarray(action, dtype=float).round(4).tolist())


def run_episode(env: gym.Env, agent: Agent, seed: int, frames: list | None = None) -> tuple[dict, EpisodeLog]:
    """Play one episode of ``agent`` from ``env.reset(seed=seed)``; append video frames to ``frames`` if
    given. The agent's ``fsm_state`` and ``target_estimate`` are recorded where it reports them
    (:class:`~skygrip_agents.common.ReportsMode`, :class:`~skygrip_agents.common.ReportsTarget`), a
    shield's override steps and rate (:class:`~skygrip_agents.common.ReportsOverrides`), and the
    reset's drawn ``faults`` (``randomize_faults``)."""
    obs, info = env.reset(seed=seed)
    drawn = info.get("faults")  # the episode's fault set (randomize_faults)
    agent.reset(seed=seed)
    reports_mode, reports_target = isinstance(agent, ReportsMode), isinstance(agent, ReportsTarget)
    log = EpisodeLog(seed=seed)
    success_time = None
    contact = crash = False
    reason = None
    min_clearance = math.inf
    while True:
        action = agent.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        log.record(info, action, agent.fsm_state if reports_mode else None)
        if frames is not None:
            frames.append(video_frame(env, obs))
        contact |= bool(info["flower_contact"])
        min_clearance = min(min_clearance, float(info["ee_clearance"]))
        if info["is_success"] and success_time is None:
            success_time = float(info["time"])
        reason = info["termination_reason"]
        crash |= reason in ("crash", "out_of_room", "non_finite")
        if terminated or truncated:
            break
    if "flower_done" in info:
        _mission_result(log, info)
    estimate = agent.target_estimate if reports_target else None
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
    if isinstance(agent, ReportsOverrides):  # a shield: how often it flew instead of its agent
        result["shield_override_steps"] = int(agent.override_steps)
        result["shield_override_rate"] = agent.override_steps / max(agent.steps, 1)
    if drawn is not None:
        result["faults"] = drawn
    if log.mission:
        result.update({k: v for k, v in log.mission.items() if k not in ("flower_targets", "layout")})
    return result, log


def _mission_result(log: EpisodeLog, info: dict) -> None:
    """A mission's per-episode figures (SkyGrip-Pollinate): flowers done, when, in which order."""
    done = log.mission.pop("_done_times", {})
    mission_time = float(info["time"])
    count = int(info["flowers_done"])
    times = [done[i] for i in info["pollinated_order"] if i in done]
    log.mission.update({
        "flowers_pollinated": count,
        "num_targets": int(info["num_targets"]),
        "pollinated_order": [int(i) for i in info["pollinated_order"]],
        "pollination_times_s": times,
        "mission_time_s": mission_time,
        # Mean time per pollinated flower over the whole episode (start to the last pollination).
        "time_per_flower_s": (times[-1] / count) if count else None,
        "flowers_per_minute": 60.0 * count / mission_time if mission_time > 0 else 0.0,
        "flower_targets": np.asarray(info["flower_targets"], dtype=float).round(4).tolist(),
        "layout": info.get("layout"),
    })


# ---------------------------------------------------------------- N episodes
@dataclass
class Evaluation:
    """What :func:`evaluate` played: per-episode results and logs in seed order, the first one's video."""

    env_id: str
    agent: str
    seed: int
    results: list[dict]
    logs: list[EpisodeLog]
    wall_seconds: float
    success_threshold: float
    render_fps: float | int
    frames: list[np.ndarray] | None = None

    def summary(self) -> dict[str, Any]:
        """The DESIGN.md summary (:func:`skygrip_agents.evaluation.summarize`)."""
        return summarize(self.env_id, self.agent, self.seed, self.results, self.wall_seconds)


def default_workers() -> int:
    """The cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def run_episodes(env_id: str, make_agent: AgentFactory, episodes: int = 100, seed: int = 0,
                 env_kwargs: dict[str, Any] | None = None, *, workers: int = 1, video: bool = False,
                 progress: bool = False) -> Evaluation:
    """Play agents made by ``make_agent`` for ``episodes`` episodes; report them as ``make_agent.name``.

    Episode i uses seed ``seed + i``. With ``workers > 1`` the episodes run in that many
    spawned processes, each with its own env and agent (forked children hang in Mesa's
    EGL once the parent has rendered); the results equal a serial run's. With ``video``
    the env renders ``rgb_array`` and the first episode is played (and filmed) in this
    process. Workers inherit this process's environment, so its thread settings: keep
    them alike (torch's thread count changes the learned detector's floats). Bad
    settings raise :class:`skygrip_env.ConfigError`.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ConfigError(f"episodes={episodes!r} must be an integer >= 1")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError(f"workers={workers!r} must be an integer >= 1")
    kwargs = dict(env_kwargs or {})
    if video:
        kwargs.setdefault("render_mode", "rgb_array")
    seeds = [seed + i for i in range(episodes)]
    local = seeds[:1] if video else []  # played here: the filmed episode
    remote = seeds[len(local):]
    processes = min(workers, len(remote))
    if processes <= 1:  # not worth a process: play them all here
        local, remote = seeds, []
    env = gym.make(env_id, **kwargs)  # also checks the settings before any worker starts
    threshold, fps = env.unwrapped.success_threshold, env.unwrapped.metadata["render_fps"]
    outcomes: dict[int, tuple[dict, EpisodeLog]] = {}
    frames: list | None = [] if video else None
    pool, bar = None, _NoProgress()
    try:
        local_agent = make_agent(env) if local else None
        bar = _progress(episodes, f"{make_agent.name} on {env_id}", progress)
        start = time.perf_counter()
        pool = _pool(processes) if remote else None
        spec = (env_id, kwargs, make_agent)
        futures = [pool.submit(_play_in_worker, spec, s) for s in remote] if pool else []
        for s in local:
            outcomes[s] = run_episode(env, local_agent, s, frames if s == seed else None)
            bar.update(1)
        for future in as_completed(futures):
            result, log = future.result()
            outcomes[result["seed"]] = (result, log)
            bar.update(1)
        wall = time.perf_counter() - start
    except BaseException:
        bar.leave = False  # an error: clear the progress bar, leave the message alone
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        bar.close()
        env.close()
    return Evaluation(env_id, make_agent.name, seed, [outcomes[s][0] for s in seeds],
                      [outcomes[s][1] for s in seeds], wall, threshold, fps, frames)


def _pool(processes: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(max_workers=processes, mp_context=multiprocessing.get_context("spawn"))


_WORKER: dict[str, Any] = {}  # in a worker process: the env and agent of the spec it plays


def _play_in_worker(spec: tuple, seed: int) -> tuple[dict, EpisodeLog]:
    """One episode in a worker process; the env and agent are built on its first episode."""
    if _WORKER.get("spec") != spec:
        env_id, kwargs, make_agent = spec
        if "env" in _WORKER:
            _WORKER["env"].close()
        env = gym.make(env_id, **kwargs)
        _WORKER.update(spec=spec, env=env, agent=make_agent(env))
    return run_episode(_WORKER["env"], _WORKER["agent"], seed)


class _NoProgress:
    leave = True

    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: int, desc: str, enabled: bool):
    if enabled:
        try:
            from tqdm import tqdm

            return tqdm(total=total, desc=desc, unit="ep", file=sys.stderr)
        except ImportError:
            pass
    return _NoProgress()
