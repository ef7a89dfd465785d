"""URDF as ROS description packages ship it, made loadable by MuJoCo's URDF parser.

`package://NAME/...` paths are resolved against the file's own package folder (an ancestor folder named NAME or
holding a package.xml of that name, or a sibling folder NAME); collision meshes MuJoCo cannot load (COLLADA .dae
and the like) become their bounding box when the mesh can be read, and are dropped otherwise (a foot can then
get a sole box from the config); an absent collision mesh is an error, as MuJoCo makes it in an MJCF; visuals are
dropped (only collision shapes are simulated). MuJoCo itself turns `<mimic>` into an equality constraint and keeps
links joined by fixed joints as bodies of their own.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from spotter.errors import SpotterError

MUJOCO_MESHES = (".stl", ".obj", ".msh")  # what MuJoCo's mesh loader reads


def _package_root(package: str, start: Path) -> Path | None:
    for folder in (start, *start.parents):
        manifest = folder / "package.xml"
        if folder.name == package:
            return folder
        if manifest.is_file():
            try:
                name = ET.parse(manifest).getroot().findtext("name")
            except ET.ParseError:
                name = None
            if name is not None and name.strip() == package:
                return folder
        if (folder / package).is_dir():
            return folder / package
    return None


def resolve_uri(uri: str, base: Path) -> Path | None:
    """The file a URDF mesh filename points to (package://, file:// or a path relative to the URDF), None if it
    cannot be found."""
    if uri.startswith("package://"):
        package, _, rest = uri[len("package://") :].partition("/")
        root = _package_root(package, base)
        path = None if root is None else root / rest
    elif uri.startswith("file://"):
        path = Path(uri[len("file://") :])
    else:
        path = Path(uri) if Path(uri).is_absolute() else base / uri
    return path.resolve() if path is not None and path.is_file() else None


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _children(el: ET.Element, name: str) -> list[ET.Element]:
    return [c for c in el if _local(c.tag) == name]


def _node_matrix(node: ET.Element) -> np.ndarray:
    """A COLLADA node's transform: its matrix, translate, rotate and scale elements in order."""
    out = np.eye(4)
    for el in node:
        kind = _local(el.tag)
        values = [float(v) for v in (el.text or "").split()]
        m = np.eye(4)
        if kind == "matrix" and len(values) == 16:
            m = np.array(values).reshape(4, 4)
        elif kind == "translate" and len(values) == 3:
            m[:3, 3] = values
        elif kind == "scale" and len(values) == 3:
            m[:3, :3] = np.diag(values)
        elif kind == "rotate" and len(values) == 4:
            axis, angle = np.array(values[:3]), np.radians(values[3])
            axis = axis / (np.linalg.norm(axis) or 1.0)
            k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
            m[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
        out = out @ m
    return out


def dae_points(path: Path) -> np.ndarray:
    """Every vertex of a COLLADA file in metres, in the file's frame (node transforms applied); ValueError if the
    file holds none that can be read."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ValueError(f"malformed COLLADA: {err}") from None
    unit = 1.0
    for el in root.iter():
        if _local(el.tag) == "unit":
            unit = float(el.get("meter", "1") or 1)
            break
    sources = {}  # float_array id -> (n, 3) positions
    for el in root.iter():
        if _local(el.tag) == "source":
            arrays = _children(el, "float_array")
            if arrays:
                values = np.array([float(v) for v in (arrays[0].text or "").split()])
                stride = 3
                for acc in el.iter():
                    if _local(acc.tag) == "accessor":
                        stride = int(acc.get("stride", "3"))
                if stride >= 3 and len(values) >= stride:
                    sources[el.get("id")] = values[: len(values) // stride * stride].reshape(-1, stride)[:, :3]
    geometry = {}  # geometry id -> positions
    for geom in root.iter():
        if _local(geom.tag) != "geometry":
            continue
        points = []
        for vertices in geom.iter():
            if _local(vertices.tag) != "vertices":
                continue
            for inp in _children(vertices, "input"):
                if inp.get("semantic") == "POSITION" and inp.get("source", "").lstrip("#") in sources:
                    points.append(sources[inp.get("source", "").lstrip("#")])
        if points:
            geometry[geom.get("id")] = np.vstack(points)
    placed = []

    def walk(node: ET.Element, transform: np.ndarray) -> None:
        transform = transform @ _node_matrix(node)
        for child in node:
            if _local(child.tag) == "instance_geometry" and child.get("url", "").lstrip("#") in geometry:
                pts = geometry[child.get("url", "").lstrip("#")]
                placed.append(pts @ transform[:3, :3].T + transform[:3, 3])
            elif _local(child.tag) == "node":
                walk(child, transform)

    for scene in root.iter():
        if _local(scene.tag) == "visual_scene":
            for node in _children(scene, "node"):
                walk(node, np.eye(4))
    if not placed:  # no scene that places them: the geometry as stored
        placed = list(geometry.values())
    if not placed:
        raise ValueError("no vertex positions in it")
    return np.vstack(placed) * unit


def _rpy_matrix(rpy: list[float]) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _floats(text: str | None, n: int, default: float) -> list[float]:
    values = [float(v) for v in (text or "").split()]
    return values if len(values) == n else [default] * n


def _mesh_to_box(collision: ET.Element, mesh: ET.Element, points: np.ndarray) -> None:
    """Replace a collision mesh element by the box that bounds its (scaled) points, origin moved to the box."""
    scale = np.array(_floats(mesh.get("scale"), 3, 1.0))
    pts = points * scale
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    origin = collision.find("origin")
    if origin is None:
        origin = ET.SubElement(collision, "origin")
    xyz = np.array(_floats(origin.get("xyz"), 3, 0.0))
    rpy = _floats(origin.get("rpy"), 3, 0.0)
    center = xyz + _rpy_matrix(rpy) @ ((lo + hi) / 2)
    origin.set("xyz", " ".join(f"{v:.6g}" for v in center))
    origin.set("rpy", " ".join(f"{v:.6g}" for v in rpy))
    geometry = collision.find("geometry")
    assert geometry is not None
    geometry.remove(mesh)
    ET.SubElement(geometry, "box", {"size": " ".join(f"{max(v, 1e-4):.6g}" for v in hi - lo)})


def _collision_meshes(root: ET.Element, base: Path, notes: list[str]) -> None:
    """Resolve each collision mesh to an absolute path MuJoCo loads, or its bounding box, or drop it."""
    boxed: list[str] = []
    resolved_packages: set[str] = set()
    for link in root.findall("link"):
        for col in link.findall("collision"):
            mesh = col.find("geometry/mesh")
            if mesh is None:
                continue
            uri = mesh.get("filename", "")
            path = resolve_uri(uri, base)
            if uri.startswith("package://") and path is not None:
                resolved_packages.add(uri[len("package://") :].split("/", 1)[0])
            if path is None:  # as MuJoCo refuses an MJCF's absent mesh: dropping it would change what collides
                raise SpotterError(
                    f"the collision mesh of link {link.get('name')!r} is missing: {uri} (relative to {base}); "
                    "restore it or delete that <collision>"
                )
            if path.suffix.lower() in MUJOCO_MESHES:
                mesh.set("filename", str(path))
            else:
                try:
                    points = dae_points(path)
                except (ValueError, OSError) as err:
                    link.remove(col)
                    notes.append(
                        f"dropped a collision mesh of link {link.get('name')!r}: MuJoCo cannot load "
                        f"{path.name} and it cannot be read ({err})"
                    )
                    continue
                _mesh_to_box(col, mesh, points)
                boxed.append(f"{link.get('name')} ({path.name})")
    if resolved_packages:
        notes.append(f"package:// paths resolved from the file's folder: {', '.join(sorted(resolved_packages))}")
    if boxed:
        notes.append(
            f"collision meshes MuJoCo cannot load replaced by their bounding box: {', '.join(boxed)}",
        )


def clean_urdf(root: ET.Element, base: Path) -> tuple[str, list[str]]:
    """URDF text MuJoCo loads (visuals dropped, meshes resolved or boxed, joints to missing links dropped), and
    what was changed."""
    notes: list[str] = []
    links = {link.get("name") for link in root.findall("link")}
    visuals = absent = 0
    for link in root.findall("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            absent += mesh is not None and resolve_uri(mesh.get("filename", ""), base) is None
            link.remove(visual)
            visuals += 1
    if visuals:
        notes.append(
            f"dropped {visuals} visual elements (collision shapes are simulated; {absent} of them name mesh files "
            "that are absent)"
        )
    _collision_meshes(root, base, notes)
    for joint in root.findall("joint"):
        for end in ("parent", "child"):
            el = joint.find(end)
            target = None if el is None else el.get("link")
            if target not in links:
                root.remove(joint)
                notes.append(
                    f"dropped joint {joint.get('name')!r}: its {end} link {target!r} is not defined in the file"
                )
                break
    mimics = [j.get("name") for j in root.findall("joint") if j.find("mimic") is not None]
    if mimics:
        notes.append(f"mimic joints follow their leader by an equality constraint, unactuated: {', '.join(mimics)}")
    for tag in ("transmission", "gazebo", "mujoco"):
        for el in root.findall(tag):
            root.remove(el)
    # keep every named link as its own body, so that feet and hands joined by fixed joints stay addressable;
    # mesh paths are absolute (strippath off)
    mj = ET.SubElement(root, "mujoco")
    ET.SubElement(
        mj,
        "compiler",
        {"fusestatic": "false", "discardvisual": "true", "balanceinertia": "true", "strippath": "false"},
    )
    return ET.tostring(root, encoding="unicode"), notes


def mimic_joints(root: ET.Element) -> set[str]:
    return {j.get("name", "") for j in root.findall("joint") if j.find("mimic") is not None}


def urdf_limits(root: ET.Element) -> dict[str, tuple[float, float]]:
    """(effort, velocity) per joint from the URDF <limit> elements."""
    out = {}
    for joint in root.findall("joint"):
        limit = joint.find("limit")
        if limit is not None:
            out[joint.get("name", "")] = (
                float(limit.get("effort", 0) or 0),
                float(limit.get("velocity", 0) or 0),
            )
    return out
