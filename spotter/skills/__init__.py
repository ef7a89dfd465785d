"""Skills: task configs (commands, reward terms with weights, episode and fall settings) per robot."""

from __future__ import annotations

import math
from functools import partial
from typing import Callable

from spotter.errors import SpotterError
from spotter.robots import Robot
from spotter.skills.base import RewardTerm, TaskConfig

from spotter.skills.jump import jump_task, spin_jump_task
from spotter.skills.walk import walk_clock_task, walk_task

# each skill's builder: the robot's geometry -> the task's defaults; keyword arguments are a preset's skill.params
SKILLS: dict[str, Callable[..., TaskConfig]] = {
    "walk": walk_task,
    "walk_clock": walk_clock_task,  # labelled variant with a gait clock: not reference-free
    "jump": jump_task,
    "spin_jump": spin_jump_task,  # 180 degrees
    "spin_jump_360": partial(spin_jump_task, turn=2 * math.pi),
    "spin_jump_continuous": partial(spin_jump_task, turn=math.pi, continuous=True),
}


def make_task(skill: str, robot: Robot, **params) -> TaskConfig:
    """The skill's builder alone (tests, tools); a run's task also has its preset's values (`spotter.config`)."""
    if skill not in SKILLS:
        raise SpotterError(f"unknown skill {skill!r}; skills: {', '.join(SKILLS)}")
    return SKILLS[skill](robot, **params)


__all__ = ["SKILLS", "make_task", "TaskConfig", "RewardTerm"]
