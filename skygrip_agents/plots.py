"""Pictures of an evaluation: per-episode trajectory / error plots, the missions' top-down view.

matplotlib (the ``eval`` extra) is imported when a function draws.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from skygrip_agents.evaluation import EpisodeLog
from skygrip_env import farm_layout as farm

__all__ = ["plot_episodes", "plot_missions"]


def plot_episodes(logs: Sequence[EpisodeLog], results: Sequence[dict], out: Path, threshold: float,
                  max_episodes: int = 10) -> list[Path]:
    """Per-episode 3D end-effector trajectory and error vs time (paper Fig. 6 C/D); error histogram."""
    import matplotlib  # the eval extra, needed only to draw

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for log, result in list(zip(logs, results, strict=True))[:max_episodes]:
        ee, target = np.array(log.ee_pos), np.array(log.target)
        fig = plt.figure(figsize=(10, 4.2))
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        ax.plot(*ee.T, lw=1.5, label="end-effector")
        ax.scatter(*ee[0], c="tab:green", s=30, label="start")
        ax.scatter(*target[-1], c="tab:red", marker="*", s=120, label="target")
        ax.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title=f"seed {log.seed}: trajectory")
        ax.legend(loc="upper left", fontsize=8)
        ax2 = fig.add_subplot(1, 2, 2)
        ax2.plot(log.time, 100 * np.array(log.ee_error), lw=1.5)
        ax2.axhline(100 * threshold, color="tab:red", ls="--", label=f"{100 * threshold:.0f} cm")
        ax2.set(xlabel="time [s]", ylabel="end-effector error [cm]", yscale="log",
                title="success" if result["success"] else f"failed: {result['termination_reason']}")
        ax2.legend()
        fig.tight_layout()
        path = out / f"episode_{log.seed}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.hist([100 * r["ee_error_final_m"] for r in results], bins=30)
    ax.axvline(100 * threshold, color="tab:red", ls="--", label=f"{100 * threshold:.0f} cm")
    ax.set(xlabel="final end-effector error [cm]", ylabel="episodes", title="final errors")
    ax.legend()
    fig.tight_layout()
    path = out / "final_error_hist.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return paths + [path]


def plot_missions(logs: Sequence[EpisodeLog], results: Sequence[dict], out: Path,
                  max_episodes: int = 10) -> list[Path]:
    """Top-down view of each mission episode: the UAV's path, the benches (farm layout) and the
    target flowers, numbered in the order they were pollinated (grey x: not pollinated)."""
    import matplotlib  # the eval extra, needed only to draw

    matplotlib.use("Agg")
    import matplotlib.patches as patches
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for log, result in list(zip(logs, results, strict=True))[:max_episodes]:
        fig, ax = plt.subplots(figsize=(5.6, 5.6))
        if log.mission.get("layout") == "farm":
            for centre, half in farm.bench_boxes()[::2]:  # the lower tiers carry the footprint
                ax.add_patch(patches.Rectangle(centre[:2] - half[:2], 2 * half[0], 2 * half[1],
                                               color="0.8", zorder=0))
        ax.add_patch(patches.Circle(farm.HOME_PAD[:2], farm.HOME_PAD_RADIUS, color="tab:blue", alpha=0.3))
        path = np.array(log.uav_pos)
        ax.plot(path[:, 0], path[:, 1], lw=1.2, color="tab:blue", label="UAV path")
        targets = np.array(log.mission["flower_targets"])
        order = log.mission["pollinated_order"]
        for i, target in enumerate(targets):
            if i in order:
                ax.scatter(*target[:2], s=260, c="gold", edgecolors="k", zorder=3)
                ax.annotate(str(order.index(i) + 1), target[:2], ha="center", va="center", fontsize=9,
                            zorder=4)
            else:
                ax.scatter(*target[:2], s=80, c="0.5", marker="x", zorder=3)
        status = "success" if result["success"] else f"failed: {result['termination_reason']}"
        ax.set(xlim=(-3, 3), ylim=(-3, 3), aspect="equal", xlabel="x [m]", ylabel="y [m]",
               title=f"seed {log.seed}: {log.mission['flowers_pollinated']}/{log.mission['num_targets']} "
                     f"flowers, {status}")
        ax.legend(loc="upper right", fontsize=8)
        fig.tight_layout()
        path_png = out / f"mission_{log.seed}.png"
        fig.savefig(path_png, dpi=110)
        plt.close(fig)
        paths.append(path_png)
    return paths
