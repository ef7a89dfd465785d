#!/usr/bin/env python
"""Learning benchmark: a skill (default kxr walk) with the full assistive-force curriculum against plain PPO
(--assist none), same rewards, same wall-time budget, trained side by side (one core each), then both evaluated
unassisted with the skill's success criteria (walk: 20 s at the evaluation command; jumps: one episode).

    .venv/bin/python scripts/learning_benchmark.py --minutes 45            # train both, then evaluate
    .venv/bin/python scripts/learning_benchmark.py --minutes 30 --skill jump --tag r9
    .venv/bin/python scripts/learning_benchmark.py --collect RUN_A RUN_B   # only evaluate and tabulate

Prints a Markdown table (wall time, env steps, stage-switch iterations, first sample count meeting the walk
target in the periodic unassisted evaluations, final unassisted eval) and writes it as JSON.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path


def train_both(minutes: float, runs: Path, tag: str, robot: str, skill: str, seed: int = 0) -> list[Path]:
    procs, dirs = [], []
    for assist in ("learned", "none"):
        name = f"{tag}-{robot}-{skill}-{assist}"
        dirs.append(runs / name)
        log = open(runs / f"{name}.log", "w")
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "spotter.cli",
                    "train",
                    "--robot",
                    robot,
                    "--skill",
                    skill,
                    "--assist",
                    assist,
                    "--minutes",
                    str(minutes),
                    "--threads",
                    "1",
                    "--eval-every",
                    "60",
                    "--eval-episodes",
                    "16",
                    "--runs",
                    str(runs),
                    "--name",
                    name,
                    "--seed",
                    str(seed),
                ],
                stdout=log,
                stderr=subprocess.STDOUT,
            )
        )
    for p in procs:
        if p.wait() != 0:
            raise SystemExit(f"training failed; see the logs in {runs}")
    return dirs


def evaluate_run(run: Path, episodes: int) -> dict:
    out = subprocess.run(
        [sys.executable, "-m", "spotter.cli", "eval", str(run), "--episodes", str(episodes), "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout)


def row(run: Path, final: dict) -> dict:
    summary = json.loads((run / "summary.json").read_text())
    config = json.loads((run / "config.json").read_text())
    switches = {s["stage"]: s["iteration"] for s in summary["switches"]}
    first = summary.get("first_success")
    out = {
        "run": run.name,
        "skill": final["skill"],
        "assist": config["curriculum"]["mode"],
        "wall_min": round(summary["wall_s"] / 60, 1),
        "env_steps": summary["env_steps"],
        "iterations": summary["iterations"],
        "stage2_it": switches.get(2),
        "stage3_it": switches.get(3),
        "first_target_env_steps": first["env_steps"] if first else None,
        "fall_rate": final["fall_rate"],
        "success_rate": final["success_rate"],
        "meets_target": final.get("meets_target", final.get("meets_walk_target")),
    }
    keys = ("speed_mean", "speed_cmd", "steps_per_s", "apex_rise_mean_m", "apex_rise_cmd_m", "landed_yaw_error_deg")
    return out | {k: final[k] for k in keys if k in final}


def _skill_cells(r: dict) -> tuple[str, str]:
    """The skill's own columns: walk speed and steps per second; jump apex rise; spin jump landed yaw error."""
    if r["skill"].startswith("walk"):
        return f"{r['speed_mean']:.3f} / {r['speed_cmd']:.2f}", f"{r['steps_per_s']:.2f}"
    yaw = r.get("landed_yaw_error_deg")
    return f"{r['apex_rise_mean_m']:.3f} / {r['apex_rise_cmd_m']:.3f}", "-" if yaw is None else f"{yaw:.0f}"


def table(rows: list[dict]) -> str:
    walk = rows[0]["skill"].startswith("walk")
    extra = "speed / cmd [m/s] | steps/s" if walk else "apex rise / cmd [m] | landed yaw error [deg]"
    head = (
        "| assist | wall [min] | env steps | stage 2 / 3 at it. | first meets target at | fall rate | success | "
        f"{extra} | meets target |"
    )
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        first = f"{r['first_target_env_steps']:,}" if r["first_target_env_steps"] else "not reached"
        a, b = _skill_cells(r)
        lines.append(
            f"| {r['assist']} | {r['wall_min']} | {r['env_steps']:,} | {r['stage2_it']} / {r['stage3_it']} | "
            f"{first} | {r['fall_rate']:.0%} | {r['success_rate']:.0%} | {a} | {b} | {r['meets_target']} |"
        )
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=45.0, help="wall-time budget of each run")
    ap.add_argument("--robot", default="kxr")
    ap.add_argument("--skill", default="walk")
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--tag", default="bench")
    ap.add_argument("--seed", type=int, default=0, help="training seed of both runs")
    ap.add_argument("--episodes", type=int, default=32, help="final unassisted evaluation episodes")
    ap.add_argument("--collect", nargs=2, metavar="RUN", help="skip training: evaluate these two run folders")
    args = ap.parse_args()
    runs = Path(args.runs)
    runs.mkdir(parents=True, exist_ok=True)
    dirs = (
        [Path(d) for d in args.collect]
        if args.collect
        else train_both(args.minutes, runs, args.tag, args.robot, args.skill, args.seed)
    )
    rows = [row(d, evaluate_run(d, args.episodes)) for d in dirs]
    print(table(rows))
    (runs / f"{args.tag}-{args.robot}-{args.skill}-table.json").write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
