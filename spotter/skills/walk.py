"""walk: track a commanded base velocity (vx, vy, yaw rate), reference-free (no clock, no gait reward)."""

from __future__ import annotations

import math

from spotter.robots import Robot
from spotter.skills.base import RewardTerm, TaskConfig

# forward speed range per robot [m/s]: jaxon and atlas cover the seed's 0.2 m/s; kxr's is scaled to its legs
# (0.18 m of leg; JSK's kxr walked near 0.3 m/s)
MAX_FORWARD_SPEED = {"kxr": 0.2, "jaxon": 0.3, "atlas": 0.3}
LOCOMOTION_JOINTS = (r"hip|knee|ankle|_leg_", r"shoulder_pitch|shoulder_roll|arm_shx|arm_ely|elbow|arm_elx")
HELD_JOINTS = (r"neck|head|wrist|gripper|shoulder_yaw|arm_shz|arm_uwy|arm_mwx|arm_lwy|collar",)
GRAVITY = 9.81
DEFAULT_FORWARD_PER_LEG = 1.0  # [1/s]: max forward speed = leg length per second for other robots


def walk_task(robot: Robot) -> TaskConfig:
    leg = leg_length(robot)
    vmax = MAX_FORWARD_SPEED.get(robot.name, DEFAULT_FORWARD_PER_LEG * leg)
    pendulum_s = math.sqrt(leg / GRAVITY)  # time scale of a leg as an inverted pendulum (kxr 0.14 s, atlas 0.29 s)
    swing = {"min_s": 1.0 * pendulum_s, "max_s": 2.5 * pendulum_s}
    design = SPOTTER_DESIGN.get(robot.name, {})
    return TaskConfig(
        name="walk",
        command_names=("vx", "vy", "wz"),
        # mostly forward (the skill the experiments evaluate), a little sideways and turning; standing
        # commands come from `standing_fraction`
        command_low=(0.25 * vmax, -0.15 * vmax, -0.25),
        command_high=(vmax, 0.15 * vmax, 0.25),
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
            # so that falling is never the cheapest policy; kxr: a cost of living instead (SPOTTER_DESIGN)
            "alive": RewardTerm("alive", design.get("alive", 0.5)),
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
        assist=dict(design.get("assist", {})),
        curriculum=dict(design.get("curriculum", {})),
    )


# the walk's spotter where it was measured to beat plain PPO (kxr, round 26 of results/README.md, three seeds):
# - a cost of living, alive -2 (the seed's regime: standing still pays about nothing, so plain PPO "is discouraged
#   by the early termination"; with +0.5 plain PPO walked first, round 7);
# - the learned force corrects a PD hold (zero outputs hold the robot, letting go is what it learns), whose tilt
#   push rights the sideways lean only (a pitch push let every held gait lunge forward on it) and which leads the
#   robot at the commanded velocity (m x 8/s x the velocity error);
# - every robot held until Stage 3 (no unassisted share): 30 iterations of Stage 1, the cap ramped 1 -> 0 over 400,
#   Stage 3 at the latest 400 iterations into Stage 2.
# The other robots keep the settings they were measured with (jaxon, round 24): the learned force alone, an alive
# bonus, the curriculum's defaults. `spotter train --reward alive=-2 --assist-prior pd ...` gives them this one.
WALK_ASSIST = {"prior": "pd", "pd_tilt_roll_only": True, "pd_lead_gain": 8.0}
WALK_CURRICULUM = {
    "stage1_max_iterations": 30,
    "level_floor": 0.0,
    "ramp_iterations": 400,
    "stage2_max_iterations": 400,
    "handover_max": 0.0,
}
SPOTTER_DESIGN = {"kxr": {"alive": -2.0, "assist": WALK_ASSIST, "curriculum": WALK_CURRICULUM}}


GAIT_PERIOD_S = {"kxr": 0.5}  # a full left-right cycle; larger robots step slower (pendulum time scale)


def walk_clock_task(robot: Robot) -> TaskConfig:
    """`walk` plus a gait clock in the observation and a contact-schedule reward: NOT reference-free (a periodic
    prior), a labelled comparison variant (METHOD.md section 8), never a default."""
    task = walk_task(robot)
    period = GAIT_PERIOD_S.get(robot.name, 3.5 * math.sqrt(leg_length(robot) / GRAVITY))
    task.name = "walk_clock"
    task.gait_period_s = period
    task.rewards["gait_schedule"] = RewardTerm("gait_schedule", 1.0, {"period_s": period})
    return task


def leg_length(robot: Robot) -> float:
    """Root height in the home pose: hip-to-sole length plus the small pelvis offset [m]."""
    return robot.base_height
