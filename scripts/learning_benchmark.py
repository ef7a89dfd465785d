#!/usr/bin/env python
"""Learning benchmark: a skill (default kxr walk) with the full assistive-force curriculum against plain PPO
(assist.mode none), same rewards, same budget (iterations, hence env steps, or wall time), trained side by side (one
core each), then both evaluated unassisted with the skill's success criteria (walk: 20 s at the evaluation
command; jumps: one episode), at the end of training and at each run's best periodic evaluation.

    .venv/bin/python scripts/learning_benchmark.py --iterations 1500 --seed 3   # train both, then evaluate
    .venv/bin/python scripts/learning_benchmark.py --minutes 30 --skill jump --tag r9
    .venv/bin/python scripts/learning_benchmark.py --iterations 900 -- --set skill.rewards.alive.weight=0.5   # flags for both runs
    .venv/bin/python scripts/learning_benchmark.py --collect RUN_A RUN_B   # only evaluate and tabulate

Prints a Markdown table (wall time, env steps, stage-switch iterations, the first sample count meeting the
target in the periodic unassisted evaluations and plain PPO's over the curriculum's, the final and the best
checkpoint's unassisted evaluation) and writes it as JSON.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from spotter.config.run import recorded_tree  # noqa: E402
from spotter.train.checkpoint import best_checkpoint  # noqa: E402


def train_both(args: argparse.Namespace, runs: Path, train_args: list[str]) -> list[Path]:
    budget = ["--iterations", str(args.iterations)] if args.iterations else ["--minutes", str(args.minutes)]
    procs, dirs = [], []
    for core, assist in enumerate(("learned", "none")):
        name = f"{args.tag}-{args.robot}-{args.skill}-{assist}-s{args.seed}"
        dirs.append(runs / name)
        cmd = [sys.executable, "-m", "spotter.cli", "train", args.skill, "--robot", args.robot]
        cmd += ["--set", f"assist.mode={assist}", *budget, "--threads", "1", "--seed", str(args.seed)]
        cmd += [
            "--set",
            f"eval.every={args.eval_every}",
            "--set",
            "eval.episodes=16",
            "--runs",
            str(runs),
            "--name",
            name,
        ]
        cmd += train_args
        log = open(runs / f"{name}.log", "w")
        procs.append(subprocess.Popen(_on_core(cmd, core), stdout=log, stderr=subprocess.STDOUT))
    for p in procs:
        if p.wait() != 0:
            raise SystemExit(f"training failed; see the logs in {runs}")
    return dirs


def _on_core(cmd: list[str], core: int) -> list[str]:
    """Pin a run to one core where `taskset` exists and the core does, so the two runs do not share one."""
    import os
    import shutil

    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    if shutil.which("taskset") and len(cores) >= 2:
        return ["taskset", "-c", str(cores[core]), *cmd]
    return cmd


def evaluate_all(targets: list[Path], episodes: int) -> list[dict]:
    """`spotter eval` of run folders (their latest checkpoint) or checkpoint files, all at once; JSON beside each."""
    procs = []
    for target in targets:
        out = target / "eval.json" if target.is_dir() else target.with_name(f"{target.stem}-eval.json")
        cmd = [sys.executable, "-m", "spotter.cli", "eval", str(target), "--episodes", str(episodes), "--out", str(out)]
        procs.append((subprocess.Popen(cmd, stdout=subprocess.DEVNULL), out))
    for p, out in procs:
        if p.wait() != 0:
            raise SystemExit(f"evaluation failed: {out}")
    return [json.loads(out.read_text()) for _, out in procs]


def rows(dirs: list[Path], episodes: int) -> list[dict]:
    """Each run's row: its summary, its final evaluation and that of its best evaluated checkpoint (if another)."""
    summaries = {run: json.loads((run / "summary.json").read_text()) for run in dirs}
    best = {}  # run -> (its best evaluated checkpoint, that evaluation), or (run, None) where that is its end
    for run in dirs:
        ckpt, periodic = best_checkpoint(run)
        ended_there = periodic is None or periodic["iteration"] == summaries[run]["iterations"]
        best[run] = (run, None) if ended_there else (ckpt, periodic)
    targets = list(dirs) + [ckpt for ckpt, periodic in best.values() if periodic is not None]
    results = dict(zip(targets, evaluate_all(targets, episodes)))
    out = []
    for run in dirs:
        summary = summaries[run]
        config = recorded_tree(run)
        switches = {s["stage"]: s["iteration"] for s in summary["switches"]}
        first = summary.get("first_success")
        ckpt, periodic = best[run]
        out.append(
            {
                "run": run.name,
                "skill": results[run]["skill"],
                "assist": config["curriculum"].get("mode") or config["assist"]["mode"],  # older runs: the curriculum's
                "wall_min": round(summary["wall_s"] / 60, 1),
                "env_steps": summary["env_steps"],
                "iterations": summary["iterations"],
                "stage2_it": switches.get(2),
                "stage3_it": switches.get(3),
                "first_target_env_steps": first["env_steps"] if first else None,
                "first_target_it": first["iteration"] if first else None,
                "final": _metrics(results[run]),
                "best_it": periodic["iteration"] if periodic else summary["iterations"],
                "best": _metrics(results[ckpt]),
            }
        )
    return out


def _metrics(result: dict) -> dict:
    keys = ("fall_rate", "success_rate", "speed_mean", "speed_cmd", "steps_per_s", "foot_slip_m_per_s")
    keys += ("swing_clearance_m", "failed", "high_freq_share", "apex_rise_mean_m", "apex_rise_cmd_m")
    keys += ("landed_yaw_error_deg",)
    out = {k: result[k] for k in keys if k in result}
    return out | {"meets_target": result.get("meets_target", result.get("meets_walk_target"))}


def ratio(rows: list[dict]) -> str:
    """Plain PPO's first sample count meeting the target over the curriculum's ('> x' if plain PPO never met it)."""
    learned, plain = rows
    if not learned["first_target_env_steps"]:
        return "-" if not plain["first_target_env_steps"] else "< 1"
    if not plain["first_target_env_steps"]:
        return f"> {plain['env_steps'] / learned['first_target_env_steps']:.2f}"
    return f"{plain['first_target_env_steps'] / learned['first_target_env_steps']:.2f}"


def _skill_cell(m: dict, walk: bool) -> str:
    """The skill's own column: walk speed / command; jump apex rise / command (and the landed yaw error)."""
    if walk:  # a walk counts only with its gait beside it
        failed = (", ".join(m["failed"]) or "none") if "failed" in m else "-"
        slip = m.get("foot_slip_m_per_s")
        return (
            f"{m['speed_mean']:.3f} / {m['speed_cmd']:.2f}, {m['steps_per_s']:.1f} steps/s, slip "
            f"{'-' if slip is None else format(slip, '.3f')} m/s, unmet: {failed}"
        )
    yaw = m.get("landed_yaw_error_deg")
    return f"{m['apex_rise_mean_m']:.3f} / {m['apex_rise_cmd_m']:.3f}" + ("" if yaw is None else f", {yaw:.0f} deg")


def _eval_cell(m: dict, walk: bool) -> str:
    return (
        f"{m['fall_rate']:.0%} falls, {m['success_rate']:.0%} success, {_skill_cell(m, walk)}, met {m['meets_target']}"
    )


def table(rows: list[dict]) -> str:
    walk = "steps_per_s" in rows[0]["final"]  # a walk's evaluation has gait figures, a jump's has none
    unit = "speed / cmd [m/s]" if walk else "apex rise / cmd [m]"
    head = (
        "| assist | wall [min] | env steps | stage 2 / 3 at it. | first meets target at (it.) | "
        f"final eval ({unit}) | best evaluated checkpoint (it.: eval) |"
    )
    lines = [head, "|" + "---|" * 7]
    for r in rows:
        first = (
            f"{r['first_target_env_steps']:,} ({r['first_target_it']})"
            if r["first_target_env_steps"]
            else "not reached"
        )
        stages = f"{r['stage2_it'] or '-'} / {r['stage3_it'] or '-'}"
        lines.append(
            f"| {r['assist']} | {r['wall_min']} | {r['env_steps']:,} | {stages} | {first} | "
            f"{_eval_cell(r['final'], walk)} | {r['best_it']}: {_eval_cell(r['best'], walk)} |"
        )
    if len(rows) == 2:
        lines.append(f"\nplain PPO's samples to the target over the curriculum's: {ratio(rows)}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    budget = ap.add_mutually_exclusive_group()
    budget.add_argument("--iterations", type=int, help="budget of each run in PPO iterations (the same env steps)")
    budget.add_argument("--minutes", type=float, default=45.0, help="wall-time budget of each run (default 45)")
    ap.add_argument("--robot", default="kxr")
    ap.add_argument("--skill", default="walk")
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--tag", default="bench")
    ap.add_argument("--seed", type=int, default=0, help="training seed of both runs")
    ap.add_argument("--eval-every", type=int, default=20, help="iterations between the periodic evaluations")
    ap.add_argument("--episodes", type=int, default=32, help="final unassisted evaluation episodes")
    ap.add_argument("--collect", nargs=2, metavar="RUN", help="skip training: evaluate these two run folders")
    ap.add_argument("train_args", nargs="*", help="after --: more `spotter train` flags for both runs")
    args = ap.parse_args()
    runs = Path(args.runs)
    runs.mkdir(parents=True, exist_ok=True)
    dirs = [Path(d) for d in args.collect] if args.collect else train_both(args, runs, args.train_args)
    table_rows = rows(dirs, args.episodes)
    print(table(table_rows))
    name = dirs[0].name.removesuffix("-learned").replace("-learned-", "-")
    (runs / f"{name}-table.json").write_text(json.dumps(table_rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
