"""Skills: each builds its task config for a robot (commands, reward terms with weights, episode and fall settings)
and says how it is evaluated (episode length, default command, figures, success criterion, target)."""

from __future__ import annotations

import math

from spotter.errors import SpotterError
from spotter.robots import Robot
from spotter.skills.base import RewardTerm, Skill, TaskConfig
from spotter.skills.jump import Jump, SpinJump
from spotter.skills.walk import Walk, walk_clock_task, walk_task

# each skill by its name; calling one with a robot (and a preset's skill.params) gives the task's defaults
SKILLS: dict[str, Skill] = {
    skill.name: skill
    for skill in (
        Walk("walk", walk_task),
        Walk("walk_clock", walk_clock_task),  # labelled variant with a gait clock: not reference-free
        Jump("jump"),
        SpinJump("spin_jump", turn=math.pi),  # 180 degrees
        SpinJump("spin_jump_360", turn=2 * math.pi),
        SpinJump("spin_jump_continuous", turn=math.pi, continuous=True),
    )
}


def skill_named(name: str) -> Skill:
    """The skill of a task, an evaluation or an exported policy, by the name it records."""
    if name not in SKILLS:
        raise SpotterError(f"unknown skill {name!r}; skills: {', '.join(SKILLS)}")
    return SKILLS[name]


def meets_target(result: dict) -> bool:
    """Whether an evaluation meets its skill's target (`Skill.meets_target`: the walk's every gait criterion, the
    jumps' success rate)."""
    return skill_named(result["skill"]).meets_target(result)


def make_task(skill: str, robot: Robot, **params) -> TaskConfig:
    """The skill's builder alone (tests, tools); a run's task also has its preset's values (`spotter.config`)."""
    return skill_named(skill)(robot, **params)


__all__ = ["SKILLS", "Skill", "skill_named", "meets_target", "make_task", "TaskConfig", "RewardTerm"]
