"""`spotter robots check`: what an import inferred and whether the robot stands in its home pose under PD.

The stand test holds every joint at its home angle with the robot's own servos for 5 s, unassisted, and
watches what ends a training episode (the torso below 60 % of its home height or tilted 60 deg, a body other
than the feet on the floor) plus what makes a home pose useless although it does not fall (sinking, tilting,
joints pressed against their limits). Then 1 s of small random joint targets, as a first policy explores, must
not make the simulation diverge (light links under stiff gains at a long timestep do). Training and
benchmarking run it first, so that a robot that cannot stand stops with the reason instead of training on
episodes that end at once.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.gait import cadence_band
from spotter.robots.robot import Robot, home_data, ours

STAND_SECONDS = 5.0
FALL_HEIGHT = 0.6  # as the skills' episodes: torso below this share of its home height
FALL_UP_Z = 0.5  # torso z axis's world-z component (60 deg of tilt)
SINK_SHARE = 0.15  # standing ends more than this share below the home torso height: it sinks
TILT_DEG = 20.0  # standing ends tilted more than this: it leans
LIMIT_MARGIN = 0.02  # a joint within this share of its range from a limit is at the limit
MOVE_SECONDS = 1.0
MOVE_STD = 0.15  # [rad] random target offsets: the walk's action scale 0.5 x its initial exploration std 0.3
MAX_JOINT_VELOCITY = 200.0  # [rad/s] as EnvConfig.max_joint_velocity: beyond it a simulation has diverged


@dataclass
class StandResult:
    stands: bool
    seconds: float  # how long it stood before the first episode-ending event (STAND_SECONDS if none)
    reasons: list[str] = field(default_factory=list)  # why it does not stand
    torso_drop: float = 0.0  # share of the home torso height lost at the end
    tilt_deg: float = 0.0  # torso tilt at the end
    joints_at_limits: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        if self.stands:
            return (
                f"stands {STAND_SECONDS:g} s in its home pose under PD (torso {self.torso_drop:.0%} lower, "
                f"tilt {self.tilt_deg:.1f} deg)"
            )
        return f"does not stand {STAND_SECONDS:g} s in its home pose under PD: {'; '.join(self.reasons)}"


def _direction(up: np.ndarray) -> str:
    """Which way a torso whose z axis is `up` (world frame; the robot faces +x at home) leans."""
    x, y = float(up[0]), float(up[1])
    if abs(x) >= abs(y):
        return "forward" if x > 0 else "backward"
    return "to its left" if y > 0 else "to its right"


def _at_limits(robot: Robot, q: np.ndarray) -> list[str]:
    lo, hi = robot.joint_range[:, 0], robot.joint_range[:, 1]
    margin = LIMIT_MARGIN * (hi - lo)
    pressed = (q <= lo + margin) | (q >= hi - margin)
    return [robot.joint_names[i] for i in np.flatnonzero(pressed)]


def _floor_toucher(robot: Robot, data: mujoco.MjData) -> str | None:
    """The first body other than the feet that touches the floor."""
    m = robot.model
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, ours("floor"))
    for c in data.contact[: data.ncon]:
        if floor in (c.geom1, c.geom2):
            other = c.geom2 if c.geom1 == floor else c.geom1
            body = int(m.geom_bodyid[other])
            if body not in robot.foot_bodies:
                return mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body)
    return None


def stand_test(robot: Robot, seconds: float = STAND_SECONDS) -> StandResult:
    """Hold the home pose with the robot's PD servos, unassisted, and say whether and why not it stands."""
    m, d = robot.model, home_data(robot.model, forward=False)
    d.ctrl[:] = robot.home_joint_pos
    mujoco.mj_forward(m, d)
    torso = robot.torso_body
    z_home = float(d.xpos[torso][2])
    contacts = [robot.sensor(n) for n in ("foot_left_contacts", "foot_right_contacts", "robot_contacts")]
    reasons: list[str] = []
    stood = seconds
    steps = round(seconds / m.opt.timestep)
    for k in range(steps):
        mujoco.mj_step(m, d)
        t = (k + 1) * m.opt.timestep
        if _diverged(robot, d):
            reasons.append(f"the simulation diverges at {t:.2f} s (gains too stiff for the timestep?)")
            stood = t
            break
        if (warning := mujoco_warning(d)) is not None:
            reasons.append(f"MuJoCo warns at {t:.2f} s: {warning}")
            stood = t
            break
        up = d.xmat[torso].reshape(3, 3)[:, 2]
        feet = sum(float(d.sensordata[s][0]) for s in contacts[:2])
        if up[2] < FALL_UP_Z:
            reasons.append(f"falls {_direction(up)} at {t:.2f} s")
        elif d.xpos[torso][2] < FALL_HEIGHT * z_home:  # low: a fall if it also leans, else a collapse
            if up[2] < np.cos(np.radians(TILT_DEG)):
                reasons.append(f"falls {_direction(up)} at {t:.2f} s")
            else:
                reasons.append(f"sinks to the floor at {t:.2f} s (torso below {FALL_HEIGHT:.0%} of its home height)")
        elif float(d.sensordata[contacts[2]][0]) > feet:
            body = _floor_toucher(robot, d)
            reasons.append(f"{body!r} touches the floor at {t:.2f} s" if body else f"touches the floor at {t:.2f} s")
        if reasons:
            stood = t
            break
    q = d.qpos[robot.qpos_adr]
    drop = 1.0 - float(d.xpos[torso][2]) / z_home if np.isfinite(d.xpos[torso][2]) else 1.0
    up = d.xmat[torso].reshape(3, 3)[:, 2]
    tilt = float(np.degrees(np.arccos(np.clip(up[2], -1.0, 1.0)))) if np.all(np.isfinite(up)) else 180.0
    if not reasons:
        if drop > SINK_SHARE:
            reasons.append(f"sinks: the torso ends {drop:.0%} below its home height (servos too weak?)")
        if tilt > TILT_DEG:
            reasons.append(f"leans {_direction(up)} by {tilt:.0f} deg")
    limits = _at_limits(robot, q) if np.all(np.isfinite(q)) else []
    if limits and reasons:
        reasons.append(f"joints at their limits: {', '.join(limits[:8])}")
    if not reasons and (t := _diverges_moving(robot)) is not None:
        reasons.append(
            f"the simulation diverges {t:.2f} s into small random joint targets (light links under stiff gains at "
            'this timestep: add joint "armature" in the config\'s actuators, lower kp, or a smaller "timestep")'
        )
    return StandResult(not reasons, stood, reasons, round(drop, 4), round(tilt, 2), limits)


# MuJoCo's warnings that mean the physics is wrong (not only slow): each fails the stand check, with its text
_BAD_WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQACC: "Nan, Inf or huge value in QACC: the simulation is unstable",
    mujoco.mjtWarning.mjWARN_BADQVEL: "Nan, Inf or huge value in QVEL: the simulation is unstable",
    mujoco.mjtWarning.mjWARN_BADQPOS: "Nan, Inf or huge value in QPOS: the simulation is unstable",
    mujoco.mjtWarning.mjWARN_BADCTRL: "Nan, Inf or huge value in CTRL",
    mujoco.mjtWarning.mjWARN_CONTACTFULL: "too many contacts: the contact buffer is full",
    mujoco.mjtWarning.mjWARN_CNSTRFULL: "too many constraints: the constraint buffer is full",
}


def mujoco_warning(d: mujoco.MjData) -> str | None:
    """The first warning MuJoCo has raised on `d` that makes its physics untrustworthy, None if none."""
    for kind, text in _BAD_WARNINGS.items():
        if d.warning[kind].number > 0:
            return text
    return None


def _diverged(robot: Robot, d: mujoco.MjData) -> bool:
    return not np.all(np.isfinite(d.qpos)) or np.abs(d.qvel[robot.dof_adr]).max() > MAX_JOINT_VELOCITY


def _diverges_moving(robot: Robot, seconds: float = MOVE_SECONDS) -> float | None:
    """When (s) the simulation diverges under random joint targets about home, slewed at the servo speed; None if
    it does not."""
    m, d = robot.model, home_data(robot.model, forward=False)
    rng = np.random.default_rng(0)
    lo, hi = robot.joint_range[:, 0], robot.joint_range[:, 1]
    target = robot.home_joint_pos.copy()
    step = robot.velocity_limit * robot.control_dt
    for k in range(round(seconds / robot.control_dt)):
        desired = np.clip(robot.home_joint_pos + MOVE_STD * rng.standard_normal(robot.nu), lo, hi)
        target = target + np.clip(desired - target, -step, step)
        d.ctrl[:] = target
        mujoco.mj_step(m, d, nstep=robot.config.substeps)
        if _diverged(robot, d) or mujoco_warning(d) is not None:
            return (k + 1) * robot.control_dt
    return None


def require_standing(robot: Robot, source: str) -> None:
    """A SpotterError with the reason when the robot cannot stand in its home pose (training would be garbage)."""
    result = stand_test(robot)
    if not result.stands:
        raise SpotterError(
            f"robot {robot.name} {result.summary()}; see `spotter robots check {source}` and give home angles or "
            "gains in --robot-config"
        )


def config_for(robot: Robot, sole: list[float] | None = None) -> dict:
    """A robot config JSON that names everything the import decided, per joint: a starting point to edit."""
    c = robot.config
    out: dict = {
        "name": c.name,
        "torso": c.torso,
        "pelvis": c.pelvis,
        "feet": list(c.feet),
        "hands": list(c.hands),
        "leg_joints": list(c.leg_joints),
        "assist_points": [[b, [round(v, 4) for v in o]] for b, o in c.assist_points],
        "actuators": {
            f"^{name}$": {
                "kp": round(a.kp, 4),
                "kd": round(a.kd, 4),
                "torque": round(a.torque, 4),
                "velocity": round(a.velocity, 4),
                "home": round(a.home, 4),
            }
            for name, a in c.actuators.items()
        },
        "timestep": c.timestep,
        "substeps": c.substeps,
        "foot_friction": c.foot_friction,
    }
    if sole is not None:
        out["sole"] = sole
    return out


def check_robot(
    name_or_path: str, config_path: str | None = None, lock: list[str] | None = None
) -> tuple[dict, Robot | None]:
    """The report `spotter robots check` prints (inferred, missing, stands, mass_kg, dof, notes, stand) and the
    robot when it could be built."""
    from spotter.robots import BUILTIN, load_robot

    if name_or_path in BUILTIN:
        robot = load_robot(name_or_path, lock=lock, config_path=config_path)
        c = robot.config
        inferred = {"feet": list(c.feet), "hands": list(c.hands), "torso": c.torso, "pelvis": c.pelvis}
        inferred["leg_joints"] = list(c.leg_joints)
        how: dict[str, str] = {}
        missing: list[str] = []
        notes = list(robot.notes)
        home_source, gain_sources = "the robot's description", {j: "the robot's description" for j in robot.joint_names}
    else:
        from spotter.robots.import_config import load_user_config
        from spotter.robots.importer import build_robot
        from spotter.robots.infer import infer_parts
        from spotter.robots.robot_file import read_robot_file

        user = load_user_config(config_path)
        fm = read_robot_file(Path(name_or_path))
        parts = infer_parts(fm.model, fm.root, user)
        named = parts.named()
        inferred = {
            "feet": [named["left_foot"], named["right_foot"]],
            "hands": [named["left_hand"], named["right_hand"]],
            "torso": parts.torso,
            "pelvis": parts.pelvis,
            "leg_joints": list(parts.leg_joints),
        }
        how, missing = dict(parts.how), list(parts.missing)
        if parts.feet is None:  # reported, not raised: the check says what to name in the config
            robot, notes = None, list(fm.notes) + ["cannot build the robot without its feet"]
        else:
            robot = build_robot(fm, parts, user, lock)
            notes = list(robot.notes)
        home_source, gain_sources = fm.home_source, fm.gain_sources
    stand = stand_test(robot) if robot is not None else None
    report = {
        "robot": name_or_path,
        "name": robot.name if robot else Path(name_or_path).stem,
        "inferred": inferred,
        "how": how,
        "missing": missing,
        "stands": bool(stand and stand.stands),
        "stand": stand.as_dict() if stand else None,
        "stand_summary": stand.summary() if stand else "not tested: the robot could not be built",
        "mass_kg": round(robot.mass, 4) if robot else None,
        "dof": int(robot.nu) if robot else None,
        # what the skills scale by, and how the robot's home pose and servo gains were decided
        "leg_length_m": round(robot.base_height, 4) if robot else None,
        "gait_band_steps_per_s": [round(f, 3) for f in cadence_band(robot.base_height)] if robot else None,
        "home_source": home_source,
        "gains_source": dict(Counter(gain_sources.values())),
        "notes": notes,
    }
    return report, robot
