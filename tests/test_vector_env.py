"""SkyGripVectorEnv plays exactly the single envs' episodes.

For every id x action mode x obs mode, 4 batched envs reset with seeds s..s+3 and 4 single
envs (``gym.make``, stepped by Gymnasium's ``SyncVectorEnv``) reset with the same seeds get
the same actions for 2,000 steps (fewer in the suite's budget: :func:`steps_for`);
observations, rewards, terminations, truncations and every info value must be equal bit
for bit. The actions cycle, per env and episode, through
drivers that make every outcome happen: the expert (rates mode) or a proportional
end-effector controller (velocity mode) that hold and succeed, the same aimed 15 cm
behind the flower's face (pushing: flower contacts), uniform random actions and a
full-thrust climb (crashes), and a level hover that flies on to the short time limit
(truncations). Walls and ceiling are solid, so the vehicle leaves the room or makes
the physics diverge only when placed there: a schedule does it in both envs alike
(outside the room, with a diverging velocity, falling onto the floor and in front of a
flower moving into it).
Each termination reason must appear.
"""

from __future__ import annotations

import os

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import skygrip_env
from skygrip_agents import make_agent
from skygrip_agents.expert import Target
from skygrip_env import ACTION_MODES, ENV_IDS, SkyGripVectorEnv, robot_spec, supported_obs_modes
from skygrip_env.errors import ConfigError

N, STEPS, SEED = 4, 2000, 100_000
#: The suite's budget: 2,000 steps in the default action mode (rates) with state and goal
#: observations, 600 in the other modes and 250 with obs_mode="rgbd" (every env renders its
#: camera every step: 4.6 ms per env step here; the batched env runs the rgbd step after the
#: physics with the single env's own code). SKYGRIP_LONG_TESTS=1 runs every case for 2,000.
LONG = os.environ.get("SKYGRIP_LONG_TESTS") == "1"


def steps_for(env_id: str, action_mode: str, obs_mode: str) -> int:
    if LONG or (action_mode == "rates" and obs_mode != "rgbd"):
        return STEPS
    if obs_mode == "rgbd":  # the mission renders its wider farm: 5x the one-flower tasks' time
        return 120 if env_id in skygrip_env.MISSION_IDS else 250
    return 600
#: The time limit (steps): short, for truncations; longer where the steering drivers must
#: complete a hold (Approach's targets start 1-4 m away; Hover holds 2 s).
LIMITS = {("SkyGrip-Approach-v0", "rates"): 500, ("SkyGrip-Hover-v0", "rates"): 300,
          ("SkyGrip-Hover-v0", "velocity"): 300}
LIMIT = 150
#: Where the steering drivers complete holds: the expert (rates mode), and the straight-line
#: controller in velocity mode where no flower is in its way (on Approach the vehicle, coming
#: from 1-4 m, brushes the flower; the mission's success is every flower pollinated).
SUCCEEDS = {(env_id, "rates") for env_id in ENV_IDS[:3]} | {("SkyGrip-Hover-v0", "velocity"),
                                                           ("SkyGrip-Align-v0", "velocity")}
CASES = [(env_id, action, obs) for env_id in ENV_IDS for action in ACTION_MODES for obs in supported_obs_modes(env_id)]


def assert_same(ours, theirs, path: str = "") -> None:
    """Equal structure, dtypes, shapes and values (NaN equal to NaN), bit for bit."""
    if isinstance(theirs, tuple):
        assert isinstance(ours, tuple) and len(ours) == len(theirs), path
        for k, (a, b) in enumerate(zip(ours, theirs, strict=True)):
            assert_same(a, b, f"{path}[{k}]")
    elif isinstance(theirs, dict):
        assert set(ours) == set(theirs), (path, set(ours) ^ set(theirs))
        for key in theirs:
            assert_same(ours[key], theirs[key], f"{path}/{key}")
    elif isinstance(theirs, np.ndarray) and theirs.dtype == object:
        assert isinstance(ours, np.ndarray) and ours.shape == theirs.shape, path
        for k, (a, b) in enumerate(zip(ours, theirs, strict=True)):
            assert_same(a, b, f"{path}[{k}]")
    elif isinstance(theirs, np.ndarray):
        assert isinstance(ours, np.ndarray), path
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape, (path, ours.dtype, theirs.dtype)
        same = ours == theirs
        if not same.all():  # NaN equals NaN (a diverged step's values)
            assert (same | (np.isnan(ours) & np.isnan(theirs))).all(), (path, ours, theirs)
    else:
        assert type(ours) is type(theirs) and (ours == theirs or ours is theirs), (path, ours, theirs)


class Drivers:
    """The actions of the 4 envs: per env, episode by episode, the next of the drivers."""

    def __init__(self, ref, action_mode: str) -> None:
        self.ref, self.mode, self.target_cls = ref, action_mode, Target
        self.rng = np.random.default_rng(0)
        self.experts = [make_agent("expert:solve_every=4", e) for e in ref.envs] if action_mode == "rates" else None
        self.episode = np.zeros(N, dtype=int)
        self.start = np.ones(N, dtype=bool)
        self.height = np.zeros(N)

    #: Per env, the drivers its episodes take in turn (the expert, the costly one, in about a third).
    CYCLES = (("steer", "push"), ("steer", "random", "level"), ("random", "climb", "level"),
              ("level", "random", "climb"))

    def kind(self, i: int) -> str:
        cycle = self.CYCLES[i]
        return cycle[self.episode[i] % len(cycle)]

    def actions(self, obs) -> np.ndarray:
        out = np.zeros((N, 6), dtype=np.float32)
        for i, env in enumerate(self.ref.envs):
            kind, u = self.kind(i), env.unwrapped
            aim = np.asarray(u._target_pos) - (0.15 * np.asarray(u._target_normal) if kind == "push" else 0.0)
            if kind in ("steer", "push") and self.experts is not None:
                if self.start[i]:
                    self.experts[i].reset(seed=int(self.episode[i]))
                row = {k: v[i] for k, v in obs.items()} if isinstance(obs, dict) else obs[i]
                if kind == "push" and env_id_of(env) not in skygrip_env.MISSION_IDS:
                    out[i] = self.experts[i].act(row, target=self.target_cls(aim, np.asarray(u._target_normal)))
                else:  # the mission expert picks its own flowers
                    out[i] = self.experts[i].act(row)
            elif kind in ("steer", "push") and self.mode == "velocity":
                ee = u.data.site_xpos[u._ee_site]
                out[i, 0:3] = np.clip(2.0 * (aim - ee) / robot_spec.MAX_VELOCITY, -1.0, 1.0)
            elif kind in ("steer", "push"):  # motors: level, holding the episode's start height
                if self.start[i]:
                    self.height[i] = u.data.qpos[2]
                out[i] = hold_level(u, self.height[i])
            elif kind == "random":
                out[i] = self.rng.uniform(-1.0, 1.0, 6)
            elif kind == "level":  # hover thrust, no rates / no velocity: flies on to the time limit
                if self.mode == "rates":
                    out[i, 0] = robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
                elif self.mode == "motors":
                    if self.start[i]:
                        self.height[i] = u.data.qpos[2]
                    out[i] = hold_level(u, self.height[i])
            else:
                out[i, 0] = 1.0
                if self.mode == "motors":
                    out[i, 0:4] = 1.0
                elif self.mode == "velocity":
                    out[i, 0:3] = (1.0, 0.0, 1.0)
            self.start[i] = False
        return out

    def ended(self, done: np.ndarray) -> None:
        self.episode[done] += 1
        self.start[done] = True


def env_id_of(env) -> str:
    return env.spec.id if env.spec else ""


def hold_level(env, height: float) -> np.ndarray:
    """A motors-mode action that keeps ``env``'s vehicle level at ``height`` (attitude and
    altitude PD through the rate loop's mixer), drifting sideways: it flies to the time limit."""
    d = env.data
    w, x, y, z = d.qpos[3:7]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    p, q, r = d.qvel[3:6]
    inertia = env._flight.rate_ctrl._inertia
    thrust = robot_spec.TOTAL_MASS * (9.81 + 4.0 * (height - d.qpos[2]) - 3.0 * d.qvel[2])
    torques = (inertia[0] * (-30.0 * roll - 8.0 * p), inertia[1] * (-30.0 * pitch - 8.0 * q), inertia[2] * -4.0 * r)
    rotors = np.asarray(env._flight.rate_ctrl._alloc_rows) @ np.array([thrust, *torques])
    action = np.zeros(6, dtype=np.float32)
    action[0:4] = np.clip(2.0 * rotors / robot_spec.ROTOR_MAX_THRUST - 1.0, -1.0, 1.0)
    return action


def place(ours: SkyGripVectorEnv, ref, i: int, how: str) -> None:
    """Put env ``i``'s vehicle somewhere in both the batched and the single env."""
    for env in (ours.envs[i], ref.envs[i].unwrapped):
        d = env.data
        if how == "outside":  # above the ceiling, clear of every geom
            d.qpos[0:3] = (0.0, 0.0, 3.6)
        elif how == "diverge":
            d.qvel[0:6] = 1e30
        elif how == "floor":  # on the floor in a corner (no flower in reach), falling into it
            d.qpos[0:3] = (2.6, 2.6, 0.03)
            d.qvel[0:3] = (0.0, 0.0, -2.0)
        else:  # the end-effector 2 cm in front of the first flower's face, flying into it
            front, normal, _ = env._head_fronts[0]
            d.qpos[0:3] += np.asarray(front) + 0.02 * np.asarray(normal) - d.site_xpos[env._ee_site]
            d.qvel[0:3] = -1.5 * np.asarray(normal)
    ours.physics.refresh(i)


def make_pair(env_id: str, action_mode: str, obs_mode: str, autoreset: AutoresetMode, **extra):
    kwargs = {"action_mode": action_mode, "obs_mode": obs_mode, **extra}
    if obs_mode == "rgbd":
        kwargs.update(image_width=24, image_height=18)
    limit = LIMITS.get((env_id, action_mode), LIMIT) if steps_for(env_id, action_mode, obs_mode) >= 600 else 100
    ours = gym.make_vec(env_id, num_envs=N, autoreset_mode=autoreset, max_episode_steps=limit, threads=1,
                        **kwargs)
    ref = gym.vector.SyncVectorEnv([lambda: gym.make(env_id, max_episode_steps=limit, **kwargs)] * N,
                                   autoreset_mode=autoreset)
    return ours, ref


@pytest.mark.parametrize(("env_id", "action_mode", "obs_mode"), CASES)
def test_batched_envs_play_the_single_envs_episodes(env_id, action_mode, obs_mode):
    play_side_by_side(env_id, action_mode, obs_mode)


#: Fault randomization (a fault set per episode): the draws, the per-env gusts, command delays,
#: rotor losses, mass scales and (rgbd) camera faults follow the single envs'.
FAULT_CASES = [("SkyGrip-Approach-v0", "rates", "state"), ("SkyGrip-Align-v0", "rates", "goal"),
               ("SkyGrip-Hover-v0", "velocity", "state"), ("SkyGrip-Align-v0", "rates", "rgbd"),
               ("SkyGrip-Pollinate-v0", "motors", "state")]


@pytest.mark.parametrize(("env_id", "action_mode", "obs_mode"), FAULT_CASES)
def test_batched_envs_play_the_single_envs_episodes_under_random_faults(env_id, action_mode, obs_mode):
    # the expert (rates mode) holds under the faults; the straight-line velocity driver need not
    first = play_side_by_side(env_id, action_mode, obs_mode, action_mode == "rates", randomize_faults=True)
    drawn = first[1]["faults"]
    assert any(bool(np.any(drawn[f"_{key}"])) for key in ("wind_speed", "action_latency", "mass_scale"))


def play_side_by_side(env_id: str, action_mode: str, obs_mode: str, need_success: bool = True, **extra):
    """N batched envs and N single envs played with the same actions: every step's five values
    equal, and every termination reason (success where the drivers hold) seen. Returns the reset."""
    ours, ref = make_pair(env_id, action_mode, obs_mode, AutoresetMode.NEXT_STEP, **extra)
    assert isinstance(ours, SkyGripVectorEnv)
    first = ref.reset(seed=SEED)
    assert_same(ours.reset(seed=SEED), first)
    drivers = Drivers(ref, action_mode)
    obs, reasons, truncations, within = first[0], set(), 0, 0
    steps = steps_for(env_id, action_mode, obs_mode)
    schedule = {steps * k // 6: how for k, how in enumerate(("outside", "diverge", "flower", "floor", "flower"), 1)}
    done = np.zeros(N, dtype=bool)
    for t in range(steps):
        if t in schedule:  # an env that is not resetting this step (NEXT_STEP autoreset)
            place(ours, ref, int(np.flatnonzero(~done)[t % int((~done).sum())]), schedule[t])
        actions = drivers.actions(obs)
        got, want = ours.step(actions), ref.step(actions)
        for name, a, b in zip(("obs", "reward", "terminated", "truncated", "info"), got, want, strict=True):
            assert_same(a, b, f"step {t} {name}")
        obs, _, terminated, truncated, info = want
        reasons |= set(info["termination_reason"][terminated & info["_termination_reason"]])
        truncations += int(truncated.sum())
        within += int((info.get("within_tolerance", np.zeros(N)) & info.get("_within_tolerance", False)).sum())
        done = terminated | truncated
        drivers.ended(done)
    expected = {"crash", "flower_contact", "out_of_room", "non_finite"}
    if need_success and (env_id, action_mode) in SUCCEEDS and (obs_mode != "rgbd" or LONG):
        expected.add("success")  # the steering drivers hold the end-effector on the target
    assert expected <= reasons, f"termination reasons seen: {sorted(reasons)}"
    assert truncations > 0
    if "success" in expected:
        assert within > 0
    ours.close()
    ref.close()
    return first


@pytest.mark.parametrize("obs_mode", ["state", "goal"])
def test_same_step_autoreset_matches_gymnasium(obs_mode):
    """SAME_STEP (stable-baselines3's): the ended episode's last obs and info in final_obs /
    final_info, the step's obs the next episode's first."""
    ours, ref = make_pair("SkyGrip-Align-v0", "rates", obs_mode, AutoresetMode.SAME_STEP)
    assert_same(ours.reset(seed=SEED), ref.reset(seed=SEED))
    rng, ended = np.random.default_rng(1), 0
    for t in range(400):
        actions = rng.uniform(-1.0, 1.0, (N, 6)).astype(np.float32)
        if t % 100 < 70:
            actions[:, 0:4] *= 0.05
            actions[:, 0] += robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
        got, want = ours.step(actions), ref.step(actions)
        for name, a, b in zip(("obs", "reward", "terminated", "truncated", "info"), got, want, strict=True):
            assert_same(a, b, f"step {t} {name}")
        ended += int((want[2] | want[3]).sum())
    assert ended > 0


def test_reset_mask_and_disabled_autoreset():
    ours, ref = make_pair("SkyGrip-Hover-v0", "rates", "state", AutoresetMode.DISABLED)
    assert_same(ours.reset(seed=SEED), ref.reset(seed=SEED))
    climb = np.zeros((N, 6), dtype=np.float32)
    climb[:, 0] = 1.0
    for _ in range(LIMIT):
        got, want = ours.step(climb), ref.step(climb)
        assert_same(got, want)
        if want[2].any():
            break
    done = want[2] | want[3]
    assert done.any()
    with pytest.raises(ConfigError, match="reset_mask"):
        ours.step(climb)
    mask = done.copy()
    assert_same(ours.reset(options={"reset_mask": mask}), ref.reset(options={"reset_mask": mask}))
    with pytest.raises(ConfigError, match="reset_mask"):
        ours.reset(options={"reset_mask": np.zeros(N, dtype=bool)})


def test_every_env_argument_and_faults_are_the_single_envs():
    kwargs = dict(wind_speed=2.0, gust_std=0.5, state_noise_std=0.01, action_latency=0.04, mass_scale=1.1,
                  rotor_efficiency=(0.8, 1.0, 1.0, 1.0), rotor_fault_time=0.5, start_spread=0.5,
                  terminate_on_success=False, approach_reward=1.0, facing_reward=1.0, closing_reward=20.0,
                  clearance_reward=1.0, num_flowers=3)
    ours = gym.make_vec("SkyGrip-Approach-v0", num_envs=N, **kwargs)
    ref = gym.vector.SyncVectorEnv([lambda: gym.make("SkyGrip-Approach-v0", **kwargs)] * N)
    assert_same(ours.reset(seed=SEED), ref.reset(seed=SEED))
    ours.set_start_spread(0.2)
    ref.call("set_start_spread", 0.2)
    rng = np.random.default_rng(2)
    for t in range(300):
        actions = np.clip(rng.normal(0.0, 0.3, (N, 6)), -1, 1).astype(np.float32)
        actions[:, 0] += robot_spec.thrust_to_action(robot_spec.HOVER_THRUST)
        assert_same(ours.step(actions), ref.step(actions), f"step {t}")


def test_make_vec_modes_and_errors():
    assert isinstance(gym.make_vec("SkyGrip-Hover-v0", num_envs=2), SkyGripVectorEnv)
    sync = gym.make_vec("SkyGrip-Hover-v0", num_envs=2, vectorization_mode="sync")
    assert isinstance(sync, gym.vector.SyncVectorEnv)
    with pytest.raises(ConfigError, match="num_envs"):
        SkyGripVectorEnv("SkyGrip-Hover-v0", 0)
    with pytest.raises(ConfigError, match="autoreset_mode"):
        SkyGripVectorEnv("SkyGrip-Hover-v0", 2, autoreset_mode="sometimes")
    with pytest.raises(ConfigError, match="threads"):
        SkyGripVectorEnv("SkyGrip-Hover-v0", 2, threads=10_000)
    with pytest.raises(ConfigError, match="env_id"):
        SkyGripVectorEnv("CartPole-v1", 2)
    env = gym.make_vec("SkyGrip-Hover-v0", num_envs=2)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros((2, 6)))
    env.reset(seed=0)
    with pytest.raises(skygrip_env.ActionError, match="shape"):
        env.step(np.zeros((3, 6)))
    bad = np.zeros((2, 6))
    bad[1, 2] = np.nan
    with pytest.raises(skygrip_env.ActionError, match="env 1"):
        env.step(bad)
