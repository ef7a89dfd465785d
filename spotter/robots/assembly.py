"""`assemble`: a bare kinematic spec made a Spotter robot (floor, collisions, servos, sites, sensors, home key)."""

from __future__ import annotations

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.robots.geometry import highest_point, lowest_point, sole_of_geoms, spec_geom_collides
from spotter.robots.robot import Robot, RobotConfig, ours, root_id

# collision bits: robot geoms touch the floor, not each other (the two feet get an explicit pair)
_ROBOT_CONTYPE, _ROBOT_CONAFFINITY = 2, 1
_FLOOR_CONTYPE, _FLOOR_CONAFFINITY = 1, 2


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
        name=ours("grid"),
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=256,
        height=256,
        rgb1=[0.25, 0.3, 0.35],
        rgb2=[0.35, 0.4, 0.45],
    )
    mat = spec.add_material(name=ours("floor"))
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = ours("grid")
    mat.texrepeat = [8, 8]
    # every contact setting given: a file's default class must not shape the floor
    spec.worldbody.add_geom(
        name=ours("floor"),
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        material=ours("floor"),
        contype=_FLOOR_CONTYPE,
        conaffinity=_FLOOR_CONAFFINITY,
        condim=3,
        friction=[1.0, 0.005, 0.0001],
        solref=[0.02, 1.0],
        solimp=[0.9, 0.95, 0.001, 0.5, 2.0],
        priority=0,
        margin=0.0,
        gap=0.0,
        group=0,
    )
    spec.worldbody.add_light(
        name=ours("sun"), pos=[0, 0, 4], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    )


def _set_options(spec: mujoco.MjSpec, config: RobotConfig) -> None:
    opt = spec.option
    opt.timestep = config.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    opt.iterations = 10
    opt.ls_iterations = 10


def joint_ranges(model: mujoco.MjModel, names: list[str]) -> dict[str, tuple[float, float] | None]:
    """Each joint's range in radians (the compiled model's: degrees and autolimits resolved), None if unlimited."""
    out: dict[str, tuple[float, float] | None] = {}
    for name in names:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        out[name] = (float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1])) if model.jnt_limited[j] else None
    return out


def _add_actuators(spec: mujoco.MjSpec, config: RobotConfig, ranges: dict[str, tuple[float, float] | None]) -> None:
    for jname, p in config.actuators.items():
        if spec.joint(jname) is None:
            raise SpotterError(f"actuator config names joint {jname!r}, which the model does not have")
        act = spec.add_actuator(name=ours(jname), target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=p.kp, kv=p.kd)
        # a file's default class may give actuators gears, filters, delays or inheritrange: reset them all
        act.gear = [1.0, 0, 0, 0, 0, 0]
        act.armature, act.damping, act.delay = 0.0, [0.0, 0.0, 0.0], 0.0
        act.actlimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.inheritrange = 0.0
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-p.torque, p.torque]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = list(p.ctrlrange or ranges[jname] or (-np.pi, np.pi))


def _name_foot_geoms(spec: mujoco.MjSpec, config: RobotConfig) -> None:
    """Every colliding geom of the feet named (`spotter_sole_<side>[_<i>]` where the file gave none), before the
    spec is compiled: the soles and the foot sites are then found by name in the compiled model."""
    for side, foot in zip(("left", "right"), config.feet):
        geoms = [g for g in _body(spec, foot, "foot").geoms if spec_geom_collides(g)]
        if not geoms:
            raise SpotterError(
                f"foot body {foot!r} has no collision geometry; give the config a sole box, "
                '"sole": [length, width] (m), or name another body in "feet"'
            )
        for i, g in enumerate(geoms):
            if not g.name:
                g.name = ours(f"sole_{side}" if i == 0 else f"sole_{side}_{i}")


def _set_collision(
    spec: mujoco.MjSpec, model: mujoco.MjModel, config: RobotConfig
) -> tuple[tuple[str, str], list[str]]:
    """Robot geoms that collide in the file collide with the floor only; visual geoms stay visual. The two soles
    (each foot's largest colliding geom) also collide with each other. Returns the soles and every colliding geom
    of the feet."""
    for geom in spec.geoms:
        if geom.parent == spec.worldbody or not spec_geom_collides(geom):
            continue
        geom.contype, geom.conaffinity = _ROBOT_CONTYPE, _ROBOT_CONAFFINITY
        geom.condim = 3
        geom.friction = [config.foot_friction, 0.005, 0.0001]
    soles: list[str] = []
    foot_geoms: list[str] = []
    for side, foot in zip(("left", "right"), config.feet):
        geoms = [g for g in _body(spec, foot, "foot").geoms if spec_geom_collides(g)]
        # the sole is the geom with the largest bounding box (any type, meshes included)
        sole = max(geoms, key=lambda g: float(np.prod(np.maximum(model.geom_aabb[g.id, 3:], 1e-3))))
        soles.append(sole.name)
        foot_geoms.extend(g.name for g in geoms)
    spec.add_pair(name=ours("feet"), geomname1=soles[0], geomname2=soles[1])
    return (soles[0], soles[1]), foot_geoms


def _add_sites_and_sensors(
    spec: mujoco.MjSpec, model: mujoco.MjModel, config: RobotConfig, soles: tuple[str, str]
) -> None:
    """Spotter's sites (imu, assist points, hands, soles) and sensors. `model`: the spec compiled with its soles
    named."""
    names = list(config.actuators)
    qpos_adr = np.array([model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in names])
    home = np.array([config.actuators[n].home for n in names])
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    torso = _body(spec, config.torso, "torso")
    _body(spec, config.pelvis, "pelvis")

    def site(body: mujoco.MjsBody, name: str, pos) -> None:
        # type, size and group given, so that a body's childclass cannot restyle them
        body.add_site(name=ours(name), pos=list(pos), size=[0.01, 0, 0], type=mujoco.mjtGeom.mjGEOM_SPHERE, group=0)

    site(torso, "imu", (0, 0, 0))
    for (bname, offset), side in zip(config.assist_points, ("left", "right")):
        site(_body(spec, bname, "assist point"), f"assist_{side}", offset)
    for hand, side in zip(config.hands, ("left", "right")):
        site(_body(spec, hand, "hand"), f"hand_{side}", (0, 0, 0))
    for foot, side, sole in zip(config.feet, ("left", "right"), soles):
        body = _body(spec, foot, "foot")
        geoms = [g.name for g in body.geoms if spec_geom_collides(g)] or [sole]
        site(body, f"foot_{side}", sole_of_geoms(spec, model, geoms, home, qpos_adr.astype(np.int64)))

    def sensor(name: str, kind, objtype, objname: str, **extra) -> None:
        if objtype == O.mjOBJ_SITE:
            objname = ours(objname)
        spec.add_sensor(name=ours(name), type=kind, objtype=objtype, objname=objname, **extra)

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
            refname=ours("floor"),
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
        refname=ours("floor"),
        intprm=[1, 0, 1],
        dim=1,
    )
    sensor("com_pos", S.mjSENS_SUBTREECOM, O.mjOBJ_BODY, root.name)


def _prepare_spec(spec: mujoco.MjSpec, config: RobotConfig, lock: list[str]) -> RobotConfig:
    """A free root joint, the locked joints welded, the file's actuators, sensors and keys removed, Spotter's options
    and floor added; returns the config less the locked joints."""
    root = spec.worldbody.first_body()
    if root is None:
        raise SpotterError("the model has no bodies")
    if not any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in root.joints):
        for j in list(root.joints):
            spec.delete(j)
        root.add_freejoint(name=ours("root"))
    if lock:
        config = lock_joints(spec, config, lock)
    _strip_actuators_and_sensors(spec)
    for key in list(spec.keys):  # their qpos no longer fits: the home key below replaces them
        spec.delete(key)
    _set_options(spec, config)
    _add_floor(spec)
    return config


def _home_pose(
    model: mujoco.MjModel, qpos_adr: np.ndarray, home: np.ndarray, foot_geoms: list[str]
) -> tuple[np.ndarray, float, float]:
    """The home pose (joints at their home angles, soles on the floor): its qpos, the root's height and the
    robot's standing height."""
    data = mujoco.MjData(model)
    data.qpos[:] = model.qpos0
    data.qpos[2] = 0.0
    data.qpos[qpos_adr] = home
    mujoco.mj_kinematics(model, data)
    sole_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in foot_geoms]  # every foot geom
    base_height = -lowest_point(model, data, sole_ids) + 1e-4
    data.qpos[2] = base_height
    mujoco.mj_kinematics(model, data)
    height = highest_point(model, data)
    return data.qpos.copy(), base_height, height


def assemble(
    spec: mujoco.MjSpec, config: RobotConfig, lock: list[str] | None = None, notes: list[str] | None = None
) -> Robot:
    """Instrument a bare kinematic spec (floating root body first under the world) into a `Robot`."""
    lock = list(lock or [])
    config = _prepare_spec(spec, config, lock)
    _name_foot_geoms(spec, config)
    bare = spec.compile()
    _add_actuators(spec, config, joint_ranges(bare, list(config.actuators)))
    soles, foot_geoms = _set_collision(spec, bare, config)
    _add_sites_and_sensors(spec, bare, config, soles)
    model = spec.compile()

    joint_names = list(config.actuators)
    jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in joint_names]
    qpos_adr = np.array([model.jnt_qposadr[j] for j in jids], dtype=np.int64)
    dof_adr = np.array([model.jnt_dofadr[j] for j in jids], dtype=np.int64)
    home = np.array([config.actuators[n].home for n in joint_names])
    qpos_home, base_height, height = _home_pose(model, qpos_adr, home, foot_geoms)
    spec.add_key(name=ours("home"), qpos=qpos_home.tolist(), ctrl=home.tolist())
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
        assist_sites=(sid(ours("assist_left")), sid(ours("assist_right"))),
        mass=float(model.body_subtreemass[root_id(model)]),
        height=height,
        base_height=base_height,
        locked_joints=tuple(lock),
        notes=list(notes or []),
    )
