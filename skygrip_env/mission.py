"""SkyGrip-Pollinate-v0: the whole mission, several flowers in a vertical-farm layout.

The one-flower tasks (:mod:`skygrip_env.tasks`) end when one target is held;
here the vehicle takes off from a home pad and pollinates ``num_flowers``
sunflowers in any order. The class docstring is the documentation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium import spaces

from skygrip_env import farm_layout as farm
from skygrip_env import rewards, scene
from skygrip_env.core import SkyGripEnv
from skygrip_env.episode import EpisodeStart, FlowerPose
from skygrip_env.errors import ConfigError, SkyGripError, check_choice, check_int, check_range
from skygrip_env.geometry import pollination_point, yaw_quat
from skygrip_env.observation import MAX_MISSION_FLOWERS, mission_layout, state_bounds

LAYOUTS = ("farm", "random")
MAX_DISTRACTORS = 8
_SLOTS = mission_layout("state")  # the state observation's flower slots
_SLOT_LOW = np.array([-10.0] * 3 + [-1.0] * 3 + [0.0, 0.0], dtype=np.float32)
_SLOT_HIGH = np.array([10.0] * 3 + [1.0] * 3 + [1.0, 1.0], dtype=np.float32)
#: Episode time limit: MISSION_BASE_TIME + time_per_flower * num_flowers seconds.
MISSION_BASE_TIME = 20.0  # s
_NO_SPREAD = ("start_spread applies to the one-flower tasks (SkyGrip-Hover/Approach/Align-v0); "
              "a mission starts on its home pad")
_BENCH_AWAY = np.array([0.0, 0.0, -20.0])  # m, where the benches go for layout="random"


def _action_section() -> str:
    from skygrip_env.tasks import _COMMON_DOC

    start = _COMMON_DOC.index("    ## Action space")
    return "\n" + _COMMON_DOC[start:_COMMON_DOC.index("    ## Observation space")]


class PollinateEnv(SkyGripEnv):
    """SkyGrip-Pollinate-v0: pollinate every sunflower of a vertical farm, touching none.

    ## Description

    ``layout="farm"`` (default): two double-sided tiered benches
    (:mod:`skygrip_env.farm_layout`: 3 m long, tier tops at 0.30 and 0.90 m) with
    aisles between them and along the wall racks; the ``num_flowers`` target
    sunflowers and ``num_distractors`` closed green buds take random slots on the
    benches (28 slots: disc centres 0.79-1.04 m on the lower tier, 1.39-1.64 m on
    the upper one), facing the aisle on their side within +-25 deg. Touching a
    bench is a crash. ``layout="random"``: no benches; free-standing flowers
    anywhere in the room (as in the one-flower tasks, 1.2 m apart, 1 m from the pad).

    A flower is pollinated when the end-effector stays within ``success_threshold``
    (5 cm) of its target (``standoff`` in front of its pollination point) for
    ``hold_time`` (1 s) in a row with no contact; flowers may be done in any order,
    each once. The episode succeeds when all are pollinated.
{action}
    ## Observation space

    ``obs_mode="state"``: ``Box(float32, (96,))``: indices 0-31 as in the
    one-flower tasks, with the *current target* (the nearest flower not yet
    pollinated, from the end-effector; the last one once all are done) in 26-31;
    then 8 slots of 8 values (32-95), one per target flower in a fixed per-episode
    order: target minus end-effector (world, m, +-10), facing normal (+-1), done
    flag (0/1), valid flag (1 for slots ``< num_flowers``; padding slots are all
    zero). State noise applies to indices 0-31 only. ``obs_mode="rgbd"``: as in the
    other tasks (no targets: the flowers must be found). ``obs_mode="goal"`` does
    not apply (one goal per episode) and raises ``ConfigError``.

    ## Rewards

    ``reward_type="dense"``: the one-flower goal terms (``reward_distance``,
    ``reward_precision``, ``reward_fine``, ``reward_approach``) on the current target, plus
    ``reward_progress`` = 2.0 (+ ``approach_reward``) per pollinated flower on every step (the goal reward
    of a perfect hold, so a flower done stays worth as much as holding it, and the
    sooner it is done the more it pays: this is the time term), ``reward_pollination``
    (+5 on the step a flower is pollinated), ``reward_action_rate``, ``reward_tilt``,
    ``reward_clearance``, ``reward_facing``, ``reward_closing``, ``reward_failure`` (-10 on contact,
    crash, leaving the room) and
    ``reward_success`` (once, when the last flower is done: with
    ``terminate_on_success``, 2.0 * (num_flowers + 1) per step left, at least 5;
    else +5). Every goal term is positive, so ending early never pays.
    ``reward_type="sparse"``: ``reward_sparse`` = -(flowers left) / num_flowers.

    ## Starting state

    Hovering 1.0-1.3 m above the home pad at (-2.4, 0) m (+-0.1 m), heading down
    the central aisle (+x, +-0.3 rad), level, arm at q = 0, rotors at hover thrust.

    ## Episode end

    Terminates on ``"flower_contact"``, ``"crash"`` (room, racks or benches),
    ``"out_of_room"``, ``"non_finite"`` and, with ``terminate_on_success``, on
    ``"success"`` when all flowers are done. Truncated by the env itself after
    ``20 + time_per_flower * num_flowers`` seconds (registered without
    ``max_episode_steps``; 100 s for 4 flowers: time to search the farm in rgbd mode).

    ## Info

    Every key of the one-flower tasks (``target_pos``, ``target_normal``,
    ``ee_error``, ``within_tolerance`` and ``hold_time`` refer to the current
    target; ``is_success`` is the whole mission so far), plus ``flower_done``
    (bool per target), ``flowers_done`` (int), ``num_targets`` (int),
    ``flower_targets`` (num_flowers x 3, world, m), ``pollinated_order``
    (target indices in the order they were done), ``mission_time_limit`` (s) and
    ``layout``.

    ## Arguments

    | parameter       | default | allowed            | description |
    |-----------------|---------|--------------------|-------------|
    | layout          | "farm"  | "farm", "random"   | benches and aisles, or free-standing flowers |
    | num_flowers     | 4       | 1-8                | target flowers |
    | num_distractors | 2       | 0-8                | closed buds (obstacles, no targets) |
    | time_per_flower | 20.0    | 5-120 s            | episode time limit = 20 s + this * num_flowers |
    | obs_mode        | "state" | "state", "rgbd"    | observation type ("goal" does not apply) |

    and every argument of the one-flower tasks but ``start_spread`` (their tables; defaults as in
    SkyGrip-Approach-v0: wind 0.5 m/s, gusts 0.25 m/s, ``hold_time`` 1 s). Unknown or
    invalid arguments raise ``skygrip_env.ConfigError`` naming the parameter.

    ## Version history

    * v0: initial release (SkyGrip 0.2).
    """

    __doc__ = __doc__.replace("{action}", _action_section())

    def __init__(self, layout: str = "farm", num_flowers: int = 4, num_distractors: int = 2,
                 time_per_flower: float = 20.0, obs_mode: str = "state", **kwargs: Any) -> None:
        self.layout = check_choice("layout", layout, LAYOUTS)
        targets = check_int("num_flowers", num_flowers, 1, MAX_MISSION_FLOWERS)
        distractors = check_int("num_distractors", num_distractors, 0, MAX_DISTRACTORS)
        self.time_per_flower = float(check_range("time_per_flower", time_per_flower, 5.0, 120.0))
        if obs_mode == "goal":
            raise ConfigError('obs_mode="goal" does not apply to SkyGrip-Pollinate-v0 (one goal per '
                              'episode); use "state" or "rgbd"')
        self._targets_n, self._distractors_n = int(targets), int(distractors)
        super().__init__(obs_mode=obs_mode, num_flowers=1, **kwargs)
        if self.start_spread != 1.0:  # validated by the base class
            raise ConfigError(_NO_SPREAD)
        self.num_flowers = self._targets_n
        self.num_distractors = self._distractors_n
        # Pickle with the mission's own arguments (the base class recorded only its own).
        from gymnasium.utils import EzPickle

        EzPickle.__init__(self, layout=layout, num_flowers=num_flowers, num_distractors=num_distractors,
                          time_per_flower=time_per_flower, obs_mode=obs_mode, **kwargs)
        self._max_steps = int(round((MISSION_BASE_TIME + self.time_per_flower * self.num_flowers)
                                    / self.control_dt))
        benches = range(len(farm.BENCH_CENTERS_Y))
        self._bench_mocap = [self.model.body(f"bench{b}").mocapid[0] for b in benches]
        self._goals = np.zeros((self.num_flowers, 3))
        self._normals = np.zeros((self.num_flowers, 3))
        self._done = np.zeros(self.num_flowers, dtype=bool)
        self._holds = np.zeros(self.num_flowers)
        self._order: list[int] = []
        self._current = 0
        self._just_done = 0

    def set_start_spread(self, start_spread: float) -> None:
        """Not for a mission (it starts on its pad): raises ConfigError."""
        raise ConfigError(_NO_SPREAD)

    # ------------------------------------------------------------------ scene
    def _scene_flowers(self) -> int:
        return self._targets_n + self._distractors_n

    def _scene_options(self, width: int, height: int) -> scene.SceneOptions:
        return scene.SceneOptions(self._scene_flowers(), width, height, benches=True,
                                  buds=self._distractors_n)

    def _build_spaces(self) -> None:
        super()._build_spaces()
        if self.obs_mode == "state":
            low, high = state_bounds("state")
            low = np.concatenate([low, np.tile(_SLOT_LOW, MAX_MISSION_FLOWERS)])
            high = np.concatenate([high, np.tile(_SLOT_HIGH, MAX_MISSION_FLOWERS)])
            self.observation_space = spaces.Box(low, high, dtype=np.float32)

    # ------------------------------------------------------------------ episode
    def _sample_episode(self, rng: np.random.Generator) -> EpisodeStart:
        total = self._scene_flowers()
        sample = self._farm_flowers if self.layout == "farm" else self._random_flowers
        flowers = sample(rng, total)
        for b, mocap in enumerate(self._bench_mocap):
            at = np.array([0.0, farm.BENCH_CENTERS_Y[b], 0.0]) if self.layout == "farm" else _BENCH_AWAY
            self.data.mocap_pos[mocap] = at
        for i, flower in enumerate(flowers[: self.num_flowers]):
            self._normals[i] = flower.normal
            point = pollination_point(flower.disc_center, flower.normal)
            self._goals[i] = point + self.standoff * flower.normal
        self._done[:] = False
        self._holds[:] = 0.0
        self._order = []
        self._just_done = 0
        pad = farm.HOME_PAD
        offset = np.array([*rng.uniform(-0.1, 0.1, 2), rng.uniform(1.0, 1.3)])
        start = np.array([pad[0], pad[1], 0.0]) + offset
        self._current = self._nearest_open(start)
        return EpisodeStart(
            flowers=tuple(flowers),
            target_pos=self._goals[self._current].copy(),
            target_normal=self._normals[self._current].copy(),
            uav_pos=start,
            uav_quat=yaw_quat(float(rng.uniform(-0.3, 0.3))),
            uav_vel=rng.uniform(-0.05, 0.05, 3),
        )

    def _farm_flowers(self, rng: np.random.Generator, count: int) -> list[FlowerPose]:
        all_slots = farm.slots()
        chosen = rng.choice(len(all_slots), size=count, replace=False)
        flowers = []
        for k in chosen:
            slot = all_slots[int(k)]
            yaw = slot.outward_yaw + float(rng.uniform(-farm.HEADING_JITTER, farm.HEADING_JITTER))
            normal = np.array([math.cos(yaw), math.sin(yaw)])
            height = slot.surface + farm.POT_TOP + float(rng.uniform(*farm.STEM_LENGTH_RANGE))
            xy = slot.stem_xy + scene.STEM_TOP_BEHIND_DISC * normal
            flowers.append(FlowerPose(
                disc_center=np.array([xy[0], xy[1], height]), yaw=yaw,
                head_radius=float(rng.uniform(scene.HEAD_RADIUS_MIN, scene.HEAD_RADIUS_MAX)),
                base_z=slot.surface - 2 * scene.PEDESTAL_HALF_SIZE[2]))
        return flowers

    def _random_flowers(self, rng: np.random.Generator, count: int) -> list[FlowerPose]:
        from skygrip_env.tasks import MIN_FLOWER_SPACING, _sample_flower

        pad = farm.HOME_PAD[:2]
        flowers: list[FlowerPose] = []
        for _ in range(count):
            for _ in range(1000):
                pose = _sample_flower(rng, [f.disc_center for f in flowers], MIN_FLOWER_SPACING)
                if np.linalg.norm(pose.disc_center[:2] - pad) >= farm.HOME_CLEARANCE:
                    flowers.append(pose)
                    break
            else:
                raise SkyGripError("could not place the flowers; lower num_flowers + num_distractors")
        return flowers

    def _nearest_open(self, point: np.ndarray) -> int:
        """The target nearest to ``point`` among those not yet done (the last one if all are)."""
        open_ = np.flatnonzero(~self._done)
        if open_.size == 0:
            return self._current
        distances = np.linalg.norm(self._goals[open_] - point, axis=1)
        return int(open_[int(np.argmin(distances))])

    # ------------------------------------------------------------------ step hooks
    def _advance_success(self, info: dict[str, Any], reason: str | None) -> bool:
        ee = info["ee_pos"]
        errors = np.linalg.norm(self._goals - ee, axis=1)
        within = (errors <= self.success_threshold) & ~self._done & (not info["flower_contact"])
        self._holds = np.where(within, self._holds + self.control_dt, 0.0)
        newly = within & (self._holds >= self.hold_time - 1e-9) if reason is None else np.zeros_like(within)
        for i in np.flatnonzero(newly):
            self._order.append(int(i))
        self._done |= newly
        self._just_done = int(newly.sum())
        held = float(self._holds[self._current])
        just_succeeded = bool(self._done.all()) and not self._succeeded and reason is None
        self._succeeded = (self._succeeded or just_succeeded) and reason is None
        # The current target moves on once its flower is done.
        current = self._nearest_open(ee)
        if current != self._current:
            self._current = current
            self._target_pos = self._goals[current].copy()
            self._target_normal = self._normals[current].copy()
            info["target_pos"] = self._target_pos.copy()
            info["target_normal"] = self._target_normal.copy()
            info["ee_error_pollinated"] = info["ee_error"]
            info["ee_error"] = float(np.linalg.norm(ee - self._target_pos))
            info["within_tolerance"] = bool(info["ee_error"] <= self.success_threshold
                                            and not info["flower_contact"])
            held = float(self._holds[current])
        info["hold_time"] = held
        info["is_success"] = info["success_held"] = self._succeeded
        self._mission_info(info)
        return just_succeeded

    def _truncated(self) -> bool:
        return self._steps >= self._max_steps

    def _episode_limit(self) -> int | None:
        return self._max_steps

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = super().reset(seed=seed, options=options)
        self._mission_info(info)  # step() adds them in _advance_success, after the flowers' update
        return obs, info

    def _mission_info(self, info: dict[str, Any]) -> None:
        info["flower_done"] = self._done.copy()
        info["flowers_done"] = int(self._done.sum())
        info["num_targets"] = self.num_flowers
        info["flower_targets"] = self._goals.copy()
        info["pollinated_order"] = list(self._order)
        info["mission_time_limit"] = self._max_steps * self.control_dt
        info["layout"] = self.layout

    def _get_reward(self, info: dict, a: np.ndarray, prev_action: np.ndarray, failed: bool,
                    just_succeeded: bool):
        done = int(self._done.sum())
        if self.reward_type == "sparse":
            terms = {"reward_sparse": -(self.num_flowers - done) / self.num_flowers}
        else:
            # The goal terms on the error this step was flown against (before the target moved on).
            error = np.asarray(info.get("ee_error_pollinated", info["ee_error"]))
            tilt = 1.0 - float(self.data.xmat[self._body_id][8])
            clearance, closing = self._barrier_terms()
            terms = {
                **rewards.goal_terms(error, self.approach_reward),
                "reward_progress": rewards.max_goal_reward(self.approach_reward) * done,
                "reward_pollination": rewards.success_bonus(None) * self._just_done,
                **rewards.other_terms(a, prev_action, tilt, failed, self._success_reward(just_succeeded),
                                      clearance=clearance, facing=self._facing_term(), closing=closing),
            }
        terms = {k: float(v) for k, v in terms.items()}
        return float(sum(terms.values())), terms

    def _success_reward(self, just_succeeded: bool) -> float:
        if not just_succeeded:
            return 0.0
        if not self.terminate_on_success:
            return rewards.success_bonus(None)
        per_step = rewards.max_goal_reward(self.approach_reward) * (self.num_flowers + 1)
        return max(rewards.success_bonus(None), per_step * max(self._max_steps - self._steps, 0))

    # ------------------------------------------------------------------ observation
    def _get_obs(self):
        obs = super()._get_obs()
        if self.obs_mode != "state":
            return obs
        ee = self.data.site_xpos[self._ee_site]
        slots = np.zeros((_SLOTS.max_flowers, _SLOTS.slot_size), dtype=np.float32)
        n = self.num_flowers
        slots[:n, _SLOTS.target_rel] = np.clip(self._goals - ee, -10.0, 10.0)
        slots[:n, _SLOTS.target_normal] = self._normals
        slots[:n, _SLOTS.done] = self._done
        slots[:n, _SLOTS.valid] = 1.0
        return np.concatenate([obs, slots.reshape(-1)])
