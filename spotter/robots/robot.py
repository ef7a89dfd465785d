"""The robot object every other part of Spotter uses: a compiled MuJoCo model plus its named places.

Built-in robots and imported files become one through the same `spotter.robots.assembly.assemble`, which adds
the floor, collision filtering, one position actuator per joint, the named sites (torso IMU, feet soles, hands,
the two assist points) and the sensors the environments read. Everything it adds is named with
`RESERVED_PREFIX`, so that an imported file's own names (a site `imu`, a geom `floor`) never collide.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import mujoco
import numpy as np

Vec3 = tuple[float, float, float]

RESERVED_PREFIX = "spotter_"  # every site, sensor, actuator, geom, key and light that Spotter adds


def ours(name: str) -> str:
    """The model name of something Spotter adds (`ours("imu")` is the IMU site)."""
    return RESERVED_PREFIX + name


@dataclass(frozen=True)
class ActuatorParams:
    kp: float  # [N m / rad]
    kd: float  # [N m s / rad]
    torque: float  # [N m]
    velocity: float  # [rad/s] servo speed limit: targets move at most this fast
    home: float = 0.0  # [rad]
    # [rad] the targets' range when it is not the joint's (a reused position actuator's ctrlrange)
    ctrlrange: tuple[float, float] | None = None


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
    baseline_speed: float | None = None  # [m/s] see RobotDescription.baseline_speed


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
        """The slice of `sensordata` that Spotter's sensor `name` (unprefixed, e.g. "torso_quat") fills."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SENSOR, ours(name))
        if sid < 0:
            raise KeyError(name)
        adr = int(self.model.sensor_adr[sid])
        return slice(adr, adr + int(self.model.sensor_dim[sid]))

    def site(self, name: str) -> int:
        """Id of Spotter's site `name` (unprefixed, e.g. "hand_left")."""
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, ours(name))
        if sid < 0:
            raise KeyError(name)
        return sid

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


def root_id(model: mujoco.MjModel) -> int:
    """Body id of the floating root: the body of the free joint."""
    free = np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
    return int(model.jnt_bodyid[free[0]]) if len(free) else 1


HOME_KEY = 0  # the keyframe `assemble` adds: joints at home, soles on the floor, the servos holding home


def home_data(model: mujoco.MjModel, forward: bool = True) -> mujoco.MjData:
    """A new MjData of `model` at the robot's home keyframe; with `forward`, its positions, contacts and sensors
    computed (as a step would see them)."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, HOME_KEY)
    if forward:
        mujoco.mj_forward(model, data)
    return data


def action_joint_index(robot: Robot, patterns: tuple[str, ...] | None) -> np.ndarray:
    """Indices of the joints whose names match one of `patterns` (a skill's driven joints); None: every joint."""
    if patterns is None:
        return np.arange(robot.nu)
    index = [i for i, name in enumerate(robot.joint_names) if any(re.search(p, name) for p in patterns)]
    # an imported robot whose names follow no known convention: the policy drives every joint
    return np.array(index) if index else np.arange(robot.nu)


def torso_height_at_home(robot: Robot) -> float:
    """[m] the torso body's height in the home pose."""
    return float(home_data(robot.model).xpos[robot.torso_body][2])


def com_height_at_home(robot: Robot) -> float:
    """[m] the whole robot's centre of mass height in the home pose."""
    return float(home_data(robot.model).subtree_com[root_id(robot.model)][2])
