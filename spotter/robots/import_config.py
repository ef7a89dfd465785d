"""The JSON config of an imported robot: checked on loading, then resolved with what was inferred into a RobotConfig."""

from __future__ import annotations

import re

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.files import read_json
from spotter.robots.balance import balance_home
from spotter.robots.geometry import colliding_geoms
from spotter.robots.infer import BodyTree, Parts
from spotter.robots.robot import ActuatorParams, RobotConfig
from spotter.robots.robot_file import FileModel, few_names, hinge_ranges, home_qpos
from spotter.robots.source import robot_name

DEFAULT_VELOCITY = 10.0  # [rad/s]
FULL_TORQUE_ERROR = 0.25  # [rad] position error at which the default kp reaches the torque limit
DEFAULT_TORQUE_SHARE = 0.25  # the default torque limit is this share of m g h
GRAVITY = 9.81  # [m/s^2]
# Servo gains of joints the file gives no position gain (motor actuators, URDF joints), as mjlab derives G1's:
# kp = I w^2 and kd = 2 zeta I w, I the joint's reflected inertia at home (its armature plus the links it moves,
# the mass matrix's diagonal). w is a multiple of the pendulum frequency sqrt(g / L) of the robot's leg length L,
# so a 0.2 m kit robot gets faster servos than a 1 m humanoid, as their own gains are.
SERVO_FREQUENCY_SCALE = 15.0  # w / sqrt(g / L)
SERVO_DAMPING_RATIO = 1.0  # zeta
# A standing robot pivots about its ankles (and its legs' other pitch and roll joints) like an inverted pendulum
# of its mass m at its centre-of-mass height h. In single support, which every step has, one leg carries it all:
# each joint of that leg needs a stiffness above m g h, or the stance leg under PD folds over its ankle. Files tuned
# for a policy that balances (feet-only scenes, motor actuators) often have less; a leg joint's kp is raised to this
# share of that bound. Raised to 1.5 x the two-foot bound m g h / 2 only, G1, T1 and Apollo stood, but on the walk's
# base they stood still or stepped in place (docs/results.md)
STANCE_STIFFNESS_SHARE = 1.5
# The raise stops where the timestep can no longer integrate the servo: a stiffness kp on a joint of effective
# inertia I (the other joints free) oscillates at w = sqrt(kp / I), and MuJoCo's explicit position feedback is
# stable only for w dt < 2; a light ankle link raised to the stance stiffness went past it (the stand check
# diverged). The raise keeps w dt at most this, 90 % of that bound
MAX_SERVO_W_DT = 1.8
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


def _timestep(user: dict) -> float:
    """[s] the physics timestep: the config's, else RobotConfig's default."""
    return float(user.get("timestep", RobotConfig.timestep))


def _default_torque(fm: FileModel) -> float:
    """m g h / 4: a torque scale for joints the file gives no limit (h: the model's height in its zero pose)."""
    tree = BodyTree(fm.model, fm.root)
    m, d = fm.model, tree.data
    geoms = np.flatnonzero(m.geom_bodyid > 0)
    top = max(d.geom_xpos[g][2] + m.geom_rbound[g] for g in geoms)
    bottom = min(d.geom_xpos[g][2] - m.geom_rbound[g] for g in geoms)
    mass = float(m.body_subtreemass[fm.root])
    return DEFAULT_TORQUE_SHARE * mass * 9.81 * max(float(top - bottom), 0.05)


def _home_inertia(fm: FileModel) -> tuple[dict[str, float], dict[str, float], float, float, float]:
    """Each hinge's reflected inertia at home [kg m^2] (armature included, the mass matrix's diagonal) and its
    effective inertia with the other joints free (1 / the inverse mass matrix's diagonal, which sets how fast a
    servo on it oscillates), and the robot's mass [kg], leg length [m] (root above the lowest point) and
    centre-of-mass height [m] above that point, in the home pose."""
    m = fm.model
    d = mujoco.MjData(m)
    d.qpos[:] = home_qpos(m, fm.home)
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    free = np.linalg.inv(full)
    hinges = {
        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j): int(m.jnt_dofadr[j])
        for j in range(m.njnt)
        if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
    }
    inertia = {name: float(full[a, a]) for name, a in hinges.items()}
    effective = {name: 1.0 / float(free[a, a]) for name, a in hinges.items()}
    geoms = colliding_geoms(m, range(1, m.nbody)) or [g for g in range(m.ngeom) if m.geom_bodyid[g] > 0]
    bottom = min(float(d.geom_xpos[g][2] - m.geom_rbound[g]) for g in geoms)
    leg = max(float(d.xpos[fm.root][2]) - bottom, 0.05)
    com = max(float(d.subtree_com[fm.root][2]) - bottom, 0.05)
    return inertia, effective, float(m.body_subtreemass[fm.root]), leg, com


def _actuator_params(
    fm: FileModel, user: dict, notes: list[str], leg_joints: tuple[str, ...] = ()
) -> dict[str, ActuatorParams]:
    ranges = hinge_ranges(fm.model)
    actuated = [j for j in fm.hinges() if j not in fm.passive]
    if not actuated:
        raise SpotterError(f"{fm.path}: the model has no hinge joints to actuate")
    rules = [(re.compile(k), v) for k, v in user.get("actuators", {}).items()]
    fallback = _default_torque(fm)
    inertia, effective, mass, leg, com = _home_inertia(fm)
    omega = SERVO_FREQUENCY_SCALE * np.sqrt(GRAVITY / leg)
    stance_kp = STANCE_STIFFNESS_SHARE * mass * GRAVITY * com
    timestep = _timestep(user)
    defaulted, clamped, derived, raised, capped = [], [], [], [], []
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
        inert = inertia.get(j, 0.0)
        if servo is not None:
            kp, kd = servo.kp, servo.kd
            fm.gain_sources[j] = "the file's position actuator"
        elif inert > 0:
            kp, kd = inert * omega**2, 2 * SERVO_DAMPING_RATIO * inert * omega
            derived.append(j)
            fm.gain_sources[j] = "reflected inertia"
        else:
            kp = torque / FULL_TORQUE_ERROR
            kd = kp / 50.0
            fm.gain_sources[j] = "torque limit"
        if j in leg_joints and "kp" not in params and kp < stance_kp:
            # the joint's effective inertia as it will be simulated: a config's armature replaces the file's
            dof = fm.model.jnt_dofadr[mujoco.mj_name2id(fm.model, mujoco.mjtObj.mjOBJ_JOINT, j)]
            armature = float(fm.model.dof_armature[dof])
            inert_sim = effective.get(j, 0.0) - armature + float(params.get("armature", armature))
            stable_kp = inert_sim * (MAX_SERVO_W_DT / timestep) ** 2 if inert_sim > 0 else stance_kp
            new_kp = min(stance_kp, stable_kp)
            if new_kp > kp:
                if stable_kp < stance_kp:
                    capped.append(j)
                # keep the damping ratio the file's gains had (or critical damping if they had none)
                ratio = kd / (2 * np.sqrt(kp * inert)) if kp > 0 and inert > 0 and kd > 0 else SERVO_DAMPING_RATIO
                kp = new_kp
                kd = max(kd, 2 * ratio * np.sqrt(kp * inert))
                raised.append(j)
                fm.gain_sources[j] = "raised to the stance stiffness"
        if "kp" in params or "kd" in params:
            fm.gain_sources[j] = "config"
        kp, kd = params.get("kp", kp), params.get("kd", kd)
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
    if derived:
        notes.append(
            f"servo gains from the joints' reflected inertia at home (w = {SERVO_FREQUENCY_SCALE:g} sqrt(g/L) = "
            f"{omega:.3g} rad/s, damping ratio {SERVO_DAMPING_RATIO:g}): {few_names(derived)}"
        )
    if raised:
        notes.append(
            f"leg joints' kp raised to {STANCE_STIFFNESS_SHARE:g} x m g h = {stance_kp:.4g} N m/rad (softer, the "
            f"{mass:.3g} kg robot folds over a stance ankle; 'kp' in the config overrides): {few_names(raised)}"
        )
    if capped:
        notes.append(
            f"leg joints' kp raised only as far as the {timestep:g} s timestep integrates (sqrt(kp / I) dt <= "
            f"{MAX_SERVO_W_DT:g}; add 'armature' or a smaller 'timestep' in the config for more): {few_names(capped)}"
        )
    if defaulted:
        notes.append(f"no torque limit in the file for {few_names(defaulted)}: m g h / 4 = {fallback:.3g} N m")
    if clamped:
        notes.append(f"home angles outside the joint range moved to the nearest limit: {few_names(clamped)}")
    return out


def _check_names(fm: FileModel, parts: Parts, leg_joints: tuple[str, ...]) -> None:
    bodies = [mujoco.mj_id2name(fm.model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, fm.model.nbody)]
    roles = [("left foot", parts.feet[0]), ("right foot", parts.feet[1])] if parts.feet else []
    roles += [("left hand", parts.hands[0]), ("right hand", parts.hands[1])] if parts.hands else []
    roles += [("torso", parts.torso), ("pelvis", parts.pelvis)]
    for role, body in roles:
        if body not in bodies:
            raise SpotterError(f"unknown body {body!r} for the {role}; bodies in the file: {few_names(bodies, 40)}")
    hinges = fm.hinges()
    for j in leg_joints:
        if j not in hinges:
            raise SpotterError(f"unknown leg joint {j!r}; hinge joints in the file: {few_names(hinges, 40)}")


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
    leaned: list[str] = []
    balance_home(fm.model, fm.root, parts, fm.home, notes, leaned)
    fm.home_source = ", ".join([fm.home_source, *leaned])
    actuators = _actuator_params(fm, user, notes, parts.leg_joints)
    return RobotConfig(
        name=user.get("name", robot_name(fm.path)),
        torso=parts.torso,
        pelvis=parts.pelvis,
        feet=parts.feet,
        hands=hands,
        assist_points=_assist_points(fm, parts, user, notes),
        actuators=actuators,
        leg_joints=tuple(j for j in parts.leg_joints if j in actuators),
        timestep=_timestep(user),
        substeps=int(user.get("substeps", 4)),
        foot_friction=float(user.get("foot_friction", 0.8)),
    )
