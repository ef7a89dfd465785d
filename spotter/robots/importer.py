"""Import a user's own robot from an MJCF or URDF file, plus an optional JSON config of names and gains.

The file is kept as it says: default classes, `childclass`, `<include>`, meshdir/assetdir, angle units, mesh
geoms and a free joint on the root are MuJoCo's to read; the file's position actuators are reused with their
gains and control ranges, its motor and general actuators are replaced by Spotter's PD servo; a keyframe named
like home/stand/init gives the home pose; a scene (robot, floor, lights) and a bare robot file both work. What
Spotter adds is prefixed (`robot.RESERVED_PREFIX`), so no name of the file can collide with it.

Config keys (all optional; what is missing is inferred from common names and reported in `robot.notes`):

    {"name": "my_bot", "torso": "utorso", "pelvis": "pelvis", "feet": ["l_foot", "r_foot"],
     "hands": ["l_hand", "r_hand"], "leg_joints": ["l_leg_hpz", ...],
     "assist_points": [["utorso", [0, 0.17, 0.4]], ["utorso", [0, -0.17, 0.4]]],
     "actuators": {"<regex on joint names>": {"kp": 300, "kd": 6, "torque": 100, "velocity": 10, "home": 0.0,
                                              "armature": 0.1, "damping": 0.5}},
     "sole": [0.26, 0.13, 0.08], "timestep": 0.005, "substeps": 4, "foot_friction": 0.8}

Angles are radians. `sole` [length, width(, drop)] [m] gives a foot without collision geometry a box sole, its
bottom `drop` below the foot body's origin (default 0). Gains not given default to the file's position actuator,
else full torque at 0.25 rad of error (kp = torque / 0.25) and kd = kp / 50; a torque the file does not give
defaults to m g h / 4 (mass, height of the model).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.files import read_json
from spotter.robots.assembly import assemble
from spotter.robots.infer import BodyTree, Parts, infer_parts, word_rank
from spotter.robots.robot import ActuatorParams, Robot, RobotConfig
from spotter.robots.urdf import clean_urdf, mimic_joints, urdf_limits

DEFAULT_VELOCITY = 10.0  # [rad/s]
FULL_TORQUE_ERROR = 0.25  # [rad] position error at which the default kp reaches the torque limit
DEFAULT_TORQUE_SHARE = 0.25  # the default torque limit is this share of m g h
HOME_KEY_WORDS = ("home", "stand", "init")
SOLE_THICKNESS = 0.01  # [m] of a config sole box
CONFIG_KEYS = {
    "name": str,
    "torso": str,
    "pelvis": str,
    "feet": list,
    "hands": list,
    "left_foot": str,
    "right_foot": str,
    "left_hand": str,
    "right_hand": str,
    "leg_joints": list,
    "assist_points": list,
    "actuators": dict,
    "sole": list,
    "timestep": (int, float),
    "substeps": int,
    "foot_friction": (int, float),
}
ACTUATOR_KEYS = ("kp", "kd", "torque", "velocity", "home", "armature", "damping")
JOINT_KEYS = ("armature", "damping")  # set on the joint itself (a URDF has no armature)


@dataclass(frozen=True)
class Servo:
    """A position actuator of the file, in joint terms (gear folded in)."""

    kp: float
    kd: float
    torque: float  # [N m], 0 when the file sets no force limit
    ctrlrange: tuple[float, float] | None  # [rad], None: the joint's range


@dataclass
class FileModel:
    """A robot file stripped to its kinematics (the file's actuators, sensors and keys read, then removed), with
    one robot body under the world."""

    path: Path
    spec: mujoco.MjSpec
    model: mujoco.MjModel  # the compiled stripped spec
    root: int  # body id of the robot's root in `model`
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)  # joint -> (torque, velocity); 0: none
    servos: dict[str, Servo] = field(default_factory=dict)
    home: dict[str, float] = field(default_factory=dict)  # joint -> angle of the file's home keyframe
    passive: set[str] = field(default_factory=set)  # hinges without an actuator of ours (mimic followers)
    notes: list[str] = field(default_factory=list)

    def hinges(self) -> list[str]:
        m = self.model
        return [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            for j in range(m.njnt)
            if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        ]


def _first_line(err: Exception) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def _read_xml(path: Path) -> ET.Element:
    if not path.is_file():
        raise SpotterError(f"robot file not found: {path}")
    try:
        return ET.parse(path).getroot()
    except ET.ParseError as err:
        raise SpotterError(f"malformed XML in {path}: {err}") from None


def _compile(spec: mujoco.MjSpec, path: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as err:  # MuJoCo's compiler error, first line
        raise SpotterError(f"MuJoCo cannot compile {path}: {_first_line(err)}") from None


def _limited(flag: mujoco.mjtLimited, lo: float, hi: float) -> bool:
    """A range attribute in force: limited="true", or "auto" with a range given (MuJoCo's autolimits)."""
    return flag == mujoco.mjtLimited.mjLIMITED_TRUE or (flag == mujoco.mjtLimited.mjLIMITED_AUTO and lo < hi)


def _is_position(act: mujoco.MjsActuator) -> bool:
    kp = act.gainprm[0]
    return (
        act.gaintype == mujoco.mjtGain.mjGAIN_FIXED
        and act.biastype == mujoco.mjtBias.mjBIAS_AFFINE
        and kp > 0
        and abs(act.biasprm[1] + kp) < 1e-9 * max(1.0, kp)
        and act.biasprm[0] == 0
    )


def _read_actuators(spec: mujoco.MjSpec, fm: FileModel, ranges: dict[str, tuple[float, float] | None]) -> None:
    """Reuse the position actuators on hinge joints (gains, force limit, control range), take the torque limit of
    the others, and say which were reused, replaced or dropped."""
    reused, replaced, dropped = [], [], []
    for act in spec.actuators:
        label = act.name or act.target
        if act.trntype != mujoco.mjtTrn.mjTRN_JOINT or act.target not in ranges:
            dropped.append(label)
            continue
        g = abs(float(act.gear[0])) or 1.0
        torque = 0.0
        if _limited(act.forcelimited, act.forcerange[0], act.forcerange[1]):
            torque = max(abs(act.forcerange[0]), abs(act.forcerange[1])) * g
        ctrl_limited = _limited(act.ctrllimited, act.ctrlrange[0], act.ctrlrange[1])
        if _is_position(act):
            ctrlrange = None
            joint_range = ranges[act.target]
            if act.inheritrange > 0 and joint_range is not None:
                mid, half = (joint_range[0] + joint_range[1]) / 2, (joint_range[1] - joint_range[0]) / 2
                ctrlrange = (mid - act.inheritrange * half, mid + act.inheritrange * half)
            elif act.inheritrange <= 0 and ctrl_limited:
                ctrlrange = (float(act.ctrlrange[0]) / g, float(act.ctrlrange[1]) / g)
            kp, kd = float(act.gainprm[0]) * g * g, -float(act.biasprm[2]) * g * g
            fm.servos[act.target] = Servo(kp, max(kd, 0.0), torque, ctrlrange)
            reused.append(label)
            continue
        if torque == 0.0 and ctrl_limited and act.gaintype == mujoco.mjtGain.mjGAIN_FIXED:
            torque = max(abs(act.ctrlrange[0]), abs(act.ctrlrange[1])) * g * abs(act.gainprm[0])  # a motor
        if torque > 0:
            fm.limits[act.target] = (torque, 0.0)
        replaced.append(label)
    if reused:
        fm.notes.append(f"reused the file's position actuators with their gains and control ranges: {_few(reused)}")
    if replaced:
        fm.notes.append(
            f"replaced the file's motor/general actuators by Spotter's PD servo (the torque limit kept): "
            f"{_few(replaced)}"
        )
    if dropped:
        fm.notes.append(f"dropped actuators that drive no hinge joint: {_few(dropped)}")


def _few(names: list[str], n: int = 6) -> str:
    return ", ".join(names[:n]) + (f" and {len(names) - n} more" if len(names) > n else "")


def _joint_actuator_limits(model: mujoco.MjModel, fm: FileModel) -> None:
    """Torque limits of joints that the file limits with actfrcrange rather than through an actuator."""
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        if name and name not in fm.limits and model.jnt_actfrclimited[j]:
            fm.limits[name] = (float(np.abs(model.jnt_actfrcrange[j]).max()), 0.0)


def _home_from_keys(spec: mujoco.MjSpec, model: mujoco.MjModel, fm: FileModel) -> None:
    """Joint angles of the keyframe named like home/stand/init (qpos in `model`'s layout)."""
    keys = [(k.name, np.asarray(k.qpos, dtype=float)) for k in spec.keys]
    ranked = [(rank, name, qpos) for name, qpos in keys if (rank := word_rank(name, HOME_KEY_WORDS)) is not None]
    if not ranked:
        if keys:
            fm.notes.append(f"no keyframe named like {'/'.join(HOME_KEY_WORDS)}: home angles are 0 (within range)")
        return
    _, name, qpos = min(ranked, key=lambda r: r[0])
    if len(qpos) != model.nq:
        fm.notes.append(f"keyframe {name!r} has {len(qpos)} qpos values, the model {model.nq}: not used")
        return
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            fm.home[mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)] = float(qpos[model.jnt_qposadr[j]])
    fm.notes.append(f"home pose from keyframe {name!r}")


def _choose_root(spec: mujoco.MjSpec, notes: list[str]) -> None:
    """Keep one robot under the world: the top-level body with a free joint, else the one with the most bodies;
    other top-level bodies (a scene's props) are removed."""
    tops = []
    body = spec.worldbody.first_body()
    while body is not None:
        tops.append(body)
        body = spec.worldbody.next_body(body)
    if len(tops) <= 1:
        return

    def size(b: mujoco.MjsBody) -> int:
        return 1 + sum(size(c) for c in b.bodies)

    free = [b for b in tops if any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in b.joints)]
    robot = free[0] if free else max(tops, key=size)
    others = [b for b in tops if b is not robot]
    names = [b.name or "(unnamed)" for b in others]
    for b in others:
        spec.delete(b)
    notes.append(f"the robot is body {robot.name!r}; removed the scene's other top-level bodies: {_few(names)}")


def _absolute_asset_dirs(spec: mujoco.MjSpec, folder: Path) -> None:
    """meshdir/texturedir relative to the file, made absolute: the robot's XML then loads from anywhere."""
    base = Path(spec.modelfiledir) if spec.modelfiledir else folder
    for attr in ("meshdir", "texturedir"):
        value = getattr(spec, attr)
        if value and not Path(value).is_absolute():
            setattr(spec, attr, str((base / value).resolve()))
        elif not value:
            setattr(spec, attr, str(base.resolve()))


def read_mjcf(path: Path) -> FileModel:
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as err:  # MuJoCo's parser error
        raise SpotterError(f"MuJoCo cannot load MJCF {path}: {_first_line(err)}") from None
    _absolute_asset_dirs(spec, path.parent)
    original = spec.copy()  # the file's actuators and keys, read once the stripped spec has compiled
    sensors = len(spec.sensors)
    for el in [*spec.actuators, *spec.sensors, *spec.keys]:
        spec.delete(el)
    full = _compile(spec, path)  # every top-level body still there: the keys' qpos layout
    fm = FileModel(path, spec, full, 1)
    _home_from_keys(original, full, fm)
    _choose_root(spec, fm.notes)
    fm.model = _compile(spec, path)
    _read_actuators(original, fm, _hinge_ranges(fm.model))
    _joint_actuator_limits(fm.model, fm)
    if sensors:
        fm.notes.append(f"left out the file's {sensors} sensors: Spotter reads its own (named spotter_*)")
    return fm


def _hinge_ranges(model: mujoco.MjModel) -> dict[str, tuple[float, float] | None]:
    out: dict[str, tuple[float, float] | None] = {}
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
            limited = bool(model.jnt_limited[j])
            out[mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)] = (
                (float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1])) if limited else None
            )
    return out


def read_urdf(root: ET.Element, path: Path) -> FileModel:
    try:
        xml, notes = clean_urdf(root, path.parent)
        limits = urdf_limits(root)
    except ValueError as err:  # a number that is not one
        raise SpotterError(f"malformed URDF {path}: {_first_line(err)}") from None
    try:
        spec = mujoco.MjSpec.from_string(xml)
    except ValueError as err:  # MuJoCo's parser error
        raise SpotterError(f"MuJoCo cannot load URDF {path}: {_first_line(err)}") from None
    model = _compile(spec, path)
    fm = FileModel(path, spec, model, 1, limits=limits, passive=mimic_joints(root), notes=notes)
    world_links = [link.get("name") for link in root.findall("link") if link.get("name") == "world"]
    if world_links:
        notes.append("link 'world' is MuJoCo's world: the robot's root is set free from it")
    return fm


def read_robot_file(path: Path) -> FileModel:
    root = _read_xml(path)
    if root.tag == "robot":
        fm = read_urdf(root, path)
    elif root.tag == "mujoco":
        fm = read_mjcf(path)
    else:
        raise SpotterError(f"{path} is neither MJCF (<mujoco>) nor URDF (<robot>): root element <{root.tag}>")
    if fm.model.nbody < 2:
        raise SpotterError(f"{path} defines no bodies")
    fm.root = 1
    root_body = fm.spec.worldbody.first_body()
    moving = [j for j in root_body.joints if j.type != mujoco.mjtJoint.mjJNT_FREE]
    if moving:
        fm.notes.append(f"the root body's joints {', '.join(j.name or '?' for j in moving)} became one free joint")
    return fm


def load_user_config(config_path: str | None) -> dict:
    """The JSON config, checked key by key (a typo is an error, not a silently ignored key)."""
    if config_path is None:
        return {}
    data = read_json(config_path, "robot config")
    if not isinstance(data, dict):
        raise SpotterError(f"robot config {config_path} must be a JSON object")
    for key, value in data.items():
        if key not in CONFIG_KEYS:
            raise SpotterError(f"robot config {config_path}: unknown key {key!r}; keys: {', '.join(CONFIG_KEYS)}")
        kind = CONFIG_KEYS[key]
        if not isinstance(value, kind) or isinstance(value, bool):
            raise SpotterError(f"robot config {config_path}: {key!r} has the wrong type ({type(value).__name__})")
    for key in ("feet", "hands"):
        if key in data and (len(data[key]) != 2 or not all(isinstance(v, str) for v in data[key])):
            raise SpotterError(f"robot config {config_path}: {key!r} must be two body names, left then right")
    if "sole" in data:
        sole = data["sole"]
        if (
            len(sole) not in (2, 3)
            or not all(isinstance(v, (int, float)) and v >= 0 for v in sole)
            or min(sole[:2]) <= 0
        ):
            raise SpotterError(
                f"robot config {config_path}: 'sole' must be [length, width] or [length, width, drop] in m"
            )
    for pattern, values in data.get("actuators", {}).items():
        try:
            re.compile(pattern)
        except re.error as err:
            raise SpotterError(f"robot config {config_path}: actuator pattern {pattern!r} is no regex: {err}") from None
        if not isinstance(values, dict) or any(
            k not in ACTUATOR_KEYS or not isinstance(v, (int, float)) for k, v in values.items()
        ):
            raise SpotterError(
                f"robot config {config_path}: actuators[{pattern!r}] must map {', '.join(ACTUATOR_KEYS)} to numbers"
            )
    return data


def _default_torque(fm: FileModel) -> float:
    """m g h / 4: a torque scale for joints the file gives no limit (h: the model's height in its zero pose)."""
    tree = BodyTree(fm.model, fm.root)
    m, d = fm.model, tree.data
    geoms = np.flatnonzero(m.geom_bodyid > 0)
    top = max(d.geom_xpos[g][2] + m.geom_rbound[g] for g in geoms)
    bottom = min(d.geom_xpos[g][2] - m.geom_rbound[g] for g in geoms)
    mass = float(m.body_subtreemass[fm.root])
    return DEFAULT_TORQUE_SHARE * mass * 9.81 * max(float(top - bottom), 0.05)


def _actuator_params(fm: FileModel, user: dict, notes: list[str]) -> dict[str, ActuatorParams]:
    ranges = _hinge_ranges(fm.model)
    actuated = [j for j in fm.hinges() if j not in fm.passive]
    if not actuated:
        raise SpotterError(f"{fm.path}: the model has no hinge joints to actuate")
    rules = [(re.compile(k), v) for k, v in user.get("actuators", {}).items()]
    fallback = _default_torque(fm)
    defaulted, clamped = [], []
    out = {}
    for j in actuated:
        params: dict = {}
        for pattern, values in rules:
            if pattern.search(j):
                params.update(values)
        servo = fm.servos.get(j)
        effort, velocity = fm.limits.get(j, (0.0, 0.0))
        torque = params.get("torque") or (servo.torque if servo else 0.0) or effort
        if not torque:
            torque = fallback
            defaulted.append(j)
        kp = params.get("kp", servo.kp if servo else torque / FULL_TORQUE_ERROR)
        kd = params.get("kd", servo.kd if servo else kp / 50.0)
        home = float(params.get("home", fm.home.get(j, 0.0)))
        lo, hi = ranges[j] or (-np.pi, np.pi)
        if not lo <= home <= hi:
            clamped.append(j)
            home = float(np.clip(home, lo, hi))
        out[j] = ActuatorParams(
            kp=float(kp),
            kd=float(kd),
            torque=float(torque),
            velocity=float(params.get("velocity", velocity or DEFAULT_VELOCITY)),
            home=home,
            ctrlrange=servo.ctrlrange if servo else None,
        )
    if defaulted:
        notes.append(f"no torque limit in the file for {_few(defaulted)}: m g h / 4 = {fallback:.3g} N m")
    if clamped:
        notes.append(f"home angles outside the joint range moved to the nearest limit: {_few(clamped)}")
    return out


def _check_names(fm: FileModel, parts: Parts, leg_joints: tuple[str, ...]) -> None:
    bodies = [mujoco.mj_id2name(fm.model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, fm.model.nbody)]
    roles = [("left foot", parts.feet[0]), ("right foot", parts.feet[1])] if parts.feet else []
    roles += [("left hand", parts.hands[0]), ("right hand", parts.hands[1])] if parts.hands else []
    roles += [("torso", parts.torso), ("pelvis", parts.pelvis)]
    for role, body in roles:
        if body not in bodies:
            raise SpotterError(f"unknown body {body!r} for the {role}; bodies in the file: {_few(bodies, 40)}")
    hinges = fm.hinges()
    for j in leg_joints:
        if j not in hinges:
            raise SpotterError(f"unknown leg joint {j!r}; hinge joints in the file: {_few(hinges, 40)}")


def _assist_points(fm: FileModel, parts: Parts, user: dict, notes: list[str]) -> tuple:
    if "assist_points" in user:
        try:
            (b0, o0), (b1, o1) = user["assist_points"]
            return (b0, tuple(float(x) for x in o0)), (b1, tuple(float(x) for x in o1))
        except (TypeError, ValueError):
            raise SpotterError('"assist_points" must be [[body, [x, y, z]], [body, [x, y, z]]]') from None
    # as far apart as the feet: beside the torso for any size of robot
    tree = BodyTree(fm.model, fm.root)
    assert parts.feet is not None
    half = max(abs(tree.lateral(tree.id(parts.feet[0])) - tree.lateral(tree.id(parts.feet[1]))) / 2, 0.02)
    notes.append(f"assist points default to {half:.3g} m left and right of the torso body {parts.torso!r}")
    return (parts.torso, (0.0, half, 0.0)), (parts.torso, (0.0, -half, 0.0))


def resolve_config(fm: FileModel, parts: Parts, user: dict, notes: list[str]) -> RobotConfig:
    """The RobotConfig of a file: the config's names and gains, the rest inferred; an error names what is missing."""
    if parts.feet is None:
        missing = ", ".join(m for m in parts.missing if "foot" in m or m == "feet")
        raise SpotterError(
            f'cannot infer the feet ({missing}) from the names in the file; give "feet": [left, right] in the config'
        )
    hands = parts.hands
    if hands is None:
        hands = (parts.torso, parts.torso)
        notes.append(f"no hand bodies found: hand pushes and --assist-points hands act on the torso {parts.torso!r}")
    _check_names(fm, parts, parts.leg_joints)
    named = parts.named()
    for role, how in parts.how.items():
        if how != "config" and named.get(role) is not None:
            value = named[role] if role != "leg_joints" else f"{len(parts.leg_joints)} joints"
            notes.append(f"inferred {role.replace('_', ' ')}: {value!r} ({how})")
    actuators = _actuator_params(fm, user, notes)
    return RobotConfig(
        name=user.get("name", fm.path.stem),
        torso=parts.torso,
        pelvis=parts.pelvis,
        feet=parts.feet,
        hands=hands,
        assist_points=_assist_points(fm, parts, user, notes),
        actuators=actuators,
        leg_joints=tuple(j for j in parts.leg_joints if j in actuators),
        timestep=float(user.get("timestep", 0.005)),
        substeps=int(user.get("substeps", 4)),
        foot_friction=float(user.get("foot_friction", 0.8)),
    )


def add_soles(spec: mujoco.MjSpec, feet: tuple[str, str], sole: list[float] | None, notes: list[str]) -> None:
    """A box sole from the config under each foot that has no collision geometry (a massless geom)."""
    if sole is None:
        return
    length, width = float(sole[0]), float(sole[1])
    drop = float(sole[2]) if len(sole) > 2 else 0.0
    for foot in feet:
        body = spec.body(foot)
        if body is None or any(g.contype or g.conaffinity for g in body.geoms):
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
        raise SpotterError(f"MuJoCo cannot compile {fm.path} with Spotter's additions: {_first_line(err)}") from None
    if not np.isfinite(robot.mass) or robot.mass <= 0:
        raise SpotterError(f"{fm.path}: the robot has no mass")
    return robot


def import_robot(path: str, config_path: str | None = None, lock: list[str] | None = None) -> Robot:
    user = load_user_config(config_path)
    fm = read_robot_file(Path(path))
    parts = infer_parts(fm.model, fm.root, user)
    return build_robot(fm, parts, user, lock)
