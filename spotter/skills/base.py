"""A skill's task is data (its commands, reward terms with weights, episode length and fall conditions); the skill
itself (`Skill`) builds that task for a robot and says how an evaluation judges it."""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Callable

import numpy as np

from spotter.config.tree import checked
from spotter.sim.policy_io import heading_hold_setting, yaw_rate_range
from spotter.skills.rewards import TERMS

if TYPE_CHECKING:
    from spotter.robots import Robot


def term_params(func: str) -> list[str]:
    """The parameters a reward term's function takes besides its context."""
    return list(inspect.signature(TERMS[func]).parameters)[1:]


@dataclass
class RewardTerm:
    func: str  # a name in `spotter.skills.rewards.TERMS`
    weight: float  # k_* (negative for penalties), per second of episode: the env multiplies by dt
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.func not in TERMS:
            raise ValueError(f"unknown reward term {self.func!r}; terms: {', '.join(TERMS)}")
        accepted = term_params(self.func)
        for key in self.params:
            if key not in accepted:
                raise ValueError(
                    f"reward term {self.func!r} takes no param {key!r}; its params: {', '.join(accepted) or 'none'}"
                )
        # lists (as TOML reads them) as tuples, so a recorded task equals the one it was built as
        self.params = {k: tuple(v) if isinstance(v, list) else v for k, v in self.params.items()}


@dataclass
class TaskConfig:
    name: str
    command_names: tuple[str, ...]
    command_low: tuple[float, ...]
    command_high: tuple[float, ...]
    rewards: dict[str, RewardTerm]
    episode_length_s: float = checked(20.0, gt=0)
    command_resample_s: float = checked(10.0, gt=0)
    action_scale: float = checked(0.5, gt=0)  # [rad] joint target offset from home per unit action
    fall_height: float = checked(0.6, ge=0, lt=1)  # torso below this fraction of its home height ends the episode
    fall_up_z: float = checked(0.5, ge=-1, lt=1)  # torso z axis below this world-z component (60 deg tilt) ends it
    standing_fraction: float = checked(0.1, ge=0, le=1)  # share of episodes with a zero command
    # regexes of the joints the policy drives; the others hold their home angle (None: all joints)
    action_joints: tuple[str, ...] | None = None
    # regexes of joints the skill holds still: `spotter train` welds them at home (fewer DoF, faster physics;
    # recorded in the run's lock_joints, so eval and export rebuild the same robot). Empty: weld nothing.
    held_joints: tuple[str, ...] = ()
    # the labelled gait-clock variant: (sin, cos) of the phase of this period in the policy observation. None
    # (every default skill): no clock, reference-free
    gait_period_s: float | None = checked(None, gt=0)
    # the skill's eq. 1 term: the curriculum's tracking statistics read it (term / weight, 1 = exact)
    tracking_term: str = "command_tracking"
    # the critic also sees the flight bookkeeping (airborne, flights, time since landing, best apex, yaw turned in
    # the air): the jumps' eq. 1 pays after a landing by the flights' apex or turn, history the joint state does
    # not show, so without it the value cannot tell what a fall after the landing costs
    critic_flight_state: bool = False
    # the policy also sees the heading turned since the episode start (the IMU's yaw, unwrapped): a rotation jump's
    # robot otherwise cannot tell standing before its turn from standing after it, so it hopped on after turning
    # and could not correct a short turn
    observe_heading: bool = False
    # each new command (every `command_resample_s`) starts the skill again: the jumps' flight bookkeeping and the
    # heading turned start from zero, so the robot sees and is paid for each round as for one jump (continuous
    # rotation jumping: a new 180-degree turn every round)
    restart_each_command: bool = False
    # a heading hold on the yaw-rate command (column "wz") [1/s]: the policy sees, and eq. 1 tracks, the commanded
    # yaw rate plus this gain times the heading the command has turned through less the heading turned, clipped to
    # `heading_max_rate` [rad/s] (legged_gym's heading command, kept a yaw-rate command). 0: none. It steers a
    # trained walk (evaluation, experiments, deployment); the learner's environments run without it (`for_learning`)
    heading_gain: float = checked(0.0, ge=0)
    heading_max_rate: float = checked(0.0, ge=0)
    # time constant of a first-order low-pass filter on the policy's joint targets [s] (0: none): the servos' set
    # point cannot follow exploration noise or tapping at the control rate; exported policies carry it
    target_filter_s: float = checked(0.0, ge=0)
    # each command's sign when the world is mirrored through the robot's sagittal plane (walk: vx, -vy, -wz), for
    # PPO's symmetry augmentation (`ppo.symmetry`); None: the skill has no mirror
    command_mirror: tuple[float, ...] | None = None
    # the skill builder's arguments this task was made with (`skill.params` of a preset; a record, the fields
    # above are what the environment uses)
    params: dict = field(default_factory=dict)

    def with_weights(self, weights: dict[str, float]) -> "TaskConfig":
        """A copy with some reward weights replaced (runs from before the config tree recorded weights only)."""
        unknown = sorted(set(weights) - set(self.rewards))
        if unknown:
            raise ValueError(f"skill {self.name!r} has no reward term {unknown[0]!r}; terms: {', '.join(self.rewards)}")
        rewards = {k: replace(t, weight=float(weights.get(k, t.weight))) for k, t in self.rewards.items()}
        return replace(self, rewards=rewards)

    def held_joint_names(self, joint_names: list[str]) -> list[str]:
        import re

        return [n for n in joint_names if any(re.search(p, n) for p in self.held_joints)]

    # width of each command's tracking kernel (eq. 1), in the command's unit; None: the span of its range
    tracking_widths: tuple[float, ...] | None = checked(None, gt=0)

    def command_scale(self) -> np.ndarray:
        """Width of each command's kernel: the configured widths, else the span of each range (at least 0.05)."""
        if self.tracking_widths is not None:
            return np.asarray(self.tracking_widths, dtype=float)
        span = np.asarray(self.command_high) - np.asarray(self.command_low)
        return np.maximum(np.abs(span), 0.05)

    def heading_hold(self) -> tuple[int, float] | None:
        """(the yaw-rate command's column, the steered yaw rate's limit [rad/s]) of the heading hold, or None without
        one (`heading_gain` 0)."""
        if self.heading_gain == 0.0:
            return None
        column = yaw_rate_range(self.name, self.command_names, self.command_low, self.command_high)[0]
        return column, self.heading_max_rate

    def for_learning(self) -> "TaskConfig":
        """The task a learner trains on: without the heading hold, which steers a trained walk (evaluation,
        experiments, deployment): trained with it, kxr's preset met the gait on 2 seeds of 3 instead of 3.
        `build_env` and the gymnasium wrapper use it."""
        return replace(self, heading_gain=0.0)

    def with_heading_gain(self, gain: float | None) -> "TaskConfig":
        """A copy with the heading hold's gain replaced (`spotter eval --heading-gain`; None: this task, its own
        gain); a task recorded before the hold takes its limit from its yaw-rate range."""
        if gain is None:
            return self
        gain, limit = heading_hold_setting(
            gain, self.name, self.command_names, self.command_low, self.command_high, self.heading_max_rate
        )
        return replace(self, heading_gain=gain, heading_max_rate=limit)


# a skill other than the walk meets its target when at least this share of its evaluation episodes succeed
TARGET_SUCCESS_RATE = 0.7


class Skill(ABC):
    """A skill: the builder of its task for a robot (commands, reward terms, episode) and what its evaluation is:
    episode length, default command, figures with the success criterion, and the target a run is judged by.

    Calling it builds the task; it has its builder's signature, against which a preset's `skill.params` are
    checked (`spotter.config.run.build_task`)."""

    def __init__(self, name: str, build: Callable[..., TaskConfig]):
        self.name = name
        self.build = build
        self.__signature__ = inspect.signature(build)

    def __call__(self, robot: Robot, **params) -> TaskConfig:
        return self.build(robot, **params)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"

    def eval_seconds(self, episode_length_s: float) -> float:
        """Seconds per evaluation episode, given the training episode's length: by default one training episode."""
        return float(episode_length_s)

    def default_eval_command(self, task: TaskConfig) -> tuple[float, ...]:
        """The command evaluations use unless told one: by default the middle of each command's training range."""
        return tuple(0.5 * (lo + hi) for lo, hi in zip(task.command_low, task.command_high))

    @abstractmethod
    def metrics(self, episodes: dict[str, np.ndarray], command: tuple[float, ...], leg_length: float) -> dict:
        """An evaluation's figures from per-episode arrays (`spotter.evaluate`'s rollout), with `success_rate`: the
        share of episodes that meet the skill's success criterion."""

    def replay_metrics(self, episodes: dict[str, np.ndarray], command: tuple[float, ...], leg_length: float) -> dict:
        """The figures of a replay without the environment's bookkeeping (`spotter play`: survival, time and the
        gait recorder's arrays only): by default the fall rate and the mean survival."""
        return {
            "command": list(command),
            "fall_rate": float(1.0 - episodes["survived"].mean()),
            "mean_survival_s": float(episodes["time"].mean()),
        }

    def meets_target(self, result: dict) -> bool:
        """Whether an evaluation's figures (`metrics`) meet the skill's target: by default a success rate of at least
        `TARGET_SUCCESS_RATE`."""
        return bool(result.get("success_rate", 0.0) >= TARGET_SUCCESS_RATE)

    @abstractmethod
    def headline(self, result: dict) -> str:
        """The skill's figures for a one-line summary of an evaluation, after its fall and success rates."""


def finite_mean(x: np.ndarray, mask: np.ndarray | None = None) -> float | None:
    """Mean of the finite entries of `x` (those under `mask`); None when there are none."""
    x = np.asarray(x, dtype=float) if mask is None else np.asarray(x, dtype=float)[mask]
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if len(x) else None
