"""Learned sunflower detector: a tiny CenterNet-style CNN (torch, CPU).

The network sees the RGB frame at 160 x 120 (other sizes are resized) and
predicts, on a grid of stride :data:`STRIDE` = 4 px (40 x 30 cells), seven maps:

====  ==========================================================================
  ch  meaning
====  ==========================================================================
   0  seed-disc centre heatmap (logit; sigmoid = score)
 1-2  sub-cell offset of the centre, ``u / STRIDE - col`` and ``v / STRIDE - row``
   3  ``log`` of the disc's semi-major axis in px (at 160 x 120)
   4  minor / major axis ratio (logit; a disc seen at an angle is an ellipse)
 5-6  ``(cos 2a, sin 2a)`` of the major-axis direction ``a`` (rad from +u towards +v)
====  ==========================================================================

A detection is a local maximum of the heatmap (3 x 3 max-pool, as in
CenterNet) above ``score_threshold``; detections centred inside a better one's
disc are then dropped. Centres are in the image convention of
:mod:`skygrip_agents.perception.detection` (pixel ``(col, row)`` covers
``[col, col + 1) x [row, row + 1)``); cell ``(row, col)`` covers
``[STRIDE col, STRIDE (col + 1))`` in u.

The network is a patchify stem to stride 4, an encoder to stride 16 (about
110 px of receptive field, so close discs are seen whole) and a two-step
decoder with skip connections back to stride 4: 150 k parameters, ~55 M
multiply-adds per frame (~2 ms on one CPU core). Batch norm is folded into the
convs of the shipped weights (``weights/center_net.pt``, float16 state dict). Train
them with ``scripts/train_detector.py`` (synthetic SkyGrip renders labelled from
MuJoCo's segmentation).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import torch
from torch import nn

from skygrip_agents.perception.detection import Detection, Detector, DetectorUnavailableError
from skygrip_env import ConfigError, check_int, check_range

#: Network input size (width, height), px.
INPUT_SIZE = (160, 120)
#: Output grid stride, px.
STRIDE = 4
#: Output channels (see the module docstring).
NUM_OUTPUTS = 7
#: The packaged weights.
PACKAGED_WEIGHTS = Path(__file__).resolve().parent / "weights" / "center_net.pt"
#: Encoder widths at strides 4, 8, 16.
WIDTHS = (32, 48, 64)


def _block(c_in: int, c_out: int, stride: int = 1, batch_norm: bool = True) -> nn.Sequential:
    conv = nn.Conv2d(c_in, c_out, 3, stride, 1, bias=not batch_norm)
    layers: list[nn.Module] = [conv, nn.BatchNorm2d(c_out)] if batch_norm else [conv]
    return nn.Sequential(*layers, nn.ReLU(inplace=True))


class CenterNet(nn.Module):
    """The detector network: uint8-range RGB ``(N, 3, 120, 160)`` -> maps ``(N, 7, 30, 40)``.

    Args:
        batch_norm: train with batch norm; the shipped network has it folded
            (:func:`fold_batch_norm`) and is built with ``batch_norm=False``.
    """

    def __init__(self, batch_norm: bool = False) -> None:
        super().__init__()
        w4, w8, w16 = WIDTHS
        bn = batch_norm
        # A patchify stem (8 x 8 kernels, stride 4, 2 px overlap): no stride-2 feature map to pay for.
        self.stem = nn.Sequential(nn.Conv2d(3, w4, 8, 4, 2, bias=not bn),
                                  *([nn.BatchNorm2d(w4)] if bn else []), nn.ReLU(inplace=True))
        self.down4 = _block(w4, w4, 1, bn)
        self.down8 = nn.Sequential(_block(w4, w8, 2, bn), _block(w8, w8, 1, bn))
        self.down16 = nn.Sequential(_block(w8, w16, 2, bn), _block(w16, w16, 1, bn))
        self.lateral16 = nn.Conv2d(w16, w8, 1)
        self.up8 = _block(w8, w8, 1, bn)
        self.lateral8 = nn.Conv2d(w8, w4, 1)
        self.up4 = _block(w4, 32, 1, bn)
        self.head = nn.Conv2d(32, NUM_OUTPUTS, 1)

    def forward(self, rgb: torch.Tensor) -> torch.Tensor:
        x = rgb * (1.0 / 255.0) - 0.5
        f4 = self.down4(self.stem(x))
        f8 = self.down8(f4)
        f16 = self.down16(f8)
        x = f8 + nn.functional.interpolate(self.lateral16(f16), size=f8.shape[-2:], mode="nearest")
        x = self.up8(x)
        x = f4 + nn.functional.interpolate(self.lateral8(x), size=f4.shape[-2:], mode="nearest")
        return self.head(self.up4(x))


def fold_batch_norm(trained: CenterNet) -> CenterNet:
    """A ``batch_norm=False`` copy of ``trained`` (eval-mode statistics folded into the convs)."""
    folded = CenterNet(batch_norm=False)
    src = dict(trained.named_modules())
    with torch.no_grad():
        for name, module in folded.named_modules():
            if not isinstance(module, nn.Conv2d):
                continue
            conv = src[name]
            parent, index = name.rsplit(".", 1) if "." in name else ("", "")
            bn = src.get(f"{parent}.{int(index) + 1}") if index.isdigit() else None
            if isinstance(bn, nn.BatchNorm2d):
                scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                module.weight.copy_(conv.weight * scale[:, None, None, None])
                module.bias.copy_(bn.bias - bn.running_mean * scale)
            else:
                module.weight.copy_(conv.weight)
                module.bias.copy_(conv.bias)
    return folded.eval()


def load_network(weights: str | Path | None = None, device: str = "cpu") -> CenterNet:
    """The folded network from a weights file (None = the packaged one), in eval mode.

    Raises :class:`DetectorUnavailableError` if the file is missing or does not fit.
    """
    path = PACKAGED_WEIGHTS if weights is None else Path(weights)
    if not path.is_file():
        raise DetectorUnavailableError(
            f"weights={str(path)!r} not found; train them with `python scripts/train_detector.py "
            f"--out {path}` or pass weights=None for the packaged file")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        net = CenterNet(batch_norm=False)
        net.load_state_dict({k: v.float() for k, v in state.items()})
    except (RuntimeError, KeyError, AttributeError, ValueError) as exc:
        raise DetectorUnavailableError(f"weights={str(path)!r} do not fit CenterNet: {exc}") from exc
    return net.eval().to(device)


def decode(maps: np.ndarray, score_threshold: float, max_detections: int) -> list[tuple[float, ...]]:
    """Peaks of one output ``(7, 30, 40)``: ``(u, v, score, major, minor, angle)``, px at 160 x 120.

    Best score first; at most ``max_detections``.
    """
    logit = maps[0]
    height, width = logit.shape
    padded = np.pad(logit, 1, constant_values=-np.inf)
    neighbourhood = np.max(np.stack([padded[r:r + height, c:c + width] for r in range(3) for c in range(3)]),
                           axis=0)
    threshold = math.log(score_threshold / (1.0 - score_threshold))
    rows, cols = np.nonzero((logit >= neighbourhood) & (logit > threshold))
    order = np.argsort(-logit[rows, cols], kind="stable")[:max_detections]
    found = []
    for r, c in zip(rows[order], cols[order], strict=True):
        score = 1.0 / (1.0 + math.exp(-float(logit[r, c])))
        u = STRIDE * (c + float(np.clip(maps[1, r, c], 0.0, 1.0)))
        v = STRIDE * (r + float(np.clip(maps[2, r, c], 0.0, 1.0)))
        major = math.exp(float(np.clip(maps[3, r, c], -1.0, 5.0)))
        ratio = 1.0 / (1.0 + math.exp(-float(maps[4, r, c])))
        angle = 0.5 * math.atan2(float(maps[6, r, c]), float(maps[5, r, c]))
        found.append((u, v, score, major, ratio * major, angle))
    return found


class LearnedDetector(Detector):
    """Seed-disc detector from a small CenterNet-style CNN (see the module docstring).

    Args:
        weights: state-dict file of :class:`CenterNet` (float16 or float32); None = packaged.
        score_threshold: smallest heatmap score kept, in (0, 1).
        max_detections: most detections per frame, 1-64.
        device: torch device the network runs on (``"cpu"``, ``"cuda"``, ...).
    """

    def __init__(self, weights: str | Path | None = None, score_threshold: float = 0.5,
                 max_detections: int = 8, device: str = "cpu") -> None:
        self.score_threshold = check_range("score_threshold", score_threshold, 1e-3, 1.0 - 1e-3)
        self.max_detections = check_int("max_detections", max_detections, 1, 64)
        try:
            self.device = torch.device(device)
        except (RuntimeError, TypeError) as exc:
            raise ConfigError(f"device={device!r} is not a torch device (e.g. 'cpu', 'cuda')") from exc
        self.weights_path = PACKAGED_WEIGHTS if weights is None else Path(weights)
        self.network = load_network(self.weights_path, self.device)

    def predict(self, rgb: np.ndarray) -> np.ndarray:
        """Raw output maps ``(7, 30, 40)`` float32 of one RGB image (uint8, H x W x 3)."""
        image = _check_image(rgb)
        if image.shape[1::-1] != INPUT_SIZE:
            image = cv2.resize(image, INPUT_SIZE, interpolation=cv2.INTER_AREA)
        with torch.inference_mode():
            x = torch.from_numpy(image).to(self.device).permute(2, 0, 1)[None].float()
            return self.network(x)[0].cpu().numpy()

    def detect(self, rgb: np.ndarray) -> list[Detection]:
        """Seed discs in ``rgb`` (uint8 H x W x 3, any size), best score first."""
        height, width = np.shape(rgb)[:2]
        maps = self.predict(rgb)
        sx, sy = width / INPUT_SIZE[0], height / INPUT_SIZE[1]
        scale = math.sqrt(sx * sy)
        kept: list[Detection] = []
        for u, v, score, major, minor, angle in decode(maps, self.score_threshold, self.max_detections):
            u, v, major, minor = u * sx, v * sy, major * scale, minor * scale
            if any(math.hypot(u - k.u, v - k.v) <= k.radius for k in kept):
                continue  # a second peak on a disc already found
            x0, y0 = max(int(math.floor(u - major)), 0), max(int(math.floor(v - major)), 0)
            x1, y1 = min(int(math.ceil(u + major)), width), min(int(math.ceil(v + major)), height)
            kept.append(Detection(center=(u, v), radius=major, score=score,
                                  bbox=(x0, y0, max(x1 - x0, 1), max(y1 - y0, 1)),
                                  minor_radius=minor, angle=angle))
        return kept


def _check_image(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8 or min(rgb.shape[:2]) < 8:
        raise ConfigError(f"rgb has shape {rgb.shape} and dtype {rgb.dtype}; expected uint8 (H, W, 3)")
    return np.ascontiguousarray(rgb)
