"""Rough floors for the experiments: small free-rolling pipes scattered on the walking path, and soles of another
friction (high-friction socks, slippery ground).

Pipes are free bodies added after the robot (its qpos, bodies and sensors keep their indices) and collide with the
floor, the robot and each other; the home keyframe gets their resting poses, so every reset puts them back."""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from spotter.robots import Robot
from spotter.robots.geometry import colliding_geoms, spec_geom_collides
from spotter.robots.robot import ours

PIPE_CONTYPE = PIPE_CONAFFINITY = 3  # collides with the floor (1/2) and the robot (2/1)


@dataclass(frozen=True)
class PipeField:
    radius: float  # [m]
    length: float  # [m]
    mass: float  # [kg] each
    start_x: float  # [m] first pipe's distance ahead of the robot
    end_x: float  # [m]
    spacing: float  # [m] mean gap along the path (exponential)
    half_width: float  # [m] pipes' centres lie within +-half_width of the path
    max_skew_deg: float = 30.0  # pipe axis within this angle of lying across the path
    seed: int = 0


def pipe_field_for(robot: Robot, length_m: float, seed: int = 0) -> PipeField:
    """Sizes scaled by the robot's leg (its standing root height): radius 4 %, length 60 %, a pipe every
    half leg length on average along `length_m` of path, mass 2 % of the robot's per pipe."""
    leg = robot.base_height
    return PipeField(
        radius=0.04 * leg,
        length=0.6 * leg,
        mass=0.02 * robot.mass,
        start_x=0.6 * leg,
        end_x=0.6 * leg + length_m,
        spacing=0.5 * leg,
        half_width=0.5 * leg,
        seed=seed,
    )


def pipe_poses(field: PipeField) -> np.ndarray:
    """(k, 7) resting poses (x, y, z, quaternion) of the pipes, lying across the path."""
    rng = np.random.default_rng(field.seed)
    xs, x = [], field.start_x
    while x < field.end_x:
        xs.append(x)
        x += rng.exponential(field.spacing) + 2 * field.radius
    poses = []
    for x in xs:
        y = rng.uniform(-field.half_width, field.half_width)
        yaw = np.pi / 2 + np.radians(rng.uniform(-field.max_skew_deg, field.max_skew_deg))
        lying, turn, quat = np.zeros(4), np.zeros(4), np.zeros(4)
        mujoco.mju_axisAngle2Quat(lying, np.array([0.0, 1.0, 0.0]), np.pi / 2)  # cylinder axis z -> x
        mujoco.mju_axisAngle2Quat(turn, np.array([0.0, 0.0, 1.0]), yaw)
        mujoco.mju_mulQuat(quat, turn, lying)
        poses.append([x, y, field.radius, *quat])
    return np.array(poses).reshape(-1, 7)


def with_terrain(robot: Robot, field: PipeField | None = None, sole_friction: float | None = None) -> Robot:
    """A copy of `robot` with the pipes of `field` on the floor and/or its soles' sliding friction set."""
    spec = robot.spec.copy()
    if sole_friction is not None:
        for geom in _sole_specs(spec, robot):
            geom.friction = [sole_friction, *list(geom.friction)[1:]]
    poses = pipe_poses(field) if field is not None else np.zeros((0, 7))
    for i, pose in enumerate(poses):
        body = spec.worldbody.add_body(name=f"pipe_{i}", pos=list(pose[:3]), quat=list(pose[3:]))
        body.add_freejoint(name=f"pipe_{i}")
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[field.radius, field.length / 2, 0.0],
            mass=field.mass,
            contype=PIPE_CONTYPE,
            conaffinity=PIPE_CONAFFINITY,
            condim=3,
            friction=[1.0, 0.005, 0.0001],
            rgba=[0.85, 0.55, 0.2, 1.0],
        )
    qpos_home = np.concatenate([robot.qpos_home, poses.ravel()])
    key = spec.key(ours("home"))
    key.qpos = qpos_home.tolist()
    model = spec.compile()
    return replace(robot, spec=spec, model=model, qpos_home=qpos_home)


def contact_friction(robot: Robot) -> float:
    """The sliding friction of the soles' contact with the floor in the robot's own model: MuJoCo takes the larger
    of the two geoms' coefficients (kxr's soles say 0.8, the floor 1.0: its feet meet the floor at 1.0)."""
    m = robot.model
    floor = max(float(m.geom_friction[g, 0]) for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE)
    return max([floor, *(float(m.geom_friction[g, 0]) for g in _sole_geoms(robot))])


def with_sole_friction(robot: Robot, sliding: float, spin: bool = False) -> Robot:
    """A copy of `robot` whose feet meet the floor at sliding friction `sliding` whatever the floor's (the soles'
    geoms get a higher contact priority, so MuJoCo uses their coefficients). `spin`: also torsional and rolling
    friction, scaled from MuJoCo's defaults by `sliding` over the model's own `contact_friction`, and acting
    (condim 6): rubber dots resist a foot turning on the floor, which a point-contact model (condim 3) ignores."""
    ratio = sliding / contact_friction(robot)
    spec = robot.spec.copy()
    for geom in _sole_specs(spec, robot):
        torsion, rolling = list(geom.friction)[1:]
        geom.friction = [sliding, torsion * ratio, rolling * ratio] if spin else [sliding, torsion, rolling]
        geom.priority = 1
        if spin:
            geom.condim = 6
    return replace(robot, spec=spec, model=spec.compile())


def _sole_specs(spec: mujoco.MjSpec, robot: Robot) -> list[mujoco.MjsGeom]:
    """The colliding geoms of the robot's feet in `spec` (a copy of its spec), to edit before it compiles."""
    return [g for foot in robot.config.feet for g in spec.body(foot).geoms if spec_geom_collides(g)]


def _sole_geoms(robot: Robot) -> list[int]:
    m = robot.model
    return colliding_geoms(m, [m.body(foot).id for foot in robot.config.feet])
