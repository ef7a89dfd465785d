"""asymmetric: kxr with its left knee locked (welded at its home angle) learns to walk with the curriculum
(the seed's asymmetric robot); unassisted evaluation table and a video."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from spotter.config.tree import checked
from spotter.experiments.common import ExperimentResult, ExperimentSetup, policy_for, policy_note


@dataclass
class Settings(ExperimentSetup):
    robot: str = checked("kxr", help="built-in robot (kxr, jaxon, atlas) or an MJCF/URDF file (default kxr)")
    lock: tuple[str, ...] = checked(("l_knee",), help="joint to lock (repeatable; default l_knee)")
    speed: float = checked(0.15, gt=0, help="forward speed of the evaluation [m/s] (default 0.15)")
    episodes: int = checked(32, gt=0, help="evaluation episodes (default 32)")
    video: bool = checked(True, help="write the MP4 of one episode")
    seed: int = checked(0, help="evaluation seed")
    # one leg's knee locked took longer than the two-legged preset's 2000 iterations of then: the measured gait
    # first met the target at iteration 3900 (docs/results.md)
    iterations: int | None = checked(
        4000, gt=0, help="training budget in PPO iterations when no policy is given (default 4000)"
    )


def run(settings: Settings, out: Path) -> ExperimentResult:
    from spotter.evaluate import evaluate
    from spotter.export import export_onnx
    from spotter.play import play
    from spotter.skills import meets_target
    from spotter.train.checkpoint import load_policy

    lock = tuple(settings.lock) + tuple(j for j in settings.lock_joint if j not in settings.lock)
    ckpt = policy_for(settings, lock_joints=lock)
    policy = load_policy(str(ckpt))
    command = (settings.speed, 0.0, 0.0)
    task = settings.policy_task(policy)
    result = evaluate(policy, policy.robot, task, command, episodes=settings.episodes, seed=settings.seed)
    result["meets_target"] = meets_target(result)
    figures = []
    if settings.video:
        onnx = export_onnx(str(ckpt), str(out / "policy.onnx"))
        play(
            str(onnx),
            episodes=1,
            command=command,
            video=str(out / "walk.mp4"),
            seed=settings.seed,
            heading_gain=settings.heading_gain,
        )
        figures.append("walk.mp4")
    locked = ", ".join(policy.config.robot.lock_joints) or "none"
    row = [
        settings.robot,
        ", ".join(lock),
        result["episodes"],
        result["fall_rate"],
        result["speed_mean"],
        result["speed_cmd"],
        result["success_rate"],
        result["steps_per_s"],
        result["foot_slip_m_per_s"],
        result["swing_clearance_m"],
        result["meets_target"],
    ]
    return ExperimentResult(
        name="asymmetric",
        title=f"{settings.robot} with a locked {', '.join(lock)}: unassisted walking",
        columns=[
            "robot",
            "locked",
            "episodes",
            "fall rate",
            "speed [m/s]",
            "command [m/s]",
            "success",
            "steps/s",
            "foot slip [m/s]",
            "clearance [m]",
            "meets walk target",
        ],
        rows=[row],
        notes=[
            f"{result['episodes']} unassisted episodes of {result['duration_s']:g} s at {settings.speed} m/s; the walk "
            "target: at most 10 % falls and a gait (criteria failed: " + (", ".join(result["failed"]) or "none") + ").",
            f"welded joints (locked and held still by the skill): {locked}",
            policy_note(ckpt, task),
        ],
        figures=figures,
        data={"eval": result, "policy": str(ckpt)},
    )
