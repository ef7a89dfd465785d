"""Push survival of the capture-point baseline: directions x push times spread over one step period.

    .venv/bin/python scripts/baseline_push_benchmark.py [--robot jaxon] [--speed 0.2] [--force 500] \
        [--times 8] [--json pushes.json] [--txt pushes.txt]

Each cell is one walk from the home pose, pushed once on the torso (0.1 s) at the given time, simulated for
`--after` seconds more; it survives when the robot has not fallen by then. Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from spotter.baseline.simulate import Push, walk
from spotter.baseline.walker import CapturePointWalker
from spotter.robots import load_robot

DIRECTIONS = {"backward": ((-1.0, 0.0), ""), "forward": ((1.0, 0.0), ""), "swing": ((0.0, 0.0), "swing")}
DIRECTIONS["support"] = ((0.0, 0.0), "support")


def push_times(first: float, period: float, count: int) -> list[float]:
    """`count` push onsets spread evenly over one step period from `first`, on the control grid (20 ms)."""
    return [round(first + i * period / count, 2) for i in range(count)]


def run_cell(robot, speed: float, direction: str, start: float, args: argparse.Namespace) -> dict:
    vector, towards = DIRECTIONS[direction]
    push = Push(args.force, start, args.push_duration, vector if not towards else (-1.0, 0.0), "torso", towards)
    r = walk(robot, speed, start + args.after, pushes=(push,))
    return {
        "direction": direction,
        "start_s": start,
        "survived": not r.falls,
        "fall_time_s": r.fall_time_s,
        "adjustments": r.footstep_adjustments,
        "shortened": r.shortened_steps,
        "falling_detected": r.falling_detected,
        "push_world_direction": r.pushes[0]["direction"],
        "real_time_factor": round(r.real_time_factor, 1),
    }


def markdown(cells: list[dict], directions: list[str], times: list[float]) -> str:
    head = "| direction | " + " | ".join(f"{t:.2f} s" for t in times) + " | survived |"
    lines = [head, "|" + "---|" * (len(times) + 2)]
    for name in directions:
        row = [c for c in cells if c["direction"] == name]
        marks = ["ok" if c["survived"] else f"fell {c['fall_time_s']:.2f}" for c in row]
        lines.append(f"| {name} | " + " | ".join(marks) + f" | {sum(c['survived'] for c in row)}/{len(row)} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robot", default="jaxon")
    ap.add_argument("--speed", type=float, default=0.2)
    ap.add_argument("--force", type=float, default=500.0)
    ap.add_argument("--push-duration", type=float, default=0.1)
    ap.add_argument("--first", type=float, default=5.0, help="first push onset [s]")
    ap.add_argument("--times", type=int, default=8, help="push onsets over one step period")
    ap.add_argument("--after", type=float, default=5.0, help="seconds simulated after each push onset")
    ap.add_argument("--directions", default="backward,swing,support", help=f"from {','.join(DIRECTIONS)}")
    ap.add_argument("--json", help="write the cells here")
    ap.add_argument("--txt", help="write the Markdown table here")
    args = ap.parse_args()
    robot = load_robot(args.robot, lock=[])
    period = CapturePointWalker(robot).config.step_time
    times = push_times(args.first, period, args.times)
    directions = args.directions.split(",")
    t0 = time.perf_counter()
    cells = [run_cell(robot, args.speed, name, t, args) for name in directions for t in times]
    wall = time.perf_counter() - t0
    table = markdown(cells, directions, times)
    title = (
        f"{robot.name} at {args.speed} m/s, {args.force:.0f} N for {args.push_duration} s on the torso, "
        f"push onsets over one step period ({period:.3f} s), {args.after} s simulated after each; {wall:.0f} s wall"
    )
    print(title + "\n\n" + table)
    if args.json:
        Path(args.json).write_text(json.dumps({"setup": title, "cells": cells}, indent=1) + "\n")
    if args.txt:
        Path(args.txt).write_text(title + "\n\n" + table + "\n")


if __name__ == "__main__":
    main()
