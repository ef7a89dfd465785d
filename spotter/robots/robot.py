"""The robot object every other part of Spotter uses: a compiled MuJoCo model plus its named places.

Built-in robots and imported files end up here through the same `assemble` function, which adds the
floor, collision filtering, one position actuator per joint, the named sites (torso IMU, feet soles,
hands, the two assist points) and the sensors the environments read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from spotter.errors import SpotterError

Vec3 = tuple[float, float, float]

# collision bits: robot geoms touch the floor, not each other (the two feet get an explicit pair)
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 2, 1
_FLOOR_CONTYPE, _FLOOR_CONAFFINITY = 1, 2


@dataclass(frozen=True)
class ActuatorParams:
    kp: float  # [N m / rad]
    kd: float  # [N m s / rad]
    torque: float  # [N m]
    velocity: float  # [rad/s] servo speed limit: targets move at most this fast
    home: float = 0.0  # [rad]


@dataclass(frozen=True)
class RobotConfig:
    """The names and numbers that turn a bare kinematic model into a Spotter robot."""

    name: str
    torso: str
    pelvis: str
    feet: tuple[str, str]  # left, right body names
    hands: tuple[str, str]
    assist_points: tuple[tuple[str, Vec3], tuple[str, Vec3]]  # (body, offset) left, right
    actuators: dict[str, ActuatorParams]  # joint name -> params; dict order is actuator order
    leg_joints: tuple[str, ...]
    timestep: float = 0.005
    substeps: int = 4
    foot_friction: float = 0.8


@dataclass
class Robot:
    name: str
    config: RobotConfig
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    joint_names: list[str]  # actuated joints, in actuator order
    kp: np.ndarray
    kd: np.ndarray
    torque_limit: np.ndarray
    velocity_limit: np.ndarray
    joint_range: np.ndarray  # (nu, 2)
    home_joint_pos: np.ndarray  # (nu,)
    qpos_home: np.ndarray  # (nq,) with the soles on the floor
    qpos_adr: np.ndarray  # (nu,) qpos index of each actuated joint
    dof_adr: np.ndarray  # (nu,) qvel index of each actuated joint
    leg_mask: np.ndarray  # (nu,) bool
    torso_body: int
    pelvis_body: int
    foot_bodies: tuple[int, int]
    hand_bodies: tuple[int, int]
    assist_bodies: tuple[int, int]
    assist_sites: tuple[int, int]
    mass: float  # [kg]
    height: float  # [m] standing height in the home pose
    base_height: float  # [m] root body height in the home pose
    locked_joints: tuple[str, ...] = ()
    notes: list[str] = field(default_factory=list)  # what an import dropped or inferred

    @property
    def nu(self) -> int:
        return self.model.nu

    @property
    def weight(self) -> float:
        """m g [N]."""
        return self.mass * float(-self.model.opt.gravity[2])

    @property
    def control_dt(self) -> float:
        return self.model.opt.timestep * self.config.substeps

    def sensor(self, name: str) -> slice:
        """The slice of `sensordata` that sensor `name` fills."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sid < 0:
            raise KeyError(name)
        adr = int(self.model.sensor_adr[sid])
        return slice(adr, adr + int(self.model.sensor_dim[sid]))

    def to_xml(self) -> str:
        return self.spec.to_xml()

    def summary(self) -> dict:
        """The JSON object `spotter robots show --json` prints."""
        joints = []
        for i, name in enumerate(self.joint_names):
            joints.append(
                {
                    "name": name,
                    "range_rad": [float(self.joint_range[i, 0]), float(self.joint_range[i, 1])],
                    "torque_nm": float(self.torque_limit[i]),
                    "velocity_rad_s": float(self.velocity_limit[i]),
                    "kp": float(self.kp[i]),
                    "kd": float(self.kd[i]),
                    "home_rad": float(self.home_joint_pos[i]),
                    "leg": bool(self.leg_mask[i]),
                }
            )
        return {
            "name": self.name,
            "mass_kg": round(self.mass, 4),
            "height_m": round(self.height, 4),
            "base_height_m": round(self.base_height, 4),
            "dof": int(self.nu),
            "timestep_s": float(self.model.opt.timestep),
            "substeps": int(self.config.substeps),
            "control_dt_s": float(self.control_dt),
            "torso": self.config.torso,
            "pelvis": self.config.pelvis,
            "feet": list(self.config.feet),
            "hands": list(self.config.hands),
            "assist_points": [[b, list(o)] for b, o in self.config.assist_points],
            "locked_joints": list(self.locked_joints),
            "joints": joints,
            "notes": list(self.notes),
        }


def _body(spec: mujoco.MjSpec, name: str, role: str) -> mujoco.MjsBody:
    body = spec.body(name)
    if body is None:
        names = [b.name for b in spec.bodies if b.name]
        raise SpotterError(f"unknown body {name!r} for the {role}; the model has: {', '.join(names[:40])}")
    return body


def lock_joints(spec: mujoco.MjSpec, config: RobotConfig, names: list[str]) -> RobotConfig:
    """Weld each named joint at its home angle: the joint and its actuator disappear from the model."""
    actuators = dict(config.actuators)
    for name in names:
        joint = spec.joint(name)
        if joint is None or joint.type != mujoco.mjtJoint.mjJNT_HINGE:
            hinges = [j.name for j in spec.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
            raise SpotterError(f"cannot lock {name!r}: no such hinge joint; joints are: {', '.join(hinges)}")
        angle = actuators[name].home if name in actuators else 0.0
        body = joint.parent
        # the child keeps the pose it has at the locked angle: rotate its frame about the joint axis
        axis = np.asarray(joint.axis, dtype=float)
        rot = np.zeros(4)
        mujoco.mju_axisAngle2Quat(rot, axis / np.linalg.norm(axis), angle)
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, np.asarray(body.quat, dtype=float), rot)
        body.quat = quat
        spec.delete(joint)
        actuators.pop(name, None)
    return RobotConfig(
        **{
            **config.__dict__,
            "actuators": actuators,
            "leg_joints": tuple(j for j in config.leg_joints if j not in names),
        }
    )


def _strip_actuators_and_sensors(spec: mujoco.MjSpec) -> None:
    for act in list(spec.actuators):
        spec.delete(act)
    for sensor in list(spec.sensors):
        spec.delete(sensor)


def _add_floor(spec: mujoco.MjSpec) -> None:
    for geom in spec.worldbody.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_PLANE:
            spec.delete(geom)
    spec.add_texture(
        name="spotter_grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=256,
        height=256,
        rgb1=[0.25, 0.3, 0.35],
        rgb2=[0.35, 0.4, 0.45],
    )
    mat = spec.add_material(name="spotter_floor")
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "spotter_grid"
    mat.texrepeat = [8, 8]
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        material="spotter_floor",
        contype=_FLOOR_CONTYPE,
        conaffinity=_FLOOR_CONAFFINITY,
    )
    spec.worldbody.add_light(
        name="spotter_sun", pos=[0, 0, 4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )


def _set_options(spec: mujoco.MjSpec, config: RobotConfig) -> None:
    opt = spec.option
    opt.timestep = config.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    opt.iterations = 10
    opt.ls_iterations = 10


def _add_actuators(spec: mujoco.MjSpec, config: RobotConfig) -> None:
    for jname, p in config.actuators.items():
        joint = spec.joint(jname)
        if joint is None:
            raise SpotterError(f"actuator config names joint {jname!r}, which the model does not have")
        act = spec.add_actuator(name=jname, target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=p.kp, kv=p.kd)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-p.torque, p.torque]
        if joint.limited == mujoco.mjtLimited.mjLIMITED_FALSE:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-np.pi, np.pi]
        else:
            act.inheritrange = 1.0  # ctrlrange = joint range, in the file's angle unit


def _set_collision(spec: mujoco.MjSpec, config: RobotConfig) -> tuple[str, str]:
    """Robot geoms collide with the floor only; visual-only geoms (no mass, group >= 3) never collide."""
    foot_geoms: list[str] = []
    for geom in spec.geoms:
        if geom.parent.name == "world" or geom.parent == spec.worldbody:
            continue
        geom.contype, geom.conaffinity = _ROBOT_CONTYPE, _ROBOT_CONAFFINITY
        geom.condim = 3
        geom.friction = [config.foot_friction, 0.005, 0.0001]
    for side, foot in enumerate(config.feet):
        body = _body(spec, foot, "foot")
        geoms = [g for g in body.geoms if g.contype or g.conaffinity]
        if not geoms:
            raise SpotterError(f"foot body {foot!r} has no collision geometry")
        # the largest geom of the foot is its sole
        sole = max(geoms, key=lambda g: float(np.prod(np.maximum(np.asarray(g.size[:3]), 1e-3))))
        if not sole.name:
            sole.name = f"spotter_sole_{'left' if side == 0 else 'right'}"
        foot_geoms.append(sole.name)
    spec.add_pair(name="feet", geomname1=foot_geoms[0], geomname2=foot_geoms[1])
    return foot_geoms[0], foot_geoms[1]


def _sole_point(spec: mujoco.MjSpec, geom_name: str) -> list[float]:
    """The sole's contact point in its foot's frame: the bottom face's centre of an upright box sole, else the
    geom's centre. Foot position and slip are measured there: measured at the foot body's origin (the ankle, 3 cm
    above kxr's sole and 10 cm above jaxon's), a foot rocking on the floor read as slip, and a foot lifted a
    millimetre read as the clearance of a swing."""
    geom = spec.geom(geom_name)
    pos = np.asarray(geom.pos, dtype=float)
    upright = np.allclose(np.asarray(geom.quat), [1.0, 0.0, 0.0, 0.0])
    if geom.type == mujoco.mjtGeom.mjGEOM_BOX and upright:
        pos = pos - np.array([0.0, 0.0, float(geom.size[2])])
    return pos.tolist()


def _add_sites_and_sensors(spec: mujoco.MjSpec, config: RobotConfig, soles: tuple[str, str]) -> None:
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    torso = _body(spec, config.torso, "torso")
    _body(spec, config.pelvis, "pelvis")
    torso.add_site(name="imu", pos=[0, 0, 0])
    for (bname, offset), side in zip(config.assist_points, ("left", "right")):
        _body(spec, bname, "assist point").add_site(name=f"assist_{side}", pos=list(offset), size=[0.01, 0, 0])
    for hand, side in zip(config.hands, ("left", "right")):
        _body(spec, hand, "hand").add_site(name=f"hand_{side}", pos=[0, 0, 0])
    for foot, side, sole in zip(config.feet, ("left", "right"), soles):
        _body(spec, foot, "foot").add_site(name=f"foot_{side}", pos=_sole_point(spec, sole))

    def sensor(name: str, kind, objtype, objname: str, **extra) -> None:
        spec.add_sensor(name=name, type=kind, objtype=objtype, objname=objname, **extra)

    sensor("torso_quat", S.mjSENS_FRAMEQUAT, O.mjOBJ_SITE, "imu")
    sensor("torso_gyro", S.mjSENS_GYRO, O.mjOBJ_SITE, "imu")
    sensor("torso_linvel", S.mjSENS_VELOCIMETER, O.mjOBJ_SITE, "imu")
    sensor("torso_pos", S.mjSENS_FRAMEPOS, O.mjOBJ_SITE, "imu")
    # left and right sensors of a kind are adjacent, so a pair reads as one (N, 2, k) view
    for kind, what in [("pos", S.mjSENS_FRAMEPOS), ("quat", S.mjSENS_FRAMEQUAT), ("linvel", S.mjSENS_FRAMELINVEL)]:
        for side in ("left", "right"):
            sensor(f"foot_{side}_{kind}", what, O.mjOBJ_SITE, f"foot_{side}")
    # contact counts with the floor ("found", data bit 0): per foot and for the whole robot
    for foot, side in zip(config.feet, ("left", "right")):
        sensor(
            f"foot_{side}_contacts",
            S.mjSENS_CONTACT,
            O.mjOBJ_BODY,
            foot,
            reftype=O.mjOBJ_GEOM,
            refname="floor",
            intprm=[1, 0, 1],
            dim=1,
        )
    root = spec.worldbody.first_body()
    sensor(
        "robot_contacts",
        S.mjSENS_CONTACT,
        O.mjOBJ_XBODY,
        root.name,
        reftype=O.mjOBJ_GEOM,
        refname="floor",
        intprm=[1, 0, 1],
        dim=1,
    )
    sensor("com_pos", S.mjSENS_SUBTREECOM, O.mjOBJ_BODY, root.name)


def _z_extent(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> float:
    """Half height of geom g along world z (exact for boxes, spheres, capsules, cylinders), after mj_kinematics."""
    size, R = model.geom_size[g], data.geom_xmat[g].reshape(3, 3)
    t = model.geom_type[g]
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        return float(np.abs(R[2]) @ size)
    if t == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(size[0])
    if t in (mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_CYLINDER):
        return float(abs(R[2, 2]) * size[1] + size[0])
    return float(model.geom_rbound[g])


def _lowest_point(model: mujoco.MjModel, data: mujoco.MjData, geoms: list[int]) -> float:
    return min(float(data.geom_xpos[g][2]) - _z_extent(model, data, g) for g in geoms)


def _highest_point(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    return max(float(data.geom_xpos[g][2]) + _z_extent(model, data, g) for g in geoms)


def assemble(
    spec: mujoco.MjSpec, config: RobotConfig, lock: list[str] | None = None, notes: list[str] | None = None
) -> Robot:
    """Instrument a bare kinematic spec (floating root body first under the world) into a `Robot`."""
    lock = list(lock or [])
    root = spec.worldbody.first_body()
    if root is None:
        raise SpotterError("the model has no bodies")
    if not any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in root.joints):
        for j in list(root.joints):
            spec.delete(j)
        root.add_freejoint(name="root")
    if lock:
        config = lock_joints(spec, config, lock)
    _strip_actuators_and_sensors(spec)
    _set_options(spec, config)
    _add_floor(spec)
    _add_actuators(spec, config)
    spec.compile()
    foot_geoms = _set_collision(spec, config)
    _add_sites_and_sensors(spec, config, foot_geoms)
    model = spec.compile()

    joint_names = list(config.actuators)
    jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joint_names]
    qpos_adr = np.array([model.jnt_qposadr[j] for j in jids], dtype=np.int64)
    dof_adr = np.array([model.jnt_dofadr[j] for j in jids], dtype=np.int64)
    home = np.array([config.actuators[n].home for n in joint_names])

    # home pose: joints at their home angles, soles on the floor
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    data.qpos[2] = 0.0
    data.qpos[qpos_adr] = home
    mujoco.mj_kinematics(model, data)
    sole_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in foot_geoms]
    base_height = -_lowest_point(model, data, sole_ids) + 1e-4
    data.qpos[2] = base_height
    mujoco.mj_kinematics(model, data)
    height = _highest_point(model, data)
    qpos_home = data.qpos.copy()
    _add_com_assist_sites(spec, model, data, config)
    spec.add_key(name="home", qpos=qpos_home.tolist(), ctrl=home.tolist())
    model = spec.compile()

    def bid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    def sid(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)

    acts = [config.actuators[n] for n in joint_names]
    return Robot(
        name=config.name,
        config=config,
        spec=spec,
        model=model,
        joint_names=joint_names,
        kp=np.array([a.kp for a in acts]),
        kd=np.array([a.kd for a in acts]),
        torque_limit=np.array([a.torque for a in acts]),
        velocity_limit=np.array([a.velocity for a in acts]),
        joint_range=model.actuator_ctrlrange.copy(),
        home_joint_pos=home,
        qpos_home=qpos_home,
        qpos_adr=qpos_adr,
        dof_adr=dof_adr,
        leg_mask=np.array([n in config.leg_joints for n in joint_names]),
        torso_body=bid(config.torso),
        pelvis_body=bid(config.pelvis),
        foot_bodies=(bid(config.feet[0]), bid(config.feet[1])),
        hand_bodies=(bid(config.hands[0]), bid(config.hands[1])),
        assist_bodies=(bid(config.assist_points[0][0]), bid(config.assist_points[1][0])),
        assist_sites=(sid("assist_left"), sid("assist_right")),
        mass=float(model.body_subtreemass[root_id(model)]),
        height=height,
        base_height=base_height,
        locked_joints=tuple(lock),
        notes=list(notes or []),
    )


def _add_com_assist_sites(spec: mujoco.MjSpec, model: mujoco.MjModel, data: mujoco.MjData, config: RobotConfig) -> None:
    """Sites `assist_com_left/right` on the pelvis at the height of the whole robot's centre of mass in the home
    pose, as far apart sideways as the shoulder points: a body-weight-support harness (`--assist-points com`)
    that lifts without the righting moment of a lift above the centre of mass."""
    mujoco.mj_comPos(model, data)
    pelvis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, config.pelvis)
    com = data.subtree_com[root_id(model)]
    local = data.xmat[pelvis].reshape(3, 3).T @ (com - data.xpos[pelvis])
    half_width = abs(float(config.assist_points[0][1][1]))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        pos = local + np.array([0.0, sign * half_width, 0.0])
        _body(spec, config.pelvis, "pelvis").add_site(name=f"assist_com_{side}", pos=pos.tolist(), size=[0.01, 0, 0])


def root_id(model: mujoco.MjModel) -> int:
    """Body id of the floating root: the body of the free joint."""
    free = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
    return int(model.jnt_bodyid[free[0]]) if len(free) else 1
