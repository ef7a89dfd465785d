"""Import a user's own robot from an MJCF or URDF file, plus an optional JSON config of names and gains.

The file is kept as it says: default classes, `childclass`, `<include>`, meshdir/assetdir, angle units, mesh
geoms and a free joint on the root are MuJoCo's to read; the file's position actuators are reused with their
gains and control ranges, its motor and general actuators are replaced by Spotter's PD servo; a keyframe named
like home/stand/init gives the home pose; a scene (robot, floor, lights) and a bare robot file both work. What
Spotter adds is prefixed (`robot.RESERVED_PREFIX`), so no name of the file can collide with it. The file is read in
`robot_file`, the config checked and resolved in `import_config`; this module adds the config's soles and joint
properties and assembles the robot.

Config keys (all optional; what is missing is inferred from common names and reported in `robot.notes`):

    {"name": "my_bot", "torso": "utorso", "pelvis": "pelvis", "feet": ["l_foot", "r_foot"],
     "hands": ["l_hand", "r_hand"], "leg_joints": ["l_leg_hpz", ...],
     "assist_points": [["utorso", [0, 0.17, 0.4]], ["utorso", [0, -0.17, 0.4]]],
     "actuators": {"<regex on joint names>": {"kp": 300, "kd": 6, "torque": 100, "velocity": 10, "home": 0.0,
                                              "armature": 0.1, "damping": 0.5}},
     "sole": [0.26, 0.13, 0.08], "timestep": 0.005, "substeps": 4, "foot_friction": 0.8}

Angles are radians. `sole` [length, width(, drop)] [m] gives a foot without collision geometry a box sole, its
bottom `drop` below the foot body's origin (default 0). Gains not given default to the file's position actuator,
else to kp = I w^2, kd = 2 zeta I w from the joint's reflected inertia I at home (`import_config`); leg joints
softer than the stance stiffness are raised to it; a torque the file does not give defaults to m g h / 4 (mass,
height of the model).
"""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.robots.assembly import assemble
from spotter.robots.geometry import spec_geom_collides
from spotter.robots.import_config import JOINT_KEYS, load_user_config, resolve_config
from spotter.robots.infer import Parts, infer_parts
from spotter.robots.robot import Robot
from spotter.robots.robot_file import FileModel, first_line, read_robot_file

SOLE_THICKNESS = 0.01  # [m] of a config sole box


def add_soles(spec: mujoco.MjSpec, feet: tuple[str, str], sole: list[float] | None, notes: list[str]) -> None:
    """A box sole from the config under each foot that has no collision geometry (a massless geom)."""
    if sole is None:
        return
    length, width = float(sole[0]), float(sole[1])
    drop = float(sole[2]) if len(sole) > 2 else 0.0
    for foot in feet:
        body = spec.body(foot)
        if body is None or any(spec_geom_collides(g) for g in body.geoms):
            continue
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[length / 2, width / 2, SOLE_THICKNESS / 2],
            pos=[0.0, 0.0, -drop + SOLE_THICKNESS / 2],
            mass=0.0,
            density=0.0,
            contype=1,
            conaffinity=1,
            group=3,
        )
        notes.append(f"foot {foot!r} has no collision geometry: a sole box {length:g} x {width:g} m from the config")


def set_joint_properties(spec: mujoco.MjSpec, user: dict) -> None:
    """The config's joint armature and damping (reflected rotor inertia and passive damping), by joint pattern."""
    for pattern, values in user.get("actuators", {}).items():
        for key in JOINT_KEYS:
            if key in values:
                for joint in spec.joints:
                    if joint.type == mujoco.mjtJoint.mjJNT_HINGE and re.search(pattern, joint.name):
                        setattr(joint, key, float(values[key]) if key == "armature" else [float(values[key]), 0, 0])


def build_robot(fm: FileModel, parts: Parts, user: dict, lock: list[str] | None = None) -> Robot:
    notes = list(fm.notes)
    config = resolve_config(fm, parts, user, notes)
    add_soles(fm.spec, config.feet, user.get("sole"), notes)
    set_joint_properties(fm.spec, user)
    try:
        robot = assemble(fm.spec, config, lock=lock, notes=notes)
    except ValueError as err:  # MuJoCo's compiler, e.g. a name of the file that starts with the reserved prefix
        raise SpotterError(f"MuJoCo cannot compile {fm.path} with Spotter's additions: {first_line(err)}") from None
    if not np.isfinite(robot.mass) or robot.mass <= 0:
        raise SpotterError(f"{fm.path}: the robot has no mass")
    return robot


def import_robot(path: str, config_path: str | None = None, lock: list[str] | None = None) -> Robot:
    user = load_user_config(config_path)
    fm = read_robot_file(Path(path))
    parts = infer_parts(fm.model, fm.root, user)
    return build_robot(fm, parts, user, lock)
