import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from spotter.cli import main
from spotter.errors import SpotterError
from spotter.robots import load_robot

from conftest import ATLAS_URDF

TINY_BIPED = """
<mujoco model="tiny">
  <compiler angle="degree"/>
  <worldbody>
    <body name="base_link" pos="0 0 0.5">
      <geom type="box" size="0.08 0.1 0.06" mass="3"/>
      <body name="left_thigh" pos="0 0.06 -0.06">
        <joint name="left_hip" axis="0 1 0" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.5"/>
        <body name="left_foot" pos="0 0 -0.2">
          <joint name="left_knee" axis="0 1 0" range="0 120"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.18" size="0.02" mass="0.3"/>
          <geom type="box" pos="0.02 0 -0.19" size="0.05 0.03 0.01" mass="0.1"/>
        </body>
      </body>
      <body name="right_thigh" pos="0 -0.06 -0.06">
        <joint name="right_hip" axis="0 1 0" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.2" size="0.02" mass="0.5"/>
        <body name="right_foot" pos="0 0 -0.2">
          <joint name="right_knee" axis="0 1 0" range="0 120"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.18" size="0.02" mass="0.3"/>
          <geom type="box" pos="0.02 0 -0.19" size="0.05 0.03 0.01" mass="0.1"/>
        </body>
      </body>
      <body name="left_hand" pos="0 0.12 0.05"><geom type="sphere" size="0.02" mass="0.1"/></body>
      <body name="right_hand" pos="0 -0.12 0.05"><geom type="sphere" size="0.02" mass="0.1"/></body>
    </body>
  </worldbody>
  <actuator><motor joint="left_hip" gear="10" ctrlrange="-1 1" ctrllimited="true"/></actuator>
</mujoco>
"""


@pytest.mark.skipif(not ATLAS_URDF.is_file(), reason="the shared Atlas URDF is not beside this clone")
def test_shared_atlas_urdf_loads_and_says_what_was_dropped():
    r = load_robot(str(ATLAS_URDF))
    assert 170.0 < r.mass < 175.0
    assert r.nu == 29  # 30 revolute joints, neck_ry dropped
    notes = " ".join(r.notes)
    assert "neck_ry" in notes and "'head'" in notes
    assert "visual" in notes and "mesh" in notes
    assert r.model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE  # a floating base was added
    assert r.config.feet == ("l_foot", "r_foot") and r.config.torso == "utorso"
    hpy = r.joint_names.index("l_leg_hpy")
    assert r.torque_limit[hpy] == pytest.approx(840.0)


def test_mjcf_import_adds_floating_base_and_infers_names(tmp_path):
    path = tmp_path / "tiny.xml"
    path.write_text(TINY_BIPED)
    r = load_robot(str(path))
    assert r.nu == 4 and r.model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    assert r.config.feet == ("left_foot", "right_foot") and r.config.hands == ("left_hand", "right_hand")
    assert set(r.config.leg_joints) == {"left_hip", "left_knee", "right_hip", "right_knee"}
    # degrees in the file became radians in the actuator range; torque from the motor's gear x ctrlrange
    assert r.joint_range[r.joint_names.index("left_knee"), 1] == pytest.approx(2.0944, abs=1e-3)
    assert r.torque_limit[r.joint_names.index("left_hip")] == pytest.approx(10.0)


def test_config_names_and_unknown_body(tmp_path):
    path = tmp_path / "tiny.xml"
    path.write_text(TINY_BIPED)
    cfg = tmp_path / "cfg.json"
    cfg.write_text(
        json.dumps(
            {
                "torso": "base_link",
                "feet": ["left_foot", "right_foot"],
                "actuators": {"knee": {"kp": 7.0, "torque": 3.0}},
            }
        )
    )
    r = load_robot(str(path), config_path=str(cfg))
    assert r.kp[r.joint_names.index("left_knee")] == 7.0
    cfg.write_text(json.dumps({"feet": ["left_foot", "no_such_body"]}))
    with pytest.raises(SpotterError, match="no_such_body"):
        load_robot(str(path), config_path=str(cfg))


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "not found"),
        ("<mujoco><worldbody>", "malformed XML"),
        ("<robot name='x'><link name='a'/></robot>", "foot"),
        ("<html/>", "neither MJCF"),
    ],
)
def test_bad_files_give_one_line_errors(tmp_path, capsys, content, message):
    path = tmp_path / "bad.xml"
    if content is not None:
        path.write_text(content)
    with pytest.raises(SpotterError, match=message):
        load_robot(str(path))
    code = main(["robots", "show", str(path)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("spotter: error:") and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    "path, name",
    [
        ("unitree_g1/scene.xml", "unitree_g1"),
        ("op3/xmls/scene_mjx_feetonly.xml", "op3"),
        ("unitree_g1/g1.xml", "g1"),
        ("my_bot/urdf/robot.urdf", "my_bot"),
    ],
)
def test_a_scene_files_robot_is_named_after_its_folder(tmp_path, path, name):
    from spotter.robots.source import RobotSource, robot_name

    assert robot_name(tmp_path / path) == name
    # the run folder's default name (`spotter train --robot FILE` without --name) uses it too
    assert RobotSource(str(tmp_path / path)).stem == name


def test_an_unnamed_hinge_gets_a_name_instead_of_crashing(tmp_path):
    # a keyframe and an unnamed joint once crashed MuJoCo (a None name looked up); now the joint is named
    fixture = Path(__file__).parent / "fixtures" / "robots" / "keyframe_biped.xml"
    path = tmp_path / "unnamed.xml"
    path.write_text(fixture.read_text().replace('<joint name="lhip_roll"', "<joint", 1))
    robot = load_robot(str(path))
    assert "lthigh_hinge0" in robot.joint_names
    assert any("unnamed hinge" in note for note in robot.notes)


def test_soft_leg_servos_are_raised_to_the_single_support_stiffness(tmp_path):
    # position servos of kp 1 cannot hold the 5 kg tiny biped on one leg: each leg joint is raised to 1.5 m g h, h
    # the centre of mass (0.41 m: the body at 0.5, the legs lower) above the lowest point, which the import takes
    # from the geoms' bounding spheres (the sole box's centre 0.05 m minus its half-diagonal)
    soft = "".join(
        f'<position joint="{j}" kp="1" ctrlrange="-1 1"/>' for j in ("left_hip", "left_knee", "right_hip", "right_knee")
    )
    path = tmp_path / "soft.xml"
    path.write_text(TINY_BIPED.replace('<motor joint="left_hip" gear="10" ctrlrange="-1 1" ctrllimited="true"/>', soft))
    r = load_robot(str(path))
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    com_above_soles = d.subtree_com[1][2] - (0.05 - np.sqrt(0.05**2 + 0.03**2 + 0.01**2))
    assert com_above_soles == pytest.approx(0.419, abs=0.001)
    np.testing.assert_allclose(r.kp, 1.5 * 5.0 * 9.81 * com_above_soles, rtol=1e-6)
    assert any("raised" in n for n in r.notes)
