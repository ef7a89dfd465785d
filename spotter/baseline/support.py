"""The feet as support: each sole's rectangle, the yaw rotation of the plane, and a ZMP clamped into the soles."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from spotter.baseline.footsteps import LEFT, RIGHT
from spotter.robots.geometry import colliding_geoms


def sole_rect(model: mujoco.MjModel, foot_body: int) -> tuple[np.ndarray, np.ndarray]:
    """Centre (2,) and half size (2,) of the foot's collision geoms in the foot frame (x forward)."""
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    for g in colliding_geoms(model, [foot_body]):
        center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        rot = rot.reshape(3, 3)
        for corner in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3):
            p = model.geom_pos[g] + rot @ (center + corner * half)
            lo, hi = np.minimum(lo, p[:2]), np.maximum(hi, p[:2])
    if not np.all(np.isfinite(lo)):
        raise ValueError(f"foot body {model.body(foot_body).name!r} has no collision geoms")
    return (lo + hi) / 2, (hi - lo) / 2


def rot2(yaw: float) -> np.ndarray:
    """The 2 x 2 rotation by `yaw` [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def clamp_to_both_soles(
    zmp: np.ndarray,
    soles: list[tuple[np.ndarray, np.ndarray]],
    foot_xy: list[np.ndarray],
    foot_yaw: list[float],
    margin: float,
) -> np.ndarray:
    """`zmp` clamped to the world-aligned box around both soles (double support), each sole shrunk by `margin` (a
    share of its half size)."""
    m = 1.0 - margin
    pts = []
    for side in (LEFT, RIGHT):
        center, half = soles[side]
        for sx in (-1, 1):
            for sy in (-1, 1):
                local = center + m * half * np.array([sx, sy])
                pts.append(foot_xy[side] + rot2(foot_yaw[side]) @ local)
    pts = np.asarray(pts)
    return np.clip(zmp, pts.min(axis=0), pts.max(axis=0))


def clamp_to_sole(
    zmp: np.ndarray, sole: tuple[np.ndarray, np.ndarray], foot_xy: np.ndarray, foot_yaw: float, margin: float
) -> np.ndarray:
    """`zmp` clamped to one foot's sole (single support), in the foot's frame, the sole shrunk by `margin`."""
    m = 1.0 - margin
    center, half = sole
    yaw, (fx, fy) = foot_yaw, foot_xy
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = float(zmp[0]) - fx, float(zmp[1]) - fy
    lx = min(max(c * dx + s * dy, center[0] - m * half[0]), center[0] + m * half[0])
    ly = min(max(-s * dx + c * dy, center[1] - m * half[1]), center[1] + m * half[1])
    return np.array([fx + c * lx - s * ly, fy + s * lx + c * ly])
