"""walk: track a commanded base velocity (vx, vy, yaw rate), reference-free (no clock, no gait reward)."""

from __future__ import annotations

import math

from spotter.robots import Robot
from spotter.skills.base import RewardTerm, TaskConfig

LOCOMOTION_JOINTS = (r"hip|knee|ankle|_leg_", r"shoulder_pitch|shoulder_roll|arm_shx|arm_ely|elbow|arm_elx")
HELD_JOINTS = (r"neck|head|wrist|gripper|shoulder_yaw|arm_shz|arm_uwy|arm_mwx|arm_lwy|collar",)
GRAVITY = 9.81
DEFAULT_FORWARD_PER_LEG = 1.0  # [1/s]: max forward speed = leg length per second, unless a preset says
MAX_YAW_RATE = 0.25  # [rad/s] the commanded turning range, also the heading hold's limit
# [1/s] the heading hold on a trained walk's yaw-rate command (`TaskConfig.heading_gain`; not in training): the
# committed walks turned 0.24 (kxr), 0.37 (jaxon) and 0.45 rad (atlas) in 20 s without it, 0.04 / 0.17 / 0.29
# with it, their gait figures kept (at 1.0: kxr 0.05); results/gait/README.md, "The heading hold"
HEADING_GAIN = 0.5


def walk_task(robot: Robot, max_forward_speed: float | None = None, heading_gain: float = HEADING_GAIN) -> TaskConfig:
    """The walk on `robot`; `max_forward_speed` [m/s] tops the commanded range (the built-in robots' presets set
    theirs), by default one leg length per second; `heading_gain` [1/s]: the heading hold on the yaw-rate command
    (`TaskConfig.heading_gain`; 0: none)."""
    leg = leg_length(robot)
    vmax = DEFAULT_FORWARD_PER_LEG * leg if max_forward_speed is None else float(max_forward_speed)
    if not vmax > 0:
        raise ValueError(f"max_forward_speed must be positive, got {max_forward_speed}")
    if not heading_gain >= 0:
        raise ValueError(f"heading_gain must be at least 0, got {heading_gain}")
    pendulum_s = math.sqrt(leg / GRAVITY)  # time scale of a leg as an inverted pendulum (kxr 0.14 s, atlas 0.29 s)
    swing = {"min_s": 1.0 * pendulum_s, "max_s": 2.5 * pendulum_s}
    return TaskConfig(
        name="walk",
        command_names=("vx", "vy", "wz"),
        command_mirror=(1.0, -1.0, -1.0),
        # mostly forward (the skill the experiments evaluate), a little sideways and turning; standing
        # commands come from `standing_fraction`
        command_low=(0.25 * vmax, -0.15 * vmax, -MAX_YAW_RATE),
        command_high=(vmax, 0.15 * vmax, MAX_YAW_RATE),
        rewards={
            # eq. 1 split in two (the seed's single kernel over vx, vy and yaw rate multiplies the errors: until the
            # small robot also turns on command, walking forward paid almost nothing, and rounds 1-5 stood or
            # stepped in place, even assisted). Linear velocity, kernel 4: standing at the mean command pays 0.2,
            # half its speed 0.68, so there is a slope towards walking from standing.
            "command_tracking": RewardTerm("command_tracking", 4.0, {"kernel": 4.0, "axes": (0, 1)}),
            "yaw_tracking": RewardTerm("command_tracking", 1.0, {"kernel": 4.0, "axes": (2,)}),
            "action_smoothness": RewardTerm("action_smoothness", -0.05),
            "energy": RewardTerm("energy", -0.02),
            "foot_parallel": RewardTerm("foot_parallel", 0.1),
            "contact_switch": RewardTerm("contact_switch", -0.05),
            # eq. 6 weighted so that it matters: at -0.1 the walks slid their feet as fast as they moved
            "foot_slip": RewardTerm("foot_slip", -0.5),
            "torso_angular_velocity": RewardTerm("torso_angular_velocity", -0.05),
            # eq. 8 weighted up: swing phases at the desired height are worth exploring
            "foot_clearance": RewardTerm(
                "foot_clearance", 1.0, {"height": 0.1, "kernel": 400.0, "max_swing_s": swing["max_s"]}
            ),
            # not in the seed (reasons at the functions): single stances of a pendulum's length, paid while they
            # last. The step reward per touchdown of rounds 5-27 (weight 0; older runs set their own weight) paid
            # any swing past its minimum, and the walks tapped at 12-19 steps/s (results/gait/README.md)
            "step_air_time": RewardTerm("step_air_time", 0.0, swing),
            "single_stance": RewardTerm("single_stance", 2.0, {"max_s": 1.3 * pendulum_s, "until_s": swing["max_s"]}),
            "assistance": RewardTerm("assistance", 0.0),  # k_T: set by the assist curriculum
            "assist_allowance": RewardTerm("assist_allowance", 0.0),  # k_T x allowance: set by the curriculum
            # so that falling is never the cheapest policy (kxr's preset: a cost of living instead)
            "alive": RewardTerm("alive", 0.5),
        },
        # kernel widths from the robot's speed scale, the same for vx and vy: a narrow lateral kernel turns the
        # small robot's step-to-step sway into a tracking loss that no gait can avoid (measured: run round1)
        tracking_widths=(vmax, vmax, 0.5),
        episode_length_s=20.0,
        command_resample_s=10.0,
        action_scale=0.5,
        # legs and arm swing; neck, wrists and grippers hold still (fewer outputs, faster learning)
        action_joints=LOCOMOTION_JOINTS,
        held_joints=HELD_JOINTS,
        # the servos' set point low-passed with 0.3 sqrt(L/g) (kxr 0.04 s, a 4 Hz corner): tapping at the control
        # rate and exploration noise do not reach the joints
        target_filter_s=0.3 * pendulum_s,
        heading_gain=float(heading_gain),
        heading_max_rate=MAX_YAW_RATE,
    )


def walk_clock_task(
    robot: Robot,
    max_forward_speed: float | None = None,
    gait_period_s: float | None = None,
    heading_gain: float = HEADING_GAIN,
) -> TaskConfig:
    """`walk` plus a gait clock in the observation and a contact-schedule reward: NOT reference-free (a periodic
    prior), a labelled comparison variant (METHOD.md section 8), never a default. `gait_period_s`: a full
    left-right cycle, by default 3.5 sqrt(L/g) (larger robots step slower)."""
    task = walk_task(robot, max_forward_speed, heading_gain)
    period = 3.5 * math.sqrt(leg_length(robot) / GRAVITY) if gait_period_s is None else float(gait_period_s)
    task.name = "walk_clock"
    task.gait_period_s = period
    task.rewards["gait_schedule"] = RewardTerm("gait_schedule", 1.0, {"period_s": period})
    return task


def leg_length(robot: Robot) -> float:
    """Root height in the home pose: hip-to-sole length plus the small pelvis offset [m]."""
    return robot.base_height
