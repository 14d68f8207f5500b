"""Figures of an evaluation: the Wilson interval, the summary (the DESIGN.md JSON contract), its table."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["wilson_interval", "summarize", "format_table"]


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score 95% interval of a binomial proportion."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarize(env_id: str, agent: str, seed: int, results: list[dict], wall: float) -> dict[str, Any]:
    """The summary of per-episode ``results`` (in seed order) of ``agent`` on ``env_id``."""
    n = len(results)
    successes = sum(r["success"] for r in results)
    errors = np.array([r["ee_error_final_m"] for r in results])
    times = [r["time_to_success_s"] for r in results if r["time_to_success_s"] is not None]
    return {
        "env": env_id,
        "agent": agent,
        "episodes": n,
        "seed": seed,
        "success_rate": successes / n if n else 0.0,
        "success_ci95": list(wilson_interval(successes, n)),
        "ee_error_final_median_m": float(np.median(errors)) if n else None,
        "ee_error_final_p90_m": float(np.percentile(errors, 90)) if n else None,
        "time_to_success_median_s": float(np.median(times)) if times else None,
        "flower_contact_rate": sum(r["flower_contact"] for r in results) / n if n else 0.0,
        "crash_rate": sum(r["crash"] for r in results) / n if n else 0.0,
        "sim_seconds": float(sum(r["sim_seconds"] for r in results)),
        "wall_seconds": wall,
        # Over every episode whose agent ended with an estimate (success or not).
        "target_estimate_error_median_m": _median_or_none(
            [r["target_estimate_error_m"] for r in results if r["target_estimate_error_m"] is not None]),
        "target_estimate_missing": sum(r["target_estimate_error_m"] is None for r in results),
        "ee_clearance_min_m": float(min(r["ee_clearance_min_m"] for r in results)) if n else None,
        **_mission_summary(results),
        **_shield_summary(results),
        "per_episode": results,
    }


def _shield_summary(results: list[dict]) -> dict[str, Any]:
    """A shielded agent's override figures: the mean share of steps the shield flew, and the share of
    episodes it flew in at all; nothing for other agents."""
    if not results or "shield_override_rate" not in results[0]:
        return {}
    rates = [r["shield_override_rate"] for r in results]
    return {"shield_override_rate": float(np.mean(rates)),
            "shield_override_episodes": sum(r["shield_override_steps"] > 0 for r in results) / len(results)}


def _mission_summary(results: list[dict]) -> dict[str, Any]:
    """A mission's figures over the episodes (SkyGrip-Pollinate), or nothing for one-flower tasks."""
    if not results or "flowers_pollinated" not in results[0]:
        return {}
    n = len(results)
    done = [r["flowers_pollinated"] for r in results]
    per_flower = [r["time_per_flower_s"] for r in results if r["time_per_flower_s"] is not None]
    successes = [r for r in results if r["success"]]
    return {
        "mission_success_rate": len(successes) / n,
        "mission_success_ci95": list(wilson_interval(len(successes), n)),
        "num_targets": results[0]["num_targets"],
        "flowers_pollinated_mean": float(np.mean(done)),
        "flowers_pollinated_total": int(sum(done)),
        "time_per_flower_median_s": _median_or_none(per_flower),
        "flowers_per_minute_median": float(np.median([r["flowers_per_minute"] for r in results])),
        "mission_time_median_s": _median_or_none([r["mission_time_s"] for r in successes]),
    }


def _median_or_none(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def format_table(s: dict[str, Any]) -> str:
    """A markdown table of a :func:`summarize` dict."""
    def cm(x):
        return "-" if x is None else f"{100 * x:.2f} cm"

    lo, hi = s["success_ci95"]
    tts = s["time_to_success_median_s"]
    rows = [
        ("env", s["env"]),
        ("agent", s["agent"]),
        ("episodes", f"{s['episodes']} (seeds {s['seed']}..{s['seed'] + s['episodes'] - 1})"),
        ("success rate", f"{100 * s['success_rate']:.1f}%  (Wilson 95%: {100 * lo:.1f}-{100 * hi:.1f}%)"),
        ("final ee error median", cm(s["ee_error_final_median_m"])),
        ("final ee error p90", cm(s["ee_error_final_p90_m"])),
        ("time to success median", "-" if tts is None else f"{tts:.2f} s"),
        ("flower contact rate", f"{100 * s['flower_contact_rate']:.1f}%"),
        ("crash rate", f"{100 * s['crash_rate']:.1f}%"),
        ("min end-effector clearance", cm(s["ee_clearance_min_m"])),
        ("target estimate error median (all episodes)", cm(s["target_estimate_error_median_m"])
         + (f", {s['target_estimate_missing']} without an estimate"
            if s["target_estimate_missing"] and s["target_estimate_error_median_m"] is not None else "")),
        ("sim / wall seconds", f"{s['sim_seconds']:.1f} / {s['wall_seconds']:.1f} "
                               f"({s['sim_seconds'] / max(s['wall_seconds'], 1e-9):.1f}x real time)"),
    ]
    if "mission_success_rate" in s:
        lo, hi = s["mission_success_ci95"]
        per_flower, mission = s["time_per_flower_median_s"], s["mission_time_median_s"]
        rows[3:4] = [
            ("mission success rate", f"{100 * s['mission_success_rate']:.1f}%  (Wilson 95%: "
                                     f"{100 * lo:.1f}-{100 * hi:.1f}%), all {s['num_targets']} flowers"),
            ("flowers pollinated per episode", f"{s['flowers_pollinated_mean']:.2f} of {s['num_targets']} "
                                               f"({s['flowers_pollinated_total']} in all)"),
            ("time per flower median", "-" if per_flower is None else f"{per_flower:.2f} s"),
            ("flowers per minute median", f"{s['flowers_per_minute_median']:.2f}"),
            ("mission time median (successes)", "-" if mission is None else f"{mission:.2f} s"),
        ]
    width = max(len(k) for k, _ in rows)
    lines = [f"| {'metric'.ljust(width)} | value", f"|{'-' * (width + 2)}|{'-' * 40}"]
    lines += [f"| {k.ljust(width)} | {v}" for k, v in rows]
    return "\n".join(lines)
