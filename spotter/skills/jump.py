"""jump and spin_jump: leave the ground with both feet, (turn in the air,) land and stay up. Reference-free.

jump: command = (apex rise [m]); success = a flight phase whose apex rise is within 50 % of the command,
      then standing (not fallen) at least 2 s after the landing. Eq. 1 pays the episode's best apex while the
      robot stands after a flight, so one good jump and standing is the best an episode can do.
spin_jump: command = (apex rise [m], yaw turn [rad]); 180 and 360 degree variants; success = a flight phase,
      a landed yaw within 20 degrees of the command, standing at least 2 s after the landing. The continuous
      variant (`spin_jump_continuous`) commands the turn again every round (`ROUNDS` rounds an episode), each
      round a rotation jump of its own; success = turns adding up to every round's (within 20 degrees a
      round), and no fall.
Sizes scale with the robot: the commanded rise is a share of the leg length. Evaluated over one training episode
at the middle of the command range.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from functools import partial

import numpy as np

from spotter.robots import Robot
from spotter.skills.base import RewardTerm, Skill, TaskConfig, finite_mean
from spotter.skills.flight import APEX_TOLERANCE

JUMP_RISE = (0.10, 0.25)  # commanded apex rise as a share of leg length
WHOLE_BODY = (r"hip|knee|ankle|_leg_", r"shoulder_pitch|shoulder_roll|arm_shx|arm_ely|elbow|arm_elx", r"back_bk|chest")
# the exploration noise, the spotter's initial support and the spin jump's slower handover are in their presets
HELD = (r"neck|head|wrist|gripper|shoulder_yaw|arm_shz|arm_uwy|arm_mwx|arm_lwy|collar",)
STAND_AFTER_S = 2.0  # [s] a jump succeeds when the robot still stands this long after its landing
YAW_TOLERANCE = np.radians(20.0)  # a rotation jump succeeds when it landed within this of the commanded turn
# continuous rotation jumping: an episode of this many rounds, each `ROUND_PENDULUM_TIMES` sqrt(L/g) long (atlas
# 2.9 s, kxr 1.5 s: a jump, its landing and a moment to stand still). Before, its episode paid the turn times the
# flights so far, and atlas spun on in small hops (14 flights, 1566 degrees in 12 s) and fell in 97 % of them
ROUNDS = 4
ROUND_PENDULUM_TIMES = 10.0
# the jump's cost per second of single support (`single_support`). Without it the base jump on the heavier public
# humanoids settled on stepping or skipping in place with brief flights (G1, Apollo: 6-21 flights of 3-4 cm for
# commands of 14-19 cm, flat for 300-600 iterations); a jump pays single support only at take-off and landing
FEET_TOGETHER = 1.0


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
        # a second in the air after the jump counted costs what a second of standing after it earns: with it H1
        # jumps once and stands (100 % of 32 episodes); without it, it hopped on at its commanded height
        "hop_after_jump": RewardTerm("airborne_after_jump", -4.0),
        "jump_height": RewardTerm("jump_height", 1.0, {"kernel": 4.0}),
        "torso_angular_velocity": RewardTerm("torso_angular_velocity", -0.05),
        # a jump leaves and lands on both feet: a second on one foot costs two seconds of the alive bonus
        "feet_together": RewardTerm("single_support", -FEET_TOGETHER),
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
    # whole control steps, so that an episode is exactly `ROUNDS` rounds
    round_s = round(ROUND_PENDULUM_TIMES * math.sqrt(leg / 9.81) / robot.control_dt) * robot.control_dt
    rewards = {
        "spin_tracking": RewardTerm("spin_tracking", 3.0, {"kernel": 4.0}),
        "spin_rate": RewardTerm("spin_rate", 0.5, {"rate": turn / 0.3, "until_turned": True}),
        "jump_height": RewardTerm("jump_height", 1.0, {"kernel": 2.0, "until_turned": True}),
        # eq. 7 without the yaw rate, which the turn needs
        "tilt_rate": RewardTerm("torso_angular_velocity", -0.05, {"exclude_yaw": True}),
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
        episode_length_s=ROUNDS * round_s if continuous else 6.0,
        command_resample_s=round_s if continuous else 1e9,
        restart_each_command=continuous,
        action_scale=0.6,
        critic_flight_state=True,
        observe_heading=True,
        standing_fraction=0.0,
        action_joints=WHOLE_BODY,
        held_joints=HELD,
    )


class FlightSkill(Skill):
    """The jumps: evaluated over one training episode at the middle of the command range, each judged on its
    flights and on standing after the landing."""

    def metrics(self, episodes: dict[str, np.ndarray], command: tuple[float, ...], leg_length: float) -> dict:
        success, figures = self.judge(episodes, command)
        return flight_metrics(episodes, command) | figures | {"success_rate": float(success.mean())}

    @abstractmethod
    def judge(self, episodes: dict[str, np.ndarray], command: tuple[float, ...]) -> tuple[np.ndarray, dict]:
        """(episodes,) bool: which episodes meet the skill's success criterion, and the skill's own figures."""

    def headline(self, result: dict) -> str:
        line = (
            f"flights {result['flight_rate']:.0%}, apex {result['apex_rise_mean_m']:.3f} / "
            f"{result['apex_rise_cmd_m']:.3f} m"
        )
        if result.get("landed_yaw_error_deg") is not None:
            line += f", landed yaw error {result['landed_yaw_error_deg']:.0f} deg"
        return line


class Jump(FlightSkill):
    """Success: a flight whose apex rise is within `APEX_TOLERANCE` of the command, then standing `STAND_AFTER_S`."""

    def __init__(self, name: str):
        super().__init__(name, jump_task)

    def judge(self, episodes: dict[str, np.ndarray], command: tuple[float, ...]) -> tuple[np.ndarray, dict]:
        rise_cmd = float(command[0])
        apex_ok = np.abs(episodes["apex"] - rise_cmd) <= APEX_TOLERANCE * rise_cmd
        return _flew(episodes) & apex_ok & _stood(episodes), {}


class SpinJump(FlightSkill):
    """Success: a flight, a yaw turned in the air within `YAW_TOLERANCE` of the command, then standing
    `STAND_AFTER_S`. `continuous`: the robot keeps jumping around, each flight's turn commanded again."""

    def __init__(self, name: str, turn: float, continuous: bool = False):
        super().__init__(name, partial(spin_jump_task, turn=turn, continuous=continuous))
        self.continuous = continuous

    def judge(self, episodes: dict[str, np.ndarray], command: tuple[float, ...]) -> tuple[np.ndarray, dict]:
        ep, flew = episodes, _flew(episodes)
        turn = float(command[1])
        rounds = ep["rounds"] if self.continuous else 1
        yaw_err = np.abs(ep["yaw_in_air"] - turn * rounds)
        stood = ep["survived"] if self.continuous else _stood(ep)  # the last round may leave under 2 s
        success = flew & (yaw_err <= YAW_TOLERANCE * rounds) & stood
        figures = {
            "turn_cmd_rad": turn,
            "landed_yaw_error_deg": float(np.degrees(yaw_err[flew].mean())) if flew.any() else None,
            "yaw_in_air_mean_deg": float(np.degrees(ep["yaw_in_air"].mean())),
        }
        if self.continuous:
            # whole commanded turns the episode's flights added up to (a 20-degree shortfall still counts), of the
            # rounds commanded
            turns = np.floor((np.sign(turn) * ep["yaw_in_air"] + YAW_TOLERANCE) / abs(turn))
            figures["turns_completed_mean"] = float(np.maximum(turns, 0.0).mean())
            figures["rounds_mean"] = float(ep["rounds"].mean())
        else:
            # the turn summed over the flights counts five 36-degree hops as a 180-degree rotation jump; these say
            # whether one flight made the turn (the largest turn of a single flight, towards the command)
            one_flight = np.sign(turn) * ep["max_flight_yaw"]
            figures |= {
                "largest_flight_turn_deg": float(np.degrees(one_flight[flew].mean())) if flew.any() else None,
                "one_flight_success_rate": float((success & (np.abs(one_flight - abs(turn)) <= YAW_TOLERANCE)).mean()),
            }
        return success, figures


def flight_metrics(ep: dict[str, np.ndarray], command: tuple[float, ...]) -> dict:
    """The figures every jump reports: falls, flights and their apex rise, survival, and the chatter of the joint
    targets with the torque it costs (the walk's figures, on every skill)."""
    flew = _flew(ep)
    return {
        "command": [float(c) for c in command],
        "fall_rate": float(1.0 - ep["survived"].mean()),
        "flight_rate": float(flew.mean()),
        "apex_rise_mean_m": float(ep["apex"][flew].mean()) if flew.any() else 0.0,
        "apex_rise_cmd_m": float(command[0]),
        "flights_mean": float(ep["flights"].mean()),
        "mean_survival_s": float(ep["time"].mean()),
        "high_freq_share": finite_mean(ep["high_freq_share"]),
        "leg_torque_norm_nm": float(ep["leg_torque_norm"].mean()),
        "leg_torque_saturated_share": finite_mean(ep["torque_saturated"]),
    }


def _flew(ep: dict[str, np.ndarray]) -> np.ndarray:
    return ep["flights"] > 0


def _stood(ep: dict[str, np.ndarray]) -> np.ndarray:
    """Survived, and stood at least `STAND_AFTER_S` after the last landing."""
    return ep["survived"] & (ep["since_landing"] >= STAND_AFTER_S)
