import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "osmesa")

ROOT = Path(__file__).resolve().parents[1]
ZOO = ROOT / "zoo"  # the committed policies
# ../shared beside a clone holds the project's reference files; users do not have it, so tests that read it skip
SHARED = ROOT.parent / "shared"
ATLAS_URDF = SHARED / "robots" / "atlas_v5_simple_shapes.urdf"


@pytest.fixture(scope="session")
def robots():
    from spotter.robots import BUILTIN, load_builtin

    return {name: load_builtin(name) for name in BUILTIN}
