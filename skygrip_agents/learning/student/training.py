"""Training the camera-only student: DAgger with the state expert as a privileged teacher.

The teacher is the state-observation expert; during training it reads the target
through :func:`skygrip_env.privileged_state` (the rgbd state plus ``info``'s target),
which the student never gets. DAgger (Ross et al., 2011): round 0 flies the teacher,
round ``r`` flies the student with probability ``1 - beta ** r``; the teacher labels
every step either way, the labels are aggregated and the student refitted
(warm-started from the last round). Perception is regressed on the privileged target
(on the frames where the flower is in view, with ``track``), control on the teacher's
labels with the privileged target (plus a little noise) as its input; both on the
frames of every round, so perception learns the views the student's own flight produces.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import skygrip_env  # noqa: F401  (registers the ids)
from skygrip_agents.common.seeds import check_development_seeds
from skygrip_agents.expert import ExpertAgent, settings_for_env
from skygrip_agents.learning.networks import CNNPolicy, check_controller, require_torch
from skygrip_agents.learning.policy_files import load_policy, save_policy
from skygrip_agents.learning.runs import next_run_dir, write_records
from skygrip_agents.learning.student.agent import StudentAgent
from skygrip_agents.learning.student.preprocess import IMAGE_SIZE, aux_target, preprocess
from skygrip_agents.learning.student.settings import StudentSettings, StudentTraining
from skygrip_agents.perception import project
from skygrip_env import FINE_FEATURES, ConfigError, privileged_state, state_layout
from skygrip_env import robot_spec as spec

__all__ = ["VIEW_MARGIN", "FrameBuffer", "fit_round", "in_view", "train_student"]

_STATE = state_layout("rgbd")
_FINE = dict(FINE_FEATURES)  # field -> scale of the squashed copies (m, m/s)
#: px, how far inside the image the pollination point must be to count as in view (training labels).
VIEW_MARGIN = 4


def in_view(obs, privileged: np.ndarray, standoff: float, margin: float = VIEW_MARGIN) -> bool:
    """Whether the flower's pollination point (``standoff`` m behind the privileged target) is in
    the rgbd observation's image, at least ``margin`` px inside it and in front of the camera:
    the label of the student's visibility output."""
    layout = state_layout("state")
    privileged = np.asarray(privileged, dtype=float)
    target = privileged[layout.ee_pos] + privileged[layout.target_rel]
    point = target - standoff * privileged[layout.target_normal]
    height, width = np.shape(obs["rgb"])[:2]
    u, v, depth = project(point, np.asarray(obs["state"], float), spec.camera_intrinsics(width, height))
    return bool(depth > 0.02 and margin <= u <= width - margin and margin <= v <= height - margin)


class FrameBuffer:
    """The aggregated DAgger data: preprocessed frames, states, teacher labels, auxiliary targets
    and whether the flower was in view."""

    def __init__(self) -> None:
        self.rgb, self.depth, self.state, self.label, self.aux, self.seen = [], [], [], [], [], []

    def add(self, obs, privileged: np.ndarray, label: np.ndarray, seen: bool = True) -> None:
        rgb, depth, state = preprocess(obs)
        self.rgb.append(rgb)
        self.depth.append(depth)
        self.state.append(state)
        self.label.append(np.asarray(label, dtype=np.float32))
        self.aux.append(aux_target(privileged))
        self.seen.append(bool(seen))

    def __len__(self) -> int:
        return len(self.label)

    def arrays(self):
        return (np.stack(self.rgb), np.stack(self.depth), np.stack(self.state), np.stack(self.label),
                np.stack(self.aux), np.asarray(self.seen, dtype=np.float32))


def fit_round(policy, data: FrameBuffer, *, seed: int, steps_per_round: int, batch_size: int,
         control_steps_per_round: int, control_batch_size: int, learning_rate: float, weight_decay: float,
         target_noise=(0.005, 0.02), near_weight=0.0, optimizers=None):
    """One round's fitting on the aggregate: ``steps_per_round`` Adam steps of the perception (CNN ->
    target, on minibatches of frames) and ``control_steps_per_round`` of the controller (state +
    privileged target with N(0, target_noise) noise (m on target - EE, unit on the normal) ->
    the teacher's action). ``near_weight`` adds that weight times the squared error of
    ``tanh(target_rel / 0.1 m)`` (the fine feature control reads) to perception's loss, which
    keeps the last centimetres large where the target's spread is metres (Approach). Returns
    (optimizers, action loss, target loss, in-view loss), the
    losses the means of the last tenth of each, the target loss in units of the target's spread
    (with the near term when ``near_weight``; on the in-view frames when the policy has the
    in-view output; its loss 0 when it has not)."""
    torch = require_torch()
    torch.manual_seed(seed)
    rgb, depth, state, label, aux, seen = (torch.as_tensor(a) for a in data.arrays())
    if optimizers is None:
        perception = [p for n, p in policy.named_parameters()
                      if not n.startswith(("controller.", "state_controller."))]
        adam = dict(lr=learning_rate, weight_decay=weight_decay)
        own = policy.controller  # None when a fixed state controller steers
        optimizers = (torch.optim.Adam(perception, **adam),
                      None if own is None else torch.optim.Adam(own.parameters(), **adam))
    seeing, steering = optimizers
    generator = torch.Generator().manual_seed(seed)
    policy.train()
    n = len(label)
    aux_losses, seen_losses, action_losses = [], [], []
    for step in range(steps_per_round):
        idx = torch.randint(n, (min(batch_size, n),), generator=generator)
        predicted, logit = policy.perceive_seen(rgb[idx], depth[idx], state[idx])
        error = torch.mean(((predicted - aux[idx]) / policy.aux_std) ** 2, dim=-1)
        if near_weight:
            scale = _FINE["target_rel"]
            near = torch.tanh(predicted[:, :3] / scale) - torch.tanh(aux[idx][:, :3] / scale)
            error = error + near_weight * torch.mean(near ** 2, dim=-1)
        if logit is None:
            target_loss = torch.mean(error)
            seen_loss = torch.zeros(())
        else:  # the target where the flower is in view (elsewhere no frame can tell), and whether it is
            mask = seen[idx]
            target_loss = torch.sum(error * mask) / mask.sum().clamp_min(1.0)
            seen_loss = torch.nn.functional.binary_cross_entropy_with_logits(logit, mask)
        loss = target_loss + seen_loss
        seeing.zero_grad()
        loss.backward()
        seeing.step()
        if step >= steps_per_round - max(1, steps_per_round // 10):
            aux_losses.append(float(target_loss.detach()))
            seen_losses.append(float(seen_loss.detach()))
    noise = torch.tensor([target_noise[0]] * 3 + [target_noise[1]] * 3, dtype=torch.float32)
    if steering is None:  # a fixed state controller: its loss on the aggregate, privileged target
        with torch.no_grad():
            idx = torch.randint(n, (min(4 * control_batch_size, n),), generator=generator)
            action_losses.append(float(torch.mean((policy.control(state[idx], aux[idx]) - label[idx]) ** 2)))
        control_steps_per_round = 0
    for step in range(control_steps_per_round):
        idx = torch.randint(n, (min(control_batch_size, n),), generator=generator)
        target = aux[idx] + noise * torch.randn(len(idx), 6, generator=generator)
        loss = torch.mean((policy.control(state[idx], target) - label[idx]) ** 2)
        steering.zero_grad()
        loss.backward()
        steering.step()
        if step >= control_steps_per_round - max(1, control_steps_per_round // 10):
            action_losses.append(float(loss.detach()))
    policy.eval()
    return (optimizers, float(np.mean(action_losses or [np.nan])), float(np.mean(aux_losses or [np.nan])),
            float(np.mean(seen_losses or [np.nan])))


def _rollouts(env: gym.Env, teacher, student: StudentAgent | None, beta: float, episodes: int, seed: int,
              rng: np.random.Generator, data: FrameBuffer) -> tuple[int, int]:
    """Fly ``episodes`` episodes (the teacher, or the student with probability ``1 - beta``), the teacher
    labelling every step from the privileged state; returns (successes, flower contacts). The
    student sees every frame (its track follows them all) whoever flies the step."""
    successes = contacts = 0
    standoff = env.unwrapped.standoff
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        teacher.reset(seed + i)
        if student is not None:
            student.reset(seed + i)
        done = False
        while not done:
            privileged = privileged_state(obs, info)
            label = teacher.act(privileged)
            data.add(obs, privileged, label, in_view(obs, privileged, standoff))
            proposal = None if student is None else student.act(obs)
            action = label if proposal is None or rng.random() < beta else proposal
            teacher.applied(action)  # its observer follows what was flown
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes += bool(info["is_success"])
        contacts += info["termination_reason"] == "flower_contact"
    return successes, contacts


def train_student(env_id: str, *, seed: int = 0, env_kwargs: dict | None = None, out: Path = Path("runs"),
                  record: dict | None = None, progress: bool = False, controller: Path | str | None = None,
                  **options) -> Path:
    """DAgger of the camera-only student with the state expert as the privileged teacher; returns the
    run folder ``<out>/student/<env>_<n>/``. Round ``r`` uses seeds ``seed + 1000 r + i``.

    ``options`` are :class:`~skygrip_agents.learning.student.StudentTraining` fields. ``track``:
    perception also learns whether the flower is in view (labelled by projecting the privileged
    target into the image, :func:`in_view`), its target only where it is, and the student keeps
    a world-frame track of it (:class:`~skygrip_agents.learning.student.StudentAgent`); ``False``
    is the first, stateless design. ``scan`` (with ``track``): until it first sees the flower the
    student looks around (:func:`~skygrip_agents.learning.student.scan_action`, hand-written)
    instead of flying on the estimate of a frame without it; its own flights in training do the same.

    ``controller``: the ``policy.pt`` of a BC or DAgger policy of ``env_id`` (heading frame)
    that becomes the student's control, fed the state and perception's estimate; only
    perception is trained then (on the frames of the student's own flights with that
    control), and the run's ``policy.pt`` carries the controller's weights."""
    training = StudentTraining.from_mapping(options)
    rounds, episodes_per_round, beta = training.rounds, training.episodes_per_round, training.beta
    env_kwargs = dict(env_kwargs or {})
    if env_kwargs.setdefault("obs_mode", "rgbd") != "rgbd":
        raise ConfigError(f"the student trains on obs_mode='rgbd', got obs_mode={env_kwargs['obs_mode']!r}")
    check_development_seeds(seed, 1000 * (rounds - 1) + episodes_per_round, "the student's episodes")
    fit_options = training.fit_options()
    torch = require_torch()
    threads = torch.get_num_threads()
    # One thread: on a shared 2-core machine two torch threads beside the renderer spin-wait
    # for each other (measured: 87-120 ms per student step against 7 ms on one thread).
    torch.set_num_threads(1)
    env = gym.make(env_id, **env_kwargs)
    u = env.unwrapped
    if u.obs_mode != "rgbd":
        raise ConfigError(f"{env_id} has no rgbd observations")
    teacher = ExpertAgent(settings_for_env(env_id, standoff=u.standoff), "state", "rates", u.control_dt)
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    control_settings = None
    if controller is not None:
        state_policy, control_settings = load_policy(Path(controller))
        check_controller(control_settings)
        if control_settings.get("env") != env_id:
            raise ConfigError(f"controller {controller} was trained on {control_settings.get('env')}, "
                              f"not {env_id}")
        control_settings = {k: v for k, v in control_settings.items() if k != "round_log"}
        control_settings["source"] = str(controller)
    policy = CNNPolicy(visibility=training.track, controller=control_settings)
    if controller is not None:
        policy.state_controller.load_state_dict(state_policy.state_dict())
    flying = StudentSettings(scan=training.scan)
    data, log, optimizers, student = FrameBuffer(), [], None, None
    start = time.perf_counter()
    for r in range(rounds):
        share = 1.0 if student is None else beta ** r
        flown = time.perf_counter()
        successes, contacts = _rollouts(env, teacher, student, share, episodes_per_round, seed + 1000 * r,
                                        rng, data)
        flown = time.perf_counter() - flown
        if r == 0:  # the normalization comes from the teacher's own episodes
            _, _, states, _, aux, _ = data.arrays()
            policy.state_mean.copy_(torch.as_tensor(states.mean(0)))
            policy.state_std.copy_(torch.as_tensor(states.std(0)).clamp_min(1e-3))
            policy.aux_mean.copy_(torch.as_tensor(aux.mean(0)))
            policy.aux_std.copy_(torch.as_tensor(aux.std(0)).clamp_min(1e-2))
        fitted = time.perf_counter()
        optimizers, action_loss, aux_loss, seen_loss = fit_round(policy, data, seed=seed + r,
                                                            optimizers=optimizers, **fit_options)
        fitted = time.perf_counter() - fitted
        student = StudentAgent(policy=policy, settings=flying)
        log.append({"round": r, "samples": len(data), "episodes": episodes_per_round, "expert_share": share,
                    "success_flown": successes / episodes_per_round,
                    "contacts_flown": contacts / episodes_per_round, "action_loss": action_loss,
                    "aux_loss": aux_loss, "seen_loss": seen_loss, "in_view": float(np.mean(data.seen)),
                    "fly_seconds": round(flown, 1), "fit_seconds": round(fitted, 1)})
        if progress:
            print(f"student {env_id} round {r}: {len(data)} samples, flown {successes}/{episodes_per_round} "
                  f"success, {contacts} contacts (expert share {share:.3f}), action loss {action_loss:.4f}, "
                  f"aux loss {aux_loss:.3f}, in-view loss {seen_loss:.3f} ({flown:.0f} s flying, "
                  f"{fitted:.0f} s fitting)", flush=True)
    env.close()
    torch.set_num_threads(threads)
    wall = time.perf_counter() - start
    settings: dict[str, Any] = {
        "algo": "student", "policy": "cnn", "env": env_id, "obs_mode": "rgbd", "obs_frame": "heading",
        "image_size": list(IMAGE_SIZE), "obs_dim": _STATE.size, "act_dim": 6, "rounds": rounds,
        "episodes_per_round": episodes_per_round, "beta": beta, "seed": seed, "env_kwargs": env_kwargs,
        "track": training.track, "track_gain": flying.track_gain, "scan": training.scan, "round_log": log,
        **fit_options}
    if control_settings is not None:
        settings["controller"] = control_settings
    record = record or dict(algo="student", env=env_id, seed=seed, rounds=rounds,
                            episodes_per_round=episodes_per_round, beta=beta)
    run = next_run_dir(Path(out), "student", env_id)
    save_policy(run / "policy.pt", policy, settings)
    write_records(run, settings, record, {"wall_seconds": round(wall, 1), "samples": len(data)})
    return run
