"""JAXON (JSK, DRC Finals 2015), from FACTS.md: 1.88 m, about 131.7 kg, 33 body joints.

Legs 6 x 2 with FACTS.md's geometry, torque and velocity limits and reflected motor inertia; chest 3, head 2,
arms 8 x 2. Link masses are split so that the total matches the URDF sum (131.7 kg); the upper-body
geometry is an estimate. The outside sole edge (0.075 m) is an estimate; front, rear and inside are FACTS.md's.
"""

from __future__ import annotations

from spotter.robots.description import Joint, Link, RobotDescription, mirror_links
from spotter.robots.parts import X, Y, Z, LegDims, box, capsule, chain, leg, sphere

DAMPING = 0.2  # [N m s / rad]
# reflected inertia [kg m^2] by gear ratio: 240 -> 0.40, 384 -> 1.03, 288 -> 0.58, 241.5 -> 0.41
ARM_240, ARM_384, ARM_288, ARM_241 = 0.40, 1.03, 0.58, 0.41
CROUCH = 0.25  # [rad]


def _leg(
    name: str,
    axis,
    lo: float,
    hi: float,
    torque: float,
    armature: float,
    home: float = 0.0,
    kp: float = 2500.0,
    kd: float = 40.0,
) -> Joint:
    return Joint(
        name,
        axis,
        (lo, hi),
        torque=torque,
        velocity=17.0,
        kp=kp,
        kd=kd,
        armature=armature,
        damping=DAMPING,
        home=home,
        group="leg",
    )


def _upper(
    name: str,
    axis,
    lo: float,
    hi: float,
    torque: float,
    group: str,
    home: float = 0.0,
    kp: float = 600.0,
    kd: float = 15.0,
    armature: float = ARM_240,
) -> Joint:
    return Joint(
        name,
        axis,
        (lo, hi),
        torque=torque,
        velocity=4.0,
        kp=kp,
        kd=kd,
        armature=armature,
        damping=DAMPING,
        home=home,
        group=group,
    )


def description() -> RobotDescription:
    legs = LegDims(
        hip=(0.0, 0.10, -0.10),
        yaw_to_roll=0.122,
        thigh=0.38,
        shank=0.38,
        ankle_pitch_to_roll=0.04,
        sole_drop=0.10,
        foot_front=0.13,
        foot_rear=0.10,
        foot_inside=0.055,
        foot_outside=0.075,
        foot_thickness=0.03,
        masses=(2.5, 3.5, 9.0, 5.5, 1.5, 2.5),
        radius=0.06,
    )
    left_leg = leg(
        "l_",
        "pelvis",
        legs,
        [
            _leg("l_hip_yaw", Z, -0.8, 0.8, 246.0, ARM_240),
            _leg("l_hip_roll", X, -0.5, 0.9, 393.6, ARM_384),
            _leg("l_hip_pitch", Y, -2.2, 0.7, 492.0, ARM_384, home=-CROUCH),
            _leg("l_knee", Y, 0.0, 2.6, 492.0, ARM_384, home=2 * CROUCH),
            _leg("l_ankle_pitch", Y, -1.3, 1.0, 295.2, ARM_288, home=-CROUCH),
            _leg("l_ankle_roll", X, -0.6, 0.6, 247.5, ARM_241),
        ],
        ["l_hip_yaw_link", "l_hip_roll_link", "l_thigh", "l_shank", "l_ankle", "l_foot"],
    )
    chest = chain(
        "pelvis",
        [
            (
                "chest_yaw_link",
                (0.0, 0.0, 0.10),
                3.0,
                (sphere((0, 0, 0), 0.08),),
                _upper("chest_yaw", Z, -0.8, 0.8, 393.6, "torso", kp=2000.0, kd=40.0, armature=ARM_384),
            ),
            (
                "chest_pitch_link",
                (0.0, 0.0, 0.05),
                3.0,
                (sphere((0, 0, 0), 0.07),),
                _upper("chest_pitch", Y, -0.3, 0.8, 787.2, "torso", kp=2500.0, kd=50.0, armature=ARM_384),
            ),
            (
                "chest",
                (0.0, 0.0, 0.0),
                33.0,
                (box((0.0, 0.0, 0.23), (0.14, 0.17, 0.16)),),
                _upper("chest_roll", X, -0.3, 0.3, 787.2, "torso", kp=2500.0, kd=50.0, armature=ARM_384),
            ),
        ],
    )
    head = chain(
        "chest",
        [
            (
                "neck",
                (0.0, 0.0, 0.42),
                1.0,
                (sphere((0, 0, 0), 0.05),),
                _upper("head_yaw", Z, -1.2, 1.2, 472.0, "head", kp=200.0, kd=5.0),
            ),
            (
                "head",
                (0.0, 0.0, 0.04),
                2.7,
                (box((0.02, 0.0, 0.09), (0.09, 0.08, 0.08)),),
                _upper("head_pitch", Y, -0.5, 0.8, 472.0, "head", kp=200.0, kd=5.0),
            ),
        ],
    )
    arm = dict(group="arm", torque=472.0)
    left_arm = chain(
        "chest",
        [
            (
                "l_collar",
                (0.0, 0.12, 0.38),
                2.2,
                (capsule((0, 0, 0), (0, 0.10, 0), 0.05),),
                _upper("l_collar_yaw", Z, -0.5, 0.5, **arm),
            ),
            (
                "l_shoulder_link",
                (0.0, 0.12, 0.0),
                2.0,
                (sphere((0, 0, 0), 0.06),),
                _upper("l_shoulder_pitch", Y, -3.0, 1.5, **arm),
            ),
            (
                "l_upper_arm",
                (0.0, 0.0, 0.0),
                2.5,
                (capsule((0, 0, 0), (0, 0, -0.14), 0.05),),
                _upper("l_shoulder_roll", X, -0.2, 2.5, home=0.12, **arm),
            ),
            (
                "l_upper_arm2",
                (0.0, 0.0, -0.14),
                2.0,
                (capsule((0, 0, 0), (0, 0, -0.14), 0.045),),
                _upper("l_shoulder_yaw", Z, -1.6, 1.6, **arm),
            ),
            (
                "l_forearm",
                (0.0, 0.0, -0.14),
                2.0,
                (capsule((0, 0, 0), (0, 0, -0.14), 0.045),),
                _upper("l_elbow", Y, -2.4, 0.0, home=-0.3, **arm),
            ),
            (
                "l_wrist_yaw_link",
                (0.0, 0.0, -0.14),
                1.0,
                (capsule((0, 0, 0), (0, 0, -0.12), 0.04),),
                _upper("l_wrist_yaw", Z, -1.6, 1.6, **arm),
            ),
            (
                "l_wrist_roll_link",
                (0.0, 0.0, -0.12),
                0.8,
                (sphere((0, 0, 0), 0.035),),
                _upper("l_wrist_roll", X, -1.2, 1.2, **arm),
            ),
            (
                "l_hand",
                (0.0, 0.0, 0.0),
                0.9,
                (box((0, 0, -0.07), (0.03, 0.05, 0.06)),),
                _upper("l_wrist_pitch", Y, -1.2, 1.2, **arm),
            ),
        ],
    )
    pelvis = [Link("pelvis", None, (0.0, 0.0, 1.0), 14.0, (box((0.0, 0.0, -0.02), (0.12, 0.16, 0.08)),))]
    left = left_leg + left_arm
    return RobotDescription(
        name="jaxon",
        links=tuple(pelvis + chest + head + left + mirror_links(left)),
        torso="chest",
        pelvis="pelvis",
        feet=("l_foot", "r_foot"),
        hands=("l_hand", "r_hand"),
        foot_geoms=("l_sole", "r_sole"),
        assist_points=(("chest", (0.0, 0.17, 0.38)), ("chest", (0.0, -0.17, 0.38))),
        timestep=0.005,
        substeps=4,
        foot_friction=0.9,
    )
