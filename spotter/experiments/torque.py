"""torque: walking at the seed's speed, the capture-point controller against the learned policy, compared by
their averaged joint torques (the seed's Fig. 3 and its JAXON figures; definitions in `spotter.torques`).

Both drive the same position actuators; the averages run over the joints both simulate (a learned skill may
weld joints it holds still, e.g. the wrists), from the first to the last second of the walk."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spotter.errors import SpotterError
from spotter.config.tree import checked
from spotter.experiments.common import ExperimentResult, ExperimentSetup, policy_for, policy_note
from spotter.robots import Robot
from spotter.torques import TorqueLog, plot_torques, record_policy_torques, torque_averages


@dataclass
class Settings(ExperimentSetup):
    robot: str = checked("jaxon", help="built-in robot (kxr, jaxon, atlas) or an MJCF/URDF file (default jaxon)")
    speed: float = checked(0.2, gt=0, help="forward speed [m/s] (default 0.2, the seed's)")
    duration: float = checked(10.0, gt=1, help="seconds of walking per controller (default 10)")


SEED_JAXON = {  # the seed's Fig. 3 figures for JAXON [N m]: (total, legs)
    "model-based": (211.55, 207.88),
    "learned": (213.00, 192.85),
}


def baseline_torque_log(robot: Robot, speed: float, duration_s: float) -> tuple[TorqueLog, dict]:
    from spotter.baseline.simulate import log_columns, walk

    result = walk(robot, speed, duration_s, record=True)
    columns = log_columns(robot)
    tau = result.table[:, [columns.index(f"tau_{n}") for n in robot.joint_names]]
    log = TorqueLog(result.table[:, 0], tau, list(robot.joint_names), np.asarray(robot.leg_mask, dtype=bool))
    log.fell_at = result.fall_time_s
    return log, result.to_dict()


def common_joints(a: TorqueLog, b: TorqueLog, start_s: float) -> tuple[TorqueLog, TorqueLog]:
    """Both logs cut to the joints they share (in a's order) and to times from `start_s` on."""
    names = [n for n in a.joint_names if n in b.joint_names]

    def cut(log: TorqueLog) -> TorqueLog:
        cols = [log.joint_names.index(n) for n in names]
        keep = log.time >= start_s
        air = log.airborne[keep] if log.airborne is not None else None
        return TorqueLog(log.time[keep], log.torque[keep][:, cols], names, log.leg_mask[cols], air, log.fell_at)

    return cut(a), cut(b)


def run(settings: Settings, out: Path) -> ExperimentResult:
    from spotter.train.checkpoint import load_policy

    robot = settings.load_robot()
    base_log, base_walk = baseline_torque_log(robot, settings.speed, settings.duration)
    ckpt = policy_for(settings)
    policy = load_policy(str(ckpt))
    learned_log = record_policy_torques(
        policy, policy.robot, settings.policy_task(policy), (settings.speed, 0.0, 0.0), settings.duration
    )
    base_cut, learned_cut = common_joints(base_log, learned_log, start_s=1.0)
    if len(learned_cut.time) == 0 or len(base_cut.time) == 0:
        raise SpotterError("a controller fell within the first second: no torques to compare")
    limit = robot.torque_limit[[list(robot.joint_names).index(n) for n in base_cut.joint_names]]
    avg = {
        "model-based (capture point)": torque_averages(base_cut, limit),
        "learned policy": torque_averages(learned_cut, limit),
    }
    figure = plot_torques(
        {"capture point": base_cut, "learned": learned_cut},
        out / "torques.png",
        f"{settings.robot} walking at {settings.speed} m/s: joint torques",
    )
    falls = {"model-based (capture point)": base_log.fell_at, "learned policy": learned_log.fell_at}
    rows = [
        [
            name,
            a["torque_norm_total"],
            a["torque_norm_legs"],
            a["legs_share"],
            a["torque_abs_total"],
            a["torque_abs_legs"],
            a["legs_saturated_share"],
            a["duration_s"],
            "none" if falls[name] is None else f"at {falls[name]:.1f} s",
        ]
        for name, a in avg.items()
    ]
    (b, lp) = avg.values()
    rows.append(
        [
            "learned / model-based",
            lp["torque_norm_total"] / b["torque_norm_total"],
            lp["torque_norm_legs"] / b["torque_norm_legs"],
            None,
            lp["torque_abs_total"] / b["torque_abs_total"],
            lp["torque_abs_legs"] / b["torque_abs_legs"],
            None,
            None,
            None,
        ]
    )
    notes = [
        f"{settings.robot} walking at {settings.speed} m/s for {settings.duration:g} s; averages from 1 s on over the "
        f"{len(base_cut.joint_names)} joints both controllers simulate ({int(base_cut.leg_mask.sum())} leg joints).",
        "norm = time mean of the Euclidean norm of the joint torque vector; abs = time mean of the sum of absolute "
        "joint torques (N m); legs at the limit: the share of the leg joints' time within 5 % of their torque limit.",
        policy_note(ckpt, settings.policy_task(policy)),
    ]
    if settings.robot == "jaxon":
        notes.append(
            "the seed's JAXON figures (norm, total / legs): model-based {:.2f} / {:.2f} N m, learned {:.2f} / "
            "{:.2f} N m.".format(*SEED_JAXON["model-based"], *SEED_JAXON["learned"])
        )
    return ExperimentResult(
        name="torque",
        title=f"Joint torque: capture-point controller against the learned policy ({settings.robot})",
        columns=[
            "controller",
            "norm total [N m]",
            "norm legs [N m]",
            "legs share",
            "abs total [N m]",
            "abs legs [N m]",
            "legs at the limit",
            "averaged over [s]",
            "fall",
        ],
        rows=rows,
        notes=notes,
        figures=[figure.name],
        data={"averages": avg, "baseline_walk": base_walk, "policy": str(ckpt), "joints": base_cut.joint_names},
    )
