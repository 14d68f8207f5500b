"""Playing and scoring: the episode runner, the metric's summary and the video of an episode.

* :func:`run_episode` / :func:`run_episodes` (:mod:`~skygrip_agents.evaluation.runner`): agents
  made by an :class:`AgentFactory`, one episode or N, serially or in worker processes;
* :func:`summarize`, :func:`wilson_interval`, :func:`format_table`
  (:mod:`~skygrip_agents.evaluation.metrics`): the DESIGN.md summary of per-episode results;
* :func:`video_frame`, :func:`write_video` (:mod:`~skygrip_agents.evaluation.video`).

It takes agent objects and factories and knows no agent names, so the learning layer
(checkpoint selection, callbacks) may use it.
"""

from __future__ import annotations

from skygrip_agents.evaluation.metrics import format_table, summarize, wilson_interval
from skygrip_agents.evaluation.runner import (
    AgentFactory,
    EpisodeLog,
    Evaluation,
    default_workers,
    run_episode,
    run_episodes,
)
from skygrip_agents.evaluation.video import video_frame, write_video

__all__ = ["AgentFactory", "EpisodeLog", "Evaluation", "default_workers", "format_table", "run_episode",
           "run_episodes", "summarize", "video_frame", "write_video", "wilson_interval"]
