"""`spotter play`: replay a policy in a fresh MuJoCo simulation through the deployment (ONNX) runner."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from spotter.cli.args import add_episode_args, add_heading_gain_arg, check_command, positive, print_result, seed


def command_ranges(policy: str) -> tuple[str, list[str], list[float], list[float]] | None:
    """The skill, command names and trained command range of an ONNX file, run folder (checked as eval checks it)
    or checkpoint; None for an export from before the ranges were recorded."""
    path = Path(policy)
    if path.suffix == ".onnx":
        if not path.is_file():
            return None  # `play` says it is missing
        from spotter.deploy import read_metadata

        meta = read_metadata(path)
        if "command_low" not in meta:
            return None
        return meta["skill"], meta["command_names"], meta["command_low"], meta["command_high"]
    from spotter.train.checkpoint import policy_config

    task = policy_config(policy).skill
    return task.name, list(task.command_names), list(task.command_low), list(task.command_high)


def cmd_play(args: argparse.Namespace) -> int:
    from spotter.files import require_writable
    from spotter.play import play

    if args.video:
        require_writable(args.video, "--video")
    if args.command or Path(args.policy).is_dir():  # a run folder is checked even without --command
        ranges = command_ranges(args.policy)
        if args.command and ranges is not None:
            check_command(args.command, *ranges)
    result = play(
        args.policy,
        episodes=args.episodes,
        duration_s=args.duration,
        command=args.command,
        sim_dt=args.sim_dt,
        latency=args.latency,
        video=args.video,
        viewer=args.viewer,
        seed=args.seed,
        heading_gain=args.heading_gain,
    )
    if args.json:
        print(json.dumps(result, indent=2, default=float))
    else:
        print_result(result)
        if args.video:
            print(f"wrote {args.video}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("play", help="replay a policy in a fresh MuJoCo simulation through the ONNX runner")
    p.add_argument("policy", help="ONNX file, run folder or checkpoint")
    add_episode_args(p, episodes=1)
    p.add_argument("--sim-dt", type=positive(float), help="physics timestep [s] (sim-to-sim check)")
    p.add_argument(
        "--latency", type=positive(int, allow_zero=True), default=0, help="delay the targets by this many control steps"
    )
    p.add_argument("--video", metavar="MP4", help="render the first episode offscreen to this MP4")
    p.add_argument("--viewer", action="store_true", help="open MuJoCo's interactive viewer (needs a display)")
    p.add_argument("--seed", type=seed, default=0)
    add_heading_gain_arg(p)
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=cmd_play)
