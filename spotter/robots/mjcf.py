"""Generate an MjSpec (and so MJCF) from a `RobotDescription`."""

from __future__ import annotations

import math

import mujoco

from spotter.robots.description import Geom, RobotDescription


def _geom_volume(g: Geom) -> float:
    if g.kind == "sphere":
        return 4.0 / 3.0 * math.pi * g.size[0] ** 3
    if g.kind == "box":
        return 8.0 * g.size[0] * g.size[1] * g.size[2]
    assert g.fromto is not None
    r = g.size[0]
    length = math.dist(g.fromto[:3], g.fromto[3:])
    return math.pi * r * r * length + 4.0 / 3.0 * math.pi * r**3


_GEOM_TYPES = {
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
}


def build_spec(desc: RobotDescription) -> mujoco.MjSpec:
    """Bodies, hinge joints and primitive geoms of the description; `robot.instrument` adds the rest."""
    spec = mujoco.MjSpec()
    spec.modelname = desc.name
    spec.compiler.degree = False  # every angle here is in radians (an MJCF trap otherwise)
    bodies: dict[str, mujoco.MjsBody] = {}
    for link in desc.links:
        parent = spec.worldbody if link.parent is None else bodies[link.parent]
        body = parent.add_body(name=link.name, pos=list(link.pos))
        bodies[link.name] = body
        if link.parent is None:
            body.add_freejoint(name="root")
        if link.joint is not None:
            j = link.joint
            body.add_joint(
                name=j.name,
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=list(j.axis),
                range=list(j.range),
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                armature=j.armature,
                damping=j.damping,
            )
        volumes = [_geom_volume(g) for g in link.geoms]
        total = sum(volumes)
        for g, vol in zip(link.geoms, volumes):
            kwargs = dict(
                type=_GEOM_TYPES[g.kind], size=list(g.size) + [0.0] * (3 - len(g.size)), mass=link.mass * vol / total
            )
            if g.name:
                kwargs["name"] = g.name
            if g.fromto is not None:
                kwargs["fromto"] = list(g.fromto)
            else:
                kwargs["pos"] = list(g.pos)
            body.add_geom(**kwargs)
    return spec
