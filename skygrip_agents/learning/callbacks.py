"""Training callbacks: evaluation with shared normalization, best-model statistics, progress,
and a start-spread curriculum (stable-baselines3 classes: the ``train`` extra)."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import yaml
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from skygrip_agents.common.files import write_atomic
from skygrip_env import ConfigError

__all__ = ["SyncNormalizeEval", "SaveNormalizeWithBest", "ProgressCallback", "StartSpreadCurriculum",
           "TorchThreads", "WallClock", "check_curriculum"]

#: A recipe's ``curriculum`` mapping: key -> (default, check, what is allowed).
CURRICULUM_KEYS = {
    "start": (0.2, lambda v: 0.0 <= v <= 1.0, "a number in 0-1"),
    "step": (0.2, lambda v: 0.0 < v <= 1.0, "a number in (0, 1]"),
    "success": (0.8, lambda v: 0.0 <= v <= 1.0, "a number in 0-1"),
    "episodes": (50, lambda v: isinstance(v, int) and v >= 1, "an integer >= 1"),
}


def check_curriculum(value) -> dict | None:
    """The recipe's ``curriculum`` with defaults filled in (None: no curriculum); raises ConfigError.

    ``true`` takes every default; a mapping may set ``start``, ``step``, ``success``, ``episodes``.
    """
    if value is None or value is False:
        return None
    if value is True:
        value = {}
    if not isinstance(value, dict):
        raise ConfigError(f"curriculum={value!r} must be true or a mapping of {sorted(CURRICULUM_KEYS)}")
    unknown = sorted(set(value) - set(CURRICULUM_KEYS))
    if unknown:
        raise ConfigError(f"curriculum: unknown key {unknown[0]!r}; allowed: {sorted(CURRICULUM_KEYS)}")
    out = {}
    for key, (default, ok, allowed) in CURRICULUM_KEYS.items():
        v = value.get(key, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not ok(v):
            raise ConfigError(f"curriculum.{key}={v!r} must be {allowed}")
        out[key] = int(v) if key == "episodes" else float(v)
    return out


class SyncNormalizeEval(EvalCallback):
    """EvalCallback whose eval env shares the training env's observation statistics.

    ``train_env`` and ``eval_env`` are VecNormalize wrappers, or ``train_env`` is None
    (no normalization). ``normalized_eval_env`` is the eval env's VecNormalize when another
    wrapper (a ``VecFrameStack``) is around it (default: ``eval_env`` itself).
    """

    def __init__(self, eval_env, train_env=None, normalized_eval_env=None, **kwargs) -> None:
        super().__init__(eval_env, **kwargs)
        self._normalized_eval_env = eval_env if normalized_eval_env is None else normalized_eval_env
        self._train_env = train_env

    def continue_from(self, evaluations: Path) -> None:
        """Carry on a resumed run's record: its past evaluations and its best mean reward.

        Without this a resumed run's ``evaluations.npz`` would restart empty and its
        first evaluation would replace ``best_model.zip`` whatever its score.
        """
        if not evaluations.is_file():
            return
        past = np.load(evaluations)
        self.evaluations_timesteps = [int(t) for t in past["timesteps"]]
        self.evaluations_results = [list(r) for r in past["results"]]
        self.evaluations_length = [list(n) for n in past["ep_lengths"]]
        if "successes" in past:
            self.evaluations_successes = [list(map(bool, r)) for r in past["successes"]]
        if len(self.evaluations_results):
            self.best_mean_reward = float(max(np.mean(r) for r in self.evaluations_results))

    def _on_step(self) -> bool:
        if self._train_env is not None:
            self._normalized_eval_env.obs_rms = self._train_env.obs_rms
        return super()._on_step()


class TorchThreads(BaseCallback):
    """torch's thread count: ``rollout`` threads while the policy acts (the batched envs' physics
    has the cores then), ``update`` threads while it learns (the envs are idle)."""

    def __init__(self, rollout: int = 1, update: int = 2) -> None:
        super().__init__()
        self.rollout, self.update = int(rollout), int(update)

    def _on_rollout_start(self) -> None:
        import torch

        torch.set_num_threads(self.rollout)

    def _on_rollout_end(self) -> None:
        import torch

        torch.set_num_threads(self.update)

    def _on_step(self) -> bool:
        return True


class WallClock(BaseCallback):
    """Writes ``RUN/walltime.csv``: env steps and wall seconds since ``start`` (a
    ``time.perf_counter()`` reading: train.py's start) every ``every`` calls (evaluations and
    checkpoints fall on these), so learning curves can be drawn against wall time."""

    def __init__(self, path: Path, every: int, start: float) -> None:
        super().__init__()
        self.path, self.every, self.start = Path(path), max(int(every), 1), start
        if not self.path.is_file():
            self.path.write_text("env_steps,wall_seconds\n")

    def _on_step(self) -> bool:
        if self.n_calls % self.every == 0:
            with self.path.open("a") as f:
                f.write(f"{self.num_timesteps},{time.perf_counter() - self.start:.2f}\n")
        return True


class SaveNormalizeWithBest(BaseCallback):
    """On each new best model: save the VecNormalize statistics beside it (same moment), if any."""

    def __init__(self, vec_normalize, path: Path) -> None:
        super().__init__()
        self._vec_normalize = vec_normalize
        self._path = path

    def _on_step(self) -> bool:
        if self._vec_normalize is not None:
            self._vec_normalize.save(str(self._path))
        return True


class ProgressCallback(BaseCallback):
    """A tqdm bar over env steps with the env steps/s (stderr); silent without tqdm."""

    def __init__(self, total: int, description: str) -> None:
        super().__init__()
        self._total, self._description = total, description
        self._bar = None

    def _on_training_start(self) -> None:
        try:
            from tqdm import tqdm  # optional (the eval extra): a bar only where it is installed
        except ImportError:
            return
        self._bar = tqdm(total=self._total, initial=self.model.num_timesteps, desc=self._description,
                         unit="step", unit_scale=True, smoothing=0.05)  # its rate is env steps/s

    def _on_step(self) -> bool:
        if self._bar is not None:
            self._bar.update(self.model.num_timesteps - self._bar.n)
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()


class StartSpreadCurriculum(BaseCallback):
    """Widen the training envs' (the model's vector env's) ``start_spread`` as their episodes succeed.

    The training envs start at ``start``; once ``episodes`` training episodes begun at
    the current spread have ended and at least ``success`` of them succeeded
    (``info["is_success"]`` at their last step, the 5 cm metric), the spread grows by
    ``step`` (up to 1, the task's own start distribution) through
    ``env_method("set_start_spread", s)``; below ``success`` the count starts again.
    Episodes begun before a change are not counted (a vector env resets inside its
    step, before the callback sees it end). The evaluation env is not touched: it
    scores the full task. The spread is logged (``curriculum/start_spread``) and each
    change written to ``path`` (YAML: the current spread and the env step of each
    change), which a resumed run reads back.
    """

    def __init__(self, start: float, step: float, success: float, episodes: int,
                 path: Path | None = None) -> None:
        super().__init__()
        self.spread, self._step, self._success, self._episodes = float(start), step, success, episodes
        self._path = Path(path) if path is not None else None
        self.history: list[dict] = []
        self._outcomes: list[bool] = []
        self._started: list[float] = []
        if self._path is not None and self._path.is_file():  # a resumed run carries on
            saved = yaml.safe_load(self._path.read_text()) or {}
            self.spread = float(saved.get("start_spread", self.spread))
            self.history = list(saved.get("history", []))

    def _on_training_start(self) -> None:
        self.training_env.env_method("set_start_spread", self.spread)
        # Every env resets at learn()'s start, after this: its first episode has this spread.
        self._started = [self.spread] * self.training_env.num_envs
        if not self.history:
            self._record()

    def _on_step(self) -> bool:
        for i, (done, info) in enumerate(zip(self.locals["dones"], self.locals["infos"], strict=True)):
            if not done:
                continue
            if self._started[i] == self.spread:
                self._outcomes.append(bool(info.get("is_success", False)))
            self._started[i] = self.spread  # its next episode (already reset) has this spread
        if len(self._outcomes) >= self._episodes:
            rate = sum(self._outcomes) / len(self._outcomes)
            self.logger.record("curriculum/success_rate", rate)
            if rate >= self._success and self.spread < 1.0:
                self.spread = min(1.0, round(self.spread + self._step, 6))
                self.training_env.env_method("set_start_spread", self.spread)
                self._record(rate)
            self._outcomes = []
        self.logger.record("curriculum/start_spread", self.spread)
        return True

    def _record(self, rate: float | None = None) -> None:
        self.history.append({"timesteps": int(self.num_timesteps), "start_spread": self.spread,
                             **({} if rate is None else {"success_rate": round(rate, 3)})})
        if self._path is not None:
            write_atomic(self._path, yaml.safe_dump({"start_spread": self.spread, "history": self.history}))
