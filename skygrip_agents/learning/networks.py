"""The learned policies' torch networks: the MLP state policy (BC, DAgger) and the camera-only student's.

torch is an optional dependency (the ``train`` extra): it is imported on first use, so the
expert and the evaluation runner never load it.

The student's network (:func:`CNNPolicy`) has two parts. *Perception*: the image
(:mod:`~skygrip_agents.learning.student.preprocess`) through three convolutions; a spatial
softmax turns each of the 32 feature maps into a keypoint (expected x and y), the depth there
and how strongly it fired (Levine et al., 2016); with the normalized heading-frame state they
go through a 256-256 MLP to an estimate of the target (target - EE and the facing normal,
heading frame), and with ``visibility`` whether the flower is in view. *Control*: a 256-256
MLP from the state and a target to the tanh action, or a fixed state policy (``controller``,
a BC / DAgger :func:`MLPPolicy`) fed the estimate.
"""

from __future__ import annotations

from skygrip_env import FINE_FEATURES, ConfigError, state_layout

__all__ = ["CNNPolicy", "MLPPolicy", "check_controller", "require_torch"]

_STATE = state_layout("rgbd")


def require_torch():
    """The ``torch`` module, or a ConfigError naming the extra to install."""
    try:
        import torch  # heavy and optional (the train extra): loaded on first use
    except ImportError as exc:
        raise ConfigError("BC, DAgger and the camera-only student need torch "
                          "(pip install 'skygrip[train]')") from exc
    return torch


def MLPPolicy(obs_dim: int, act_dim: int, hidden=(256, 256)):  # noqa: N802  (a module factory)
    """tanh-squashed MLP from the normalized state to the action, with the statistics as buffers."""
    torch = require_torch()
    nn = torch.nn

    class _Policy(nn.Module):
        def __init__(self):
            super().__init__()
            layers, width = [], obs_dim
            for h in hidden:
                layers += [nn.Linear(width, h), nn.ReLU()]
                width = h
            layers.append(nn.Linear(width, act_dim))
            self.net = nn.Sequential(*layers)
            self.register_buffer("obs_mean", torch.zeros(obs_dim))
            self.register_buffer("obs_std", torch.ones(obs_dim))

        def forward(self, obs):
            return torch.tanh(self.net((obs - self.obs_mean) / self.obs_std))

    return _Policy()


def check_controller(controller: dict) -> None:
    """A state policy the student can use as its control: heading frame, state observations."""
    if controller.get("policy") == "cnn" or controller.get("obs_mode", "state") != "state":
        raise ConfigError("the student's controller must be a state policy (train.py --algo bc or dagger), "
                          f"got one of obs_mode={controller.get('obs_mode')!r}, "
                          f"policy={controller.get('policy')!r}")
    if controller.get("obs_frame") != "heading":
        raise ConfigError(f"the student's controller must read the heading frame (obs_frame='heading'), got "
                          f"obs_frame={controller.get('obs_frame')!r}")


def CNNPolicy(state_dim: int = _STATE.size, act_dim: int = 6, aux_dim: int = 6, channels: int = 32,  # noqa: N802
              hidden=(256, 256), visibility: bool = False, controller: dict | None = None):
    """The student network (module docstring): ``forward(rgb, depth, state) -> (action, target)``.

    ``perceive(rgb, depth, state)`` is the CNN's estimate of the target (target - EE and the
    facing normal, heading frame); ``control(state, target)`` the MLP from the state and that
    estimate to the action. Training feeds ``control`` the privileged target (the teacher's,
    with a little noise); running, the student feeds it its own estimate. With
    ``visibility``, perception also says whether the flower is in view:
    ``perceive_seen(rgb, depth, state) -> (target, logit)``.

    ``controller`` (the settings of a heading-frame BC or DAgger policy,
    :func:`MLPPolicy`): control is that state policy, reading the
    state with the estimate in the target's place, instead of an MLP of the student's own
    (``state_controller``; its weights are loaded into it, and training leaves them as they are).
    """
    torch = require_torch()
    nn = torch.nn
    full = state_layout("state")
    fine_fields = [(getattr(full, name), scale) for name, scale in FINE_FEATURES]

    def mlp(width, out):
        layers = []
        for size in hidden:
            layers += [nn.Linear(width, size), nn.ReLU()]
            width = size
        return nn.Sequential(*layers, nn.Linear(width, out))

    class _Student(nn.Module):
        def __init__(self):
            super().__init__()
            c = channels
            self.conv = nn.Sequential(
                nn.Conv2d(4, c // 2, 5, stride=2, padding=2), nn.ReLU(),
                nn.Conv2d(c // 2, c, 3, stride=2, padding=1), nn.ReLU(),
                nn.Conv2d(c, c, 3, stride=1, padding=1))
            self.softmax_temperature = nn.Parameter(torch.ones(1))
            self.visibility = bool(visibility)
            self.perception = mlp(4 * c + state_dim, aux_dim + int(self.visibility))
            if controller is None:
                self.controller, self.state_controller = mlp(state_dim + aux_dim + 6, act_dim), None
            else:
                check_controller(controller)
                self.controller = None
                self.state_controller = MLPPolicy(int(controller["obs_dim"]), act_dim,
                                                  tuple(controller["hidden"]))
                self.state_controller.requires_grad_(False)
                self.controller_fine = bool(controller.get("fine_features", False))
            self.register_buffer("state_mean", torch.zeros(state_dim))
            self.register_buffer("state_std", torch.ones(state_dim))
            self.register_buffer("aux_mean", torch.zeros(aux_dim))
            self.register_buffer("aux_std", torch.ones(aux_dim))

        def features(self, rgb, depth):
            depth = depth.float()
            x = torch.cat([rgb.float() / 255.0, depth], dim=1)
            logits = self.conv(x)  # (B, C, h, w)
            b, c, h, w = logits.shape
            flat = logits.reshape(b, c, h * w)
            attention = torch.softmax(flat / self.softmax_temperature, dim=-1)
            ys = torch.linspace(-1.0, 1.0, h, device=x.device)
            xs = torch.linspace(-1.0, 1.0, w, device=x.device)
            grid_y, grid_x = torch.meshgrid(ys, xs, indexing="ij")
            kx = attention @ grid_x.reshape(-1, 1)
            ky = attention @ grid_y.reshape(-1, 1)
            small_depth = nn.functional.adaptive_avg_pool2d(depth, (h, w)).reshape(b, 1, h * w)
            kd = (attention * small_depth).sum(-1, keepdim=True)
            strength = flat.amax(-1, keepdim=True)
            return torch.cat([kx, ky, kd, strength], dim=-1).reshape(b, 4 * c)

        def _state(self, state):
            return (state - self.state_mean) / self.state_std

        def perceive_seen(self, rgb, depth, state):
            z = torch.cat([self.features(rgb, depth), self._state(state)], dim=-1)
            out = self.perception(z)
            target = out[:, :aux_dim] * self.aux_std + self.aux_mean
            return target, (out[:, aux_dim] if self.visibility else None)

        def perceive(self, rgb, depth, state):
            return self.perceive_seen(rgb, depth, state)[0]

        def control(self, state, target):
            x = torch.cat([state, target], dim=-1)  # the heading-frame state layout
            # The last centimetres and cm/s stay visible next to the metre-scale normalization
            # (skygrip_env.fine_features, in torch).
            fine = torch.cat([torch.tanh(x[:, f] / scale) for f, scale in fine_fields], dim=-1)
            if self.state_controller is not None:  # the state policy, the estimate as its target
                return self.state_controller(torch.cat([x, fine], dim=-1) if self.controller_fine else x)
            z = torch.cat([self._state(state), (target - self.aux_mean) / self.aux_std, fine], dim=-1)
            return torch.tanh(self.controller(z))

        def forward(self, rgb, depth, state):
            target = self.perceive(rgb, depth, state)
            return self.control(state, target), target

    return _Student()


