"""asymmetric: kxr with its left knee locked (welded at its home angle) learns to walk with the curriculum
(the seed's asymmetric robot); unassisted evaluation table and a video."""

from __future__ import annotations

import argparse
from pathlib import Path

from spotter.experiments.common import ExperimentResult, policy_for
from spotter.robot_args import add_robot_args


def run(args: argparse.Namespace, out: Path) -> ExperimentResult:
    from spotter.evaluate import evaluate
    from spotter.export import export_onnx
    from spotter.play import play
    from spotter.train.checkpoint import load_policy
    from spotter.train.trainer import meets_target

    lock = tuple(args.lock or ["l_knee"])
    ckpt = policy_for(args, lock_joints=lock)
    policy = load_policy(str(ckpt))
    command = (args.speed, 0.0, 0.0)
    result = evaluate(policy, policy.robot, policy.task, command, episodes=args.episodes, seed=args.seed)
    result["meets_target"] = meets_target(result)
    figures = []
    if args.video:
        onnx = export_onnx(str(ckpt), str(out / "policy.onnx"))
        play(str(onnx), episodes=1, command=command, video=str(out / "walk.mp4"), seed=args.seed)
        figures.append("walk.mp4")
    locked = ", ".join(policy.config.robot.lock_joints) or "none"
    row = [
        args.robot,
        ", ".join(lock),
        result["episodes"],
        result["fall_rate"],
        result["speed_mean"],
        result["speed_cmd"],
        result["success_rate"],
        result["steps_per_s"],
        result["meets_target"],
    ]
    return ExperimentResult(
        name="asymmetric",
        title=f"{args.robot} with a locked {', '.join(lock)}: unassisted walking",
        columns=[
            "robot",
            "locked",
            "episodes",
            "fall rate",
            "speed [m/s]",
            "command [m/s]",
            "success",
            "steps/s",
            "meets walk target",
        ],
        rows=[row],
        notes=[
            f"{result['episodes']} unassisted episodes of {result['duration_s']:g} s at {args.speed} m/s; the issue's bar: "
            "at most 20 % falls.",
            f"welded joints (locked and held still by the skill): {locked}",
            f"policy: {ckpt}",
        ],
        figures=figures,
        data={"eval": result, "policy": str(ckpt)},
    )


def add_args(p: argparse.ArgumentParser) -> None:
    add_robot_args(p, default="kxr", lock=False)
    p.add_argument("--lock", action="append", default=None, metavar="JOINT", help="joint to lock (default l_knee)")
    p.add_argument("--speed", type=float, default=0.15, help="forward speed of the evaluation [m/s] (default 0.15)")
    p.add_argument("--episodes", type=int, default=32)
    p.add_argument("--no-video", dest="video", action="store_false", help="skip the MP4")
    p.add_argument("--seed", type=int, default=0)
