"""Leg inverse kinematics: joint angles that put each foot at a target pose for a given base pose.

Damped least squares on MuJoCo's own body Jacobians (`mj_jacBody`), per leg, warm-started from the last
solution, so one solver serves the built-in 6-DoF legs and imported legs of any joint layout alike.
"""

from __future__ import annotations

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


class LegIK:
    """Solves both legs for a floating base pose: `solve(base_pos, base_quat, foot_pos, foot_quat)`."""

    def __init__(self, robot: Robot, iterations: int = 6, damping: float | None = None, tolerance: float = 1e-4):
        self.robot, self.model = robot, robot.model
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = robot.qpos_home
        # damping in units of the Jacobian's position rows squared (leg lengths): the same convergence for a
        # 0.3 m kit robot and a 1.8 m humanoid
        damping = 1e-3 * robot.height**2 if damping is None else damping
        self.iterations, self.damping, self.tolerance = iterations, damping, tolerance
        self.feet = robot.foot_bodies
        self.legs = [leg_joint_indices(robot, f) for f in self.feet]
        if any(len(leg) < 6 for leg in self.legs):
            raise ValueError(f"{robot.name}: each leg needs 6 actuated joints for foot pose control")
        self.qadr = [robot.qpos_adr[leg] for leg in self.legs]
        self.dadr = [robot.dof_adr[leg] for leg in self.legs]
        self.lo = [robot.joint_range[leg, 0] for leg in self.legs]
        self.hi = [robot.joint_range[leg, 1] for leg in self.legs]
        self._jacp = np.zeros((3, self.model.nv))
        self._jacr = np.zeros((3, self.model.nv))
        self.residual = 0.0  # largest position error of the last solve [m]

    def forward(
        self, q: np.ndarray, base_pos: np.ndarray, base_quat: np.ndarray
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Foot (position, quaternion) for actuated joint angles `q` (nu,) and a base pose."""
        d = self.data
        d.qpos[self.robot.qpos_adr] = q
        d.qpos[:3], d.qpos[3:7] = base_pos, base_quat
        mujoco.mj_kinematics(self.model, d)
        return [(d.xpos[f].copy(), d.xquat[f].copy()) for f in self.feet]

    def solve(
        self,
        q: np.ndarray,
        base_pos: np.ndarray,
        base_quat: np.ndarray,
        foot_pos: list[np.ndarray],
        foot_quat: list[np.ndarray],
    ) -> np.ndarray:
        """Actuated joint angles (nu,): `q` with both legs' joints replaced by the solution."""
        m, d = self.model, self.data
        q = q.copy()
        d.qpos[self.robot.qpos_adr] = q
        d.qpos[:3], d.qpos[3:7] = base_pos, base_quat
        rot = np.zeros(3)
        for _ in range(self.iterations):
            mujoco.mj_kinematics(m, d)
            errors = []
            for side, foot in enumerate(self.feet):
                err = np.empty(6)
                err[:3] = foot_pos[side] - d.xpos[foot]
                mujoco.mju_subQuat(rot, foot_quat[side], d.xquat[foot])
                err[3:] = d.xmat[foot].reshape(3, 3) @ rot
                errors.append(err)
            self.residual = max(float(np.abs(e[:3]).max()) for e in errors)
            if self.residual < self.tolerance and max(float(np.abs(e[3:]).max()) for e in errors) < 10 * self.tolerance:
                break
            mujoco.mj_comPos(m, d)  # the Jacobians read cdof
            for side, foot in enumerate(self.feet):
                mujoco.mj_jacBody(m, d, self._jacp, self._jacr, foot)
                jac = np.vstack([self._jacp[:, self.dadr[side]], self._jacr[:, self.dadr[side]]])
                step = jac.T @ np.linalg.solve(jac @ jac.T + self.damping * np.eye(6), errors[side])
                adr = self.qadr[side]
                d.qpos[adr] = np.clip(d.qpos[adr] + step, self.lo[side], self.hi[side])
        for side in range(2):
            q[self.legs[side]] = d.qpos[self.qadr[side]]
        return q
