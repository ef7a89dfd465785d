"""What the environment knows about every simulation after a step, as (num_envs, ...) arrays.

Read once per control step from the batch's sensor outputs; reward terms, terminations and observations all
read this one snapshot, so nothing is computed twice.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

from spotter.robots import Robot
from spotter.sim.arrays import Arrays, namespace
from spotter.sim.policy_io import quat_to_euler


def quat_z_axis(q: Any) -> Any:
    """The body z axis in world coordinates for (..., 4) quaternions."""
    xp = namespace(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return xp.stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)], axis=-1)


def heading_direction(q: Any) -> Any:
    """(N, 2) cos and sin of the heading (`quat_yaw`) of (N, 4) w-x-y-z quaternions, from their components by
    products and one square root, which round the same everywhere: NumPy's atan2 rounds differently on CPUs with
    and without AVX-512, and a force computed from it made the same kxr walk run learn differently on the two kinds
    of CPU. Straight up or down (no heading) it is (1, 0), as atan2(0, 0) = 0."""
    xp = namespace(q)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    sin, cos = 2 * (w * z + x * y), 1 - 2 * (y * y + z * z)
    norm = xp.sqrt(sin * sin + cos * cos)
    defined = norm > 1e-12
    safe = xp.where(defined, norm, 1.0)
    return xp.stack([xp.where(defined, cos / safe, 1.0), xp.where(defined, sin / safe, 0.0)], axis=1)


def rotate_to_heading(v: Any, yaw: Any) -> Any:
    """World-frame (N, 3) vectors in the yaw-only heading frame (x forward, y left, z up)."""
    xp = namespace(v)
    c, s = xp.cos(yaw), xp.sin(yaw)
    return xp.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)


class SimState:
    """A snapshot after one control step; each quantity is computed on first use from copies of the raw rows.

    torso_pos (N, 3) world [m]; torso_quat (N, 4); euler (N, 3) roll, pitch, yaw [rad]; gyro (N, 3) torso
    frame [rad/s]; torso_linvel (N, 3) torso frame [m/s]; base_linvel_heading (N, 3) root velocity in the
    heading frame [m/s]; yaw_rate (N,) [rad/s]; up_z (N,) torso z axis' world z (1 upright); foot_pos,
    foot_linvel (N, 2, 3) sole sites in world; foot_tilt (N, 2) [rad]; foot_contact (N, 2) bool;
    nonfoot_contact (N,) bool; com_pos (N, 3); joint_pos, joint_vel, torque (N, nu) [rad, rad/s, N m].
    Arrays of the reader's namespace and device (`spotter.sim.arrays`).
    """

    def __init__(self, reader: "StateReader", sensordata: Any, qpos: Any, qvel: Any, torque: Any):
        self._r = reader
        self.xp = reader.arrays.xp
        copy = reader.arrays.copy
        self.sd, self.qpos, self.qvel = copy(sensordata), copy(qpos), copy(qvel)
        self.torque = copy(torque)

    def _pair(self, span: slice) -> Any:
        return self.xp.reshape(self.sd[:, span], (self.sd.shape[0], 2, -1))

    @cached_property
    def torso_pos(self) -> Any:
        return self.sd[:, self._r.torso_pos]

    @cached_property
    def torso_quat(self) -> Any:
        return self.sd[:, self._r.torso_quat]

    @cached_property
    def euler(self) -> Any:
        return quat_to_euler(self.torso_quat)

    @cached_property
    def gyro(self) -> Any:
        return self.sd[:, self._r.gyro]

    @cached_property
    def torso_linvel(self) -> Any:
        return self.sd[:, self._r.torso_linvel]

    @cached_property
    def base_linvel_heading(self) -> Any:
        return rotate_to_heading(self.qvel[:, 0:3], self.euler[:, 2])

    @cached_property
    def yaw_rate(self) -> Any:
        return _root_yaw_rate(self.qpos[:, 3:7], self.qvel[:, 3:6])

    @cached_property
    def up_z(self) -> Any:
        return quat_z_axis(self.torso_quat)[:, 2]

    @cached_property
    def foot_pos(self) -> Any:
        return self._pair(self._r.foot_pos)

    @cached_property
    def foot_tilt(self) -> Any:
        """(N, 2) angle between each sole's normal and world z [rad]."""
        q = self._pair(self._r.foot_quat)
        cos = 1.0 - 2.0 * (q[:, :, 1] ** 2 + q[:, :, 2] ** 2)
        return self.xp.acos(self.xp.clip(cos, -1.0, 1.0))

    @cached_property
    def foot_linvel(self) -> Any:
        return self._pair(self._r.foot_linvel)

    @cached_property
    def _contact_counts(self) -> Any:
        return self._pair(self._r.foot_contacts)[:, :, 0]

    @cached_property
    def foot_contact(self) -> Any:
        return self._contact_counts > 0

    @cached_property
    def nonfoot_contact(self) -> Any:
        return self.sd[:, self._r.robot_contacts][:, 0] > self.xp.sum(self._contact_counts, axis=1)

    @cached_property
    def com_pos(self) -> Any:
        return self.sd[:, self._r.com_pos]

    @cached_property
    def joint_pos(self) -> Any:
        return self.qpos[:, self._r.qpos_adr]

    @cached_property
    def joint_vel(self) -> Any:
        return self.qvel[:, self._r.dof_adr]


class StateReader:
    """Slices of `sensordata` and state rows for one robot, resolved once (the joint indices on the arrays'
    device)."""

    def __init__(self, robot: Robot, arrays: Arrays | None = None):
        s = robot.sensor
        self.robot = robot
        self.arrays = arrays or Arrays.numpy()
        self.qpos_adr, self.dof_adr = self.arrays.constant(robot.qpos_adr), self.arrays.constant(robot.dof_adr)
        self.torso_quat, self.gyro, self.torso_linvel, self.torso_pos = (
            s("torso_quat"),
            s("torso_gyro"),
            s("torso_linvel"),
            s("torso_pos"),
        )
        self.foot_pos, self.foot_quat, self.foot_linvel, self.foot_contacts = (
            _adjacent(s(f"foot_left_{kind}"), s(f"foot_right_{kind}")) for kind in ("pos", "quat", "linvel", "contacts")
        )
        self.robot_contacts = s("robot_contacts")
        self.com_pos = s("com_pos")

    def read(self, sensordata: Any, qpos: Any, qvel: Any, torque: Any) -> SimState:
        return SimState(self, sensordata, qpos, qvel, torque)


def _adjacent(left: slice, right: slice) -> slice:
    assert left.stop == right.start, "left/right sensors must be adjacent"
    return slice(left.start, right.stop)


def _root_yaw_rate(quat: Any, local_angvel: Any) -> Any:
    """World z component of the root's angular velocity (MuJoCo's free-joint qvel is in the body frame)."""
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    # third row of the rotation matrix
    r20, r21, r22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    return r20 * local_angvel[:, 0] + r21 * local_angvel[:, 1] + r22 * local_angvel[:, 2]
