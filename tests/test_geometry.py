"""Heights of geoms against hand computations: the import sets a robot down on its lowest point."""

import mujoco
import numpy as np
import pytest

from spotter.robots.geometry import z_span

XML = """<mujoco><worldbody>
  <geom name="up" type="cylinder" size="0.1 0.3" pos="0 0 1"/>
  <geom name="lying" type="cylinder" size="0.1 0.3" pos="0 0 1" euler="0 90 0"/>
  <geom name="tilted" type="capsule" size="0.1 0.3" pos="0 0 1" euler="0 60 0"/>
  <geom name="box" type="box" size="0.1 0.2 0.3" pos="0 0 1" euler="90 0 0"/>
</worldbody></mujoco>"""


@pytest.mark.parametrize(
    "name, half",
    [
        ("up", 0.3),  # an upright cylinder: its half-length
        ("lying", 0.1),  # on its side: its radius
        ("tilted", 0.3 * np.cos(np.radians(60)) + 0.1),  # a capsule: the axis projected plus the end sphere
        ("box", 0.2),  # a box turned about x: its y half-size is now vertical
    ],
)
def test_z_span_of_turned_geoms(name, half):
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    lo, hi = z_span(model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name))
    assert (lo, hi) == pytest.approx((1 - half, 1 + half), abs=1e-9)
