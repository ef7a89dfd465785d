"""A skill is data: its commands, reward terms with weights, episode length and fall conditions."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from spotter.skills.rewards import TERMS


@dataclass
class RewardTerm:
    func: str  # a name in `spotter.skills.rewards.TERMS`
    weight: float  # k_* (negative for penalties), per second of episode: the env multiplies by dt
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.func not in TERMS:
            raise ValueError(f"unknown reward term {self.func!r}; terms: {', '.join(TERMS)}")


@dataclass
class TaskConfig:
    name: str
    command_names: tuple[str, ...]
    command_low: tuple[float, ...]
    command_high: tuple[float, ...]
    rewards: dict[str, RewardTerm]
    episode_length_s: float = 20.0
    command_resample_s: float = 10.0
    action_scale: float = 0.5  # [rad] joint target offset from home per unit action
    fall_height: float = 0.6  # torso below this fraction of its home height ends the episode
    fall_up_z: float = 0.5  # torso z axis below this world-z component (60 deg tilt) ends the episode
    standing_fraction: float = 0.1  # share of episodes with a zero command
    # regexes of the joints the policy drives; the others hold their home angle (None: all joints)
    action_joints: tuple[str, ...] | None = None
    # regexes of joints the skill holds still: `spotter train` welds them at home (fewer DoF, faster physics;
    # recorded in the run's lock_joints, so eval and export rebuild the same robot). Empty: weld nothing.
    held_joints: tuple[str, ...] = ()
    # the labelled gait-clock variant: (sin, cos) of the phase of this period in the policy observation. None
    # (every default skill): no clock, reference-free
    gait_period_s: float | None = None
    # the skill's eq. 1 term: the curriculum's tracking statistics read it (term / weight, 1 = exact)
    tracking_term: str = "command_tracking"
    # PPO's initial exploration noise on the joint actions (std in action units; the target moves by
    # action_scale x that in rad)
    action_noise_std: float = 0.3
    # each assist point's initial upward force over m g: the spotter starts by holding (the policy then learns
    # where it can let go; 0 starts it idle, which lets early episodes end in falls as without help)
    assist_init_support: float = 0.25
    # the skill's own curriculum settings (CurriculumConfig field -> value), applied before `--curriculum`
    curriculum: dict = field(default_factory=dict)
    # the skill's own spotter settings (AssistConfig field -> value), applied before the `--assist-*`/`--pd-*` flags;
    # `prior` applies to the learned spotter only
    assist: dict = field(default_factory=dict)
    # the critic also sees the flight bookkeeping (airborne, flights, time since landing, best apex, yaw turned in
    # the air): the jumps' eq. 1 pays after a landing by the flights' apex or turn, history the joint state does
    # not show, so without it the value cannot tell what a fall after the landing costs
    critic_flight_state: bool = False
    # the policy also sees the heading turned since the episode start (the IMU's yaw, unwrapped): a rotation jump's
    # robot otherwise cannot tell standing before its turn from standing after it, so it hopped on after turning
    # and could not correct a short turn (rounds 20 and 21 of results/README.md). `EnvConfig.observe_heading`
    # overrides it; runs record it there, so their checkpoints rebuild the observation they were trained with
    observe_heading: bool = False
    # time constant of a first-order low-pass filter on the policy's joint targets [s] (0: none): the servos' set
    # point cannot follow exploration noise or tapping at the control rate. `EnvConfig.target_filter_s` overrides
    # it; runs record the value they trained with, and exported policies carry it (`spotter.deploy`)
    target_filter_s: float = 0.0

    def with_weights(self, weights: dict[str, float]) -> "TaskConfig":
        """A copy with some reward weights replaced (ablations: `spotter train --reward step_air_time=0`)."""
        from dataclasses import replace

        unknown = sorted(set(weights) - set(self.rewards))
        if unknown:
            raise ValueError(f"skill {self.name!r} has no reward term {unknown[0]!r}; terms: {', '.join(self.rewards)}")
        rewards = {k: replace(t, weight=float(weights.get(k, t.weight))) for k, t in self.rewards.items()}
        return replace(self, rewards=rewards)

    def held_joint_names(self, joint_names: list[str]) -> list[str]:
        import re

        return [n for n in joint_names if any(re.search(p, n) for p in self.held_joints)]

    # width of each command's tracking kernel (eq. 1), in the command's unit; None: the span of its range
    tracking_widths: tuple[float, ...] | None = None

    def command_scale(self) -> np.ndarray:
        """Width of each command's kernel: the configured widths, else the span of each range (at least 0.05)."""
        if self.tracking_widths is not None:
            return np.asarray(self.tracking_widths, dtype=float)
        span = np.asarray(self.command_high) - np.asarray(self.command_low)
        return np.maximum(np.abs(span), 0.05)
