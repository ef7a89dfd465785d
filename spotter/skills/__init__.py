"""Skills: task configs (commands, reward terms with weights, episode and fall settings) per robot."""

from __future__ import annotations

from typing import Callable

from spotter.errors import SpotterError
from spotter.robots import Robot
from spotter.skills.base import RewardTerm, TaskConfig
from spotter.skills.walk import walk_task

SKILLS: dict[str, Callable[[Robot], TaskConfig]] = {
    "walk": walk_task,
}


def make_task(skill: str, robot: Robot) -> TaskConfig:
    if skill not in SKILLS:
        raise SpotterError(f"unknown skill {skill!r}; skills: {', '.join(SKILLS)}")
    return SKILLS[skill](robot)


__all__ = ["SKILLS", "make_task", "TaskConfig", "RewardTerm"]
