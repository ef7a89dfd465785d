"""walk: track a commanded base velocity (vx, vy, yaw rate), reference-free (no clock, no gait reward).

Evaluated over 20 s of walking at a forward command: fall rate, mean forward speed (net displacement, not stepping
in place) against the command, lateral and yaw drift, net distance over path length, the contact pattern and the
gait figures of `spotter.gait` (step frequency, single support, foot slip, swing clearance, cost of transport,
high-frequency share, leg torque and the share of the leg servos' time at their torque limit). An episode succeeds
when it is a gait (`spotter.gait.walk_criteria`): no fall, speed within 25 % of the command, a natural step
frequency, feet that do not slide, swings that clear the floor.
"""

from __future__ import annotations

import math

import numpy as np

from spotter.gait import MAX_FALL_RATE, cadence_band, walk_criteria
from spotter.robots import Robot
from spotter.skills.base import RewardTerm, Skill, TaskConfig, finite_mean

LOCOMOTION_JOINTS = (r"hip|knee|ankle|_leg_", r"shoulder_pitch|shoulder_roll|arm_shx|arm_ely|elbow|arm_elx")
HELD_JOINTS = (r"neck|head|wrist|gripper|shoulder_yaw|arm_shz|arm_uwy|arm_mwx|arm_lwy|collar",)
GRAVITY = 9.81
# The walk's size scaling (one rule for every robot, so that an unseen robot gets sensible settings): times by the
# leg's pendulum time sqrt(L/g), speeds by sqrt(g L) (a Froude number), lengths by L, forces by m g.
# [1] top commanded forward speed over sqrt(g L), unless a preset says: kxr's 0.2 m/s is 0.14, the public 3 kg
# OP3 walked a gait at 0.15 (0.232 m/s). A top speed of one leg length per second instead gave the 51 kg H1 0.32
# and a command range above the 0.2 m/s evaluation speed (it walked 0.26 m/s for 0.2)
FROUDE_SPEED = 0.15
# eq. 5's contact switching costs this many pendulum times sqrt(L/g) per switch (times the control period, as every
# term: jaxon's measured -2 is 6.0, atlas's -1 3.4); a gait at the natural cadence (about 0.47 sqrt(g/L) steps/s)
# then pays 0.03 per second against the tracking reward's 4, a 10 steps/s shuffle ten times that. Measured on the
# public humanoids (seed 0): at a flat -0.05 per switch the heavy robots shuffled at 9-12 steps/s (jaxon, atlas,
# G1); at 1.5 OP3 walked a gait, G1 stepped in place, Apollo walked at 1.4 times its cadence band's top, H1
# shuffled (13.7 steps/s) and T1 stood still; at 6 without training disturbances H1 and G1 stood still; at 6 and at
# 3 with the seed's disturbances (jaxon's recipe) and a top speed of at most 0.267 m/s, OP3 walked a gait and H1,
# G1, T1 and Apollo stood still
SWITCH_COST = 1.5
# eq. 6's slip in units of the walk's top speed (the speed scale of the tracking and of the slip criterion). With
# the public robots' leg servos at the single-support stiffness, G1, T1, Apollo and Berkeley all walked at 0.5 (the
# weight kxr's and jaxon's presets give it in these units) but shuffled at 5-9 steps/s with 0.05-0.24 m/s of slip
# (seed 0, iterations 700-1100); H1 at four times that stopped shuffling (13.7 -> 2.8 steps/s)
SLIP_WEIGHT = 2.0
# single stances (`single_stance`, not in the seed) paid up to this many pendulum times sqrt(L/g), with this
# weight. A gait whose single stances last 1.8 sqrt(L/g) steps at about 0.5 sqrt(g/L) steps/s, inside the cadence
# band (0.27-0.68 sqrt(g/L)); at 1.3 the pay stopped growing at the band's top and the robots settled there or above
# (Berkeley 2.88 of its 2.96 steps/s; G1, T1 and H1 at 1.2-1.4 times the top). The weight keeps a stance shorter
# than that paying more per second of it than before (4 / 1.8 against 2 / 1.3). Measured on the public humanoids
# (seed 0, 3000 iterations): G1 and T1 became gaits (1.66 and 1.88 steps/s), OP3 and Berkeley stayed gaits (2.72
# and 2.64); Apollo, a gait before, stepped in place, and H1 still stepped at 2.7 steps/s (its band's top: 2.16)
STANCE_PENDULUMS = 1.8
STANCE_WEIGHT = 4.0
MAX_YAW_RATE = 0.25  # [rad/s] the commanded turning range, also the heading hold's limit
# [1/s] the heading hold on a trained walk's yaw-rate command (`TaskConfig.heading_gain`; not in training): the
# committed walks turned 0.24 (kxr), 0.37 (jaxon) and 0.45 rad (atlas) in 20 s without it, 0.04 / 0.17 / 0.29
# with it, their gait figures kept (at 1.0: kxr 0.05)
HEADING_GAIN = 0.5
# [s] per evaluation episode: the walk's targets are defined over 20 s of walking, whatever the training episode
EVAL_S = 20.0
SEED_EVAL_SPEED = 0.2  # [m/s] the seed's walk evaluation command
EVAL_SHARE_OF_MAX = 0.75  # a robot too small for it walks at this share of its top commanded speed


def walk_task(
    robot: Robot,
    max_forward_speed: float | None = None,
    heading_gain: float = HEADING_GAIN,
    stance_pendulums: float = STANCE_PENDULUMS,
) -> TaskConfig:
    """The walk on `robot`; `max_forward_speed` [m/s] tops the commanded range (the built-in robots' presets set
    theirs), by default `FROUDE_SPEED` sqrt(g L); `heading_gain` [1/s]: the heading hold on the yaw-rate command
    (`TaskConfig.heading_gain`; 0: none); `stance_pendulums`: single stances are paid up to this many sqrt(L/g)."""
    leg = leg_length(robot)
    vmax = default_top_speed(robot) if max_forward_speed is None else float(max_forward_speed)
    if not vmax > 0:
        raise ValueError(f"max_forward_speed must be positive, got {max_forward_speed}")
    if not heading_gain >= 0:
        raise ValueError(f"heading_gain must be at least 0, got {heading_gain}")
    if not stance_pendulums > 0:
        raise ValueError(f"stance_pendulums must be positive, got {stance_pendulums}")
    pendulum_s = math.sqrt(leg / GRAVITY)  # time scale of a leg as an inverted pendulum (kxr 0.14 s, atlas 0.29 s)
    max_swing_s = 2.5 * pendulum_s  # the longest swing a step of that pendulum takes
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
            # small robot also turns on command, walking forward paid almost nothing, and the walks trained with it
            # stood or stepped in place, even assisted). Linear velocity, kernel 4: standing at the mean command
            # pays 0.2, half its speed 0.68, so there is a slope towards walking from standing.
            "command_tracking": RewardTerm("command_tracking", 4.0, {"kernel": 4.0, "axes": (0, 1)}),
            "yaw_tracking": RewardTerm("command_tracking", 1.0, {"kernel": 4.0, "axes": (2,)}),
            "action_smoothness": RewardTerm("action_smoothness", -0.05),
            "energy": RewardTerm("energy", -0.02),
            "foot_parallel": RewardTerm("foot_parallel", 0.1),
            "contact_switch": RewardTerm("contact_switch", -SWITCH_COST * pendulum_s),
            # eq. 6 (slip in leg lengths per second) weighted so that it matters: at -0.1 kxr's walks slid their feet
            # as fast as they moved
            "foot_slip": RewardTerm("foot_slip", -SLIP_WEIGHT * leg / vmax),
            "torso_angular_velocity": RewardTerm("torso_angular_velocity", -0.05),
            # eq. 8 weighted up: swing phases at the desired height are worth exploring
            "foot_clearance": RewardTerm(
                "foot_clearance", 1.0, {"height": 0.1, "kernel": 400.0, "max_swing_s": max_swing_s}
            ),
            # not in the seed (reasons at the function): single stances of a pendulum's length, paid while they
            # last; a step reward paid per touchdown instead paid any swing past its minimum, and the walks tapped
            # at 12-19 steps/s
            "single_stance": RewardTerm(
                "single_stance", STANCE_WEIGHT, {"max_s": stance_pendulums * pendulum_s, "until_s": max_swing_s}
            ),
            "assistance": RewardTerm("assistance", 0.0),  # k_T: set by the assist curriculum
            "assist_allowance": RewardTerm("assist_allowance", 0.0),  # k_T x allowance: set by the curriculum
            # so that falling is never the cheapest policy (kxr's preset: a cost of living instead)
            "alive": RewardTerm("alive", 0.5),
        },
        # kernel widths from the robot's speed scale, the same for vx and vy: a narrow lateral kernel turns the
        # small robot's step-to-step sway into a tracking loss that no gait can avoid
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
    stance_pendulums: float = STANCE_PENDULUMS,
) -> TaskConfig:
    """`walk` plus a gait clock in the observation and a contact-schedule reward: NOT reference-free (a periodic
    prior), a labelled comparison variant (METHOD.md section 8), never a default. `gait_period_s`: a full
    left-right cycle, by default 3.5 sqrt(L/g) (larger robots step slower)."""
    task = walk_task(robot, max_forward_speed, heading_gain, stance_pendulums)
    period = 3.5 * math.sqrt(leg_length(robot) / GRAVITY) if gait_period_s is None else float(gait_period_s)
    task.name = "walk_clock"
    task.gait_period_s = period
    task.rewards["gait_schedule"] = RewardTerm("gait_schedule", 1.0, {"period_s": period})
    return task


def leg_length(robot: Robot) -> float:
    """Root height in the home pose: hip-to-sole length plus the small pelvis offset [m]."""
    return robot.base_height


def default_top_speed(robot: Robot) -> float:
    """[m/s] the top commanded forward speed of a robot's walk without a preset: `FROUDE_SPEED` sqrt(g L)."""
    return FROUDE_SPEED * math.sqrt(GRAVITY * leg_length(robot))


def eval_speed(top_speed: float) -> float:
    """[m/s] the walk's evaluation speed for a top commanded speed: the seed's 0.2 m/s, or `EVAL_SHARE_OF_MAX` of
    the top speed when that is less (kxr's preset: 0.15 m/s)."""
    return round(min(SEED_EVAL_SPEED, EVAL_SHARE_OF_MAX * top_speed), 3)


def baseline_speed(robot: Robot) -> float:
    """[m/s] the forward speed the capture-point baseline is benchmarked at: the walk's evaluation speed for a top
    speed of the walk's default range, unless the robot's description gives its own."""
    own = robot.config.baseline_speed
    return own if own is not None else eval_speed(default_top_speed(robot))


class Walk(Skill):
    """The walks (`walk`, `walk_clock`): 20 s evaluations at a forward command, judged as a gait."""

    def eval_seconds(self, episode_length_s: float) -> float:
        return EVAL_S

    def default_eval_command(self, task: TaskConfig) -> tuple[float, ...]:
        """Forward at `eval_speed` of the task's top commanded speed, no sideways motion or turn."""
        return (eval_speed(task.command_high[0]), 0.0, 0.0)

    def metrics(self, episodes: dict[str, np.ndarray], command: tuple[float, ...], leg_length: float) -> dict:
        return walk_metrics(episodes, command, leg_length)

    def replay_metrics(self, episodes: dict[str, np.ndarray], command: tuple[float, ...], leg_length: float) -> dict:
        return walk_metrics(episodes, command, leg_length)

    def meets_target(self, result: dict) -> bool:
        """Every walk criterion of the evaluation's means (`spotter.gait.walk_criteria`: falls in at most 10 % of
        episodes, speed within 25 % of the command, a natural step frequency, feet that do not slide, swings that
        clear the floor), for a forward command."""
        criteria = result.get("criteria") or {}
        return (
            bool(criteria)
            and all(criteria.values())
            and result["fall_rate"] <= MAX_FALL_RATE
            and result["speed_cmd"] != 0
        )

    def headline(self, result: dict) -> str:
        return (
            f"speed {result['speed_mean']:.3f} / {result['speed_cmd']:.3f} m/s, "
            f"{result['steps_per_s']:.2f} steps/s, slip {result['foot_slip_m_per_s']:.3f} m/s"
            + (f"; not a gait: {', '.join(result['failed'])}" if result.get("failed") else "")
        )


def walk_metrics(ep: dict[str, np.ndarray], command: tuple[float, ...], leg_length: float) -> dict:
    """An evaluation's walk figures from per-episode arrays (`spotter eval`'s rollout, `spotter play`, the baseline
    harness): means over the episodes, the success criteria by name (`criteria`, on the means; `failed` names the
    unmet ones) and the share of episodes meeting every criterion (`success_rate`)."""
    vx_cmd, _, wz_cmd = (list(command) + [0.0, 0.0, 0.0])[:3]
    t = np.maximum(ep["time"], 1e-6)
    speed = ep["dx"] / t  # net forward speed [m/s]
    net = np.hypot(ep["dx"], ep["dy"])
    surv = ep["survived"]
    per_episode = [
        walk_criteria(
            {
                "survived": surv[i],
                "speed": speed[i],
                "steps_per_s": ep["steps_per_s"][i],
                "slip": ep["slip"][i],
                "clearance": ep["clearance"][i],
            },
            vx_cmd,
            leg_length,
        )
        for i in range(len(surv))
    ]
    success = np.array([all(c.values()) for c in per_episode])

    # a gait is judged on the episodes that walked to the end (a fall's last second is not a gait)
    on = surv if surv.any() else np.ones_like(surv)
    speed_mean = finite_mean(speed, on)
    figures = {
        "steps_per_s": finite_mean(ep["steps_per_s"], on),
        "single_support_s": finite_mean(ep["single_support_s"], on),
        "foot_slip_m_per_s": finite_mean(ep["slip"], on),
        "swing_clearance_m": finite_mean(ep["clearance"], on),
        "cost_of_transport": finite_mean(ep["cost_of_transport"], on),
        "high_freq_share": finite_mean(ep["high_freq_share"], on),
        "leg_torque_norm_nm": finite_mean(ep["leg_torque_norm"], on),
        "leg_torque_saturated_share": finite_mean(ep["torque_saturated"], on),
    }
    fall_rate = float(1.0 - surv.mean())
    criteria = walk_criteria(
        {
            "survived": None,
            "speed": speed_mean,
            "steps_per_s": figures["steps_per_s"],
            "slip": figures["foot_slip_m_per_s"],
            "clearance": figures["swing_clearance_m"],
        },
        vx_cmd,
        leg_length,
        fall_rate=fall_rate,
    )
    slip, clearance = figures["foot_slip_m_per_s"], figures["swing_clearance_m"]
    return {
        "command": [float(c) for c in command],
        "fall_rate": fall_rate,
        "success_rate": float(success.mean()),
        "criteria": criteria,
        "failed": [name for name, ok in criteria.items() if not ok],
        "criteria_share": {k: float(np.mean([c[k] for c in per_episode])) for k in criteria},
        "speed_cmd": float(vx_cmd),
        "speed_mean": speed_mean,
        "speed_mean_all": finite_mean(speed),
        "distance_m": finite_mean(ep["dx"]),  # net forward distance per episode, falls included [m]
        "speed_error_rel": abs(speed_mean - vx_cmd) / abs(vx_cmd) if (vx_cmd and surv.any()) else None,
        "lateral_drift_m_per_s": finite_mean(np.abs(ep["dy"]) / t),
        "yaw_drift_rad": finite_mean(np.abs(ep["yaw"] - wz_cmd * t)),
        **figures,
        "foot_slip_share": slip / abs(speed_mean) if slip is not None and speed_mean else None,
        "swing_clearance_share": clearance / leg_length if clearance is not None else None,
        "step_frequency_band": list(cadence_band(leg_length)),
        "net_over_path": finite_mean(net / np.maximum(ep["path"], 1e-6)),
        "single_support": finite_mean(ep["single"]),
        "double_support": finite_mean(ep["double"]),
        "flight": finite_mean(ep["flight"]),
        "mean_survival_s": finite_mean(ep["time"]),
    }
