"""The swing foot's path: cubic segments up to the apex and down onto its target, and a minimum-jerk blend."""

from __future__ import annotations

import numpy as np


def hermite(p: np.ndarray, v: np.ndarray, goal: np.ndarray, duration: float, dt: float):
    """Position and velocity `dt` along the cubic from (p, v) to (goal, 0) in `duration` seconds."""
    if duration <= dt:
        return goal.copy(), np.zeros_like(p)
    s = dt / duration
    h00, h10, h01 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2
    d00, d10, d01 = (6 * s**2 - 6 * s) / duration, 3 * s**2 - 4 * s + 1, (-6 * s**2 + 6 * s) / duration
    return h00 * p + h10 * duration * v + h01 * goal, d00 * p + d10 * v + d01 * goal


def min_jerk(phase: float) -> float:
    """The minimum-jerk blend (0 to 1) at `phase` (0 to 1, clipped)."""
    p = min(max(phase, 0.0), 1.0)
    return p * p * p * (10 - 15 * p + 6 * p * p)


def swing_foot_step(
    pos: np.ndarray,
    vel: np.ndarray,
    goal: np.ndarray,
    height: float,
    time_left: float,
    to_apex: float,
    stay_up_beyond: float,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The swing foot's position and velocity (3,) `dt` later, on cubic (Hermite) segments from its current ones:
    up to `height` over the landing point `goal` (3,) in `to_apex` seconds, then down onto it at touchdown in
    `time_left`; while the foot is farther than `stay_up_beyond` [m] from `goal`, it stays up. A target or touchdown
    time that changes mid-swing bends the path smoothly instead of making it jump."""
    xy, vxy = hermite(pos[:2], vel[:2], goal[:2], time_left, dt)
    apex = np.array([goal[2] + height])
    far = np.linalg.norm(goal[:2] - pos[:2]) > stay_up_beyond
    if far and time_left > 3 * dt:
        z, vz = hermite(pos[2:], vel[2:], apex, time_left, dt)
    elif to_apex > dt and to_apex < time_left:
        z, vz = hermite(pos[2:], vel[2:], apex, to_apex, dt)
    else:
        z, vz = hermite(pos[2:], vel[2:], goal[2:], time_left, dt)
    return np.concatenate([xy, z]), np.concatenate([vxy, vz])
