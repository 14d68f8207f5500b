"""Training callbacks: evaluation with shared normalization, best-model statistics, progress."""

from __future__ import annotations

from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

__all__ = ["SyncNormalizeEval", "SaveNormalizeWithBest", "ProgressCallback"]


class SyncNormalizeEval(EvalCallback):
    """EvalCallback whose eval env shares the training env's observation statistics.

    ``train_env`` and ``eval_env`` are VecNormalize wrappers, or ``train_env`` is None
    (no normalization).
    """

    def __init__(self, eval_env, train_env=None, **kwargs) -> None:
        super().__init__(eval_env, **kwargs)
        self._normalized_eval_env = eval_env
        self._train_env = train_env

    def continue_from(self, evaluations: Path) -> None:
        """Carry on a resumed run's record: its past evaluations and its best mean reward.

        Without this a resumed run's ``evaluations.npz`` would restart empty and its
        first evaluation would replace ``best_model.zip`` whatever its score.
        """
        import numpy as np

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
            from tqdm import tqdm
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
