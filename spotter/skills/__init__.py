"""Skills: task configs (commands, reward terms with weights, episode and fall settings) per robot."""

from __future__ import annotations

from typing import Callable

from spotter.errors import SpotterError
from spotter.robots import Robot
from spotter.skills.base import RewardTerm, TaskConfig
import math

from spotter.skills.jump import jump_task, spin_jump_task
from spotter.skills.walk import walk_clock_task, walk_task

SKILLS: dict[str, Callable[[Robot], TaskConfig]] = {
    "walk": walk_task,
    "walk_clock": walk_clock_task,  # labelled variant with a gait clock: not reference-free
    "jump": jump_task,
    "spin_jump": spin_jump_task,  # 180 degrees
    "spin_jump_360": lambda robot: spin_jump_task(robot, turn=2 * math.pi),
    "spin_jump_continuous": lambda robot: spin_jump_task(robot, turn=math.pi, continuous=True),
}


def make_task(skill: str, robot: Robot) -> TaskConfig:
    if skill not in SKILLS:
        raise SpotterError(f"unknown skill {skill!r}; skills: {', '.join(SKILLS)}")
    return SKILLS[skill](robot)


__all__ = ["SKILLS", "make_task", "TaskConfig", "RewardTerm"]
