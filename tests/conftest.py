import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "osmesa")

SHARED = Path(__file__).resolve().parents[2] / "shared"
ATLAS_URDF = SHARED / "robots" / "atlas_v5_simple_shapes.urdf"


@pytest.fixture(scope="session")
def robots():
    from spotter.robots import BUILTIN, load_builtin

    return {name: load_builtin(name) for name in BUILTIN}
