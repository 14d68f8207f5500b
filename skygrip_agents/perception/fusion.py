"""Fusion over time: several flower tracks, each a small Kalman filter on a static point.

Each track estimates one flower's pollination point ``x`` (world, m) with
covariance ``P``. Between frames ``P += q * dt`` (``process_noise``: the target is
static, but the UAV pose it was seen from drifts). A measurement ``z`` (a
:class:`~skygrip_agents.perception.localization.FlowerObservation`) has isotropic noise

    sigma = (noise_floor + noise_range_coeff * range^2) / sqrt(confidence)

(depth noise grows with range^2, pixel quantisation with range). Per frame,
each observation goes to the nearest track within ``association_distance``
(each track takes at most one observation); the update is applied only if the
innovation ``nu = z - x`` passes the Mahalanobis test
``nu^T (P + R)^-1 nu <= gate_chi2``; otherwise it is rejected as an outlier.
After ``max_rejections`` rejections in a row a track is re-initialised from the
newest observation (its first sighting was the outlier). Observations far from
every track start a new one.

Confidence of a track, in [0, 1]: ``(1 - exp(-hits / hits_scale))`` x
``exp(-time_since_seen / recency_time)`` x ``1 / (1 + sigma_pos / sigma_ref)``
with ``sigma_pos = sqrt(trace(P) / 3)``. The facing normal is the weighted mean of
the observed unit normals, renormalised (a mean direction on the sphere).
Times are the caller's clock, s.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from skygrip_agents.common.settings import Settings, choice, flag, integer, real, setting
from skygrip_agents.perception.localization import FlowerObservation
from skygrip_env import ConfigError

SELECTIONS = ("confidence", "nearest")


@dataclasses.dataclass(frozen=True)
class TrackerSettings(Settings):
    """Settings of :class:`TargetTracker` (lengths m, times s); the confidence terms
    ``hits_scale``, ``recency_time`` and ``sigma_ref`` are those of the module docstring."""

    noise_floor: float = setting(0.004, real(1e-5, 1.0), "m, measurement std a in a + b range^2")
    noise_range_coeff: float = setting(0.004, real(0.0, 1.0), "1/m, measurement std b in a + b range^2")
    process_noise: float = setting(1e-5, real(0.0, 1.0), "m^2/s, covariance growth")
    association_distance: float = setting(0.3, real(1e-3, 10.0), "m, largest observation-track distance")
    gate_chi2: float = setting(16.3, real(0.1, 1e6), "Mahalanobis gate on the innovation (3 dof; 16.3 = 99.9%)")
    max_rejections: int = setting(5, integer(1, 10**6), "consecutive rejections that re-initialise a track")
    min_hits: int = setting(2, integer(1, 10**6), "hits before a track can be selected")
    tentative_max_age: float = setting(0.5, real(0.0, 1e6), "s, a track short of min_hits is dropped after this")
    max_age: float = setting(30.0, real(0.0, math.inf), "s, a track unseen this long is dropped (inf: kept)")
    merge_distance: float = setting(0.08, real(0.0, 10.0), "m, tracks closer than this merge")
    hits_scale: float = setting(3.0, real(1e-3, 1e6), "confidence: hits scale")
    recency_time: float = setting(2.0, real(1e-3, 1e6), "s, confidence: recency time")
    sigma_ref: float = setting(0.02, real(1e-5, 10.0), "m, confidence: reference std")
    use_horizontal_normal: bool = setting(True, flag(), "fuse the horizontal-projected normals (flowers face "
                                                        "horizontally)")
    selection: str = setting("confidence", choice(SELECTIONS), "'confidence' (most confident track) or "
                                                               "'nearest' (to a reference point)")


@dataclasses.dataclass(frozen=True)
class TrackedFlower:
    """A snapshot of one track (world frame, m, s).

    Attributes:
        track_id: stable id of the track (unique within a tracker until ``reset``).
        position: estimated pollination point, m.
        covariance: (3, 3) covariance of ``position``, m^2.
        normal: estimated facing normal, unit.
        disc_radius: estimated seed-disc radius, m.
        confidence: in [0, 1], see :mod:`skygrip_agents.perception.fusion`.
        hits: observations fused.
        last_seen: time of the last fused observation, s.
        time_since_seen: tracker time minus ``last_seen``, s.
    """

    track_id: int
    position: np.ndarray
    covariance: np.ndarray
    normal: np.ndarray
    disc_radius: float
    confidence: float
    hits: int
    last_seen: float
    time_since_seen: float


class _Track:
    """Mutable state of one track."""

    def __init__(self, track_id: int, obs: FlowerObservation, r: float, normal: np.ndarray, t: float):
        self.track_id = track_id
        self.start(obs, r, normal, t)

    def start(self, obs: FlowerObservation, r: float, normal: np.ndarray, t: float) -> None:
        self.x = np.array(obs.position, dtype=float)
        self.P = np.eye(3) * r
        self.normal_sum = normal / r
        self.radius_sum, self.weight_sum = obs.disc_radius / r, 1.0 / r
        self.hits, self.rejections = 1, 0
        self.last_seen = self.last_time = self.created = t

    def predict(self, t: float, q: float) -> None:
        self.P += np.eye(3) * (q * max(t - self.last_time, 0.0))
        self.last_time = t

    def update(self, obs: FlowerObservation, r: float, normal: np.ndarray, t: float) -> None:
        gain = self.P @ np.linalg.inv(self.P + np.eye(3) * r)
        self.x = self.x + gain @ (obs.position - self.x)
        self.P = (np.eye(3) - gain) @ self.P
        self.P = 0.5 * (self.P + self.P.T)
        self.normal_sum = self.normal_sum + normal / r
        self.radius_sum += obs.disc_radius / r
        self.weight_sum += 1.0 / r
        self.hits += 1
        self.rejections = 0
        self.last_seen = t

    def mahalanobis2(self, obs: FlowerObservation, r: float) -> float:
        nu = obs.position - self.x
        return float(nu @ np.linalg.solve(self.P + np.eye(3) * r, nu))


class TargetTracker:
    """Tracks several flowers at once from per-frame observations (see the module docstring)."""

    def __init__(self, settings: TrackerSettings | None = None, **overrides) -> None:
        base = settings or TrackerSettings()
        self.settings = dataclasses.replace(base, **overrides) if overrides else base
        self.reset()

    def reset(self) -> None:
        """Forget every track; the clock restarts at the next update."""
        self._tracks: list[_Track] = []
        self._next_id = 0
        self.time: float | None = None
        self.rejected = 0  #: observations rejected by the gate since the last reset

    # ------------------------------------------------------------------ update
    def update(self, observations: Sequence[FlowerObservation], t: float) -> list[TrackedFlower]:
        """Fuse one frame's ``observations`` taken at time ``t`` (s); returns the tracks."""
        s = self.settings
        t = float(t)
        self.time = t if self.time is None else max(self.time, t)
        for track in self._tracks:
            track.predict(t, s.process_noise)
        free = set(range(len(self._tracks)))
        # Nearest pairs first, each track takes at most one observation per frame.
        pairs = sorted(
            ((np.linalg.norm(o.position - tr.x), i, j) for i, o in enumerate(observations)
             for j, tr in enumerate(self._tracks)), key=lambda p: p[0])
        assigned: dict[int, int] = {}
        for dist, i, j in pairs:
            if dist > s.association_distance:
                break
            if i in assigned or j not in free:
                continue
            assigned[i] = j
            free.discard(j)
        near = {i for dist, i, _ in pairs if dist <= s.association_distance}
        for i, obs in enumerate(observations):
            r, normal = self._noise(obs), self._normal(obs)
            if i in assigned:
                track = self._tracks[assigned[i]]
                if track.mahalanobis2(obs, r) <= s.gate_chi2:
                    track.update(obs, r, normal, t)
                else:
                    self.rejected += 1
                    track.rejections += 1
                    if track.rejections >= s.max_rejections:
                        track.start(obs, r, normal, t)
            elif i not in near:
                self._tracks.append(_Track(self._next_id, obs, r, normal, t))
                self._next_id += 1
        self._merge()
        self._prune()
        return self.tracks

    def _noise(self, obs: FlowerObservation) -> float:
        s = self.settings
        sigma = s.noise_floor + s.noise_range_coeff * obs.range ** 2
        return sigma * sigma / max(obs.confidence, 0.05)

    def _normal(self, obs: FlowerObservation) -> np.ndarray:
        return np.asarray(obs.normal_horizontal if self.settings.use_horizontal_normal else obs.normal, float)

    def _merge(self) -> None:
        s = self.settings
        tracks = sorted(self._tracks, key=lambda tr: -tr.hits)
        kept: list[_Track] = []
        for tr in tracks:
            host = next((k for k in kept if np.linalg.norm(k.x - tr.x) < s.merge_distance), None)
            if host is None:
                kept.append(tr)
                continue
            # Information-form fusion of two estimates of one point.
            info_a, info_b = np.linalg.inv(host.P), np.linalg.inv(tr.P)
            host.P = np.linalg.inv(info_a + info_b)
            host.x = host.P @ (info_a @ host.x + info_b @ tr.x)
            host.normal_sum = host.normal_sum + tr.normal_sum
            host.radius_sum += tr.radius_sum
            host.weight_sum += tr.weight_sum
            host.hits += tr.hits
            host.last_seen = max(host.last_seen, tr.last_seen)
        self._tracks = sorted(kept, key=lambda tr: tr.track_id)

    def _prune(self) -> None:
        s, now = self.settings, self.time
        self._tracks = [
            tr for tr in self._tracks
            if now - tr.last_seen <= s.max_age
            and (tr.hits >= s.min_hits or now - tr.created <= s.tentative_max_age)
        ]

    # ------------------------------------------------------------------ queries
    @property
    def tracks(self) -> list[TrackedFlower]:
        """Snapshots of every live track, by id."""
        return [self._snapshot(tr) for tr in self._tracks]

    def get(self, track_id: int) -> TrackedFlower | None:
        """The track with ``track_id``, or None once it has been dropped."""
        return next((self._snapshot(tr) for tr in self._tracks if tr.track_id == track_id), None)

    def best(self, reference: np.ndarray | None = None) -> TrackedFlower | None:
        """The confirmed track to fly to, or None.

        ``selection="confidence"``: the most confident (ties: nearest to
        ``reference`` if given); ``"nearest"``: the nearest to ``reference``
        (world, m; required).
        """
        candidates = [self._snapshot(tr) for tr in self._tracks if tr.hits >= self.settings.min_hits]
        if not candidates:
            return None
        if self.settings.selection == "nearest":
            if reference is None:
                raise ConfigError("selection='nearest' needs a reference point; pass best(reference=xyz)")
            return min(candidates, key=lambda c: float(np.linalg.norm(c.position - reference)))
        ref = np.zeros(3) if reference is None else np.asarray(reference, float)
        return max(candidates, key=lambda c: (c.confidence, -float(np.linalg.norm(c.position - ref))))

    def time_since_seen(self, track_id: int | None = None) -> float:
        """Seconds since the track (default: :meth:`best`) was last seen; inf if there is none."""
        track = self.best() if track_id is None else self.get(track_id)
        return math.inf if track is None else track.time_since_seen

    def _snapshot(self, tr: _Track) -> TrackedFlower:
        s = self.settings
        age = max(self.time - tr.last_seen, 0.0)
        sigma = math.sqrt(max(np.trace(tr.P), 0.0) / 3.0)
        confidence = ((1.0 - math.exp(-tr.hits / s.hits_scale)) * math.exp(-age / s.recency_time)
                      / (1.0 + sigma / s.sigma_ref))
        norm = np.linalg.norm(tr.normal_sum)
        normal = tr.normal_sum / norm if norm > 1e-12 else np.array([1.0, 0.0, 0.0])
        return TrackedFlower(
            track_id=tr.track_id, position=tr.x.copy(), covariance=tr.P.copy(), normal=normal,
            disc_radius=tr.radius_sum / tr.weight_sum, confidence=float(confidence), hits=tr.hits,
            last_seen=tr.last_seen, time_since_seen=age)
