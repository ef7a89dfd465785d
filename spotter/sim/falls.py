"""The fall test: one rule for the batched training environment and for a single MjData (`spotter play`, the
capture-point baseline). Its thresholds are the skill's (`TaskConfig.fall_height`, `TaskConfig.fall_up_z`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from spotter.skills.base import TaskConfig

if TYPE_CHECKING:
    import mujoco

    from spotter.robots import Robot


def fallen(
    torso_z: np.ndarray,
    up_z: np.ndarray,
    nonfoot_contact: np.ndarray,
    home_torso_z: float,
    fall_height: float = TaskConfig.fall_height,
    fall_up_z: float = TaskConfig.fall_up_z,
) -> np.ndarray:
    """(N,) bool, or a bool for scalars: the torso under `fall_height` of its home height, its z axis' world z
    under `fall_up_z`, or a body other than the feet on the floor."""
    return (torso_z < fall_height * home_torso_z) | (up_z < fall_up_z) | nonfoot_contact


def mjdata_fallen(
    robot: Robot,
    d: mujoco.MjData,
    home_torso_z: float,
    fall_height: float = TaskConfig.fall_height,
    fall_up_z: float = TaskConfig.fall_up_z,
) -> bool:
    """`fallen` for one MjData: the torso's height and z axis from xpos and xmat, contacts from the robot's contact
    sensors."""
    sd = d.sensordata
    feet = sd[robot.sensor("foot_left_contacts")][0] + sd[robot.sensor("foot_right_contacts")][0]
    nonfoot = sd[robot.sensor("robot_contacts")][0] > feet
    torso = robot.torso_body
    return bool(fallen(d.xpos[torso, 2], d.xmat[torso, 8], nonfoot, home_torso_z, fall_height, fall_up_z))
