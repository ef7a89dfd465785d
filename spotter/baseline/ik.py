"""Leg inverse kinematics: joint angles that put each foot at a target pose for a given base pose.

Damped least squares, per leg, warm-started from the last solution, so one solver serves the built-in 6-DoF
legs and imported legs of any hinge/slide layout alike. The legs are solved in the base frame (the base held at
the origin), so each leg may have its own base pose; the Jacobian columns come straight from the joint axes and
anchors after one `mj_kinematics` per iteration (no `mj_comPos` / `mj_jacBody`), both legs in one batch.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from spotter.robots import Robot


def leg_joint_indices(robot: Robot, foot_body: int) -> np.ndarray:
    """Actuator indices of the actuated joints on the path from the root to `foot_body`."""
    m = robot.model
    chain, b = set(), foot_body
    while b > 0:
        chain.add(b)
        b = int(m.body_parentid[b])
    out = []
    for i, name in enumerate(robot.joint_names):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        if int(m.jnt_bodyid[jid]) in chain:
            out.append(i)
    return np.asarray(out, dtype=int)


def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def quat_conj(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_mat(q: np.ndarray) -> np.ndarray:
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, q)
    return out.reshape(3, 3)


def frame_tilt(rot: np.ndarray) -> np.ndarray:
    """Roll and pitch [rad] of a rotation matrix (world z axis seen in the body frame)."""
    x, y, z = (float(v) for v in rot[2])  # world z in body coordinates is the third row
    return np.array([math.atan2(y, z), math.atan2(-x, math.hypot(y, z))])


def frame_yaw(rot: np.ndarray) -> float:
    """Yaw [rad] of a rotation matrix (its x axis in the world's xy plane)."""
    return math.atan2(float(rot[1, 0]), float(rot[0, 0]))


class LegIK:
    """Solves both legs for a floating base pose: `solve(q, base_pos, base_quat, foot_pos, foot_quat)`, or
    each leg for its own base pose: `solve_legs(q, bases, foot_pos, foot_quat)`."""

    def __init__(self, robot: Robot, iterations: int = 6, damping: float | None = None, tolerance: float = 1e-4):
        self.robot, self.model = robot, robot.model
        m = self.model
        self.data = mujoco.MjData(m)
        self.data.qpos[:] = robot.qpos_home
        self.data.qpos[:3], self.data.qpos[3:7] = 0.0, (1.0, 0.0, 0.0, 0.0)  # the base frame
        # damping in units of the Jacobian's position rows squared (leg lengths): the same convergence for a
        # 0.3 m kit robot and a 1.8 m humanoid
        damping = 1e-3 * robot.height**2 if damping is None else damping
        self.iterations, self.damping, self.tolerance = iterations, damping, tolerance
        self.feet = np.asarray(robot.foot_bodies, dtype=int)
        self.legs = [leg_joint_indices(robot, f) for f in self.feet]
        if any(len(leg) < 6 for leg in self.legs):
            raise ValueError(f"{robot.name}: each leg needs 6 actuated joints for foot pose control")
        if len({len(leg) for leg in self.legs}) != 1:
            raise ValueError(f"{robot.name}: both legs need the same number of actuated joints")
        self.qadr = np.stack([robot.qpos_adr[leg] for leg in self.legs])  # (2, n)
        jids = np.stack(
            [[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, robot.joint_names[i]) for i in leg] for leg in self.legs]
        )
        types = m.jnt_type[jids]
        if np.any((types != mujoco.mjtJoint.mjJNT_HINGE) & (types != mujoco.mjtJoint.mjJNT_SLIDE)):
            raise ValueError(f"{robot.name}: leg joints must be hinges or slides")
        self.jids, self.hinge = jids, types == mujoco.mjtJoint.mjJNT_HINGE  # (2, n)
        self.lo = np.stack([robot.joint_range[leg, 0] for leg in self.legs])
        self.hi = np.stack([robot.joint_range[leg, 1] for leg in self.legs])
        self.all_hinge = bool(self.hinge.all())
        self._eye = damping * np.eye(6)
        self._jac = np.empty((2, 6, jids.shape[1]))
        self.residual = 0.0  # largest position error of the last solve [m]

    def forward(
        self, q: np.ndarray, base_pos: np.ndarray, base_quat: np.ndarray
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Foot (position, quaternion) in the world for actuated joint angles `q` (nu,) and a base pose."""
        d = self.data
        d.qpos[self.robot.qpos_adr] = q
        mujoco.mj_kinematics(self.model, d)
        rot = quat_mat(base_quat)
        return [(base_pos + rot @ d.xpos[f], quat_mul(base_quat, d.xquat[f])) for f in self.feet]

    def solve(
        self,
        q: np.ndarray,
        base_pos: np.ndarray,
        base_quat: np.ndarray,
        foot_pos: list[np.ndarray],
        foot_quat: list[np.ndarray],
    ) -> np.ndarray:
        """Actuated joint angles (nu,): `q` with both legs' joints replaced by the solution."""
        return self.solve_legs(q, [(base_pos, base_quat)] * 2, foot_pos, foot_quat)

    def solve_legs(
        self,
        q: np.ndarray,
        bases: list[tuple[np.ndarray, np.ndarray]],
        foot_pos: list[np.ndarray],
        foot_quat: list[np.ndarray],
    ) -> np.ndarray:
        """As `solve`, with base pose `bases[i]` (position, quaternion) for leg i."""
        m, d = self.model, self.data
        # targets in each leg's base frame
        pos_t = np.stack([quat_mat(bq).T @ (p - bp) for (bp, bq), p in zip(bases, foot_pos)])
        quat_t = [quat_mul(quat_conj(bq), fq) for (_, bq), fq in zip(bases, foot_quat)]
        q = q.copy()
        d.qpos[self.robot.qpos_adr] = q
        qleg = np.minimum(np.maximum(d.qpos[self.qadr], self.lo), self.hi)
        rot, err, jac = np.zeros(3), np.zeros((2, 6, 1)), self._jac
        feet, jflat, shape = self.feet, self.jids.ravel(), self.jids.shape
        for _ in range(self.iterations):
            d.qpos[self.qadr] = qleg
            mujoco.mj_kinematics(m, d)
            foot_xyz = d.xpos[feet]  # (2, 3)
            err[:, :3, 0] = pos_t - foot_xyz
            for side in (0, 1):
                mujoco.mju_subQuat(rot, quat_t[side], d.xquat[feet[side]])
                err[side, 3:, 0] = d.xmat[feet[side]].reshape(3, 3) @ rot
            self.residual = float(np.abs(err[:, :3]).max())
            if self.residual < self.tolerance and float(np.abs(err[:, 3:]).max()) < 10 * self.tolerance:
                break
            axes = d.xaxis[jflat].reshape(*shape, 3)  # (2, n, 3)
            r = foot_xyz[:, None, :] - d.xanchor[jflat].reshape(*shape, 3)
            ax, ay, az = axes[..., 0], axes[..., 1], axes[..., 2]
            rx, ry, rz = r[..., 0], r[..., 1], r[..., 2]
            jac[:, 0], jac[:, 1], jac[:, 2] = ay * rz - az * ry, az * rx - ax * rz, ax * ry - ay * rx
            jac[:, 3], jac[:, 4], jac[:, 5] = ax, ay, az
            if not self.all_hinge:  # slide columns: translation along the axis, no rotation
                jac[:, :3] = np.where(self.hinge[:, None, :], jac[:, :3], axes.transpose(0, 2, 1))
                jac[:, 3:] *= self.hinge[:, None, :]
            jt = jac.transpose(0, 2, 1)
            step = jt @ np.linalg.solve(jac @ jt + self._eye, err)
            qleg = np.minimum(np.maximum(qleg + step[..., 0], self.lo), self.hi)
        d.qpos[self.qadr] = qleg
        q[self.legs[0]] = d.qpos[self.qadr[0]]
        q[self.legs[1]] = d.qpos[self.qadr[1]]
        return q
