#!/usr/bin/env python
"""Seed sweep: one preset trained on several seeds (a few at a time, one core each), then how many met the skill's
target in their periodic unassisted evaluations, and the samples to the first that did (median and worst).

    .venv/bin/python scripts/seed_sweep.py walk/kxr --seeds 0-9             # train seeds 0..9, two at a time
    .venv/bin/python scripts/seed_sweep.py walk --robot FILE --seeds 0,1,2 --parallel 3 -- --set eval.every=100
    .venv/bin/python scripts/seed_sweep.py --collect runs/sweep/walk-kxr-s*   # only tabulate existing run folders

A seed counts as met when any periodic evaluation met the target (`meets_target` in the run's evals.jsonl); its
samples to target are that evaluation's env steps. Prints a Markdown table and, with --json, writes it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import IO

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def parse_seeds(text: str) -> list[int]:
    """'0-9', '0,2,5' or '0-2,7' as a sorted list of distinct seeds."""
    seeds: set[int] = set()
    for part in text.split(","):
        lo, _, hi = part.strip().partition("-")
        if not lo.isdigit() or (hi and not hi.isdigit()):
            raise ValueError(f"--seeds takes numbers and ranges such as 0-9 or 0,2,5, got {text!r}")
        seeds.update(range(int(lo), int(hi or lo) + 1))
    if not seeds:
        raise ValueError("--seeds names no seed")
    return sorted(seeds)


def run_summary(run: Path) -> dict:
    """What a run folder's periodic evaluations say: the first that met the target, how many did, the last."""
    evals_file = run / "evals.jsonl"
    if not evals_file.is_file():
        raise SystemExit(f"seed_sweep: {run} has no evals.jsonl (not a run folder, or no periodic evaluation yet)")
    evals = [json.loads(line) for line in evals_file.read_text().splitlines() if line.strip()]
    config = run / "config.toml"
    seed = tomllib.loads(config.read_text()).get("seed") if config.is_file() else None
    # runs from before the key's rename recorded it as meets_walk_target (as `best_checkpoint` reads them)
    met = [e for e in evals if e.get("meets_target", e.get("meets_walk_target"))]
    first = met[0] if met else None
    last = evals[-1] if evals else {}
    return {
        "run": str(run),
        "seed": seed,
        "evaluations": len(evals),
        "met": len(met),
        "first_iteration": first["iteration"] if first else None,
        "first_env_steps": first["env_steps"] if first else None,
        "first_wall_min": round(first["wall_s"] / 60, 1) if first and "wall_s" in first else None,
        "last_iteration": last.get("iteration"),
        "last_failed": last.get("failed", []),
    }


def tabulate(rows: list[dict]) -> tuple[str, dict]:
    """The Markdown table of the runs and the sweep's summary (seeds met, median and worst samples to target)."""
    firsts = [r["first_env_steps"] for r in rows if r["first_env_steps"] is not None]
    summary = {
        "seeds": len(rows),
        "met": len(firsts),
        "median_env_steps_to_target": statistics.median(firsts) if firsts else None,
        "worst_env_steps_to_target": max(firsts) if firsts else None,
    }
    lines = [
        "| run | seed | met the target | first at iteration | env steps (M) | evaluations met | last evaluation failed |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        first = r["first_env_steps"]
        lines.append(
            f"| {Path(r['run']).name} | {r['seed']} | {'yes' if first is not None else 'no'} | {r['first_iteration'] or '-'} | "
            f"{'-' if first is None else f'{first / 1e6:.2f}'} | {r['met']} of {r['evaluations']} | "
            f"{', '.join(r['last_failed']) or '-'} |"
        )
    med, worst = summary["median_env_steps_to_target"], summary["worst_env_steps_to_target"]
    lines.append("")
    lines.append(
        f"{summary['met']} of {summary['seeds']} seeds met the target"
        + (f"; samples to the first: median {med / 1e6:.2f} M, worst {worst / 1e6:.2f} M" if firsts else "")
    )
    return "\n".join(lines), summary


def train(args: argparse.Namespace, seeds: list[int], extra: list[str]) -> list[Path]:
    """Train every seed, `--parallel` at a time, each with one simulation thread; returns the run folders."""
    runs = Path(args.runs)
    runs.mkdir(parents=True, exist_ok=True)
    label = args.preset.replace("/", "-") + (f"-{Path(args.robot).stem}" if args.robot else "")
    queue = [(seed, runs / f"{label}-s{seed}") for seed in seeds]
    running: list[tuple[subprocess.Popen, Path, IO]] = []
    done: list[Path] = []
    while queue or running:
        while queue and len(running) < args.parallel:
            seed, folder = queue.pop(0)
            cmd = [sys.executable, "-m", "spotter.cli", "train", args.preset, "--seed", str(seed), "--threads", "1"]
            cmd += (["--robot", args.robot] if args.robot else []) + ["--runs", str(runs), "--name", folder.name]
            log = open(runs / f"{folder.name}.log", "w")
            running.append((subprocess.Popen(cmd + extra, stdout=log, stderr=subprocess.STDOUT), folder, log))
        time.sleep(1.0)
        for entry in list(running):
            proc, folder, log = entry
            if proc.poll() is not None:
                running.remove(entry)
                log.close()
                if proc.returncode != 0:
                    raise SystemExit(f"seed_sweep: the training of {folder.name} failed; see {folder}.log")
                done.append(folder)
    return sorted(done)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = argv[argv.index("--") + 1 :] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("preset", nargs="?", help="SKILL or SKILL/NAME, as `spotter train` takes it")
    parser.add_argument("--robot", help="a built-in robot or a robot file (default: the preset's)")
    parser.add_argument("--seeds", default="0-4", help="e.g. 0-9 or 0,2,5 (default 0-4)")
    parser.add_argument("--parallel", type=int, default=2, help="trainings at a time, one core each (default 2)")
    parser.add_argument("--runs", default="runs/sweep", help="parent folder of the run folders")
    parser.add_argument("--collect", nargs="+", metavar="RUN", help="only tabulate these run folders")
    parser.add_argument("--json", metavar="FILE", help="also write the rows and the summary as JSON")
    args = parser.parse_args(argv)
    if args.parallel < 1:
        parser.error(f"--parallel must be at least 1, got {args.parallel}")
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as err:
        parser.error(str(err))
    if args.collect:
        folders = [Path(p) for p in args.collect]
    elif args.preset:
        folders = train(args, seeds, extra)
    else:
        parser.error("give a preset to train, or --collect RUN ...")
    rows = sorted((run_summary(f) for f in folders), key=lambda r: (r["seed"] is None, r["seed"]))
    table, summary = tabulate(rows)
    print(table)
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "summary": summary}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
