"""A robot as data: a tree of links, each with at most one hinge joint, turned into MJCF by `mjcf.py`.

Built-in robots are written in this form from `FACTS.md`; units are SI (m, kg, rad, N m, rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Vec3 = tuple[float, float, float]
JointGroup = Literal["leg", "arm", "torso", "head", "hand"]


@dataclass(frozen=True)
class Joint:
    name: str
    axis: Vec3
    range: tuple[float, float]  # [rad]
    torque: float  # [N m] actuator force limit
    velocity: float  # [rad/s] servo speed limit
    kp: float  # [N m / rad]
    kd: float  # [N m s / rad]
    armature: float = 0.0  # [kg m^2] reflected rotor inertia
    damping: float = 0.0  # [N m s / rad] passive joint damping
    home: float = 0.0  # [rad] home pose angle
    group: JointGroup = "leg"


@dataclass(frozen=True)
class Geom:
    """A primitive collision shape in its link's frame: capsule (fromto, radius), box (pos, half sizes), sphere."""

    kind: Literal["capsule", "box", "sphere"]
    size: tuple[float, ...]
    pos: Vec3 = (0.0, 0.0, 0.0)
    fromto: tuple[float, float, float, float, float, float] | None = None
    name: str | None = None


@dataclass(frozen=True)
class Link:
    name: str
    parent: str | None  # None for the floating root
    pos: Vec3  # origin in the parent frame (the joint sits at the origin) [m]
    mass: float  # [kg], spread over the geoms by volume
    geoms: tuple[Geom, ...]
    joint: Joint | None = None


@dataclass(frozen=True)
class RobotDescription:
    """Everything needed to generate a robot's MJCF and to name its important places."""

    name: str
    links: tuple[Link, ...]
    torso: str  # body names
    pelvis: str
    feet: tuple[str, str]  # left, right
    hands: tuple[str, str]
    foot_geoms: tuple[str, str]
    assist_points: tuple[tuple[str, Vec3], tuple[str, Vec3]]  # (body, offset) left, right
    timestep: float = 0.005  # [s] physics
    substeps: int = 4  # physics steps per control step
    foot_friction: float = 0.8
    # [m/s] the capture-point baseline's benchmark speed where the walk's evaluation speed is past what it walks
    # (None: that speed)
    baseline_speed: float | None = None
    notes: tuple[str, ...] = field(default=())

    def joints(self) -> list[Joint]:
        return [link.joint for link in self.links if link.joint is not None]


def mirror(name: str) -> str:
    """Left-side name to right-side name, for the usual prefixes (l_, left_, L)."""
    for left, right in (("left_", "right_"), ("l_", "r_"), ("L", "R")):
        if name.startswith(left):
            return right + name[len(left) :]
    raise ValueError(f"no left-side prefix in {name!r}")


def mirror_links(links: list[Link]) -> list[Link]:
    """The right-side copy of a left-side chain: y positions, roll/yaw axes and their ranges are mirrored."""

    def flip_y(v: Vec3) -> Vec3:
        return (v[0], -v[1], v[2])

    def flip_geom(g: Geom) -> Geom:
        fromto = None
        if g.fromto is not None:
            fromto = (g.fromto[0], -g.fromto[1], g.fromto[2], g.fromto[3], -g.fromto[4], g.fromto[5])
        return Geom(g.kind, g.size, flip_y(g.pos), fromto, mirror(g.name) if g.name else None)

    out = []
    for link in links:
        joint = link.joint
        if joint is not None:
            ax = joint.axis
            # a reflection in the x-z plane keeps rotations about y and flips those about x and z
            flips = abs(ax[1]) < 0.5
            lo, hi = joint.range
            joint = Joint(
                mirror(joint.name),
                ax,
                (-hi, -lo) if flips else (lo, hi),
                joint.torque,
                joint.velocity,
                joint.kp,
                joint.kd,
                joint.armature,
                joint.damping,
                -joint.home if flips else joint.home,
                joint.group,
            )
        parent = link.parent
        if parent is not None:
            try:
                parent = mirror(parent)
            except ValueError:
                pass  # attached to a central body
        out.append(
            Link(mirror(link.name), parent, flip_y(link.pos), link.mass, tuple(flip_geom(g) for g in link.geoms), joint)
        )
    return out
