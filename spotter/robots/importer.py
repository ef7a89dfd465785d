"""Import a user's own robot from an MJCF or URDF file, plus an optional JSON config of names and gains.

Config keys (all optional; what is missing is inferred from common names and reported in `robot.notes`):

    {"name": "my_bot", "torso": "utorso", "pelvis": "pelvis", "feet": ["l_foot", "r_foot"],
     "hands": ["l_hand", "r_hand"], "leg_joints": ["l_leg_hpz", ...],
     "assist_points": [["utorso", [0, 0.17, 0.4]], ["utorso", [0, -0.17, 0.4]]],
     "actuators": {"<regex on joint names>": {"kp": 300, "kd": 6, "torque": 100, "velocity": 10, "home": 0.0}},
     "timestep": 0.005, "substeps": 4, "foot_friction": 0.8}

Gains not given default to full torque at 0.25 rad of error (kp = torque / 0.25) and kd = kp / 50.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.files import read_json
from spotter.robots.robot import ActuatorParams, Robot, RobotConfig, assemble

DEFAULT_TORQUE = 100.0  # [N m] where neither the file nor the config gives one
DEFAULT_VELOCITY = 10.0  # [rad/s]
FULL_TORQUE_ERROR = 0.25  # [rad] position error at which the default kp reaches the torque limit


def _read_xml(path: Path) -> ET.Element:
    if not path.is_file():
        raise SpotterError(f"robot file not found: {path}")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as err:
        raise SpotterError(f"malformed XML in {path}: {err}") from None


def _mesh_exists(filename: str, base: Path) -> bool:
    if filename.startswith("package://"):
        return False  # ROS package paths cannot be resolved without a ROS workspace
    p = Path(filename)
    return (p if p.is_absolute() else base / p).is_file()


def clean_urdf(root: ET.Element, base: Path) -> tuple[str, list[str]]:
    """Drop what MuJoCo cannot load (visuals, absent meshes, joints to missing links); say what was dropped."""
    notes: list[str] = []
    links = {link.get("name") for link in root.findall("link")}
    visuals = 0
    absent_meshes = 0
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is not None and not _mesh_exists(mesh.get("filename", ""), base):
                absent_meshes += 1
            link.remove(visual)
            visuals += 1
        for col in link.findall("collision"):
            mesh = col.find("geometry/mesh")
            if mesh is not None and not _mesh_exists(mesh.get("filename", ""), base):
                link.remove(col)
                notes.append(f"dropped a collision mesh of link {link.get('name')!r}: {mesh.get('filename')} is absent")
    if visuals:
        notes.append(
            f"dropped {visuals} visual elements (collision shapes are simulated; "
            f"{absent_meshes} of them name mesh files that are absent)"
        )
    for joint in root.findall("joint"):
        for end in ("parent", "child"):
            el = joint.find(end)
            target = None if el is None else el.get("link")
            if target not in links:
                root.remove(joint)
                notes.append(
                    f"dropped joint {joint.get('name')!r}: its {end} link {target!r} is not defined in the file"
                )
                break
    for tag in ("transmission", "gazebo"):
        for el in root.findall(tag):
            root.remove(el)
    # keep every named link as its own body, so that feet and hands joined by fixed joints stay addressable
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(mj, "compiler", {"fusestatic": "false", "discardvisual": "true", "balanceinertia": "true"})
    return ET.tostring(root, encoding="unicode"), notes


def _urdf_limits(root: ET.Element) -> dict[str, tuple[float, float]]:
    """(effort, velocity) per joint from the URDF <limit> elements."""
    out = {}
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if limit is not None:
            out[joint.get("name")] = (float(limit.get("effort", 0) or 0), float(limit.get("velocity", 0) or 0))
    return out


def _mjcf_limits(spec: mujoco.MjSpec) -> dict[str, tuple[float, float]]:
    """Torque limits from existing actuators (force range times gear) or joint actuator force ranges."""
    out: dict[str, tuple[float, float]] = {}
    for act in spec.actuators:
        if act.trntype != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        gear = abs(act.gear[0])
        torque = 0.0
        if act.forcelimited != mujoco.mjtLimited.mjLIMITED_FALSE:
            torque = max(abs(act.forcerange[0]), abs(act.forcerange[1])) * gear
        if (
            torque == 0.0
            and act.ctrllimited != mujoco.mjtLimited.mjLIMITED_FALSE
            and act.gaintype == mujoco.mjtGain.mjGAIN_FIXED
            and act.biastype == mujoco.mjtBias.mjBIAS_NONE
        ):
            torque = max(abs(act.ctrlrange[0]), abs(act.ctrlrange[1])) * gear * abs(act.gainprm[0])  # a motor
        if torque > 0:
            out[act.target] = (torque, 0.0)
    for joint in spec.joints:
        if joint.name not in out and joint.actfrclimited == mujoco.mjtLimited.mjLIMITED_TRUE:
            out[joint.name] = (max(abs(joint.actfrcrange[0]), abs(joint.actfrcrange[1])), 0.0)
    return out


def _find(names: list[str], side: str | None, words: tuple[str, ...]) -> str | None:
    """The first name containing one of `words` (in order of preference), on the given side if any."""
    side_pattern = {
        "left": r"(^|[_\-.])(l|left)([_\-.]|$)|^l(?=[A-Z_])|^left",
        "right": r"(^|[_\-.])(r|right)([_\-.]|$)|^r(?=[A-Z_])|^right",
        None: "",
    }[side]
    for word in words:
        for name in names:
            low = name.lower()
            if word in low and (side is None or re.search(side_pattern, name, flags=re.IGNORECASE)):
                return name
    return None


def _chain_joints(spec: mujoco.MjSpec, body_name: str, stop: str) -> list[str]:
    """Hinge joints on the path from body `body_name` up to (not including) body `stop`."""
    out = []
    body = spec.body(body_name)
    while body is not None and body.name != stop and body != spec.worldbody:
        out.extend(j.name for j in body.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE)
        body = body.parent
    return out[::-1]


def _resolve_config(
    spec: mujoco.MjSpec, user: dict, limits: dict[str, tuple[float, float]], name: str, notes: list[str]
) -> RobotConfig:
    bodies = [b.name for b in spec.bodies if b.name and b != spec.worldbody]
    root = spec.worldbody.first_body()

    def pick(key: str, found: str | None, what: str) -> str:
        if key in user:
            return user[key]
        if found is None:
            raise SpotterError(f'cannot infer the {what} body from the names in the file; give "{key}" in the config')
        notes.append(f"inferred {what}: {found!r}")
        return found

    feet = (
        tuple(user["feet"])
        if "feet" in user
        else (
            pick("left_foot", _find(bodies, "left", ("foot", "sole", "ankle")), "left foot"),
            pick("right_foot", _find(bodies, "right", ("foot", "sole", "ankle")), "right foot"),
        )
    )
    hands = (
        tuple(user["hands"])
        if "hands" in user
        else (
            pick(
                "left_hand", _find(bodies, "left", ("hand", "wrist", "palm", "farm", "forearm", "elbow")), "left hand"
            ),
            pick(
                "right_hand",
                _find(bodies, "right", ("hand", "wrist", "palm", "farm", "forearm", "elbow")),
                "right hand",
            ),
        )
    )
    torso = pick(
        "torso", _find(bodies, None, ("utorso", "upper_torso", "chest", "torso", "trunk", "body")) or root.name, "torso"
    )
    pelvis = pick("pelvis", _find(bodies, None, ("pelvis", "waist", "hip", "base")) or root.name, "pelvis")
    for body, role in [
        (feet[0], "left foot"),
        (feet[1], "right foot"),
        (hands[0], "left hand"),
        (hands[1], "right hand"),
        (torso, "torso"),
        (pelvis, "pelvis"),
    ]:
        if spec.body(body) is None:
            raise SpotterError(f"unknown body {body!r} for the {role}; bodies in the file: {', '.join(bodies)}")

    hinges = [j.name for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
    if not hinges:
        raise SpotterError("the model has no hinge joints to actuate")
    leg_joints = tuple(
        user.get("leg_joints") or _chain_joints(spec, feet[0], root.name) + _chain_joints(spec, feet[1], root.name)
    )
    for j in leg_joints:
        if j not in hinges:
            raise SpotterError(f"unknown leg joint {j!r}; hinge joints in the file: {', '.join(hinges)}")

    rules = [(re.compile(k), v) for k, v in user.get("actuators", {}).items()]
    actuators = {}
    for j in hinges:
        params: dict = {}
        for pattern, values in rules:
            if pattern.search(j):
                params.update(values)
        effort, velocity = limits.get(j, (0.0, 0.0))
        torque = float(params.get("torque", effort or DEFAULT_TORQUE))
        kp = float(params.get("kp", torque / FULL_TORQUE_ERROR))
        actuators[j] = ActuatorParams(
            kp=kp,
            kd=float(params.get("kd", kp / 50.0)),
            torque=torque,
            velocity=float(params.get("velocity", velocity or DEFAULT_VELOCITY)),
            home=float(params.get("home", 0.0)),
        )
    if "assist_points" in user:
        assist = tuple((b, tuple(float(x) for x in o)) for b, o in user["assist_points"])
    else:
        assist = ((torso, (0.0, 0.1, 0.0)), (torso, (0.0, -0.1, 0.0)))
        notes.append(f"assist points default to 0.1 m left and right of the torso body {torso!r}")
    return RobotConfig(
        name=user.get("name", name),
        torso=torso,
        pelvis=pelvis,
        feet=feet,
        hands=hands,  # type: ignore[arg-type]
        assist_points=assist,
        actuators=actuators,
        leg_joints=leg_joints,  # type: ignore[arg-type]
        timestep=float(user.get("timestep", 0.005)),
        substeps=int(user.get("substeps", 4)),
        foot_friction=float(user.get("foot_friction", 0.8)),
    )


def _load_user_config(config_path: str | None) -> dict:
    if config_path is None:
        return {}
    data = read_json(config_path, "robot config")
    if not isinstance(data, dict):
        raise SpotterError(f"robot config {config_path} must be a JSON object")
    return data


def import_robot(path: str, config_path: str | None = None, lock: list[str] | None = None) -> Robot:
    file = Path(path)
    root = _read_xml(file)
    user = _load_user_config(config_path)
    notes: list[str] = []
    if root.tag == "robot":
        xml, notes = clean_urdf(root, file.parent)
        limits = _urdf_limits(root)
        try:
            spec = mujoco.MjSpec.from_string(xml)
        except Exception as err:  # MuJoCo's own parse error, first line
            raise SpotterError(f"MuJoCo cannot load URDF {file}: {str(err).splitlines()[0]}") from None
    elif root.tag == "mujoco":
        cwd = os.getcwd()
        try:
            spec = mujoco.MjSpec.from_file(str(file))
        except Exception as err:
            raise SpotterError(f"MuJoCo cannot load MJCF {file}: {str(err).splitlines()[0]}") from None
        finally:
            os.chdir(cwd)
        limits = _mjcf_limits(spec)
    else:
        raise SpotterError(f"{file} is neither MJCF (<mujoco>) nor URDF (<robot>): root element <{root.tag}>")
    if spec.worldbody.first_body() is None:
        raise SpotterError(f"{file} defines no bodies")
    config = _resolve_config(spec, user, limits, file.stem, notes)
    robot = assemble(spec, config, lock=lock, notes=notes)
    if not np.isfinite(robot.mass) or robot.mass <= 0:
        raise SpotterError(f"{file}: the robot has no mass")
    return robot
