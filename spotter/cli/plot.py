"""`spotter plot`: PNGs of a run's assistive-force trend and learning curves (and its joint torques)."""

from __future__ import annotations

import argparse
from pathlib import Path

from spotter.cli.args import command, positive


def cmd_plot(args: argparse.Namespace) -> int:
    from spotter.plot import plot_run, plot_run_torques

    paths = plot_run(Path(args.run))
    if args.torques:
        paths += plot_run_torques(Path(args.run), args.command, args.duration, args.checkpoint)
    for path in paths:
        print(f"wrote {path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="PNGs of the assistive-force trend and learning curves of a run")
    p.add_argument("run", help="run folder")
    p.add_argument(
        "--torques",
        action="store_true",
        help="also roll the latest policy out once, unassisted, and plot its joint torques per joint group",
    )
    p.add_argument("--command", type=command, help="command of that episode (default: the run's evaluation one)")
    p.add_argument("--duration", type=positive(float), help="seconds of that episode (default: the skill's)")
    p.add_argument("--checkpoint", help="the checkpoint to roll out (default: the run's latest)")
    p.set_defaults(func=cmd_plot)
