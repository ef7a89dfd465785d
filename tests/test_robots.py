import mujoco
import numpy as np
import pytest

from spotter.errors import SpotterError
from spotter.robots import load_robot

MASS_RANGE = {"kxr": (1.5, 1.9), "jaxon": (125.0, 135.0), "atlas": (171.0, 177.0)}
DOF = {"kxr": 30, "jaxon": 33, "atlas": 30}


@pytest.mark.parametrize("name", ["kxr", "jaxon", "atlas"])
def test_builtin_mass_dof_and_named_places(robots, name):
    r = robots[name]
    lo, hi = MASS_RANGE[name]
    assert lo <= r.mass <= hi
    assert r.nu == DOF[name] == len(r.joint_names)
    assert r.model.nu == r.nu and r.model.nkey == 1
    for sensor in ("torso_quat", "foot_left_pos", "foot_right_contacts", "robot_contacts", "com_pos"):
        r.sensor(sensor)
    assert min(r.assist_sites) >= 0 and min(r.foot_bodies) > 0 and min(r.hand_bodies) > 0
    # every actuator is a position servo with the configured torque limit
    np.testing.assert_allclose(r.model.actuator_forcerange[:, 1], r.torque_limit)
    np.testing.assert_allclose(r.model.actuator_gainprm[:, 0], r.kp)


def test_kxr_servo_limits(robots):
    r = robots["kxr"]
    np.testing.assert_allclose(r.torque_limit, 0.656)
    np.testing.assert_allclose(r.velocity_limit, 7.48)


@pytest.mark.parametrize("name", ["kxr", "jaxon", "atlas"])
def test_builtin_stands_10s_under_pd(robots, name):
    r = robots[name]
    m, d = r.model, mujoco.MjData(r.model)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    z0 = d.qpos[2]
    for _ in range(int(10.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert d.qpos[2] > 0.95 * z0, "sank or fell"
    tilt = 2 * np.arccos(min(1.0, abs(d.qpos[3])))
    assert tilt < np.radians(5.0)
    assert np.linalg.norm(d.qpos[:2]) < 0.1 * r.height
    assert np.all(np.isfinite(d.qpos))


def test_soles_touch_floor_at_home(robots):
    for r in robots.values():
        d = mujoco.MjData(r.model)
        mujoco.mj_resetDataKeyframe(r.model, d, 0)
        for _ in range(20):
            mujoco.mj_step(r.model, d)
        bodies = {int(r.model.geom_bodyid[c.geom[i]]) for c in d.contact[: d.ncon] for i in range(2)}
        assert set(r.foot_bodies) <= bodies, r.name
        assert bodies - {0} <= set(r.foot_bodies), f"{r.name}: a non-foot body touches the floor"


def test_generated_mjcf_reloads(robots):
    for r in robots.values():
        model = mujoco.MjModel.from_xml_string(r.to_xml())
        assert model.nu == r.nu and model.nbody == r.model.nbody
        assert abs(sum(model.body_mass) - r.mass) < 1e-6


def test_lock_knee_gives_valid_robot_with_one_actuator_fewer(robots):
    full = robots["kxr"]
    locked = load_robot("kxr", lock=["l_knee"])
    assert locked.nu == full.nu - 1
    assert "l_knee" not in locked.joint_names
    assert mujoco.mj_name2id(locked.model, mujoco.mjtObj.mjOBJ_JOINT, "l_knee") == -1
    assert locked.locked_joints == ("l_knee",)
    assert abs(locked.mass - full.mass) < 1e-9
    # the shank keeps the home bend: the sole height is unchanged and the robot still stands
    assert abs(locked.base_height - full.base_height) < 1e-6
    d = mujoco.MjData(locked.model)
    mujoco.mj_resetDataKeyframe(locked.model, d, 0)
    for _ in range(500):
        mujoco.mj_step(locked.model, d)
    assert d.qpos[2] > 0.9 * locked.base_height


def test_lock_two_joints_and_unknown_joint():
    r = load_robot("atlas", lock=["l_leg_kny", "back_bkz"])
    assert r.nu == 28
    with pytest.raises(SpotterError, match="no_such_joint"):
        load_robot("kxr", lock=["no_such_joint"])


def test_unknown_robot_name():
    with pytest.raises(SpotterError, match="unknown robot"):
        load_robot("wall-e")
