"""DRC Atlas (Boston Dynamics; open model by team-vigir / OSRF / Drake), from FACTS.md: 174.05 kg, 30 joints.

Back z, y, x; neck y; legs 6 x 2 (hpz, hpx, hpy, kny, aky, akx); arms 7 x 2 (shz, shx, ely, elx, uwy, mwx, lwy).
Link masses and torque limits are FACTS.md's; ltorso (2.27 kg), mtorso (0.799 kg) and head (1.418 kg) are
Drake's. The arms hang down in the zero pose here (the original's point sideways).
Hydraulic actuators have no armature in the original model; this model gives each joint 0.1 kg m^2 of
armature so that 5 ms steps stay stable with the light talus (0.125 kg) and hands under PD control.
"""

from __future__ import annotations

from spotter.robots.description import Joint, Link, RobotDescription, mirror_links
from spotter.robots.parts import X, Y, Z, LegDims, box, capsule, chain, leg, sphere

SPEED = 12.0  # [rad/s]
DAMPING = 0.1  # [N m s / rad]
ARMATURE = 0.1  # [kg m^2], see the module note
CROUCH = 0.25  # [rad]
LEAN = 0.08  # [rad] shank tilted further forward than the thigh: the centre of mass sits over the foot


def _j(
    name: str, axis, lo: float, hi: float, torque: float, kp: float, kd: float, group: str, home: float = 0.0
) -> Joint:
    return Joint(
        name,
        axis,
        (lo, hi),
        torque=torque,
        velocity=SPEED,
        kp=kp,
        kd=kd,
        armature=ARMATURE,
        damping=DAMPING,
        home=home,
        group=group,
    )


def description() -> RobotDescription:
    legs = LegDims(
        hip=(0.0, 0.089, 0.0),
        yaw_to_roll=0.0,
        thigh=0.377,
        shank=0.422,
        ankle_pitch_to_roll=0.0,
        sole_drop=0.076,
        foot_front=0.178,
        foot_rear=0.082,
        foot_inside=0.065,
        foot_outside=0.065,
        foot_thickness=0.05,
        masses=(1.959, 0.898, 8.204, 4.515, 0.125, 2.41),
        radius=0.06,
    )
    leg_j = dict(group="leg")
    left_leg = leg(
        "l_",
        "pelvis",
        legs,
        [
            _j("l_leg_hpz", Z, -0.17, 0.79, 275.0, 1000.0, 20.0, **leg_j),
            _j("l_leg_hpx", X, -0.52, 0.52, 530.0, 2500.0, 40.0, **leg_j),
            _j("l_leg_hpy", Y, -1.61, 0.65, 840.0, 3000.0, 50.0, home=-CROUCH + LEAN, **leg_j),
            _j("l_leg_kny", Y, 0.0, 2.35, 890.0, 3000.0, 50.0, home=2 * CROUCH, **leg_j),
            _j("l_leg_aky", Y, -1.0, 0.7, 740.0, 3000.0, 50.0, home=-CROUCH - LEAN, **leg_j),
            _j("l_leg_akx", X, -0.8, 0.8, 360.0, 1500.0, 25.0, **leg_j),
        ],
        ["l_uglut", "l_lglut", "l_uleg", "l_lleg", "l_talus", "l_foot"],
    )
    back = chain(
        "pelvis",
        [
            (
                "ltorso",
                (-0.0125, 0.0, 0.0),
                2.27,
                (sphere((0, 0, 0.08), 0.07),),
                _j("back_bkz", Z, -0.66, 0.66, 106.0, 500.0, 10.0, "torso"),
            ),
            (
                "mtorso",
                (0.0, 0.0, 0.162),
                0.799,
                (sphere((0, 0, 0), 0.05),),
                _j("back_bky", Y, -0.22, 0.54, 445.0, 2500.0, 40.0, "torso"),
            ),
            (
                "utorso",
                (0.0, 0.0, 0.05),
                84.409,
                (box((0.0, 0.0, 0.30), (0.16, 0.17, 0.27)),),
                _j("back_bkx", X, -0.52, 0.52, 300.0, 2500.0, 40.0, "torso"),
            ),
        ],
    )
    head = chain(
        "utorso",
        [
            (
                "head",
                (0.12, 0.0, 0.62),
                1.418,
                (sphere((0.04, 0.0, 0.08), 0.1),),
                _j("neck_ry", Y, -0.6, 1.1, 25.0, 60.0, 2.0, "head"),
            ),
        ],
    )
    arm = dict(group="arm")
    left_arm = chain(
        "utorso",
        [
            (
                "l_clav",
                (0.05, 0.22, 0.40),
                4.466,
                (capsule((0, 0, 0), (0, 0.07, 0), 0.05),),
                _j("l_arm_shz", Z, -1.57, 0.79, 87.0, 300.0, 8.0, **arm),
            ),
            (
                "l_scap",
                (0.0, 0.07, 0.0),
                3.899,
                (sphere((0, 0, 0), 0.06),),
                _j("l_arm_shx", X, -1.57, 1.57, 99.0, 300.0, 8.0, home=0.1, **arm),
            ),
            (
                "l_uarm",
                (0.0, 0.0, -0.05),
                4.386,
                (capsule((0, 0, 0), (0, 0, -0.18), 0.05),),
                _j("l_arm_ely", Y, -3.1, 3.1, 63.0, 200.0, 5.0, **arm),
            ),
            (
                "l_larm",
                (0.0, 0.0, -0.18),
                3.248,
                (capsule((0, 0, 0), (0, 0, -0.12), 0.045),),
                _j("l_arm_elx", Y, -2.35, 0.0, 112.0, 300.0, 8.0, home=-0.3, **arm),
            ),
            (
                "l_ufarm",
                (0.0, 0.0, -0.12),
                2.48,
                (capsule((0, 0, 0), (0, 0, -0.12), 0.04),),
                _j("l_arm_uwy", Z, -3.0, 3.0, 25.0, 60.0, 2.0, **arm),
            ),
            (
                "l_lfarm",
                (0.0, 0.0, -0.12),
                0.648,
                (sphere((0, 0, 0), 0.035),),
                _j("l_arm_mwx", X, -1.2, 1.2, 25.0, 60.0, 2.0, **arm),
            ),
            (
                "l_hand",
                (0.0, 0.0, -0.03),
                0.584,
                (box((0, 0, -0.06), (0.03, 0.045, 0.05)),),
                _j("l_arm_lwy", Z, -3.0, 3.0, 25.0, 60.0, 2.0, **arm),
            ),
        ],
    )
    pelvis = [Link("pelvis", None, (0.0, 0.0, 0.95), 9.509, (box((0.0, 0.0, 0.0), (0.1, 0.15, 0.07)),))]
    left = left_leg + left_arm
    return RobotDescription(
        name="atlas",
        links=tuple(pelvis + back + head + left + mirror_links(left)),
        torso="utorso",
        pelvis="pelvis",
        feet=("l_foot", "r_foot"),
        hands=("l_hand", "r_hand"),
        foot_geoms=("l_sole", "r_sole"),
        assist_points=(("utorso", (0.0, 0.17, 0.42)), ("utorso", (0.0, -0.17, 0.42))),
        timestep=0.005,
        substeps=4,
        foot_friction=0.9,
    )
