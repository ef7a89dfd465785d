"""Offscreen rendering on a CPU-only machine (MUJOCO_GL=osmesa with Debian's libosmesa6, or egl)."""

from __future__ import annotations

from pathlib import Path

import mujoco  # the backend is chosen in spotter/__init__.py, before MuJoCo's first import
import numpy as np

from spotter.errors import SpotterError


def _camera(robot_height: float, lookat: np.ndarray) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = lookat
    cam.distance = 2.2 * robot_height
    cam.azimuth = 135.0
    cam.elevation = -15.0
    return cam


def render_frame(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    robot_height: float,
    width: int = 640,
    height: int = 480,
    renderer: mujoco.Renderer | None = None,
) -> np.ndarray:
    """One RGB frame (H, W, 3) uint8 of the robot, camera centred on its root body."""
    own = renderer is None
    if own:
        renderer = open_renderer(model, width, height)
    try:
        lookat = data.xpos[1].copy()
        lookat[2] = 0.5 * robot_height
        renderer.update_scene(data, camera=_camera(robot_height, lookat))
        return renderer.render().copy()
    finally:
        if own:
            renderer.close()


def open_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # no GL library: say what to install
        raise SpotterError(
            f"offscreen rendering unavailable ({str(err).splitlines()[0]}); install Debian's "
            "libosmesa6 (apt-get install libosmesa6) and set MUJOCO_GL=osmesa"
        ) from None


def save_png(image: np.ndarray, path: str | Path) -> Path:
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    Image.fromarray(image).save(tmp, format="PNG")
    tmp.replace(path)
    return path


def write_video(frames: list[np.ndarray], path: str, fps: int) -> Path:
    """MP4 (H.264) through imageio-ffmpeg's bundled ffmpeg, written atomically."""
    import imageio.v2 as imageio

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.stem + ".tmp" + out.suffix)
    with imageio.get_writer(tmp, fps=fps, codec="libx264", macro_block_size=16) as writer:
        for frame in frames:
            writer.append_data(frame)
    tmp.replace(out)
    return out
