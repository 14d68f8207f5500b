"""Command-delay estimation and prediction: flying well when the commands arrive late.

A transport delay between the agent and the vehicle (``action_latency``) makes a
planner act on a state that is already gone: MPPI's plan starts from the
measured state, but its first command lands ``d`` steps later. The expert is not
told the delay; it estimates it:

* each step, replay the last step of the internal model
  (:class:`~skygrip_agents.control.quad_model.QuadModel`) from the previous state under
  the command sent ``k`` steps before it, for every candidate ``k``, and compare
  the predicted body rates with the measured ones (rates answer a command within
  a step, so they show the delay clearly); the squared misses are averaged with
  exponential forgetting, and the best ``k`` minus the model's own lag
  (:data:`MODEL_LAG_STEPS`) is the delay estimate, in agent steps;
* :meth:`CommandDelay.predict` rolls the model forward over the commands still in
  flight, so the planner starts from where the vehicle will be when its command lands
  (a Smith predictor).

On development seeds with ``action_latency`` 0, 20, 40, 60 and 80 ms the best
candidate was 1, 2, 3, 4 and 5 steps (Align, 3 episodes each): the internal model
answers a rate command one step sooner than the env's motors and rate loop do.
That step is the calibration :data:`MODEL_LAG_STEPS`: without latency the estimate
is 0 and nothing changes.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from skygrip_agents.control.quad_model import QuadModel
from skygrip_env import check_int, check_range

__all__ = ["MODEL_LAG_STEPS", "CommandDelay"]

#: Steps by which the env's rate response trails the internal model's at zero latency.
MODEL_LAG_STEPS = 1
_RATES = slice(10, 13)


class CommandDelay:
    """Delay estimate (agent steps) from the body-rate response, and the state the commands land on.

    Args:
        control_dt: agent period, s.
        max_delay: the largest delay considered, steps (0 turns estimation off).
        forgetting: per-step factor of the exponentially weighted misses, (0, 1).
        min_samples: steps of evidence before the estimate may leave 0.
        margin: another delay must lower the weighted miss of the current estimate by this
            fraction to be taken ...
        confirm: ... for this many steps in a row.
    """

    def __init__(self, control_dt: float, max_delay: int = 6, forgetting: float = 0.98,
                 min_samples: int = 3, margin: float = 0.2, confirm: int = 5) -> None:
        self.control_dt = float(control_dt)
        self.max_delay = check_int("max_delay", max_delay, 0, 20)
        self.forgetting = check_range("forgetting", forgetting, 0.5, 0.9999)
        self.min_samples = check_int("min_samples", min_samples, 1, 100000)
        self.margin = check_range("margin", margin, 0.0, 0.9)
        self.confirm = check_int("confirm", confirm, 1, 1000)
        self._model = QuadModel(self.control_dt)
        self.reset()

    def reset(self) -> None:
        candidates = self.max_delay + MODEL_LAG_STEPS + 1
        self._sent: deque[np.ndarray] = deque(maxlen=candidates + 1)
        self._misses = np.zeros(candidates)
        self._samples = 0
        self._last_x: np.ndarray | None = None
        self._challenger: int | None = None  # the candidate that leads the current estimate
        self._wins = 0  # steps in a row it has led by the margin
        self.delay = 0

    def update(self, x: np.ndarray, thrust: float, force: np.ndarray) -> int:
        """Take in the measured state ``x`` (13,); returns the delay estimate (steps).

        ``thrust`` (N) and ``force`` (N, world) are the collective-thrust and
        disturbance estimates of the last step.
        """
        if self.max_delay == 0:
            return 0
        if self._last_x is not None and len(self._sent) == self._sent.maxlen:
            start = np.append(self._last_x, thrust)
            history = list(self._sent)  # oldest first; history[-1] was sent from _last_x
            misses = np.empty_like(self._misses)
            for k in range(len(misses)):
                predicted = self._model.step(start, history[-1 - k], force)
                misses[k] = float(np.sum((predicted[_RATES] - x[_RATES]) ** 2))
            self._misses = self.forgetting * self._misses + misses
            self._samples += 1
            if self._samples >= self.min_samples:
                self.delay = self._choose()
        self._last_x = np.asarray(x, dtype=float).copy()
        return self.delay

    def _choose(self) -> int:
        best = int(np.argmin(self._misses))
        base = MODEL_LAG_STEPS
        # Change the estimate (at first: leave the no-delay assumption) only on clear evidence:
        # in quiet flight every candidate explains the rates about as well, and a bare argmin
        # would flicker between them.
        current = base + self.delay
        if best == current or self._misses[best] > (1.0 - self.margin) * self._misses[current]:
            self._challenger, self._wins = None, 0
            return self.delay
        # ... and only once the same candidate has kept that lead for `confirm` steps in a row
        # (one unexplained jolt of the body rates, e.g. the arm's reaction, is not evidence).
        self._wins = self._wins + 1 if best == self._challenger else 1
        self._challenger = best
        return max(0, best - base) if self._wins >= self.confirm else self.delay

    def record(self, u: np.ndarray) -> None:
        """The command (4,) sent this step."""
        self._sent.append(np.asarray(u, dtype=float).copy())

    def replace_last(self, u: np.ndarray) -> None:
        """The command actually sent this step, if it was not the one recorded (DAgger)."""
        if self._sent:
            self._sent[-1] = np.asarray(u, dtype=float).copy()

    def in_flight(self, delay: int | None = None) -> list[np.ndarray]:
        """The commands sent but not yet acting (oldest first), by the estimate (or with ``delay``
        steps of delay)."""
        delay = self.delay if delay is None else int(delay)
        if delay <= 0:
            return []
        return list(self._sent)[-delay:]

    def applied(self) -> np.ndarray | None:
        """The command acting during the step just begun (sent ``delay`` steps ago), if known."""
        if not self._sent:
            return None
        index = -1 - self.delay
        return self._sent[index] if len(self._sent) >= -index else None

    def predict(self, x: np.ndarray, thrust: float, force: np.ndarray, delay: int | None = None) -> np.ndarray:
        """Where the vehicle will be when this step's command lands: ``x`` (13,) rolled forward over
        the commands in flight, with the disturbance ``force`` (N). Without a delay estimate that is
        ``x`` itself; with one, a model state (14,) whose last entry is the collective thrust
        (N) the motors will have reached. ``delay`` (steps) replaces the estimate (a shield's
        worst case)."""
        pending = self.in_flight(delay)
        if not pending:
            return x
        state = np.append(np.asarray(x, dtype=float), thrust)
        for u in pending:
            state = self._model.step(state, u, force)
        q = state[6:10]
        state[6:10] = q / max(float(np.linalg.norm(q)), 1e-12)
        return state

