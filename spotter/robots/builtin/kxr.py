"""KXR-class kit humanoid with 6-DoF legs (kxrl2l6a6h2 layout), from FACTS.md.

30 joints: legs 6 x 2, arms 6 x 2 plus a 2-finger gripper each, neck yaw and pitch; about 1.71 kg.
Every servo: 0.656 N m stall torque, 7.48 rad/s (JSK's measured KRS-3304R2 figures).
Sole size (0.09 m x 0.05 m) and the upper-body dimensions are estimates for the kit; the leg geometry is
FACTS.md's.
"""

from __future__ import annotations

from spotter.robots.description import Joint, Link, RobotDescription, mirror_links
from spotter.robots.parts import X, Y, Z, LegDims, box, capsule, chain, leg, sphere

TORQUE = 0.656  # [N m]
SPEED = 7.48  # [rad/s]
# FACTS.md: kp about 25, kd about 1 for this size; torque saturation dominates. armature of the servo gearbox.
SERVO = dict(torque=TORQUE, velocity=SPEED, kp=25.0, kd=0.5, armature=0.005, damping=0.02)
CROUCH = 0.35  # [rad] home hip/ankle pitch; the knee bends twice as far


def _j(name: str, axis, lo: float, hi: float, home: float = 0.0, group: str = "leg") -> Joint:
    return Joint(name, axis, (lo, hi), home=home, group=group, **SERVO)


def description() -> RobotDescription:
    legs = LegDims(
        hip=(0.0, 0.0235, 0.0),
        yaw_to_roll=0.031,
        thigh=0.058,
        shank=0.058,
        ankle_pitch_to_roll=0.0,
        sole_drop=0.031,
        foot_front=0.055,
        foot_rear=0.035,
        foot_inside=0.018,
        foot_outside=0.032,
        foot_thickness=0.006,
        masses=(0.025, 0.06, 0.07, 0.07, 0.06, 0.05),
        radius=0.012,
    )
    left_leg = leg(
        "l_",
        "pelvis",
        legs,
        [
            _j("l_hip_yaw", Z, -1.0, 1.0),
            _j("l_hip_roll", X, -0.5, 1.0),
            _j("l_hip_pitch", Y, -2.0, 1.0, home=-CROUCH),
            _j("l_knee", Y, 0.0, 2.4, home=2 * CROUCH),
            _j("l_ankle_pitch", Y, -1.3, 1.3, home=-CROUCH),
            _j("l_ankle_roll", X, -0.6, 0.6),
        ],
        ["l_hip_yaw_link", "l_hip_roll_link", "l_thigh", "l_shank", "l_ankle", "l_foot"],
    )
    left_arm = chain(
        "torso",
        [
            (
                "l_shoulder_link",
                (0.0, 0.055, 0.045),
                0.02,
                (sphere((0, 0, 0), 0.012),),
                _j("l_shoulder_pitch", Y, -3.0, 3.0, group="arm"),
            ),
            (
                "l_upper_arm",
                (0.0, 0.015, 0.0),
                0.04,
                (capsule((0, 0, 0), (0, 0, -0.03), 0.011),),
                _j("l_shoulder_roll", X, -0.3, 2.5, home=0.15, group="arm"),
            ),
            (
                "l_upper_arm2",
                (0.0, 0.0, -0.03),
                0.03,
                (capsule((0, 0, 0), (0, 0, -0.035), 0.01),),
                _j("l_shoulder_yaw", Z, -1.6, 1.6, group="arm"),
            ),
            (
                "l_forearm",
                (0.0, 0.0, -0.035),
                0.04,
                (capsule((0, 0, 0), (0, 0, -0.035), 0.01),),
                _j("l_elbow", Y, -2.2, 0.0, home=-0.3, group="arm"),
            ),
            (
                "l_wrist",
                (0.0, 0.0, -0.035),
                0.02,
                (sphere((0, 0, 0), 0.009),),
                _j("l_wrist_pitch", Y, -1.5, 1.5, group="arm"),
            ),
            (
                "l_hand",
                (0.0, 0.0, -0.012),
                0.01,
                (box((0, 0, -0.008), (0.008, 0.005, 0.008)),),
                _j("l_wrist_roll", X, -1.5, 1.5, group="arm"),
            ),
        ],
    )
    left_fingers = [
        chain(
            "l_hand",
            [
                (
                    "l_finger_a",
                    (0.006, 0.0, -0.016),
                    0.005,
                    (capsule((0, 0, 0), (0, 0, -0.015), 0.004),),
                    _j("l_gripper_a", Y, -0.8, 0.8, group="hand"),
                )
            ],
        )[0],
        chain(
            "l_hand",
            [
                (
                    "l_finger_b",
                    (-0.006, 0.0, -0.016),
                    0.005,
                    (capsule((0, 0, 0), (0, 0, -0.015), 0.004),),
                    _j("l_gripper_b", Y, -0.8, 0.8, group="hand"),
                )
            ],
        )[0],
    ]
    core = [Link("torso", None, (0.0, 0.0, 0.25), 0.50, (box((0.0, 0.0, 0.02), (0.028, 0.043, 0.045)),))]
    pelvis = chain("torso", [("pelvis", (0.0, 0.0, -0.0345), 0.10, (box((0, 0, 0.004), (0.02, 0.035, 0.008)),), None)])
    neck = chain(
        "torso",
        [
            ("neck", (0.0, 0.0, 0.07), 0.02, (sphere((0, 0, 0), 0.01),), _j("neck_yaw", Z, -1.5, 1.5, group="head")),
            (
                "head",
                (0.0, 0.0, 0.012),
                0.04,
                (sphere((0.0, 0.0, 0.02), 0.022),),
                _j("neck_pitch", Y, -0.8, 0.8, group="head"),
            ),
        ],
    )
    left = left_leg + left_arm + left_fingers
    links = tuple(core + pelvis + neck + left + mirror_links(left))
    return RobotDescription(
        name="kxr",
        links=links,
        torso="torso",
        pelvis="pelvis",
        feet=("l_foot", "r_foot"),
        hands=("l_hand", "r_hand"),
        foot_geoms=("l_sole", "r_sole"),
        assist_points=(("torso", (0.0, 0.045, 0.045)), ("torso", (0.0, -0.045, 0.045))),
        timestep=0.005,
        substeps=4,
        foot_friction=0.8,
        # the capture-point controller walks kxr up to 0.12 m/s and falls at 0.15 (the walk's evaluation speed for
        # its legs is 0.154): its benchmark figures are measured at 0.1
        baseline_speed=0.1,
    )
