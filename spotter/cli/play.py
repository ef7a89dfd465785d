"""`spotter play`: replay a policy in a fresh MuJoCo simulation through the deployment (ONNX) runner."""

from __future__ import annotations

import argparse
import json

from spotter.cli.args import add_episode_args, add_heading_gain_arg, positive, print_result


def cmd_play(args: argparse.Namespace) -> int:
    from spotter.play import play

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
    p.add_argument("--seed", type=int, default=0)
    add_heading_gain_arg(p)
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=cmd_play)
