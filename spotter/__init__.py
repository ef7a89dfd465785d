"""Spotter: reference-free bipedal motor skills with learned assistive force curricula."""

import os as _os

# MuJoCo picks its OpenGL backend when it is first imported: without a display, render offscreen with OSMesa
# (Debian's libosmesa6). Set MUJOCO_GL yourself (egl, glfw) to choose another.
if not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "osmesa")
    _os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])

__version__ = "0.1.0"
