"""A user's MJCF or URDF file read into a `FileModel`: its kinematics, and the file's actuators, limits and home key."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.robots.geometry import spec_geom_collides
from spotter.robots.infer import word_rank
from spotter.robots.urdf import clean_urdf, mimic_joints, urdf_limits

HOME_KEY_WORDS = ("home", "stand", "knees_bent", "init")  # stand_bent_knees: "stand"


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
    # where the home pose and each joint's gains came from, as `spotter robots check --json` reports them
    home_source: str = "zero pose (no keyframe named like a home)"
    gain_sources: dict[str, str] = field(default_factory=dict)  # joint -> "file", "reflected inertia", ...
    passive: set[str] = field(default_factory=set)  # hinges without an actuator of ours (mimic followers)
    notes: list[str] = field(default_factory=list)

    def hinges(self) -> list[str]:
        m = self.model
        return [
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
            for j in range(m.njnt)
            if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        ]


def first_line(err: Exception) -> str:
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
        raise SpotterError(f"MuJoCo cannot compile {path}: {first_line(err)}") from None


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
    the others, and say which were reused, replaced or dropped. Gains are read from the compiled file, where
    MuJoCo has resolved a default class's `kv` and turned a `dampratio` into a damping gain."""
    reused, replaced, dropped = [], [], []
    try:
        compiled = spec.compile()
    except ValueError:  # the file's own actuators do not compile: read them as written
        compiled = None
    for i, act in enumerate(spec.actuators):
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
            gain, bias = (
                (compiled.actuator_gainprm[i], compiled.actuator_biasprm[i])
                if compiled
                else (
                    act.gainprm,
                    act.biasprm,
                )
            )
            kp, kd = float(gain[0]) * g * g, -float(bias[2]) * g * g
            fm.servos[act.target] = Servo(kp, max(kd, 0.0), torque, ctrlrange)
            reused.append(label)
            continue
        if torque == 0.0 and ctrl_limited and act.gaintype == mujoco.mjtGain.mjGAIN_FIXED:
            torque = max(abs(act.ctrlrange[0]), abs(act.ctrlrange[1])) * g * abs(act.gainprm[0])  # a motor
        if torque > 0:
            fm.limits[act.target] = (torque, 0.0)
        replaced.append(label)
    if reused:
        fm.notes.append(
            f"reused the file's position actuators with their gains and control ranges: {few_names(reused)}"
        )
    if replaced:
        fm.notes.append(
            f"replaced the file's motor/general actuators by Spotter's PD servo (the torque limit kept): "
            f"{few_names(replaced)}"
        )
    if dropped:
        fm.notes.append(f"dropped actuators that drive no hinge joint: {few_names(dropped)}")


def few_names(names: list[str], n: int = 6) -> str:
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
    if not ranked and len(keys) == 1:  # the file's only keyframe, whatever its name
        ranked = [(0, keys[0][0], keys[0][1])]
    if not ranked:
        if keys:
            fm.notes.append(f"no keyframe named like {'/'.join(HOME_KEY_WORDS)}: home angles are 0 (within range)")
        return
    _, name, qpos = min(ranked, key=lambda r: r[0])
    if len(qpos) != model.nq:
        fm.notes.append(f"keyframe {name!r} has {len(qpos)} qpos values, the model {model.nq}: not used")
        return
    for j in range(model.njnt):
        joint = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and joint:
            fm.home[joint] = float(qpos[model.jnt_qposadr[j]])
    fm.notes.append(f"home pose from keyframe {name!r}")
    fm.home_source = f"keyframe {name!r}"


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
    notes.append(f"the robot is body {robot.name!r}; removed the scene's other top-level bodies: {few_names(names)}")


def _absolute_asset_dirs(spec: mujoco.MjSpec, folder: Path) -> None:
    """meshdir/texturedir relative to the file, made absolute: the robot's XML then loads from anywhere."""
    base = Path(spec.modelfiledir) if spec.modelfiledir else folder
    for attr in ("meshdir", "texturedir"):
        value = getattr(spec, attr)
        if value and not Path(value).is_absolute():
            setattr(spec, attr, str((base / value).resolve()))
        elif not value:
            setattr(spec, attr, str(base.resolve()))


def _floor_pairs(spec: mujoco.MjSpec, notes: list[str]) -> None:
    """Contact pairs with the file's floor plane (which Spotter replaces by its own) removed; a robot geom that
    collided only through such a pair (contype = conaffinity = 0, as feet-only scenes declare their soles) is
    made a colliding geom, so that it touches Spotter's floor as it touched the file's."""
    floors = {g.name for g in spec.worldbody.geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE and g.name}
    if not floors:
        return
    enabled: list[str] = []
    removed = 0
    for pair in list(spec.pairs):
        names = {pair.geomname1, pair.geomname2}
        if not names & floors:
            continue
        for name in names - floors:
            geom = spec.geom(name)
            if geom is not None and not spec_geom_collides(geom):
                geom.contype, geom.conaffinity = 1, 1
                enabled.append(name)
        spec.delete(pair)
        removed += 1
    if removed:
        notes.append(
            f"replaced {removed} contact pairs with the file's floor by Spotter's floor contacts"
            + (f"; geoms that touched the floor only through them now collide: {few_names(enabled)}" if enabled else "")
        )


def _name_hinges(spec: mujoco.MjSpec, notes: list[str]) -> None:
    """Unnamed hinge joints get a name from their body (`<body>_hinge<k>`): Spotter addresses joints by name (its
    servos, home angles, the config's patterns)."""
    taken = {j.name for j in spec.joints if j.name}
    named = []
    for j in spec.joints:
        if j.type == mujoco.mjtJoint.mjJNT_HINGE and not j.name:
            k, base = 0, f"{j.parent.name or 'body'}_hinge"
            while f"{base}{k}" in taken:
                k += 1
            j.name = f"{base}{k}"
            taken.add(j.name)
            named.append(j.name)
    if named:
        notes.append(f"named the file's unnamed hinge joints: {few_names(named)}")


def read_mjcf(path: Path) -> FileModel:
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as err:  # MuJoCo's parser error
        raise SpotterError(f"MuJoCo cannot load MJCF {path}: {first_line(err)}") from None
    _absolute_asset_dirs(spec, path.parent)
    notes: list[str] = []
    _floor_pairs(spec, notes)
    _name_hinges(spec, notes)
    original = spec.copy()  # the file's actuators and keys, read once the stripped spec has compiled
    sensors = len(spec.sensors)
    for el in [*spec.actuators, *spec.sensors, *spec.keys]:
        spec.delete(el)
    full = _compile(spec, path)  # every top-level body still there: the keys' qpos layout
    fm = FileModel(path, spec, full, 1, notes=notes)
    _home_from_keys(original, full, fm)
    _choose_root(spec, fm.notes)
    fm.model = _compile(spec, path)
    _read_actuators(original, fm, hinge_ranges(fm.model))
    _joint_actuator_limits(fm.model, fm)
    if sensors:
        fm.notes.append(f"left out the file's {sensors} sensors: Spotter reads its own (named spotter_*)")
    return fm


def home_qpos(model: mujoco.MjModel, home: dict[str, float]) -> np.ndarray:
    """`model`'s qpos0 with the joints of `home` (joint -> angle) at their angles. A joint the model lacks (a hinge
    of a scene's prop, removed with it) is not the robot's and is skipped."""
    qpos = model.qpos0.copy()
    for name, angle in home.items():
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j >= 0:
            qpos[model.jnt_qposadr[j]] = angle
    return qpos


def hinge_ranges(model: mujoco.MjModel) -> dict[str, tuple[float, float] | None]:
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
        raise SpotterError(f"malformed URDF {path}: {first_line(err)}") from None
    try:
        spec = mujoco.MjSpec.from_string(xml)
    except ValueError as err:  # MuJoCo's parser error
        raise SpotterError(f"MuJoCo cannot load URDF {path}: {first_line(err)}") from None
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
