"""Geometry of a compiled robot model: the points that bound a geom, a foot's sole point, heights of geoms."""

from __future__ import annotations

import mujoco
import numpy as np


def geom_id(model: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)


def spec_geom_collides(geom: mujoco.MjsGeom) -> bool:
    """Whether a geom of a spec (before it compiles) collides: visual geoms have contype = conaffinity = 0."""
    return bool(geom.contype or geom.conaffinity)


def colliding_geoms(model: mujoco.MjModel, bodies) -> list[int]:
    """The geoms of `bodies` (body ids) that collide (visual geoms have contype = conaffinity = 0)."""
    wanted = {int(b) for b in bodies}
    return [
        g
        for g in range(model.ngeom)
        if int(model.geom_bodyid[g]) in wanted and (model.geom_contype[g] or model.geom_conaffinity[g])
    ]


def aabb_corners(model: mujoco.MjModel, g: int) -> np.ndarray:
    """(8, 3) corners of geom g's bounding box, in the geom's own frame."""
    return model.geom_aabb[g, :3] + _CORNERS * model.geom_aabb[g, 3:]


def geom_points(model: mujoco.MjModel, g: int) -> np.ndarray:
    """Points that bound geom g, in its body's frame: a mesh's vertices, else its bounding box's corners."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[g])
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        local = model.mesh_vert[model.mesh_vertadr[mesh] : model.mesh_vertadr[mesh] + model.mesh_vertnum[mesh]]
    else:
        local = aabb_corners(model, g)
    return model.geom_pos[g] + local @ rot.reshape(3, 3).T


def sole_of_geoms(
    spec: mujoco.MjSpec, model: mujoco.MjModel, geom_names: list[str], home: np.ndarray, qpos_adr: np.ndarray
) -> list[float]:
    """The contact point of a foot in its frame: the bottom centre of the box around its colliding geoms (spheres
    or capsules at heel and toe, as feet-only models have), taken level with the floor in the home pose, so that a
    foot body whose frame is tilted or turned (a URDF's joint frames) still gets its sole. A foot of one geom
    whose frame is level at home keeps the geom's own bottom face."""
    body = int(model.geom_bodyid[geom_id(model, geom_names[0])])
    data = mujoco.MjData(model)
    data.qpos[qpos_adr] = home
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[body].reshape(3, 3)
    if len(geom_names) == 1 and abs(rot[2, 2] - 1.0) < 1e-9:
        return sole_point(spec, model, geom_names[0])
    world = np.concatenate([geom_points(model, geom_id(model, n)) for n in geom_names]) @ rot.T
    lo, hi = world.min(axis=0), world.max(axis=0)
    bottom = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return (rot.T @ bottom).tolist()  # points are relative to the body's origin: back to its frame


def sole_point(spec: mujoco.MjSpec, model: mujoco.MjModel, geom_name: str) -> list[float]:
    """The sole's contact point in its foot's frame: the bottom face's centre of an upright box sole or of a mesh
    sole's vertices, else the geom's centre. Foot position and slip are measured there: measured at the foot
    body's origin (the ankle, 3 cm above kxr's sole and 10 cm above jaxon's), a foot rocking on the floor read as
    slip, and a foot lifted a millimetre read as the clearance of a swing."""
    geom = spec.geom(geom_name)
    g = geom_id(model, geom_name)
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:  # its vertices in the foot's frame
        mesh, rot = model.geom_dataid[g], np.zeros(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        verts = model.mesh_vert[model.mesh_vertadr[mesh] : model.mesh_vertadr[mesh] + model.mesh_vertnum[mesh]]
        pts = model.geom_pos[g] + verts @ rot.reshape(3, 3).T
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return [float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2, float(lo[2])]
    pos = np.asarray(geom.pos, dtype=float)
    upright = np.allclose(np.asarray(geom.quat), [1.0, 0.0, 0.0, 0.0])
    if geom.type == mujoco.mjtGeom.mjGEOM_BOX and upright:
        pos = pos - np.array([0.0, 0.0, float(geom.size[2])])
    return pos.tolist()


def z_span(model: mujoco.MjModel, data: mujoco.MjData, g: int) -> tuple[float, float]:
    """Lowest and highest world z of geom g (exact for boxes, spheres, capsules, cylinders and meshes), after
    mj_kinematics."""
    size, R, z = model.geom_size[g], data.geom_xmat[g].reshape(3, 3), float(data.geom_xpos[g][2])
    t = int(model.geom_type[g])  # a plain int: numpy ints are not equal to MuJoCo enums under `in`
    if t == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[g]
        adr, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        heights = z + model.mesh_vert[adr : adr + n] @ R[2]
        return float(heights.min()), float(heights.max())
    if t == mujoco.mjtGeom.mjGEOM_BOX:
        half = float(np.abs(R[2]) @ size)
    elif t == mujoco.mjtGeom.mjGEOM_SPHERE:
        half = float(size[0])
    elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:  # the axis' half-length projected, plus the end spheres' radius
        half = float(abs(R[2, 2]) * size[1] + size[0])
    elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:  # the axis projected, plus the rim disc's extent along z
        half = float(abs(R[2, 2]) * size[1] + size[0] * np.sqrt(max(0.0, 1.0 - R[2, 2] ** 2)))
    else:
        half = float(model.geom_rbound[g])
    return z - half, z + half


def lowest_point(model: mujoco.MjModel, data: mujoco.MjData, geoms: list[int]) -> float:
    return min(z_span(model, data, g)[0] for g in geoms)


def highest_point(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    return max(z_span(model, data, g)[1] for g in geoms)
