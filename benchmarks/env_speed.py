"""Env speed of every SkyGrip id against its physics floor and PyFlyt's QuadX-Hover.

For each id in ``skygrip_env.ENV_IDS`` and ``obs_mode`` in ("state", "rgbd"):

* env steps/s and real-time factor (RTF, simulated s per wall s) of
  ``gym.make(id)`` driven by fixed seeded near-hover actions, reset when an
  episode ends; median over repeats;
* the physics floor: ``n_substeps`` raw ``mj_step`` calls per env step from the
  same recorded states (no Python control), and the ratio env / floor;
* for rgbd: the cost of one RGB+depth render of the arm camera against an
  RGB-only render of the same frame.

Everything runs in one process pinned to one CPU with BLAS/OpenMP threads at 1.
PyFlyt pins numpy<2, so it runs from its own venv (``benchmarks/.venv-pyflyt``,
created with ``python3 -m venv`` + ``pip install PyFlyt`` when missing) as a
subprocess (``_pyflyt_worker.py``) pinned to the same CPU, which prints JSON back.

Rates differ between the two, so the table states them beside every figure (RTF
compares simulated time, not steps): PyFlyt/QuadX-Hover-v4 steps pybullet at
240 Hz physics, runs the QuadX's own rate controller at 120 Hz and the agent at
40 Hz (6 physics steps per env step; PyFlyt 0.29/0.30 defaults: Aviary
physics_hz=240, QuadX control_hz=120, QuadXHoverEnv agent_hz=40). The worker
reads the rates from the env it runs, and they are checked against these.

    MUJOCO_GL=egl .venv/bin/python benchmarks/env_speed.py [--quick] [--no-pyflyt] [--json PATH]
"""

from __future__ import annotations

import os

# Before numpy is imported: one thread everywhere.
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: E402
from skygrip_agents.common import write_result  # noqa: E402
from skygrip_env import robot_spec as spec  # noqa: E402

_HERE = Path(__file__).resolve().parent
_PYFLYT_VENV = _HERE / ".venv-pyflyt"
_PYFLYT_WORKER = _HERE / "_pyflyt_worker.py"

# Targets (see the module docstring of the project brief).
_STATE_STEPS_PER_S = 5000.0
_STATE_RTF = 100.0
_STATE_FLOOR_RATIO = 3.0
_RGBD_STEPS_PER_S = 200.0
_RGBD_RENDER_RATIO = 1.3
_PYFLYT_RTF_RATIO = 10.0

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION

# PyFlyt/QuadX-Hover-v4 defaults (PyFlyt 0.29-0.30 source: core/aviary.py Aviary(physics_hz=240),
# core/drones/quadx.py QuadX(control_hz=120), gym_envs/quadx_envs/quadx_hover_env.py agent_hz=40,
# quadx_base_env.py env_step_ratio = 120 / agent_hz Aviary steps of physics_hz / control_hz each).
PYFLYT_RATES = {
    "env": "PyFlyt/QuadX-Hover-v4", "physics_hz": 240.0, "drone_control_hz": 120.0,
    "agent_hz": 40.0, "physics_steps_per_env_step": 6,
    "source": "PyFlyt 0.29/0.30 defaults (Aviary physics_hz=240, QuadX control_hz=120, "
              "QuadXHoverEnv agent_hz=40)",
}  # fmt: skip


def _actions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Seeded near-hover rates-mode actions (thrust around hover, small rates, arm still)."""
    a = rng.uniform(-0.05, 0.05, (n, 6)).astype(np.float32)
    a[:, 0] += spec.thrust_to_action(spec.HOVER_THRUST)
    return a


def _run_env(env: gym.Env, actions: np.ndarray, seed: int) -> tuple[float, int]:
    """Step ``env`` through ``actions`` (resetting when an episode ends); (wall s, resets)."""
    env.reset(seed=seed)
    step, reset = env.step, env.reset
    resets = 0
    start = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = step(a)
        if terminated or truncated:
            reset()
            resets += 1
    return time.perf_counter() - start, resets


def _physics_floor(env: gym.Env, actions: np.ndarray, seed: int, repeats: int) -> float:
    """Median wall s per env step of ``n_substeps`` raw mj_step calls from recorded env states."""
    base = env.unwrapped
    model, data = base.model, base.data
    size = mujoco.mj_stateSize(model, _INTEGRATION)
    states = np.empty((len(actions), size))
    env.reset(seed=seed)
    for i, a in enumerate(actions):
        mujoco.mj_getState(model, data, states[i], _INTEGRATION)
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    n_sub = base.n_substeps
    mj_step, set_state, clock = mujoco.mj_step, mujoco.mj_setState, time.perf_counter
    results = []
    for _ in range(repeats):
        total = 0.0
        for state in states:
            set_state(model, data, state, _INTEGRATION)
            start = clock()
            for _ in range(n_sub):
                mj_step(model, data)
            total += clock() - start
        results.append(total / len(states))
    return statistics.median(results)


def _render_costs(env: gym.Env, repeats: int, frames: int) -> tuple[float, float]:
    """Median s of one arm-camera render: (RGB + depth, RGB only), same frame."""
    base = env.unwrapped
    width, height = base.image_size
    # The observation camera's settings (skygrip_env.camera.DepthCamera), built from the public API.
    renderer = skygrip_env.Renderer(base.model, width, height, "quadrotor/arm_camera",
                                    geom_groups=(0, skygrip_env.scene.FLOWER_GEOM_GROUP), shadows=False,
                                    multisample=False, reflections=False)
    out = {}
    for depth in (True, False, True, False):  # interleaved: drift hits both alike
        renderer.render(base.data, depth=depth)
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(frames):
                renderer.render(base.data, depth=depth)
            times.append((time.perf_counter() - start) / frames)
        out.setdefault(depth, []).extend(times)
    renderer.close()
    return statistics.median(out[True]), statistics.median(out[False])


def bench_skygrip(env_id: str, obs_mode: str, steps: int, repeats: int) -> dict:
    env = gym.make(env_id, obs_mode=obs_mode)
    base = env.unwrapped
    actions = _actions(np.random.default_rng(0), steps)
    _run_env(env, actions[: max(20, steps // 10)], seed=1)  # warm-up (GL context, caches)
    times, resets = [], 0
    for r in range(repeats):
        wall, n = _run_env(env, actions, seed=100 + r)
        times.append(wall / steps)
        resets += n
    per_step = statistics.median(times)
    floor = _physics_floor(env, actions, seed=100, repeats=repeats)
    row = {
        "env": env_id, "mode": obs_mode, "steps": steps, "repeats": repeats,
        "resets": resets, "control_dt": base.control_dt, "physics_dt": base.physics_dt,
        "n_substeps": base.n_substeps,
        "steps_per_s": 1.0 / per_step, "ms_per_step": 1e3 * per_step,
        "rtf": base.control_dt / per_step,
        "floor_ms_per_step": 1e3 * floor, "floor_steps_per_s": 1.0 / floor,
        "ratio_vs_floor": per_step / floor,
        "repeat_ms_per_step": [1e3 * t for t in times],
    }
    if obs_mode == "rgbd":
        both, rgb = _render_costs(env, repeats, frames=max(10, steps // 4))
        row.update(render_rgbd_ms=1e3 * both, render_rgb_ms=1e3 * rgb, render_ratio=both / rgb)
    env.close()
    return row


def _ensure_pyflyt_venv() -> Path:
    python = _PYFLYT_VENV / "bin" / "python"
    if python.exists():
        probe = subprocess.run([str(python), "-c", "import PyFlyt"], capture_output=True)
        if probe.returncode == 0:
            return python
    if not python.exists():
        print(f"[pyflyt] creating venv {_PYFLYT_VENV} (python3 -m venv)", flush=True)
        subprocess.run(["python3", "-m", "venv", str(_PYFLYT_VENV)], check=True)
    print("[pyflyt] installing PyFlyt into it (pip install PyFlyt; pins numpy<2)", flush=True)
    subprocess.run([str(python), "-m", "pip", "install", "--quiet", "PyFlyt"], check=True)
    return python


def bench_pyflyt(steps: int, repeats: int, cpu: int) -> dict:
    python = _ensure_pyflyt_venv()
    cmd = [str(python), str(_PYFLYT_WORKER), "--steps", str(steps),
           "--repeats", str(repeats), "--cpu", str(cpu)]
    print(f"[pyflyt] running {' '.join(cmd)}", flush=True)
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ})
    if done.returncode != 0:
        raise RuntimeError(f"PyFlyt worker failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def print_report(rows: list[dict], pyflyt: dict | None) -> list[dict]:
    peer_rtf = pyflyt["rtf"] if pyflyt else None
    header = f"{'env':22s} {'mode':5s} {'agent/physics Hz':>16s} {'steps/s':>9s} {'RTF':>8s} " \
             f"{'ms/step':>8s} {'floor ms':>9s} {'vs floor':>8s} {'vs PyFlyt':>9s} " \
             f"{'RGBD/RGB render':>18s}"
    print()
    print(header)
    print("-" * len(header))
    for r in rows:
        vs_peer = f"{r['rtf'] / peer_rtf:8.1f}x" if peer_rtf else f"{'-':>9s}"
        render = (f"{r['render_rgbd_ms']:5.2f}/{r['render_rgb_ms']:5.2f}ms {r['render_ratio']:4.2f}x"
                  if "render_ratio" in r else "")
        hz = f"{1 / r['control_dt']:g}/{1 / r['physics_dt']:g}"
        print(f"{r['env']:22s} {r['mode']:5s} {hz:>16s} {r['steps_per_s']:9.0f} {r['rtf']:8.1f} "
              f"{r['ms_per_step']:8.3f} {r['floor_ms_per_step']:9.3f} {r['ratio_vs_floor']:7.2f}x "
              f"{vs_peer} {render:>18s}")
    if pyflyt:
        hz = f"{pyflyt['agent_hz']:g}/{pyflyt['physics_hz']:g}"
        print(f"{pyflyt['env']:22s} {'state':5s} {hz:>16s} {pyflyt['steps_per_s']:9.0f} "
              f"{pyflyt['rtf']:8.1f} {pyflyt['ms_per_step']:8.3f} {'-':>9s} {'-':>8s} {'1.0x':>9s}")
    else:
        hz = f"{PYFLYT_RATES['agent_hz']:g}/{PYFLYT_RATES['physics_hz']:g}"
        print(f"{PYFLYT_RATES['env']:22s} {'state':5s} {hz:>16s} {'(not run)':>9s}")
    print(f"PyFlyt QuadX-Hover-v4: {PYFLYT_RATES['physics_hz']:g} Hz pybullet physics, "
          f"{PYFLYT_RATES['drone_control_hz']:g} Hz QuadX rate controller, "
          f"{PYFLYT_RATES['agent_hz']:g} Hz agent ({PYFLYT_RATES['physics_steps_per_env_step']} "
          "physics steps per env step); SkyGrip rates per row above")
    targets = []
    state = [r for r in rows if r["mode"] == "state"]
    rgbd = [r for r in rows if r["mode"] == "rgbd"]

    def add(name, value, goal, ok):
        targets.append({"target": name, "measured": value, "goal": goal, "met": bool(ok)})

    if state:
        worst = min(state, key=lambda r: r["steps_per_s"])
        add("state env steps/s (slowest id)", round(worst["steps_per_s"]), f">= {_STATE_STEPS_PER_S:.0f}",
            worst["steps_per_s"] >= _STATE_STEPS_PER_S)
        add("state RTF (slowest id)", round(worst["rtf"], 1), f">= {_STATE_RTF:.0f}",
            worst["rtf"] >= _STATE_RTF)
        ratio = max(r["ratio_vs_floor"] for r in state)
        add("state env / physics floor (worst id)", round(ratio, 2), f"<= {_STATE_FLOOR_RATIO}",
            ratio <= _STATE_FLOOR_RATIO)
        if peer_rtf:
            add("state RTF / PyFlyt RTF (slowest id)", round(worst["rtf"] / peer_rtf, 1),
                f">= {_PYFLYT_RTF_RATIO:.0f}", worst["rtf"] / peer_rtf >= _PYFLYT_RTF_RATIO)
    if rgbd:
        worst = min(rgbd, key=lambda r: r["steps_per_s"])
        add("rgbd 160x120 env steps/s (slowest id)", round(worst["steps_per_s"]),
            f">= {_RGBD_STEPS_PER_S:.0f}", worst["steps_per_s"] >= _RGBD_STEPS_PER_S)
        ratio = max(r["render_ratio"] for r in rgbd)
        add("RGB+depth render / RGB-only render (worst id)", round(ratio, 2),
            f"<= {_RGBD_RENDER_RATIO}", ratio <= _RGBD_RENDER_RATIO)
    print("\nTargets:")
    for t in targets:
        print(f"  {t['target']:48s} {t['measured']!s:>8s}  (goal {t['goal']}): {_met(t['met'])}")
    return targets


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=str(_HERE / "results" / "env_speed.json"), help="result file")
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats (smoke run)")
    parser.add_argument("--no-pyflyt", action="store_true", help="skip the PyFlyt peer")
    parser.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: last allowed)")
    parser.add_argument("--modes", default="state,rgbd", help="comma-separated obs modes")
    args = parser.parse_args(argv)

    cpu = max(os.sched_getaffinity(0)) if args.cpu is None else args.cpu
    os.sched_setaffinity(0, {cpu})
    state_steps, rgbd_steps, repeats = (300, 30, 3) if args.quick else (3000, 300, 5)
    print(f"SkyGrip env speed: mujoco {mujoco.__version__}, gymnasium {gym.__version__}, "
          f"numpy {np.__version__}, MUJOCO_GL={os.environ['MUJOCO_GL']}, pinned to CPU {cpu}, "
          f"{repeats} repeats (median)", flush=True)
    rows = []
    for obs_mode in args.modes.split(","):
        for env_id in skygrip_env.ENV_IDS:
            steps = state_steps if obs_mode == "state" else rgbd_steps
            row = bench_skygrip(env_id, obs_mode, steps, repeats)
            print(f"  {env_id} {obs_mode}: {row['steps_per_s']:.0f} steps/s, "
                  f"{row['ratio_vs_floor']:.2f}x floor", flush=True)
            rows.append(row)
    pyflyt = None
    if not args.no_pyflyt:
        pyflyt = bench_pyflyt(state_steps, repeats, cpu)
        for key in ("agent_hz", "physics_hz"):
            if abs(pyflyt[key] - PYFLYT_RATES[key]) > 1e-9:
                print(f"[pyflyt] WARNING: measured {key} {pyflyt[key]:g} != documented "
                      f"{PYFLYT_RATES[key]:g}", flush=True)
    targets = print_report(rows, pyflyt)
    result = {
        "meta": {"mujoco": mujoco.__version__, "gymnasium": gym.__version__, "numpy": np.__version__,
                 "python": platform.python_version(),
                 "machine": platform.processor() or platform.machine(),
                 "cpu": cpu, "mujoco_gl": os.environ["MUJOCO_GL"], "quick": args.quick,
                 "time": time.strftime("%Y-%m-%dT%H:%M:%S")},
        "skygrip": rows, "pyflyt": pyflyt, "pyflyt_rates": PYFLYT_RATES, "targets": targets,
    }
    path = write_result(Path(args.json), result,
                        seeds={"actions": 0, "warm_up": 1, "first": 100, "repeats": repeats})
    print(f"\nwrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
