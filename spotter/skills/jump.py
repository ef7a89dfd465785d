"""jump and spin_jump: leave the ground with both feet, (turn in the air,) land and stay up. Reference-free.

jump: command = (apex rise [m]); success = a flight phase whose apex rise is within 50 % of the command,
      then standing (not fallen) at least 2 s after the landing. Eq. 1 pays the episode's best apex while the
      robot stands after a flight, so one good jump and standing is the best an episode can do.
spin_jump: command = (apex rise [m], yaw turn [rad]); 180 and 360 degree variants; success = a flight phase,
      a landed yaw within 20 degrees of the command, standing at least 2 s after the landing. The continuous
      variant (`spin_jump_continuous`) pays each jump's turn again, so the robot keeps jumping around.
Sizes scale with the robot: the commanded rise is a share of the leg length.
"""

from __future__ import annotations

import math

from spotter.robots import Robot
from spotter.skills.base import RewardTerm, TaskConfig

JUMP_RISE = (0.10, 0.25)  # commanded apex rise as a share of leg length
WHOLE_BODY = (r"hip|knee|ankle|_leg_", r"shoulder_pitch|shoulder_roll|arm_shx|arm_ely|elbow|arm_elx", r"back_bk|chest")
# the exploration noise, the spotter's initial support and the spin jump's slower handover are in their presets
HELD = (r"neck|head|wrist|gripper|shoulder_yaw|arm_shz|arm_uwy|arm_mwx|arm_lwy|collar",)


def _common_terms() -> dict[str, RewardTerm]:
    return {
        "action_smoothness": RewardTerm("action_smoothness", -0.02),
        "energy": RewardTerm("energy", -0.01),
        "foot_parallel": RewardTerm("foot_parallel", 0.1),
        "contact_switch": RewardTerm("contact_switch", -0.01),
        "foot_slip": RewardTerm("foot_slip", -0.1),
        "assistance": RewardTerm("assistance", 0.0),  # k_T: set by the assist curriculum
        "assist_allowance": RewardTerm("assist_allowance", 0.0),  # k_T x allowance: set by the curriculum
        "alive": RewardTerm("alive", 0.5),
    }


def jump_task(robot: Robot) -> TaskConfig:
    leg = robot.base_height
    rewards = {
        "jump_tracking": RewardTerm("jump_tracking", 4.0, {"kernel": 4.0}),
        "jump_height": RewardTerm("jump_height", 1.0, {"kernel": 4.0}),
        "torso_angular_velocity": RewardTerm("torso_angular_velocity", -0.05),
        **_common_terms(),
    }
    return TaskConfig(
        name="jump",
        tracking_term="jump_tracking",
        command_names=("rise",),
        command_mirror=(1.0,),
        command_low=(JUMP_RISE[0] * leg,),
        command_high=(JUMP_RISE[1] * leg,),
        rewards=rewards,
        episode_length_s=6.0,
        command_resample_s=1e9,
        action_scale=0.6,
        critic_flight_state=True,
        standing_fraction=0.0,
        action_joints=WHOLE_BODY,
        held_joints=HELD,
    )


def spin_jump_task(robot: Robot, turn: float = math.pi, continuous: bool = False) -> TaskConfig:
    leg = robot.base_height
    rise = 0.15 * leg
    rewards = {
        "spin_tracking": RewardTerm("spin_tracking", 3.0, {"kernel": 4.0, "continuous": continuous}),
        "spin_rate": RewardTerm("spin_rate", 0.5, {"rate": turn / 0.3, "until_turned": not continuous}),
        "jump_height": RewardTerm("jump_height", 1.0, {"kernel": 2.0, "until_turned": not continuous}),
        "tilt_rate": RewardTerm("tilt_rate", -0.05),
        **_common_terms(),
    }
    name = "spin_jump_continuous" if continuous else ("spin_jump" if turn == math.pi else "spin_jump_360")
    return TaskConfig(
        name=name,
        tracking_term="spin_tracking",
        command_names=("rise", "turn"),
        command_low=(rise, turn),
        command_high=(rise, turn),
        rewards=rewards,
        episode_length_s=12.0 if continuous else 6.0,
        command_resample_s=1e9,
        action_scale=0.6,
        critic_flight_state=True,
        observe_heading=True,
        standing_fraction=0.0,
        action_joints=WHOLE_BODY,
        held_joints=HELD,
    )
