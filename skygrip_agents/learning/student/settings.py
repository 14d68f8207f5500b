"""The camera-only student's settings: how a trained student flies, and how one is trained.

:class:`StudentSettings` live in the student's ``policy.pt`` (its ``settings`` record, beside
the network's shape) and change what it does, not its weights; ``scripts/ship_policy.py``
sets ``hold_margin``, ``clearance_reflex`` and ``track_check`` on a shipped copy. A record
without a field (an older file) takes the field's default. :class:`StudentTraining` are
``train_student``'s options (``train.py --algo student``), saved in the run's ``config.yml``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from skygrip_agents.common.settings import Settings, flag, integer, real, reals, setting
from skygrip_agents.common.validation import above
from skygrip_agents.learning.policy_inputs import MAX_HOLD_MARGIN
from skygrip_env import ConfigError

__all__ = ["MAX_CLEARANCE_REFLEX", "TRACK_GAIN", "StudentSettings", "StudentTraining"]

#: The steady gain of the student's world-frame track.
TRACK_GAIN = 0.2
#: m, the largest ``clearance_reflex`` a student may carry.
MAX_CLEARANCE_REFLEX = 0.1


@dataclass(frozen=True)
class StudentSettings(Settings):
    """How a trained student flies (see :class:`~skygrip_agents.learning.student.StudentAgent`)."""

    track_gain: float = setting(TRACK_GAIN, real(above(0.0), 1.0, "> 0 to 1"),
                                "the world-frame track's steady gain per sighting")
    scan: bool = setting(False, flag(), "look around (hover and turn) until the flower is first seen "
                                        "(a track-keeping student)")
    hold_margin: float = setting(0.0, real(0.0, MAX_HOLD_MARGIN), "m, control is fed the target moved this far "
                                                                  "out along its normal")
    clearance_reflex: float = setting(0.0, real(0.0, MAX_CLEARANCE_REFLEX), "m, climb, level, when depth shows "
                                                                            "something this near the plate (0: off)")
    track_check: bool = setting(False, flag(), "brake, level, while depth contradicts the track "
                                               "(a track-keeping student)")

    @classmethod
    def of(cls, record: Mapping[str, Any]) -> StudentSettings:
        """The settings in a ``policy.pt``'s record (other keys ignored; absent ones default)."""
        return cls.from_mapping({k: record[k] for k in cls.field_names() if k in record})


@dataclass(frozen=True)
class StudentTraining(Settings):
    """Options of :func:`~skygrip_agents.learning.student.train_student` (DAgger of the student)."""

    rounds: int = setting(8, integer(1, 10_000), "DAgger rounds")
    episodes_per_round: int = setting(30, integer(1, 100_000), "episodes flown per round")
    beta: float = setting(0.5, real(0.0, 1.0), "the teacher flies round r with probability beta ** r")
    track: bool = setting(True, flag(), "perception also learns whether the flower is in view; the student "
                                        "keeps a world-frame track")
    scan: bool = setting(False, flag(), "look around until the first sighting (needs track)")
    steps_per_round: int = setting(600, integer(1, 10**7), "perception's Adam steps per round")
    batch_size: int = setting(128, integer(1, 10**6), "perception's minibatch, frames")
    control_steps_per_round: int = setting(3000, integer(0, 10**7), "control's Adam steps per round")
    control_batch_size: int = setting(512, integer(1, 10**6), "control's minibatch")
    learning_rate: float = setting(1e-3, real(above(0.0), 1.0, "> 0 to 1"), "Adam's learning rate")
    weight_decay: float = setting(1e-5, real(0.0, 1.0), "Adam's weight decay")
    target_noise: tuple[float, float] = setting((0.005, 0.02), reals([(0.0, 1.0)] * 2),
                                                "std of the noise on control's privileged target (m; normal)")
    near_weight: float = setting(0.0, real(0.0, 1e3), "weight of perception's loss on tanh(target_rel / 0.1 m)")

    def check(self) -> None:
        if self.scan and not self.track:
            raise ConfigError("scan=True needs track=True (the look-around ends at the track's first sighting)")

    def fit_options(self) -> dict[str, Any]:
        """The per-round fitting options (the fields beyond the rounds, the flights and the design)."""
        skip = {"rounds", "episodes_per_round", "beta", "track", "scan"}
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items() if k not in skip}
