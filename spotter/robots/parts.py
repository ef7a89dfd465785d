"""Building blocks for the built-in humanoids: a 6-DoF leg and a generic serial chain, both as `Link` lists."""

from __future__ import annotations

from dataclasses import dataclass

from spotter.robots.description import Geom, Joint, Link, Vec3

X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def capsule(a: Vec3, b: Vec3, radius: float) -> Geom:
    return Geom("capsule", (radius,), fromto=(*a, *b))


def box(pos: Vec3, half: Vec3, name: str | None = None) -> Geom:
    return Geom("box", half, pos=pos, name=name)


def sphere(pos: Vec3, radius: float) -> Geom:
    return Geom("sphere", (radius,), pos=pos)


@dataclass(frozen=True)
class LegDims:
    """A left leg: hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll (z down in the zero pose) [m, kg]."""

    hip: Vec3  # hip yaw axis in the parent (pelvis) frame
    yaw_to_roll: float
    thigh: float
    shank: float
    ankle_pitch_to_roll: float
    sole_drop: float  # ankle roll axis to sole
    foot_front: float
    foot_rear: float
    foot_inside: float
    foot_outside: float
    foot_thickness: float
    masses: tuple[float, float, float, float, float, float]  # yaw, roll, thigh, shank, ankle, foot links
    radius: float  # limb capsule radius
    thigh_x: float = 0.0  # forward offset of the hip pitch axis (Atlas)


def leg(prefix: str, parent: str, d: LegDims, joints: list[Joint], links: list[str]) -> list[Link]:
    """Left leg chain; `joints` and `links` list the six joints and six link names from the hip down."""
    r = d.radius
    sole_z = -d.sole_drop
    foot_center = (
        (d.foot_front - d.foot_rear) / 2,
        (d.foot_outside - d.foot_inside) / 2,
        sole_z + d.foot_thickness / 2,
    )
    foot_half = ((d.foot_front + d.foot_rear) / 2, (d.foot_outside + d.foot_inside) / 2, d.foot_thickness / 2)
    geoms: list[tuple[Geom, ...]] = [
        (sphere((0, 0, -d.yaw_to_roll / 2), r),),
        (sphere((0, 0, 0), r),),
        (capsule((0, 0, 0), (-d.thigh_x, 0, -d.thigh), r),),
        (capsule((0, 0, 0), (0, 0, -d.shank), r * 0.9),),
        (sphere((0, 0, -d.ankle_pitch_to_roll / 2), r * 0.6),),
        (box(foot_center, foot_half, name=f"{prefix}sole"),),
    ]
    positions: list[Vec3] = [
        d.hip,
        (0, 0, -d.yaw_to_roll),
        (d.thigh_x, 0, 0),
        (-d.thigh_x, 0, -d.thigh),
        (0, 0, -d.shank),
        (0, 0, -d.ankle_pitch_to_roll),
    ]
    out, up = [], parent
    for name, joint, pos, mass, g in zip(links, joints, positions, d.masses, geoms):
        out.append(Link(name, up, pos, mass, g, joint))
        up = name
    return out


def chain(parent: str, items: list[tuple[str, Vec3, float, tuple[Geom, ...], Joint | None]]) -> list[Link]:
    """A serial chain of (link name, origin in the previous link, mass, geoms, joint)."""
    out, up = [], parent
    for name, pos, mass, geoms, joint in items:
        out.append(Link(name, up, pos, mass, geoms, joint))
        up = name
    return out
