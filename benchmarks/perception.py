"""Perception accuracy and speed on rendered frames with ground truth.

Renders frames of the arm camera from random viewpoints around the flowers of
``SkyGrip-Approach-v0`` (``obs_mode="rgbd"``, 1-3 flowers, depth noise at the
env's defaults) and scores each detector on single frames (no fusion):

* precision: detections that land on a flower (within max(3 px, its disc
  radius) of the projected pollination point) / all detections; about 15 % of
  the frames look away from every flower (walls, racks, yellow tags and leaves);
* recall: flowers whose seed disc is >= 90 % visible (ray-cast visibility of 61
  points on the disc's front face, image border included) that are detected;
* 3D error of the localized pollination point and the facing-normal error
  (plane fit and its horizontal projection) by camera range bin;
* latency: median time of ``detect`` and of ``detect`` + ``localize`` per frame
  (one process pinned to one CPU; OMP/MKL/OPENBLAS/NUMBA threads = 1 and
  torch.set_num_threads(1) for the learned detector).

Every detector is scored on the same frames; with several, a side-by-side
table closes the report.

Viewpoints: camera 0.3-3 m from the pollination point (range bins drawn
uniformly), within +-60 deg of the flower's facing direction in azimuth and
+-30 deg in elevation, line of sight to the flower clear of the room, aimed so
the flower lands anywhere within ~80 % of the half field of view (sometimes
cut by the border), random body roll +-0.3 rad and arm angles +-0.6 rad.

    python benchmarks/perception.py [--frames 500] [--quick] [--json PATH] [--seed 0] [--cpu N]
"""

from __future__ import annotations

import os

# Before numpy / OpenCV / torch are imported: one thread everywhere.
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import skygrip_env  # noqa: F401, E402  (registers the SkyGrip-* ids)
from skygrip_agents.common import REPORT_SEEDS, write_result  # noqa: E402
from skygrip_agents.perception import DetectorUnavailableError, localize, make_detector, project  # noqa: E402
from skygrip_env import (  # noqa: E402
    flower_normal,
    flower_pollination_point,
    place_camera,
    scene,  # noqa: E402
)
from skygrip_env import robot_spec as spec  # noqa: E402

_ENV_ID = "SkyGrip-Approach-v0"
_RANGE_BINS = ((0.3, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.0))
_NO_FLOWER_FRACTION = 0.15
_FRAMES_PER_EPISODE = 10
_VISIBLE = 0.9
_ROOM_MARGIN = 0.25  # m, camera kept this far inside the walls, floor and ceiling
_TARGETS = {"recall": 0.98, "precision": 0.99, "median_err_0.3-0.5_m": 0.01, "median_err_2-3_m_at_2m": 0.03}


# ---------------------------------------------------------------- ground truth
class Scene:
    """One env (``num_flowers``), its flowers' ground truth and camera placement."""

    def __init__(self, num_flowers: int, width: int, height: int) -> None:
        self.env = gym.make(_ENV_ID, obs_mode="rgbd", num_flowers=num_flowers,
                            image_width=width, image_height=height)
        self.raw = self.env.unwrapped
        self.model, self.data = self.raw.model, self.raw.data
        m = self.model
        self.num_flowers = num_flowers
        self.heads = [m.body(f"flower{i}_head").id for i in range(num_flowers)]
        self.discs = [m.geom(f"flower{i}_disc").id for i in range(num_flowers)]
        self.head_geoms = {g for i in range(num_flowers) for g in range(m.ngeom)
                           if m.geom_bodyid[g] == self.heads[i]}
        self.distractors = [g for g in range(m.ngeom)
                            if any(k in (m.geom(g).name or "") for k in ("tag", "leaf"))]
        self.geomgroup = np.array([1, 0, 1, 0, 0, 0], dtype=np.uint8)  # room + flowers, like the camera
        self.K = spec.camera_intrinsics(width, height)
        self.size = (width, height)
        radius, angle = np.meshgrid([0.0, 0.25, 0.5, 0.75, 0.95], 2 * np.pi * np.arange(15) / 15)
        self.disc_samples = np.stack([radius.ravel(), angle.ravel()], axis=1)[14:]  # one centre, 61 points
        self.segmenter = mujoco.Renderer(m, height, width)
        self.seg_option = mujoco.MjvOption()
        self.seg_option.geomgroup[:] = 0
        self.seg_option.geomgroup[0] = self.seg_option.geomgroup[scene.FLOWER_GEOM_GROUP] = 1

    def reset(self, seed: int) -> None:
        self.env.reset(seed=seed)

    def flower(self, i: int) -> tuple[np.ndarray, np.ndarray, float]:
        """(pollination point, facing normal, disc radius) of flower ``i``."""
        radius = float(self.model.geom_size[self.discs[i], 0])
        return flower_pollination_point(self.raw, i), flower_normal(self.raw, i), radius

    def clear_line(self, a: np.ndarray, b: np.ndarray) -> bool:
        """True if nothing but a flower head lies on the segment a -> b."""
        gid = np.array([-1], dtype=np.int32)
        x = mujoco.mj_ray(self.model, self.data, a, b - a, self.geomgroup, 1, -1, gid)
        return x < 0 or x >= 1.0 - 1e-6 or int(gid[0]) in self.head_geoms

    def visibility(self, i: int, state: np.ndarray) -> float:
        """Fraction of flower ``i``'s disc-face points in the image and not occluded."""
        m, d = self.model, self.data
        cam = d.cam_xpos[m.camera("quadrotor/arm_camera").id].copy()
        _, normal, radius = self.flower(i)
        rot = d.xmat[self.heads[i]].reshape(3, 3)
        width, height = self.size
        visible = 0
        gid = np.array([-1], dtype=np.int32)
        for r, a in self.disc_samples:
            local = np.array([r * radius * math.cos(a), r * radius * math.sin(a), scene.DISC_FRONT])
            p = d.xpos[self.heads[i]] + rot @ local
            u, v, depth = project(p, state, self.K)
            if depth <= spec.CAMERA_NEAR or not (0 <= u < width and 0 <= v < height):
                continue
            if np.dot(cam - p, normal) <= 0:  # seen from behind
                continue
            x = mujoco.mj_ray(m, d, cam, p - cam, self.geomgroup, 1, -1, gid)
            if int(gid[0]) == self.discs[i] or x >= 1.0 - 1e-4:
                visible += 1
        return visible / len(self.disc_samples)

    def flowers_in_view(self) -> bool:
        """True if any flower-head pixel is in the camera image (segmentation render)."""
        self.segmenter.update_scene(self.data, camera="quadrotor/arm_camera", scene_option=self.seg_option)
        self.segmenter.enable_segmentation_rendering()
        seg = self.segmenter.render()
        self.segmenter.disable_segmentation_rendering()
        ids = seg[..., 0][seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM]
        return bool(np.isin(ids, list(self.head_geoms)).any())

    def close(self) -> None:
        self.segmenter.close()
        self.env.close()


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return (v * math.cos(angle) + np.cross(axis, v) * math.sin(angle)
            + axis * np.dot(axis, v) * (1 - math.cos(angle)))


def _inside_room(p: np.ndarray) -> bool:
    half = 3.0 - _ROOM_MARGIN
    return abs(p[0]) < half and abs(p[1]) < half and _ROOM_MARGIN < p[2] < 3.0 - _ROOM_MARGIN


def sample_flower_view(sc: Scene, rng: np.random.Generator) -> tuple[float, bool]:
    """Place the camera facing flower 0; returns (range m, success)."""
    p, n, _ = sc.flower(0)
    lo, hi = _RANGE_BINS[rng.integers(len(_RANGE_BINS))]
    for _ in range(50):
        dist = rng.uniform(lo, hi)
        direction = _rotate(n, np.array([0.0, 0.0, 1.0]), rng.uniform(-1, 1) * math.radians(60))
        side = np.cross(direction, [0.0, 0.0, 1.0])
        direction = _rotate(direction, side, rng.uniform(-1, 1) * math.radians(30))
        cam = p + dist * direction
        if not _inside_room(cam) or not sc.clear_line(p + 0.02 * direction, cam):
            continue
        look = -direction
        # Aim off the flower: anywhere within ~80 % of the half field of view.
        half_v = math.radians(spec.CAMERA_FOVY) / 2
        half_u = math.atan(math.tan(half_v) * sc.size[0] / sc.size[1])
        right = np.cross(look, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        look = _rotate(look, np.array([0.0, 0.0, 1.0]), rng.uniform(-0.8, 0.8) * half_u)
        look = _rotate(look, right, rng.uniform(-0.8, 0.8) * half_v)
        place_camera(sc.raw, cam, look, rng.uniform(-0.3, 0.3), rng.uniform(-0.6, 0.6, 2))
        return dist, True
    return math.nan, False


def sample_empty_view(sc: Scene, rng: np.random.Generator) -> bool:
    """Place the camera so no flower is in view, often facing a yellow tag or leaf."""
    for _ in range(100):
        if rng.random() < 0.6:
            target = sc.data.geom_xpos[rng.choice(sc.distractors)].copy()
            off = np.array([0.0, -np.sign(target[1]), 0.0])  # the racks stand along +-y walls
            off = _rotate(off, np.array([0.0, 0.0, 1.0]), rng.uniform(-0.8, 0.8))
            cam = target + rng.uniform(0.25, 1.5) * off + np.array([0.0, 0.0, rng.uniform(-0.2, 0.2)])
            look = target - cam
        else:
            cam = np.array([rng.uniform(-2.5, 2.5), rng.uniform(-2.5, 2.5), rng.uniform(0.5, 2.2)])
            look = np.array([*_rotate(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]),
                                      rng.uniform(-math.pi, math.pi))[:2], rng.uniform(-0.4, 0.4)])
        if not _inside_room(cam):
            continue
        place_camera(sc.raw, cam, look, rng.uniform(-0.3, 0.3), rng.uniform(-0.6, 0.6, 2))
        if not sc.flowers_in_view():
            return True
    return False


# ---------------------------------------------------------------- scoring
def render_frames(n_frames: int, seed: int, size: tuple[int, int]) -> list[dict]:
    """Frames with ground truth: obs (state, rgb, depth) and per-flower truth."""
    rng = np.random.default_rng(seed)
    scenes = [Scene(k, *size) for k in (1, 2, 3)]
    frames: list[dict] = []
    episode = 0
    try:
        while len(frames) < n_frames:
            sc = scenes[episode % 3]
            sc.reset(seed + 1000 * episode)
            episode += 1
            for _ in range(min(_FRAMES_PER_EPISODE, n_frames - len(frames))):
                empty = rng.random() < _NO_FLOWER_FRACTION
                ok = sample_empty_view(sc, rng) if empty else sample_flower_view(sc, rng)[1]
                if not ok:
                    continue
                obs = sc.raw.observe()
                truth = []
                for i in range(sc.num_flowers):
                    p, n, radius = sc.flower(i)
                    u, v, depth = project(p, obs["state"], sc.K)
                    cam = sc.data.cam_xpos[sc.model.camera("quadrotor/arm_camera").id]
                    truth.append(dict(position=p, normal=n, uv=(u, v), depth=depth,
                                      radius_px=radius * sc.K[1, 1] / max(depth, 1e-6),
                                      range=float(np.linalg.norm(p - cam)),
                                      visibility=sc.visibility(i, obs["state"]) if not empty else 0.0))
                frames.append(dict(obs=obs, truth=truth, empty=empty))
    finally:
        for sc in scenes:
            sc.close()
    return frames


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(np.clip(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)), -1, 1)))


def evaluate(kind: str, frames: list[dict], K: np.ndarray) -> dict:
    """Single-frame scores of detector ``kind`` on ``frames``."""
    detector = make_detector(kind)
    detector.detect(frames[0]["obs"]["rgb"])  # warm-up
    tp = fp = 0
    found, expected = np.zeros(len(_RANGE_BINS), int), np.zeros(len(_RANGE_BINS), int)
    errors = [[] for _ in _RANGE_BINS]
    normal_errors = [[] for _ in _RANGE_BINS]
    horizontal_errors = [[] for _ in _RANGE_BINS]
    t_detect, t_total = [], []
    false_frames = 0
    for frame in frames:
        obs = frame["obs"]
        t0 = time.perf_counter()
        detections = detector.detect(obs["rgb"])
        t1 = time.perf_counter()
        seen = [localize(det, obs["depth"], obs["state"], K) for det in detections]
        t2 = time.perf_counter()
        t_detect.append(t1 - t0)
        t_total.append(t2 - t0)
        matched: set[int] = set()
        frame_fp = 0
        for det, obs_i in zip(detections, seen, strict=True):
            best, best_d = None, math.inf
            for i, gt in enumerate(frame["truth"]):
                if gt["depth"] <= 0 or i in matched:
                    continue
                dist = math.hypot(det.u - gt["uv"][0], det.v - gt["uv"][1])
                if dist <= max(3.0, gt["radius_px"]) and dist < best_d:
                    best, best_d = i, dist
            if best is None:
                fp += 1
                frame_fp += 1
                continue
            tp += 1
            matched.add(best)
            gt = frame["truth"][best]
            if gt["visibility"] >= _VISIBLE and obs_i is not None:
                b = _bin(gt["range"])
                if b is not None:
                    errors[b].append(float(np.linalg.norm(obs_i.position - gt["position"])))
                    normal_errors[b].append(_angle_deg(obs_i.normal, gt["normal"]))
                    horizontal_errors[b].append(_angle_deg(obs_i.normal_horizontal, gt["normal"]))
        false_frames += frame_fp > 0
        for i, gt in enumerate(frame["truth"]):
            b = _bin(gt["range"])
            if gt["visibility"] >= _VISIBLE and b is not None:
                expected[b] += 1
                found[b] += i in matched
    bins = []
    for b, (lo, hi) in enumerate(_RANGE_BINS):
        e = np.array(errors[b])
        bins.append(dict(
            range_m=[lo, hi], visible_flowers=int(expected[b]), detected=int(found[b]),
            recall=_ratio(found[b], expected[b]),
            localized=len(e),
            err_median_m=_pct(e, 50), err_p90_m=_pct(e, 90),
            normal_err_median_deg=_pct(np.array(normal_errors[b]), 50),
            normal_err_p90_deg=_pct(np.array(normal_errors[b]), 90),
            normal_h_err_median_deg=_pct(np.array(horizontal_errors[b]), 50),
            normal_h_err_p90_deg=_pct(np.array(horizontal_errors[b]), 90),
        ))
    return dict(
        detector=kind, frames=len(frames), empty_frames=sum(f["empty"] for f in frames),
        detections=tp + fp, true_positives=tp, false_positives=fp, frames_with_false_positive=false_frames,
        precision=_ratio(tp, tp + fp), recall=_ratio(found.sum(), expected.sum()),
        latency_detect_median_ms=1e3 * float(np.median(t_detect)),
        latency_detect_p90_ms=1e3 * float(np.percentile(t_detect, 90)),
        latency_total_median_ms=1e3 * float(np.median(t_total)),
        bins=bins,
    )


def _bin(r: float) -> int | None:
    for b, (lo, hi) in enumerate(_RANGE_BINS):
        if lo <= r < hi or (b == len(_RANGE_BINS) - 1 and r == hi):
            return b
    return None


def _ratio(a, b) -> float | None:
    return None if b == 0 else float(a) / float(b)


def _pct(x: np.ndarray, q: float) -> float | None:
    return None if x.size == 0 else float(np.percentile(x, q))


def _fmt(x, scale=1.0, digits=1) -> str:
    return "-" if x is None else f"{scale * x:.{digits}f}"


def print_table(result: dict) -> None:
    r = result
    print(f"\ndetector {r['detector']}: {r['frames']} frames ({r['empty_frames']} with no flower in view), "
          f"{r['detections']} detections")
    print(f"  precision {_fmt(r['precision'], 100)} % ({r['false_positives']} false positives), "
          f"recall {_fmt(r['recall'], 100)} % (discs >= 90 % visible)")
    print(f"  latency per frame: detect {r['latency_detect_median_ms']:.2f} ms median "
          f"(p90 {r['latency_detect_p90_ms']:.2f}), detect + localize {r['latency_total_median_ms']:.2f} ms")
    header = (f"  {'range m':>9} | {'visible':>7} | {'recall %':>8} | {'err med cm':>10} | "
              f"{'err p90 cm':>10} | {'normal med/p90 deg':>18} | {'horiz med/p90 deg':>17}")
    print(header)
    print("  " + "-" * (len(header) - 2))
    for b in r["bins"]:
        lo, hi = b["range_m"]
        normal = f"{_fmt(b['normal_err_median_deg'])} / {_fmt(b['normal_err_p90_deg'])}"
        horiz = f"{_fmt(b['normal_h_err_median_deg'])} / {_fmt(b['normal_h_err_p90_deg'])}"
        print(f"  {f'{lo}-{hi}':>9} | {b['visible_flowers']:>7} | {_fmt(b['recall'], 100):>8} | "
              f"{_fmt(b['err_median_m'], 100, 2):>10} | {_fmt(b['err_p90_m'], 100, 2):>10} | "
              f"{normal:>18} | {horiz:>17}")


def print_comparison(results: list[dict]) -> None:
    """The detectors side by side (same frames): one column each."""
    if len(results) < 2:
        return
    rows = [("precision %", lambda r: _fmt(r["precision"], 100)),
            ("recall %", lambda r: _fmt(r["recall"], 100)),
            ("false positives", lambda r: str(r["false_positives"])),
            ("detect ms (median)", lambda r: f"{r['latency_detect_median_ms']:.2f}"),
            ("detect+localize ms", lambda r: f"{r['latency_total_median_ms']:.2f}")]
    for b, (lo, hi) in enumerate(_RANGE_BINS):
        rows += [(f"recall % {lo}-{hi} m", lambda r, b=b: _fmt(r["bins"][b]["recall"], 100)),
                 (f"3D err med cm {lo}-{hi} m", lambda r, b=b: _fmt(r["bins"][b]["err_median_m"], 100, 2)),
                 (f"normal med deg {lo}-{hi} m", lambda r, b=b: _fmt(r["bins"][b]["normal_err_median_deg"])),
                 (f"horiz med deg {lo}-{hi} m", lambda r, b=b: _fmt(r["bins"][b]["normal_h_err_median_deg"]))]
    print(f"\n{'side by side':>26} | " + " | ".join(f"{r['detector']:>10}" for r in results))
    print("-" * (29 + 13 * len(results)))
    for label, cell in rows:
        print(f"{label:>26} | " + " | ".join(f"{cell(r):>10}" for r in results))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=500, help="frames to render (default 500)")
    parser.add_argument("--quick", action="store_true", help="100 frames, for a smoke run")
    parser.add_argument("--seed", type=int, default=REPORT_SEEDS, help="scene seeds from here (report seeds)")
    parser.add_argument("--size", default="160x120", help="image WIDTHxHEIGHT (default 160x120)")
    parser.add_argument("--detectors", default="classical,learned",
                        help="comma-separated kinds; unavailable ones are reported and skipped")
    parser.add_argument("--json", default=str(Path(__file__).parent / "results" / "perception.json"))
    parser.add_argument("--cpu", type=int, default=None, help="CPU to pin to (default: last allowed)")
    args = parser.parse_args(argv)
    cpu = max(os.sched_getaffinity(0)) if args.cpu is None else args.cpu
    os.sched_setaffinity(0, {cpu})  # one core, like the rest of the control loop
    try:  # the learned detector's torch on one thread, set before any torch work
        import torch

        torch.set_num_threads(1)
    except ImportError:
        torch = None
    try:  # OpenCV's own thread pool
        import cv2

        cv2.setNumThreads(1)
    except ImportError:
        pass
    n_frames = 100 if args.quick else args.frames
    width, height = (int(x) for x in args.size.lower().split("x"))
    K = spec.camera_intrinsics(width, height)

    t0 = time.perf_counter()
    frames = render_frames(n_frames, args.seed, (width, height))
    print(f"rendered {len(frames)} frames at {width}x{height} in {time.perf_counter() - t0:.1f} s, "
          f"pinned to CPU {cpu}, 1 thread")
    results, skipped = [], {}
    for kind in args.detectors.split(","):
        try:
            result = evaluate(kind.strip(), frames, K)
        except DetectorUnavailableError as exc:
            skipped[kind] = str(exc)
            print(f"\ndetector {kind}: skipped ({exc})")
            continue
        print_table(result)
        results.append(result)
    print_comparison(results)
    print(f"\ntargets: recall >= {_TARGETS['recall']:.0%}, precision >= {_TARGETS['precision']:.0%}, "
          "median 3D error <= 1 cm within 0.5 m and <= 3 cm at 2 m")
    out = dict(
        benchmark="perception", env=_ENV_ID, frames=len(frames), seed=args.seed, image_size=[width, height],
        visible_threshold=_VISIBLE, range_bins_m=[list(b) for b in _RANGE_BINS],
        python=sys.version.split()[0], platform=platform.platform(), pinned_cpu=cpu,
        affinity=sorted(os.sched_getaffinity(0)),
        torch_threads=torch.get_num_threads() if torch is not None else None,
        results=results, skipped=skipped)
    path = write_result(Path(args.json), out, seeds={"first": args.seed, "frames": len(frames)},
                        wall_seconds=time.perf_counter() - t0)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
