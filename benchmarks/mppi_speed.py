"""Speed and closed-loop quality of skygrip_agents.mppi against pytorch_mppi.

Solve time, 1024 samples x horizon 30, the same noise sigma and lambda, the
same internal quadrotor model (skygrip_agents.mppi_kernels, rewritten below as a batched
torch function; their one-step agreement is printed), one process pinned to one
CPU with one thread (OMP/MKL/OPENBLAS/NUMBA threads = 1, torch.set_num_threads(1)).
All rows are timed interleaved in rounds in one run, so load from other jobs
hits them alike; ratios are medians measured side by side.

What differs between the planners, per row of the table:

* noise: ours draws AR(1)-correlated noise (rho = noise_correlation, default
  0.7) from a 4096-level inverse-CDF table (splitmix64 counters, tails cut at
  ~3.5 sigma); pytorch_mppi draws white torch.randn noise. The "white" row of
  ours uses noise_correlation=0 (white, still table-sampled).
* precision: ours is float64 (numba, fastmath); pytorch_mppi runs in the dtype
  of its noise_sigma: float32 by default, float64 in the "f64" rows.
* cost: ours has a Delta-u term w_s |u_t - u_{t-1}|^2 (u_{-1} = the last
  applied action). pytorch_mppi's running cost sees only (x_{t+1}, u_t), so its
  "+du" rows carry u_{t-1} and |u_t - u_{t-1}|^2 in an augmented state (19 =
  14 + 4 + 1) and add the same weighted term; its default row has no such term.
  pytorch_mppi also always adds lambda * sum_t U_t^T Sigma^-1 eps_t (the
  perturbation cost of Williams et al.); ours has none. The "-pert" row turns it
  off (through pytorch_mppi's private _compute_action_cost hook), which makes
  its sample costs equal to ours: checked on one solve's samples, printed.
* always different: ours keeps the nominal plan as sample 0 and warm-starts by
  repeating the last row; pytorch_mppi samples all K around U and appends u_init
  (hover) when it shifts.

Closed loop: the planner's own model is the plant, pushed by a random gust
force (AR(1), the same sequence for every variant). With a solve every N agent
steps, between solves the vehicle either holds u*, plays the plan open loop,
or applies the Feedback-MPPI law u*_i + K (x - x_i).

    python benchmarks/mppi_speed.py [--quick] [--solves N] [--seeds N] [--cpu N] [--json PATH]
"""

from __future__ import annotations

import os

# Before numpy / numba / torch are imported: one thread everywhere.
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from importlib.metadata import version as _version  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from skygrip_agents.common import write_result  # noqa: E402
from skygrip_agents.control import HOVER_ACTION, MPPI, MPPICost, MPPISettings, QuadModel  # noqa: E402
from skygrip_agents.control import feedback as fb  # noqa: E402
from skygrip_env import robot_spec as spec  # noqa: E402

torch.set_num_threads(1)

GOAL = np.array([0.0, 0.0, 1.0])
_DEFAULT_JSON = Path(__file__).parent / "results" / "mppi_speed.json"
# Augmented pytorch_mppi state for the Delta-u term: [x (14), u_{t-1} (4), |u_t - u_{t-1}|^2].
_NX, _NX_AUG = 14, 19


def pin_to_one_cpu(cpu: int | None) -> int:
    """Pin this process to ``cpu`` (default: the last allowed one); returns it."""
    cpu = max(os.sched_getaffinity(0)) if cpu is None else cpu
    os.sched_setaffinity(0, {cpu})
    return cpu


def torch_problem(settings: MPPISettings, goal: np.ndarray, dtype=torch.float32, delta_u: bool = False):
    """(dynamics, running_cost, terminal_cost, nx) of our model and cost for pytorch_mppi.

    With ``delta_u`` the state is augmented to carry the previous action and the
    squared action change, and the running cost adds ``cost.smoothness`` times it
    (ours: w_s |u_t - u_{t-1}|^2); without it the cost has no Delta-u term.
    """
    dt = settings.timestep
    c: MPPICost = settings.cost
    a_t = math.exp(-dt / spec.ROTOR_TIME_CONSTANT)
    a_r = math.exp(-dt / spec.RATE_TIME_CONSTANT)
    max_rates = torch.tensor(spec.MAX_BODY_RATES, dtype=dtype)
    g = torch.tensor(goal, dtype=dtype)
    m = spec.TOTAL_MASS

    def model(x: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        p, v, q, w, th = x[:, 0:3], x[:, 3:6], x[:, 6:10], x[:, 10:13], x[:, 13:14]
        t_cmd = spec.MAX_COLLECTIVE_THRUST * 0.5 * (u[:, 0:1] + 1.0)
        th1 = t_cmd + a_t * (th - t_cmd)
        w_cmd = u[:, 1:4] * max_rates
        w1 = w_cmd + a_r * (w - w_cmd)
        mm = 0.25 * dt * (w + w1)
        qw, qx, qy, qz = q.unbind(1)
        mx, my, mz = mm.unbind(1)
        qt = torch.stack(
            [
                qw - qx * mx - qy * my - qz * mz,
                qx + qw * mx + qy * mz - qz * my,
                qy + qw * my - qx * mz + qz * mx,
                qz + qw * mz + qx * my - qy * mx,
            ],
            dim=1,
        )
        q1 = qt / qt.norm(dim=1, keepdim=True)
        qw, qx, qy, qz = q1.unbind(1)
        b = torch.stack(
            [2 * (qx * qz + qw * qy), 2 * (qy * qz - qw * qx), 1 - 2 * (qx * qx + qy * qy)], dim=1
        )
        drag = spec.DRAG_LINEAR + spec.DRAG_QUADRATIC * v.norm(dim=1, keepdim=True)
        acc = (th1 * b - drag * v) / m
        acc[:, 2] -= spec.GRAVITY
        v1 = v + dt * acc
        return torch.cat([p + dt * v1, v1, q1, w1, th1], dim=1)

    if delta_u:

        def dynamics(x: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
            u = u.clamp(-1.0, 1.0)
            du2 = ((u - x[:, _NX : _NX + 4]) ** 2).sum(1, keepdim=True)
            return torch.cat([model(x[:, :_NX], u), u, du2], dim=1)

    else:

        def dynamics(x: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
            return model(x, u.clamp(-1.0, 1.0))

    cos_y, sin_y = 1.0, 0.0  # goal yaw 0

    def running_cost(x1: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        # pytorch_mppi passes the state after the step, as ours does.
        u = u.clamp(-1.0, 1.0)
        qw, qx, qy, qz = x1[:, 6:10].unbind(1)
        hx, hy = 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qw * qz)
        cost = (
            c.position * ((x1[:, 0:3] - g) ** 2).sum(1)
            + c.velocity * (x1[:, 3:6] ** 2).sum(1)
            + c.tilt * 2 * (qx * qx + qy * qy)
            + c.yaw * (1 - hx * cos_y - hy * sin_y)
            + c.body_rate * (x1[:, 10:13] ** 2).sum(1)
            + c.thrust * (u[:, 0] - HOVER_ACTION) ** 2
            + c.rate_command * (u[:, 1:4] ** 2).sum(1)
        )
        if delta_u:
            cost = cost + c.smoothness * x1[:, _NX_AUG - 1]
        return cost

    def terminal_cost(states: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        x = states[0, :, -1]
        return c.terminal_position * ((x[:, 0:3] - g) ** 2).sum(1) + c.terminal_velocity * (
            x[:, 3:6] ** 2
        ).sum(1)

    return dynamics, running_cost, terminal_cost, (_NX_AUG if delta_u else _NX)


def _percentiles(times: list[float]) -> dict:
    ms = np.asarray(times) * 1e3
    return {"median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90)),
            "solves": int(ms.size)}  # fmt: skip


def _time_interleaved(fns: dict, solves: int, warmup: int, rounds: int = 10) -> dict[str, list[float]]:
    """Wall s of each call of every ``fns`` entry, timed in interleaved rounds."""
    for fn in fns.values():
        for _ in range(warmup):
            fn()
    times: dict[str, list[float]] = {k: [] for k in fns}
    per_round = max(1, solves // rounds)
    clock = time.perf_counter
    for _ in range(rounds):
        for name, fn in fns.items():
            for _ in range(per_round):
                t0 = clock()
                fn()
                times[name].append(clock() - t0)
    return times


# name, what differs from our default planner, settings overrides (ours) or options (pytorch_mppi).
OURS = (
    ("ours", "default: AR(1) rho=0.7 table noise, f64, du cost", {}),
    ("ours+feedback", "default + Feedback-MPPI gain", {"feedback": True}),
    ("ours white", "white table noise (rho=0), f64, du cost", {"noise_correlation": 0.0}),
    ("ours+barrier", "default + the expert's clearance barriers, a flower plane 0.3 m ahead", {}),
)
THEIRS = (
    ("torch f32", "white randn, f32, NO du cost, +pert cost", {"dtype": torch.float32}),
    ("torch f32 +du", "white randn, f32, du cost, +pert cost",
     {"dtype": torch.float32, "delta_u": True}),
    ("torch f64 +du", "white randn, f64, du cost, +pert cost",
     {"dtype": torch.float64, "delta_u": True}),
    ("torch f64 +du -pert", "white randn, f64, du cost, no pert cost (= our cost)",
     {"dtype": torch.float64, "delta_u": True, "no_perturbation_cost": True}),
)  # fmt: skip
# (numerator, denominator): solve-time ratios reported as "speed-ups".
PAIRS = (
    ("default vs default", "torch f32", "ours"),
    ("cost of the clearance barriers", "ours+barrier", "ours"),
    ("like for like (white noise, f64, equal costs)", "torch f64 +du -pert", "ours white"),
)


def _pytorch_planner(
    settings: MPPISettings,
    x: np.ndarray,
    goal: np.ndarray,
    dtype=torch.float32,
    delta_u: bool = False,
    no_perturbation_cost: bool = False,
):
    """(pytorch_mppi.MPPI, solve function) for our problem from state ``x``."""
    import pytorch_mppi

    dynamics, running_cost, terminal_cost, nx = torch_problem(settings, goal, dtype, delta_u)
    sigma = torch.diag(torch.tensor(settings.noise_std, dtype=dtype) ** 2)
    hover = torch.tensor([HOVER_ACTION, 0.0, 0.0, 0.0], dtype=dtype)
    kwargs = {}
    if delta_u:  # the new rows start from the hover plan, as ours does
        kwargs["U_init"] = hover.repeat(settings.horizon, 1)
    ctrl = pytorch_mppi.MPPI(
        dynamics, running_cost, nx, sigma, num_samples=settings.num_samples,
        horizon=settings.horizon, terminal_state_cost=terminal_cost,
        lambda_=settings.temperature, u_min=torch.full((4,), -1.0, dtype=dtype),
        u_max=torch.full((4,), 1.0, dtype=dtype), u_init=hover, **kwargs,
    )  # fmt: skip
    if no_perturbation_cost:
        if not hasattr(ctrl, "_compute_action_cost"):
            raise RuntimeError("this pytorch_mppi has no _compute_action_cost hook")
        ctrl._compute_action_cost = torch.zeros_like
    xt = torch.zeros(nx, dtype=dtype)
    xt[:_NX] = torch.tensor(x, dtype=dtype)
    if not delta_u:
        return ctrl, lambda: ctrl.command(xt)
    xt[_NX : _NX + 4] = hover  # u_{-1}: ours starts from hover too

    def solve():
        u = ctrl.command(xt)
        xt[_NX : _NX + 4] = u  # the next solve's previous action, as ours keeps it
        return u

    return ctrl, solve


def _cost_check(settings: MPPISettings, x: np.ndarray, goal: np.ndarray) -> dict:
    """Max relative difference between our sample costs and pytorch_mppi's on the same samples.

    One solve of ours (white noise), then pytorch_mppi (f64, +du, -pert) rolls
    out the very same clipped control samples from the same x0 and u_{-1}.
    """
    mppi = MPPI(MPPISettings(**{**settings.__dict__, "noise_correlation": 0.0}))
    mppi.command(x, goal)
    u_prev = mppi.plan[0].copy()
    mppi.command(x, goal)  # second solve: u_{-1} = the first solve's action
    ours = mppi.sample_costs
    controls = torch.from_numpy(np.ascontiguousarray(mppi._controls.transpose(2, 0, 1)))  # (K, H, 4)
    ctrl, _ = _pytorch_planner(settings, x, goal, torch.float64, delta_u=True, no_perturbation_cost=True)
    state = torch.zeros(_NX_AUG, dtype=torch.float64)
    state[:_NX] = torch.tensor(mppi._x0)
    state[_NX : _NX + 4] = torch.tensor(u_prev)
    ctrl.state = state
    theirs, _, _ = ctrl._compute_rollout_costs(controls)
    theirs = theirs.numpy()
    # pytorch_mppi's total cost adds the perturbation term; with the hook it is zero:
    ctrl.noise = controls - ctrl.U
    pert = float(torch.sum(ctrl.U * ctrl._compute_action_cost(ctrl.noise)).abs())
    return {"max_rel_diff": float(np.max(np.abs(ours - theirs) / np.abs(ours))),
            "median_cost": float(np.median(ours)), "perturbation_cost_abs_sum": pert}  # fmt: skip


def speed(settings: MPPISettings, solves: int, warmup: int) -> dict:
    x = QuadModel.hover_state(GOAL)
    x[3] = 0.3  # a little motion so the solves are not trivial
    goal = GOAL + np.array([0.5, 0.0, 0.0])
    fns, construct, differs = {}, {}, {}
    for name, what, overrides in OURS:
        t0 = time.perf_counter()
        mppi = MPPI(MPPISettings(**{**settings.__dict__, **overrides}))
        construct[name] = time.perf_counter() - t0
        if name == "ours+barrier":  # as the expert sets them near a flower (barrier weights in full)
            plate = np.array([[0.0, spec.PLATE_HALF_SIZE[1], 0.0], [0.0, 0.0, spec.PLATE_HALF_SIZE[2]]])
            mppi.set_end_effector(spec.arm_forward_kinematics(np.zeros(2)), plate)
            mppi.set_barrier(np.array([-1.0, 0.0, 0.0]), goal + np.array([0.3, 0.0, 0.0]))
        fns[name], differs[name] = (lambda m=mppi: m.command(x, goal)), what
    for name, what, options in THEIRS:
        t0 = time.perf_counter()
        _, fns[name] = _pytorch_planner(settings, x, goal, **options)
        construct[name], differs[name] = time.perf_counter() - t0, what
    times = _time_interleaved(fns, solves, warmup)
    rows = {}
    for name in fns:
        rows[name] = {**_percentiles(times[name]), "differs": differs[name],
                      "construct_s": construct[name]}  # fmt: skip
    # The two models agree: one step from the same states under the same actions.
    rng = np.random.default_rng(0)
    xs = np.tile(x, (64, 1))
    xs[:, 3:6] += rng.normal(scale=0.5, size=(64, 3))
    us = rng.uniform(-1, 1, size=(64, 4))
    plant = QuadModel(settings.timestep)
    ours = np.array([plant.step(a, b) for a, b in zip(xs, us, strict=True)])
    dynamics = torch_problem(settings, goal, torch.float64)[0]
    theirs = dynamics(torch.tensor(xs), torch.tensor(us)).numpy()
    return {
        "rows": rows,
        "pairs": {label: {"numerator": a, "denominator": b,
                          "ratio": rows[a]["median_ms"] / rows[b]["median_ms"]}
                  for label, a, b in PAIRS},
        "model_max_abs_diff": float(np.abs(ours - theirs).max()),
        "cost_check": _cost_check(settings, x, goal),
        "timing": "all rows interleaved in 10 rounds in one process; medians over all solves",
    }  # fmt: skip


def closed_loop(settings: MPPISettings, every: int, mode: str, task: str, seed: int, steps: int):
    """Position RMS error (m) of one run.

    ``mode`` between solves: ``hold`` u*; ``open_loop`` the plan rows u*_i;
    ``feedback`` u*_i + K (x - x_i) (MPPI.feedback_command); ``hold_feedback``
    u* + K (x - x0), the gain about the solve's initial state.
    """
    use_gain = mode in ("feedback", "hold_feedback")
    mppi = MPPI(MPPISettings(**{**settings.__dict__, "feedback": use_gain}))
    plant = QuadModel(settings.timestep)
    rng = np.random.default_rng(seed)
    x = QuadModel.hover_state(GOAL)
    goal = GOAL if task == "hover" else GOAL + np.array([1.0, 0.0, 0.0])
    force = np.zeros(3)
    errors = np.empty(steps)
    for i in range(steps):
        if i % every == 0:
            u = u_star = mppi.command(x[:13], goal)
            x0 = x.copy()
        elif mode == "hold_feedback":
            du = mppi.feedback_gain @ fb.state_error(x, x0)
            u = np.clip(u_star + du, -1.0, 1.0)
        elif mode != "hold":
            u = mppi.feedback_command(x[:13])
        force = 0.9 * force + rng.normal(scale=0.3, size=3)  # ~0.7 N std, ~0.2 s correlation
        x = plant.step(x, u, force)
        errors[i] = np.linalg.norm(x[:3] - goal)
    return float(np.sqrt(np.mean(errors**2)))


def quality(settings: MPPISettings, seeds: int, steps: int) -> list[dict]:
    rows = []
    modes = ("hold", "hold_feedback", "open_loop", "feedback")
    variants = [(1, "hold")] + [(n, m) for n in (2, 3, 5) for m in modes]
    for task in ("hover", "setpoint"):
        for every, mode in variants:
            rms = [closed_loop(settings, every, mode, task, s, steps) for s in range(seeds)]
            rows.append(
                {"task": task, "solve_every": every, "between_solves": mode,
                 "rms_m": float(np.mean(rms)), "rms_std_m": float(np.std(rms))}
            )  # fmt: skip
    return rows


def print_speed(sp: dict, settings: MPPISettings, cpu: int) -> None:
    rows = sp["rows"]
    ref = rows["torch f32"]["median_ms"]
    print(f"Solve time, {settings.num_samples} samples x {settings.horizon} steps, lambda "
          f"{settings.temperature:g}, sigma {tuple(settings.noise_std)}, same model; "
          f"pinned to CPU {cpu}, 1 thread")  # fmt: skip
    header = f"{'planner':<21}{'median ms':>10}{'p90 ms':>9}{'vs torch f32':>13}  differs"
    print(header)
    print("-" * (len(header) + 50))
    for name, r in rows.items():
        print(f"{name:<21}{r['median_ms']:>10.3f}{r['p90_ms']:>9.3f}"
              f"{ref / r['median_ms']:>12.1f}x  {r['differs']}")  # fmt: skip
    for label, p in sp["pairs"].items():
        print(f"speed-up, {label}: {p['numerator']} / {p['denominator']} = {p['ratio']:.1f}x")
    cc = sp["cost_check"]
    print(f"(model max |diff| numba vs torch f64, one step: {sp['model_max_abs_diff']:.1e}; "
          f"sample costs ours vs torch f64 +du -pert on the same samples: max rel diff "
          f"{cc['max_rel_diff']:.1e})")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run (CI smoke test)")
    parser.add_argument("--solves", type=int, default=None, help="timed solves per planner (200)")
    parser.add_argument("--seeds", type=int, default=None, help="closed-loop seeds per variant (8)")
    parser.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: last allowed)")
    parser.add_argument("--json", type=Path, default=_DEFAULT_JSON, help="results file")
    args = parser.parse_args()
    cpu = pin_to_one_cpu(args.cpu)
    solves, warmup, seeds, steps = (30, 5, 2, 150) if args.quick else (200, 20, 8, 250)
    solves = args.solves if args.solves is not None else solves
    seeds = args.seeds if args.seeds is not None else seeds
    settings = MPPISettings()
    t0 = time.perf_counter()
    sp = speed(settings, solves, warmup)
    print_speed(sp, settings, cpu)
    q = quality(settings, seeds, steps)
    print(f"\nClosed loop on the internal model + gusts, {seeds} seeds x {steps} steps")
    print(f"{'task':<10}{'solve every':>12}{'between solves':>16}{'RMS error m':>13}")
    for r in q:
        print(
            f"{r['task']:<10}{r['solve_every']:>12}{r['between_solves']:>16}"
            f"{r['rms_m']:>9.4f} ± {r['rms_std_m']:.4f}"
        )
    result = {
        "settings": {k: v for k, v in settings.__dict__.items() if k != "cost"},
        "cost": settings.cost.__dict__,
        "speed": sp,
        "speed_ratio_vs_pytorch_mppi": sp["pairs"]["default vs default"]["ratio"],
        "speed_ratio_like_for_like": sp["pairs"]["like for like (white noise, f64, equal costs)"][
            "ratio"
        ],
        "closed_loop": q,
        "quick": args.quick,
        "solves_per_planner": solves,
        "closed_loop_seeds": seeds,
        "machine": {
            "cpu": platform.processor() or platform.machine(),
            "python": platform.python_version(),
            "pinned_cpu": cpu,
            "affinity": sorted(os.sched_getaffinity(0)),
            "thread_env": {v: os.environ.get(v) for v in
                           ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                            "NUMBA_NUM_THREADS")},
            "torch": torch.__version__,
            "pytorch_mppi": _version("pytorch_mppi"),
            "torch_threads": torch.get_num_threads(),
            "cpu_count": os.cpu_count(),
            "loadavg_at_end": os.getloadavg(),
        },
        "wall_s": time.perf_counter() - t0,
    }  # fmt: skip
    write_result(args.json, result, seeds={"first": 0, "closed_loop": seeds}, wall_seconds=result["wall_s"])
    print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
