"""MPPI for the UAV on its internal model, with optional Feedback-MPPI gains.

The planner samples ``num_samples`` control sequences of ``horizon`` steps
around a warm-started plan, rolls them out on :mod:`skygrip_agents.control.quad_model`, and
returns the cost-weighted average of their first controls (Williams et al.,
"Information-theoretic MPC"). Controls are the env's rates-mode action
``a[0:4]``, so the output can be sent as it is. Its settings and cost weights are
:class:`~skygrip_agents.control.MPPISettings` and :class:`~skygrip_agents.control.MPPICost`.

Typical use at 50 Hz, solving every ``N`` steps::

    mppi = MPPI(MPPISettings(feedback=True))
    u = mppi.command(state, goal_pos, goal_yaw)        # solve
    u = mppi.feedback_command(next_state)               # N - 1 steps between solves

``state`` is (13,) ``[p (m), v (m/s), q wxyz, omega (rad/s, body)]`` in the
world frame (z up); a 14th entry, if given, is the collective thrust (N).
Otherwise the planner keeps its own estimate by running the motor lag on the
controls it returned, assuming each one is applied for one ``timestep``.
"""

from __future__ import annotations

import math

import numpy as np

from skygrip_agents.control import feedback as fb
from skygrip_agents.control import mppi_kernels as kern
from skygrip_agents.control.mppi_settings import MPPISettings
from skygrip_agents.control.quad_model import (
    CONTROL_DIM,
    HOVER_ACTION,
    STATE_DIM,
    lagged_thrust,
    model_params,
)
from skygrip_env import robot_spec as spec

__all__ = ["MPPI", "plate_clearance_along"]


class MPPI:
    """Sampling-based MPC of the UAV through the rates interface.

    Args:
        settings: planner settings; defaults to ``MPPISettings()``.
        wind: wind estimate (3,), m/s, world frame.
        external_force: external force estimate (3,), N, world frame.
    """

    def __init__(
        self,
        settings: MPPISettings | None = None,
        wind: np.ndarray | None = None,
        external_force: np.ndarray | None = None,
    ) -> None:
        self.settings = settings if settings is not None else MPPISettings()
        s = self.settings
        h, n = s.horizon, s.num_samples
        self._params = model_params(s.timestep, wind, external_force)
        self._weights_cost = s.cost.as_array()
        self._sigma = np.asarray(s.noise_std, dtype=float)
        self._low = np.asarray(s.control_low, dtype=float)
        self._high = np.asarray(s.control_high, dtype=float)
        self._hover = np.clip(np.array([HOVER_ACTION, 0.0, 0.0, 0.0]), self._low, self._high)
        # Work buffers, reused by every solve.
        self._noise = np.empty((CONTROL_DIM, n))
        self._controls = np.zeros((h, CONTROL_DIM, n))  # zeros until the first solve
        self._costs = np.empty(n)
        self._sample_weights = np.empty(n)
        self._plan = np.empty((h, CONTROL_DIM))
        self._goal = np.zeros(kern.GOAL_SIZE)
        self._x0 = np.empty(STATE_DIM)
        self._predicted = np.empty((h + 1, STATE_DIM))
        self.reset()
        self.warmup()

    # --- disturbance estimates ---------------------------------------------
    @property
    def wind(self) -> np.ndarray:
        """Wind estimate (3,), m/s, world frame, used by the internal model."""
        return self._params[kern.P_WIND : kern.P_WIND + 3].copy()

    @wind.setter
    def wind(self, value: np.ndarray) -> None:
        self._params[kern.P_WIND : kern.P_WIND + 3] = value

    @property
    def external_force(self) -> np.ndarray:
        """External force estimate (3,), N, world frame, used by the internal model."""
        return self._params[kern.P_FORCE : kern.P_FORCE + 3].copy()

    @external_force.setter
    def external_force(self, value: np.ndarray) -> None:
        self._params[kern.P_FORCE : kern.P_FORCE + 3] = value

    # --- end-effector and clearance barrier ----------------------------------
    def set_end_effector(self, offset: np.ndarray, plate_axes: np.ndarray | None = None) -> None:
        """Where the end-effector is on the vehicle, for the EE barrier.

        ``offset`` (3,), m, body frame: the plate's front-face centre relative to the
        body (the arm's current pose); ``plate_axes`` (2, 3), m, body frame: the face's
        half-extent vectors (None: a point).
        """
        offset = np.asarray(offset, dtype=float)
        axes = np.zeros((2, 3)) if plate_axes is None else np.asarray(plate_axes, dtype=float)
        if offset.shape != (3,) or axes.shape != (2, 3) or not (np.all(np.isfinite(offset))
                                                                 and np.all(np.isfinite(axes))):
            raise ValueError(f"set_end_effector: offset {offset!r} must be 3 and plate_axes (2, 3) "
                             "finite numbers")
        self._goal[kern.G_EE:kern.G_EE + 3] = offset
        self._goal[kern.G_PLATE_Y:kern.G_PLATE_Y + 3] = axes[0]
        self._goal[kern.G_PLATE_Z:kern.G_PLATE_Z + 3] = axes[1]

    def set_barrier(self, normal: np.ndarray, point: np.ndarray, scale: float = 1.0) -> None:
        """Keep the end-effector and the body clear of the plane through ``point`` (m, world)
        facing ``normal`` (world); the weights and margins are ``settings.cost``'s, times
        ``scale`` (>= 0) for the weights; the yaw and position weights gain ``scale *
        cost.barrier_yaw`` and ``scale * cost.barrier_position``."""
        if not scale >= 0.0 or not math.isfinite(scale):
            raise ValueError(f"set_barrier: scale={scale!r} must be a finite number >= 0")
        self._goal[kern.G_BARRIER_SCALE] = scale
        cost = self.settings.cost
        self._weights_cost[kern.W_YAW] = cost.yaw + scale * cost.barrier_yaw
        self._weights_cost[kern.W_POS] = cost.position + scale * cost.barrier_position
        normal = np.asarray(normal, dtype=float)
        norm = float(np.linalg.norm(normal))
        if not norm > 1e-9 or not np.all(np.isfinite(normal)) or not np.all(np.isfinite(point)):
            raise ValueError(f"set_barrier: normal={normal!r} must be a finite non-zero vector and "
                             f"point={point!r} finite")
        normal = normal / norm
        self._goal[kern.G_NORMAL:kern.G_NORMAL + 3] = normal
        self._goal[kern.G_PLANE] = float(normal @ np.asarray(point, dtype=float))

    def plan_clearance(self, normal: np.ndarray, point: np.ndarray, ahead: float = math.inf) -> float:
        """Least distance (m) of the end-effector plate's nearest corner in front of the plane
        through ``point`` facing ``normal`` (world), along the last solve's plan as the model
        predicts it (:func:`plate_clearance_along`), from the state it solved from to ``ahead``
        seconds on (at most the horizon).

        The plate is where :meth:`set_end_effector` last put it; ``inf`` before the first
        solve. The barriers need not be on: this is what the plan expects, with or without them.
        """
        if self._plan_index < 0:
            return math.inf
        if not ahead >= 0.0:
            raise ValueError(f"plan_clearance: ahead={ahead!r} must be >= 0 s")
        rows = None if ahead == math.inf else 1 + int(round(ahead / self.settings.timestep))
        g = self._goal
        axes = (g[kern.G_PLATE_Y:kern.G_PLATE_Y + 3], g[kern.G_PLATE_Z:kern.G_PLATE_Z + 3])
        return plate_clearance_along(self._predicted, normal, point, g[kern.G_EE:kern.G_EE + 3], axes, rows)

    def clear_barrier(self) -> None:
        """No plane to keep clear of (the barrier terms are zero, the yaw and position weights their own)."""
        self._goal[kern.G_NORMAL:kern.G_PLANE + 1] = 0.0
        self._weights_cost[kern.W_YAW] = self.settings.cost.yaw
        self._weights_cost[kern.W_POS] = self.settings.cost.position

    # --- state ----------------------------------------------------------------
    @property
    def plan(self) -> np.ndarray:
        """Current plan (horizon, 4), action units; row 0 was the last solve's output.

        Assigning a (horizon, 4) array warm-starts the next :meth:`command` from it,
        clipped to the control limits and taken as it is (no rows are dropped as
        applied); :meth:`feedback_command` then needs a solve first.
        """
        return self._nominal.copy()

    @plan.setter
    def plan(self, value: np.ndarray) -> None:
        value = np.asarray(value, dtype=float)
        if value.shape != self._nominal.shape or not np.all(np.isfinite(value)):
            raise ValueError(f"plan has shape {value.shape}; expected finite values of shape "
                             f"{self._nominal.shape} (horizon, 4)")
        self._nominal[:] = np.clip(value, self._low, self._high)
        self._plan_index = -1
        self._gain = None

    @property
    def feedback_gain(self) -> np.ndarray | None:
        """K = du*/dx0 (4, 13) of the last solve on the error state of
        :mod:`skygrip_agents.control.feedback`, or None when ``settings.feedback`` is off."""
        return None if self._gain is None else self._gain.copy()

    @property
    def sample_costs(self) -> np.ndarray:
        """Rollout costs S_k (num_samples,) of the last solve."""
        return self._costs.copy()

    @property
    def sample_weights(self) -> np.ndarray:
        """Softmax weights (num_samples,) of the last solve."""
        return self._sample_weights.copy()

    @property
    def sampled_controls(self) -> np.ndarray:
        """Clipped sampled controls (horizon, 4, num_samples) of the last solve; sample 0 is the plan."""
        return self._controls.copy()

    def reset(self, seed: int | None = None) -> None:
        """Forget the plan, the thrust estimate, the gain and the barrier; reseed if ``seed`` is given."""
        self._rng = np.random.default_rng(self.settings.seed if seed is None else seed)
        self._nominal = np.tile(self._hover, (self.settings.horizon, 1))
        self._u_prev = self._hover.copy()
        self._thrust = spec.HOVER_THRUST
        self._fresh = True
        self._plan_index = -1  # plan row applied at the last call, -1 = no plan yet
        self._gain = None
        self.clear_barrier()

    def warmup(self) -> None:
        """Compile (or load from numba's cache) every kernel on a tiny problem."""
        h, n = 2, 4
        x0 = np.zeros(STATE_DIM)
        x0[6] = 1.0
        controls = np.zeros((h, CONTROL_DIM, n))
        kern.mppi_iteration(
            x0, np.zeros((h, CONTROL_DIM)), np.zeros(CONTROL_DIM), self._sigma, 0.5, self._low,
            self._high, np.uint64(1), 1.0, self._params, self._goal, self._weights_cost,
            np.empty((CONTROL_DIM, n)), controls, np.empty(n),
            np.empty(n), np.empty((h, CONTROL_DIM)),
        )  # fmt: skip
        kern.rollout_gradients(
            x0, controls, np.arange(2), self._params, self._goal, self._weights_cost,
            np.empty((2, STATE_DIM)),
        )  # fmt: skip
        kern.simulate(x0, np.zeros((h, CONTROL_DIM)), self._params, np.empty((h + 1, STATE_DIM)))

    # --- control --------------------------------------------------------------
    def command(
        self,
        state: np.ndarray,
        goal_pos: np.ndarray,
        goal_yaw: float = 0.0,
        goal_vel: np.ndarray | None = None,
    ) -> np.ndarray:
        """Solve from ``state`` toward the goal pose; return the action a[0:4] (4,).

        Args:
            state: (13,) or (14,) model state, see the module docstring.
            goal_pos: desired position (3,), m, world.
            goal_yaw: desired heading (rad, about world z).
            goal_vel: desired velocity (3,), m/s, world; default 0.
        """
        s = self.settings
        x0 = self._begin_step(state)
        shift = self._plan_index + 1
        if shift > 0:  # warm start: drop the rows already applied, repeat the last
            shift = min(shift, s.horizon)
            self._nominal[:-shift] = self._nominal[shift:]
            self._nominal[-shift:] = self._nominal[-shift - 1 if shift < s.horizon else -1]
        goal = self._goal
        goal[0:3] = goal_pos
        goal[3:6] = 0.0 if goal_vel is None else goal_vel
        goal[6], goal[7] = np.cos(goal_yaw), np.sin(goal_yaw)
        key = np.uint64(self._rng.integers(0, 1 << 63))
        kern.mppi_iteration(
            x0, self._nominal, self._u_prev, self._sigma, s.noise_correlation, self._low,
            self._high, key, s.temperature, self._params, goal, self._weights_cost,
            self._noise, self._controls, self._costs, self._sample_weights,
            self._plan,
        )  # fmt: skip
        self._nominal, self._plan = self._plan, self._nominal
        self._plan_index = 0
        if s.feedback:
            self._gain = self._compute_gain(x0)
        kern.simulate(x0, self._nominal, self._params, self._predicted)  # feedback_command, plan_clearance
        u = self._nominal[0].copy()
        self._u_prev = u
        return u

    def feedback_command(self, state: np.ndarray) -> np.ndarray:
        """Action (4,) for the next step of the last plan, without solving.

        Returns ``clip(u*_i + K (x - x_i))``: ``u*_i`` is the plan row for this
        step, ``x_i`` the model's predicted state there and ``K`` the last
        solve's gain (no correction when ``settings.feedback`` is off). On the
        solve step itself (i = 0) this is ``u* + K (x - x0)``.
        """
        if self._plan_index < 0:
            raise RuntimeError("feedback_command() needs a plan: call command() first")
        x = self._begin_step(state)
        i = min(self._plan_index + 1, self.settings.horizon - 1)
        self._plan_index = i
        u = self._nominal[i].copy()
        if self._gain is not None:
            u += self._gain @ fb.state_error(x, self._predicted[i])
        u = np.clip(u, self._low, self._high)
        self._u_prev = u
        return u

    def applied(self, u: np.ndarray) -> None:
        """The action a[0:4] the vehicle actually got after the last call, if not this planner's
        (another policy flew the step): the thrust estimate and the Delta-u cost follow it."""
        u = np.asarray(u, dtype=float)
        if u.shape != (CONTROL_DIM,) or not np.all(np.isfinite(u)):
            raise ValueError(f"applied: u={u!r} must be {CONTROL_DIM} finite numbers")
        self._u_prev = np.clip(u, self._low, self._high)

    def _begin_step(self, state: np.ndarray) -> np.ndarray:
        """Model state x0 (14,) for this call; advances the thrust estimate."""
        state = np.asarray(state, dtype=float)
        if state.shape not in ((13,), (14,)):
            raise ValueError(f"state has shape {state.shape}; expected (13,) or (14,)")
        if not self._fresh:
            self._thrust = lagged_thrust(self._thrust, self._u_prev[0], self._params[kern.P_THRUST_ALPHA])
        self._fresh = False
        x0 = self._x0
        x0[:13] = state[:13]
        x0[6:10] /= np.linalg.norm(x0[6:10])
        if state.shape[0] == 14:
            self._thrust = state[13]
        x0[13] = self._thrust
        return x0.copy()

    def _compute_gain(self, x0: np.ndarray) -> np.ndarray:
        s = self.settings
        weights = self._sample_weights
        idx = fb.select_samples(weights, s.feedback_weight_fraction, s.feedback_max_samples)
        grads = np.empty((idx.shape[0], STATE_DIM))
        kern.rollout_gradients(x0, self._controls, idx, self._params, self._goal, self._weights_cost, grads)
        first = self._controls[0][:, idx].T
        return fb.gain(
            weights[idx], first, self._nominal[0], fb.to_error_gradients(grads, x0[6:10]),
            s.temperature,
        )  # fmt: skip


def plate_clearance_along(traj: np.ndarray, normal: np.ndarray, point: np.ndarray, ee_offset: np.ndarray,
                          plate_axes, rows: int | None = None) -> float:
    """Least distance (m) in front of the plane through ``point`` facing ``normal`` (world) of
    the nearest corner of a plate at ``ee_offset`` (m, body frame) with half-side vectors
    ``plate_axes`` (two, body frame), over the first ``rows`` (default all) rows of ``traj``
    (T, >= 10) of model states ``[p, v, q wxyz, ...]``: ``n . (p + R r) - |n . R a_y| - |n . R a_z|``,
    as the planner's EE barrier measures it. Negative: the corner is behind the plane."""
    traj = np.ascontiguousarray(traj, dtype=float)
    n = np.asarray(normal, dtype=float)
    n = n / max(float(np.linalg.norm(n)), 1e-12)
    a_y, a_z = (np.asarray(a, dtype=float) for a in plate_axes)
    return float(kern.plate_clearance_min(traj, traj.shape[0] if rows is None else int(rows), n,
                                          float(n @ np.asarray(point, dtype=float)),
                                          np.asarray(ee_offset, dtype=float), a_y, a_z))
