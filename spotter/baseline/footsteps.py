"""Footsteps from a velocity command: positions, yaw and timing, alternating feet, with stride limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEFT, RIGHT = 0, 1


@dataclass(frozen=True)
class StepLimits:
    """Where a swing foot may land, in the stance foot's frame [m]."""

    max_forward: float
    max_backward: float
    min_width: float  # centre-to-centre, towards the swing side (no crossing)
    max_width: float

    def clamp(self, stance_xy: np.ndarray, stance_yaw: float, swing_side: int, target_xy: np.ndarray) -> np.ndarray:
        """The reachable point nearest `target_xy` for the `swing_side` foot."""
        c, s = np.cos(stance_yaw), np.sin(stance_yaw)
        d = target_xy - stance_xy
        local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        side = 1.0 if swing_side == LEFT else -1.0
        local[0] = np.clip(local[0], -self.max_backward, self.max_forward)
        local[1] = side * np.clip(side * local[1], self.min_width, self.max_width)
        return stance_xy + np.array([c * local[0] - s * local[1], s * local[0] + c * local[1]])


@dataclass(frozen=True)
class Footstep:
    side: int  # LEFT or RIGHT: the foot that stands during this step
    xy: np.ndarray  # (2,) foot origin on the floor [m]
    yaw: float  # [rad]


def plan_footsteps(
    stance: Footstep, command: tuple[float, float, float], step_time: float, width: float, count: int
) -> list[Footstep]:
    """`count` footsteps after `stance` for a constant (vx, vy, wz) command in the walking frame.

    Each step advances the midpoint between the feet by the command times the step time and turns the feet
    by wz times the step time; the feet sit `width` apart, centre to centre.
    """
    vx, vy, wz = command
    steps: list[Footstep] = []
    # the midpoint between the feet, from the stance foot
    side = 1.0 if stance.side == LEFT else -1.0
    yaw = stance.yaw
    mid = stance.xy - side * 0.5 * width * np.array([-np.sin(yaw), np.cos(yaw)])
    current = stance
    for _ in range(count):
        yaw = yaw + wz * step_time
        c, s = np.cos(yaw), np.sin(yaw)
        mid = mid + step_time * np.array([c * vx - s * vy, s * vx + c * vy])
        swing = RIGHT if current.side == LEFT else LEFT
        offset = (0.5 * width if swing == LEFT else -0.5 * width) * np.array([-s, c])
        current = Footstep(swing, mid + offset, yaw)
        steps.append(current)
    return steps
