"""What ``skygrip-evaluate`` writes: the summary JSON (with its provenance), per-episode logs, plots and the video."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from skygrip_agents.common import write_json, write_result
from skygrip_agents.evaluation import Evaluation, write_video
from skygrip_agents.plots import plot_episodes, plot_missions

__all__ = ["save_outputs"]


def save_outputs(run: Evaluation, summary: dict[str, Any], json_path: Path | None = None,
                 plot_dir: Path | None = None, video_dir: Path | None = None,
                 log_dir: Path | None = None) -> list[Path]:
    """Write what evaluate.py's options ask for; return the paths (the logs' are not listed)."""
    written = []
    log_dir = log_dir or (plot_dir / "logs" if plot_dir else None)
    if log_dir:
        for log in run.logs:
            write_json(Path(log_dir) / f"episode_{log.seed}.json", log.__dict__, indent=None)
    if json_path:
        written.append(write_result(json_path, summary, wall_seconds=summary.get("wall_seconds"),
                                    seeds={"first": summary.get("seed"), "episodes": summary.get("episodes")}))
    if plot_dir:
        written += plot_episodes(run.logs, run.results, Path(plot_dir), threshold=run.success_threshold)
        if run.logs and run.logs[0].mission:
            written += plot_missions(run.logs, run.results, Path(plot_dir))
    if video_dir and run.frames:
        name = f"{run.env_id}_{run.agent.replace(':', '_').replace('/', '_')}_seed{run.seed}.mp4"
        written.append(write_video(run.frames, Path(video_dir) / name, fps=run.render_fps))
    return written
