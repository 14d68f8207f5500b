"""Any agent under faults and disturbances: success, contacts, crashes, clearance, per condition.

    python benchmarks/faults.py [--agent expert] [--obs-mode state|rgbd] [--episodes 100]
        [--seed 200000] [--workers N] [--only NAME ...] [--envs ID ...] [--json PATH] [--plot PATH]

Each condition is the envs' default settings plus the fault named in its row (the
table of the fault-suite issue), on the report seeds. The expert (``--agent expert``, the
default) plays every row, in state observations or ``obs_mode="rgbd"`` where the fault is a
camera one. Another agent (``--agent SPEC``: ``pretrained:rl``, ``shielded:pretrained:rl``,
``sb3:PATH``, ...) plays the rows of its observation mode: ``--obs-mode state`` (default: the
state rows, the camera rows left out) or ``--obs-mode rgbd`` (every row, in rgbd: a camera-only
agent); ``--envs`` keeps the rows of those env ids (a model trained on one env: ``sb3:PATH``).
It prints success (Wilson 95%), flower contact and crash rates, the final-error median, the
smallest end-effector clearance of any episode and, for a shielded agent, the share of steps
the shield flew and of episodes it flew in; writes JSON and a bar chart, and says how long it
ran. A contactless pollinator may fail to pollinate; it must not touch.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from skygrip_agents import check_agent_name, common, evaluate  # noqa: E402
from skygrip_agents.evaluation import default_workers, summarize  # noqa: E402

H, AP, AL = "SkyGrip-Hover-v0", "SkyGrip-Approach-v0", "SkyGrip-Align-v0"
#: name -> (env kwargs, env ids, target success or None: report only)
CONDITIONS: dict[str, tuple[dict, tuple[str, ...], float | None]] = {
    "default (state)": ({}, (H, AP, AL), 0.99),
    "default (rgbd)": ({"obs_mode": "rgbd"}, (AP, AL), 0.95),
    "wind 2 m/s + gusts 1.5 m/s": ({"wind_speed": 2.0, "gust_std": 1.5}, (H, AP, AL), 0.90),
    "wind 3 m/s + gusts 1 m/s": ({"wind_speed": 3.0, "gust_std": 1.0}, (H, AP, AL), None),
    "one rotor at 70% from t = 1 s": ({"rotor_efficiency": (0.7, 1.0, 1.0, 1.0), "rotor_fault_time": 1.0},
                                      (H, AL), 0.90),
    "action latency 40 ms": ({"action_latency": 0.04}, (H, AP, AL), 0.90),
    "mass x1.2": ({"mass_scale": 1.2}, (H, AL), 0.90),
    "depth missing 30% (rgbd)": ({"obs_mode": "rgbd", "depth_missing_prob": 0.3}, (AP, AL), 0.90),
    "camera blackout 1 s (rgbd)": ({"obs_mode": "rgbd", "camera_blackout": 1.0}, (AP, AL), 0.90),
    "camera mount 1 cm / 1 deg, image noise 8 (rgbd)": (
        {"obs_mode": "rgbd", "camera_pose_error": (0.01, 1.0), "image_noise_std": 8.0}, (AP, AL), 0.90),
}


def conditions_for(agent: str, obs_mode: str | None) -> dict[str, tuple[dict, tuple[str, ...], float | None]]:
    """The rows ``agent`` plays (see the module docstring): all of them for the expert in its own
    modes; the state rows (``obs_mode="state"``) or every row in rgbd (``"rgbd"``) for another."""
    if obs_mode is None:
        obs_mode = None if agent == "expert" else "state"
    if obs_mode is None:
        return CONDITIONS
    rows = {}
    for name, (kwargs, env_ids, target) in CONDITIONS.items():
        camera = kwargs.get("obs_mode") == "rgbd"
        if obs_mode == "state" and camera:
            continue
        rows[name] = ({**kwargs, "obs_mode": obs_mode}, env_ids, target)
    return rows


def run(episodes: int, seed: int, workers: int, only: list[str] | None, agent: str = "expert",
        obs_mode: str | None = None, envs: list[str] | None = None) -> list[dict]:
    rows = []
    for name, (kwargs, env_ids, target) in conditions_for(agent, obs_mode).items():
        if only and not any(o.lower() in name.lower() for o in only):
            continue
        for env_id in env_ids:
            if envs and env_id not in envs:
                continue
            played = evaluate(env_id, agent, episodes, seed, kwargs, workers=workers)
            s = summarize(env_id, agent, seed, played.results, played.wall_seconds)
            rows.append({"condition": name, "env": env_id, "agent": agent, "env_kwargs": kwargs,
                         "target_success": target,
                         **{k: s[k] for k in ("episodes", "success_rate", "success_ci95",
                                              "flower_contact_rate", "crash_rate", "ee_error_final_median_m",
                                              "ee_clearance_min_m", "wall_seconds", "shield_override_rate",
                                              "shield_override_episodes") if k in s}})
            print(_row(rows[-1]), flush=True)
    return rows


def _row(r: dict) -> str:
    lo, hi = r["success_ci95"]
    target = "report" if r["target_success"] is None else f">= {100 * r['target_success']:.0f}%"
    met = "" if r["target_success"] is None else (
        "met" if r["success_rate"] >= r["target_success"] and r["flower_contact_rate"] == 0 else "NOT met")
    return (f"| {r['condition']} | {r['env'].split('-')[1]} | {100 * r['success_rate']:.0f}% "
            f"({100 * lo:.0f}-{100 * hi:.0f}%) | {100 * r['flower_contact_rate']:.0f}% | "
            f"{100 * r['crash_rate']:.0f}% | {100 * r['ee_error_final_median_m']:.2f} cm | "
            f"{100 * r['ee_clearance_min_m']:.2f} cm | {target}, 0 contacts | {met} |{_overrides(r)}")


def _overrides(r: dict) -> str:
    if "shield_override_rate" not in r:
        return ""
    return f" {100 * r['shield_override_rate']:.1f}% of steps, {100 * r['shield_override_episodes']:.0f}% of episodes |"


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [f"{r['condition']}\n{r['env'].split('-')[1]}" for r in rows]
    fig, ax = plt.subplots(figsize=(max(8, 0.6 * len(rows)), 5))
    x = range(len(rows))
    ax.bar([i - 0.2 for i in x], [100 * r["success_rate"] for r in rows], 0.4, label="success")
    ax.bar([i + 0.2 for i in x], [100 * r["flower_contact_rate"] for r in rows], 0.4, label="flower contact",
           color="tab:red")
    ax.set_xticks(list(x), labels, rotation=75, fontsize=7)
    ax.set(ylabel="% of episodes", ylim=(0, 105), title=f"{rows[0]['agent'] if rows else ''} under faults")
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    p = common.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=common.positive_int, default=100)
    p.add_argument("--seed", type=int, default=common.REPORT_SEEDS, help="first seed (report seeds: 200000 up)")
    p.add_argument("--workers", type=common.positive_int, default=default_workers())
    p.add_argument("--only", nargs="*", help="run the conditions whose name contains one of these")
    p.add_argument("--envs", nargs="*", choices=(H, AP, AL), help="only the rows of these env ids")
    p.add_argument("--agent", default="expert", help="the agent spec (evaluate.py --agent), e.g. "
                                                      "shielded:pretrained:rl")
    p.add_argument("--obs-mode", choices=("state", "rgbd"),
                   help="another agent's observations: its rows (default: state; the expert: its own)")
    p.add_argument("--json", type=Path, help="default: benchmarks/results/faults.json (the expert), "
                                              "faults_<agent>.json (another agent)")
    p.add_argument("--plot", type=Path, help="default: the JSON's path with .png")
    args = p.parse_args()
    slug = "" if args.agent == "expert" else "_" + "".join(c if c.isalnum() else "_" for c in args.agent)
    args.json = args.json or Path(f"benchmarks/results/faults{slug}.json")
    args.plot = args.plot or args.json.with_suffix(".png")
    shielded = args.agent.startswith("shielded:")
    print("| condition | env | success (Wilson 95%) | contact | crash | final err med | min clearance "
          "| target | |" + (" shield flew |" if shielded else ""))
    print("|---|---|---|---|---|---|---|---|---|" + ("---|" if shielded else ""))
    start = time.perf_counter()
    with common.exit_on_error():
        check_agent_name(args.agent)
        rows = run(args.episodes, args.seed, args.workers, args.only, args.agent, args.obs_mode, args.envs)
    wall = time.perf_counter() - start
    print(f"{len(rows)} rows, {args.episodes} episodes each from seed {args.seed}: {wall / 60:.1f} min")
    common.write_result(args.json, {"agent": args.agent, "obs_mode": args.obs_mode, "envs": args.envs,
                                    "episodes": args.episodes,
                                    "seed": args.seed, "wall_seconds": wall, "rows": rows},
                        seeds={"first": args.seed, "episodes": args.episodes}, wall_seconds=wall)
    plot(rows, args.plot)
    print(f"wrote {args.json} and {args.plot}")


if __name__ == "__main__":
    main()
