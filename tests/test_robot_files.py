"""Robot files as people have them: the hand-written corpus in tests/fixtures/robots, one feature each."""

import json
import shutil
from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch
from conftest import ATLAS_URDF

from spotter.cli import main
from spotter.robots import load_robot
from spotter.robots.check import stand_test
from spotter.robots.infer import side_of
from spotter.robots.robot import ours
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import make_task

FIXTURES = Path(__file__).parent / "fixtures" / "robots"
TINY_URDF = FIXTURES / "ros" / "tiny_description" / "urdf" / "tiny.urdf"

# file, config, (left foot, right foot), DoF: every feature of the corpus
CORPUS = {
    "classes": ("classes_biped.xml", None, ("left_foot", "right_foot"), 12),
    "inheritrange": ("inheritrange_biped.xml", None, ("l_foot", "r_foot"), 12),
    "own_names": ("own_names_biped.xml", None, ("L_Foot", "R_Foot"), 12),
    "meshes": ("mesh_biped.xml", None, ("foot_l", "foot_r"), 12),
    "include_robot": ("include_scene/robot.xml", None, ("left_ank", "right_ank"), 12),
    "include_scene": ("include_scene/scene.xml", None, ("left_ank", "right_ank"), 12),
    "keyframe": ("keyframe_biped.xml", None, ("lfoot", "rfoot"), 12),
    "ros_package": ("ros/tiny_description/urdf/tiny.urdf", None, ("LLEG_LINK4", "RLEG_LINK4"), 12),
    "mimic_fixed": ("mimic_fixed.urdf", None, ("l_foot_link", "r_foot_link"), 14),
    "kxr_class": ("kxr_class.xml", "kxr_class.json", ("left_ankle_roll_link", "right_ankle_roll_link"), 22),
}


def _load(key: str):
    file, config, _, _ = CORPUS[key]
    return load_robot(str(FIXTURES / file), config_path=str(FIXTURES / config) if config else None)


@pytest.fixture(scope="module")
def corpus():
    return {key: _load(key) for key in CORPUS}


@pytest.mark.parametrize("key", list(CORPUS))
def test_corpus_imports_stands_and_steps(corpus, key):
    robot = corpus[key]
    _, _, feet, dof = CORPUS[key]
    assert robot.config.feet == feet and robot.nu == dof
    assert len(robot.config.leg_joints) >= 10
    result = stand_test(robot)
    assert result.stands, result.reasons
    env = SpotterEnv(robot, make_task("walk", robot), EnvConfig(num_envs=2, seed=0))
    gen = torch.Generator().manual_seed(0)
    for _ in range(10):
        obs, reward, _, _ = env.step(0.3 * torch.randn(2, env.num_actions, generator=gen))
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(reward).all()


def test_default_classes_and_childclass_are_kept(corpus):
    r = corpus["classes"]
    m = r.model
    visual = [g for g in range(m.ngeom) if m.geom_group[g] == 2]
    assert visual and all(m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 for g in visual)
    knee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "left_knee")
    assert m.jnt_range[knee].tolist() == [0.0, 2.2] and m.dof_damping[m.jnt_dofadr[knee]] == 0.5  # from classes
    i = r.joint_names.index("left_knee")
    assert r.kp[i] == 60.0 and r.kd[i] == 2.0 and r.torque_limit[i] == 20.0  # the file's servo, reused
    assert r.kp[r.joint_names.index("left_shoulder")] == 10.0
    assert any("reused the file's position actuators" in n for n in r.notes)


def test_inheritrange_servos_reused_and_motors_replaced(corpus):
    r = corpus["inheritrange"]
    knee = r.joint_names.index("l_knee")  # range -0.1..2.2, inheritrange 0.9: 90 % about the middle
    np.testing.assert_allclose(r.joint_range[knee], [1.05 - 0.9 * 1.15, 1.05 + 0.9 * 1.15])
    assert r.kp[knee] == 80.0 and r.kd[knee] == 3.0
    shoulder = r.joint_names.index("l_shoulder")  # unranged: Spotter's servo must not inherit inheritrange
    np.testing.assert_allclose(r.joint_range[shoulder], [-np.pi, np.pi])
    assert r.torque_limit[shoulder] == pytest.approx(4.0)  # the motor's gear 4 x ctrlrange 1, kept
    notes = " ".join(r.notes)
    assert "reused" in notes and "replaced the file's motor/general actuators" in notes and "l_shoulder_motor" in notes


def test_file_names_never_collide_with_spotters(corpus):
    r = corpus["own_names"]
    m = r.model
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "imu")
    assert site >= 0 and m.site_pos[site].tolist() == [0.0, 0.0, 0.05]  # the file's own IMU site, untouched
    assert r.site("imu") != site and r.site("foot_left") != mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "foot_left")
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor") < 0  # the file's floor plane gave way to ours
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, ours("floor")) >= 0
    assert any("3 sensors" in n for n in r.notes)
    # every name Spotter added carries the prefix
    for kind, count in ((mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor), (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu)):
        assert all(mujoco.mj_id2name(m, kind, i).startswith(ours("")) for i in range(count))


def test_mesh_soles_put_the_robot_on_the_floor(corpus):
    r = corpus["meshes"]
    m = r.model
    meshes = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    colliding = [g for g in meshes if m.geom_contype[g]]
    assert len(meshes) == 8 and len(colliding) == 4
    # the sole mesh's lowest vertex is 0.04 m below the ankle, which is 0.45 m below the chest
    assert r.base_height == pytest.approx(0.49, abs=1e-3)


def test_include_meshdir_and_scene(corpus, tmp_path):
    bare, scene = corpus["include_robot"], corpus["include_scene"]
    assert bare.mass == pytest.approx(scene.mass) and bare.joint_names == scene.joint_names
    assert any("crate" in n for n in scene.notes)
    # the generated XML carries an absolute meshdir: it loads from any folder
    out = tmp_path / "robot.xml"
    assert main(["robots", "xml", str(FIXTURES / "include_scene" / "scene.xml"), "--out", str(out)]) == 0
    assert mujoco.MjModel.from_xml_path(str(out)).nmesh == 1


def test_keyframe_home_pose_and_degrees(corpus):
    r = corpus["keyframe"]
    home = dict(zip(r.joint_names, r.home_joint_pos))
    assert home["lknee"] == pytest.approx(0.8) and home["rhip_pitch"] == pytest.approx(-0.4)
    assert home["lshoulder"] == pytest.approx(0.2)
    knee = mujoco.mj_name2id(r.model, mujoco.mjtObj.mjOBJ_JOINT, "lknee")
    np.testing.assert_allclose(r.model.jnt_range[knee], np.radians([5.0, 130.0]))  # degrees in the file
    assert any("keyframe 'home'" in n for n in r.notes)


def test_ros_package_paths_and_collada_feet(corpus):
    r = corpus["ros_package"]
    m = r.model
    foot = r.foot_bodies[0]
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == foot]
    assert [m.geom_type[g] for g in geoms] == [mujoco.mjtGeom.mjGEOM_BOX]
    # the COLLADA foot (millimetres, a node translation) as its bounding box: 0.14 x 0.07 x 0.02 m
    np.testing.assert_allclose(m.geom_size[geoms[0]], [0.07, 0.035, 0.01], atol=1e-6)
    np.testing.assert_allclose(m.geom_pos[geoms[0]], [0.015, 0.0, -0.03], atol=1e-6)
    assert (m.geom_type == mujoco.mjtGeom.mjGEOM_MESH).sum() == 2  # the OBJ shins through package://
    notes = " ".join(r.notes)
    assert "tiny_description" in notes and "bounding box" in notes and "7 of them name mesh files" in notes


def test_unreadable_foot_mesh_takes_the_configs_sole(tmp_path, capsys):
    package = tmp_path / "tiny_description"
    shutil.copytree(TINY_URDF.parents[1], package)
    (package / "meshes" / "foot.dae").write_text("<COLLADA><not-closed>")
    urdf = package / "urdf" / "tiny.urdf"
    config = tmp_path / "sole.json"
    feet = {"feet": ["LLEG_LINK4", "RLEG_LINK4"]}  # no name says foot, and now nothing there collides
    config.write_text(json.dumps(feet))
    assert main(["robots", "show", str(urdf), "--robot-config", str(config)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no collision geometry" in err and '"sole"' in err
    config.write_text(json.dumps(feet | {"sole": [0.14, 0.07, 0.04]}))
    r = load_robot(str(urdf), config_path=str(config))
    assert r.base_height == pytest.approx(0.49, abs=1e-3) and stand_test(r).stands
    assert any("sole box" in n for n in r.notes) and any("cannot be read" in n for n in r.notes)


def test_mimic_and_fixed_joints(corpus):
    r = corpus["mimic_fixed"]
    m = r.model
    assert "l_finger_1" in r.joint_names and "l_finger_2" not in r.joint_names  # the follower is not driven
    assert m.neq == 2 and all(m.eq_type == mujoco.mjtEq.mjEQ_JOINT)
    for body in ("l_sole", "imu_link", "torso", "base_link"):  # links on fixed joints stay bodies
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body) > 0
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE  # freed from the URDF's world link
    assert r.config.torso == "torso" and r.config.pelvis == "pelvis"


def test_kxr_class_fixture(corpus):
    r = corpus["kxr_class"]
    assert 1.3 < r.mass < 1.6 and r.name == "kxr_class"
    np.testing.assert_allclose(r.torque_limit, 0.656)
    np.testing.assert_allclose(r.velocity_limit, 7.48)
    assert 0.2 < r.base_height < 0.24  # FACTS.md: standing waist height about 0.21 m


@pytest.mark.parametrize(
    "name, side",
    [
        ("l_foot", "left"),
        ("left_ankle_roll_link", "left"),
        ("L_Foot", "left"),
        ("foot_l", "left"),
        ("ankle_L", "left"),
        ("LeftFoot", "left"),
        ("LLEG_LINK5", "left"),
        ("lhand", "left"),
        ("r_leg_akx", "right"),
        ("RARM_LINK2", "right"),
        ("hand.R", "right"),
        ("lower_torso", None),
        ("leg", None),
        ("base_link", None),
        ("l_r_joint", None),
    ],
)
def test_side_of_common_naming_schemes(name, side):
    assert side_of(name) == side


def test_check_json_and_written_config(tmp_path, capsys):
    urdf = str(TINY_URDF)
    out = tmp_path / "tiny.json"
    assert main(["robots", "check", urdf, "--json", "--write-config", str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) >= {"inferred", "missing", "stands", "mass_kg", "dof", "notes"}
    assert set(report["inferred"]) == {"feet", "hands", "torso", "pelvis", "leg_joints"}
    assert report["inferred"]["feet"] == ["LLEG_LINK4", "RLEG_LINK4"] and report["missing"] == []
    assert report["stands"] is True and report["dof"] == 12 and report["mass_kg"] == pytest.approx(6.7)
    written = json.loads(out.read_text())
    written["actuators"]["^LLEG_JOINT2$"]["home"] = 0.3  # the config is for editing: one joint changed
    out.write_text(json.dumps(written))
    again = load_robot(urdf, config_path=str(out))
    assert dict(zip(again.joint_names, again.home_joint_pos))["LLEG_JOINT2"] == pytest.approx(0.3)
    assert not any(n.startswith("inferred") for n in again.notes)  # every name now comes from the config


def test_check_reports_what_it_could_not_infer(tmp_path, capsys):
    legless = tmp_path / "stick.xml"
    legless.write_text(
        "<mujoco><worldbody><body name='trunk' pos='0 0 1'><freejoint/><geom size='0.1' mass='1'/>"
        "<body name='arm'><joint name='a' axis='0 1 0'/><geom size='0.05' pos='0 0 -0.2' mass='0.1'/></body>"
        "</body></worldbody></mujoco>"
    )
    assert main(["robots", "check", str(legless), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["stands"] is False and "left_foot" in report["missing"] and "right_foot" in report["missing"]
    assert "cannot build the robot without its feet" in report["notes"][-1]


def test_check_says_why_a_robot_does_not_stand(tmp_path, capsys):
    config = tmp_path / "lean.json"  # ankles bent: the robot pitches over its toes
    config.write_text(json.dumps({"actuators": {"_ankle_pitch$": {"home": -0.5}}}))
    path = str(FIXTURES / "classes_biped.xml")
    assert main(["robots", "check", path, "--robot-config", str(config)]) == 1
    out = capsys.readouterr().out
    assert "does not stand 5 s" in out and "falls forward" in out


def test_check_catches_a_simulation_that_diverges_once_the_joints_move(tmp_path):
    """Light ankle links under stiff gains (here kp = 400 N m/rad from a config) stand still but blow
    up once a policy moves them: episodes that all end at once. Joint armature from the config cures it. (The
    gains the import derives itself, from each joint's reflected inertia, keep such links stable.)"""
    stiff = tmp_path / "stiff.urdf"
    stiff.write_text((FIXTURES / "mimic_fixed.urdf").read_text().replace('effort="10"', 'effort="40"'))
    derived = load_robot(str(stiff))
    assert stand_test(derived).stands
    gains = {"actuators": {".": {"kp": 400.0, "kd": 8.0}}}
    (tmp_path / "stiff.json").write_text(json.dumps(gains))
    result = stand_test(load_robot(str(stiff), config_path=str(tmp_path / "stiff.json")))
    assert not result.stands and "diverges" in result.reasons[0] and "armature" in result.reasons[0]
    config = tmp_path / "armature.json"
    config.write_text(json.dumps({"actuators": {**gains["actuators"], "ankle": {"armature": 0.01}}}))
    robot = load_robot(str(stiff), config_path=str(config))
    ankle = mujoco.mj_name2id(robot.model, mujoco.mjtObj.mjOBJ_JOINT, "l_ankle_pitch")
    assert robot.model.dof_armature[robot.model.jnt_dofadr[ankle]] == 0.01
    assert stand_test(robot).stands


MALFORMED_FILES = [
    (None, "robot file not found"),
    ("<mujoco><worldbody>", "malformed XML"),
    ("<html/>", "neither MJCF"),
    ("<mujoco><worldbody/></mujoco>", "defines no bodies"),
    (
        (
            "<mujoco><asset><mesh name='m' file='absent.stl'/></asset><worldbody><body><freejoint/>"
            "<geom type='mesh' mesh='m'/></body></worldbody></mujoco>"
        ),
        "MuJoCo cannot compile",
    ),
    ("<mujoco><include file='absent.xml'/></mujoco>", "MuJoCo cannot load MJCF"),
    (
        "<mujoco><worldbody><body><joint type='hinge'/></body></worldbody></mujoco>",
        "MuJoCo cannot compile",
    ),
    ("<robot name='x'><link name='a'/></robot>", "cannot infer the feet"),
    (
        (
            "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
            "<child link='b'/><limit effort='lots'/></joint></robot>"
        ),
        "malformed URDF",
    ),
    (
        (FIXTURES / "classes_biped.xml").read_text().replace('<site name="chest_marker"', '<site name="spotter_imu"'),
        "Spotter's additions",
    ),
]


@pytest.mark.parametrize("content, message", MALFORMED_FILES)
def test_malformed_files_give_one_line_errors(tmp_path, capsys, content, message):
    path = tmp_path / ("bad.urdf" if content and content.startswith("<robot") else "bad.xml")
    if content is not None:
        path.write_text(content)
    commands = [["robots", "show", str(path)], ["train", "--robot", str(path), "--iterations", "1"]]
    if "feet" not in message:  # a robot without feet is reported by `robots check` (exit 1), not refused
        commands.append(["robots", "check", str(path)])
    for command in commands:
        assert main(command) == 2
        err = capsys.readouterr().err
        assert err.startswith("spotter: error:") and err.count("\n") == 1 and message in err, err


MALFORMED_CONFIGS = [
    ("{not json", "malformed JSON"),
    ("[1, 2]", "must be a JSON object"),
    ('{"foot": ["left_foot", "right_foot"]}', "unknown key 'foot'"),
    ('{"feet": "left_foot"}', "wrong type"),
    ('{"feet": ["left_foot"]}', "two body names"),
    ('{"feet": ["left_foot", "no_such_body"]}', "unknown body 'no_such_body'"),
    ('{"leg_joints": ["no_such_joint"]}', "unknown leg joint"),
    ('{"actuators": {"knee(": {"kp": 1}}}', "is no regex"),
    ('{"actuators": {"knee": {"stiffness": 1}}}', "must map kp"),
    ('{"sole": [0.1]}', "'sole' must be"),
    ('{"substeps": 2.5}', "wrong type"),
    ('{"assist_points": [["torso"]]}', "assist_points"),
]


@pytest.mark.parametrize("content, message", MALFORMED_CONFIGS)
def test_malformed_configs_give_one_line_errors(tmp_path, capsys, content, message):
    config = tmp_path / "cfg.json"
    config.write_text(content)
    assert main(["robots", "show", str(FIXTURES / "classes_biped.xml"), "--robot-config", str(config)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("spotter: error:") and err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["robots", "show", "kxr", "--robot-config", "x.json"], "--robot-config is for robot files"),
        (["robots", "show", str(FIXTURES / "classes_biped.xml"), "--robot-config", "absent.json"], "not found"),
        (["robots", "show", str(FIXTURES / "classes_biped.xml"), "--lock-joint", "elbow"], "cannot lock 'elbow'"),
        (["bench", "--robots", "kxr,jaxon", "--robot-config", "x.json"], "exactly one robot file"),
    ],
)
def test_robot_argument_errors(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_train_and_bench_stop_when_the_robot_cannot_stand(tmp_path, capsys):
    """The issue's measured failure: training a robot that falls at once must stop, not train on garbage."""
    runs = tmp_path / "runs"
    for argv in (
        ["train", "--robot", str(ATLAS_URDF), "--iterations", "1", "--runs", str(runs)],
        ["bench", "--robots", str(ATLAS_URDF), "--seconds", "0.1"],
    ):
        if not ATLAS_URDF.is_file():
            pytest.skip("shared Atlas URDF absent")
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "does not stand 5 s" in err and "falls backward" in err, err
    assert not runs.exists()  # nothing half-written


def test_run_records_the_robot_file_and_checks_it(tmp_path, capsys):
    robot, config = tmp_path / "biped.xml", tmp_path / "biped.json"
    shutil.copy(FIXTURES / "classes_biped.xml", robot)
    config.write_text(json.dumps({"actuators": {"_knee$": {"home": 0.2}, "_(hip|ankle)_pitch$": {"home": -0.1}}}))
    runs = tmp_path / "runs"
    argv = ["train", "--robot", str(robot), "--robot-config", str(config), "--iterations", "1", "--num-envs", "8"]
    assert main(argv + ["--set", "eval.every=0", "--runs", str(runs)]) == 0
    (run,) = runs.iterdir()
    assert run.name.startswith("biped-walk-learned-")  # the file's stem, under --runs
    import tomllib

    cfg = tomllib.loads((run / "config.toml").read_text())["robot"]
    assert cfg["name"] == str(robot.resolve()) and cfg["config"] == str(config.resolve())
    assert len(cfg["sha256"]) == 64 and len(cfg["config_sha256"]) == 64
    capsys.readouterr()
    assert main(["eval", str(run), "--episodes", "1", "--duration", "0.5"]) == 0
    config.write_text(config.read_text() + "\n")  # any change to the config counts
    for argv in (["eval", str(run)], ["export", str(run)], ["train", "--resume", str(run), "--iterations", "2"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "robot config" in err and "changed since this run was trained" in err
    config.write_text(config.read_text()[:-1])
    robot.rename(tmp_path / "elsewhere.xml")
    assert main(["eval", str(run)]) == 2
    assert "gone (moved or deleted?)" in capsys.readouterr().err


def test_bench_and_baseline_take_a_robot_file(capsys):
    robot, config = str(FIXTURES / "kxr_class.xml"), str(FIXTURES / "kxr_class.json")
    argv = ["bench", "--robots", robot, "--robot-config", config, "--seconds", "0.05", "--num-envs", "2", "--json"]
    assert main(argv + ["--threads", "1"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["robot"] == "kxr_class" and row["env_sps"] > 0
    argv = ["baseline", "walk", "--robot", robot, "--robot-config", config, "--speed", "0.1", "--duration", "2"]
    assert main(argv + ["--json"]) == 0
    walk = json.loads(capsys.readouterr().out)
    assert walk["falls"] == 0 and walk["distance_m"] > 0.1


def test_a_light_ankle_is_raised_only_as_far_as_the_timestep_integrates():
    # the fixture's ankle links weigh grams: raised to the stance stiffness, their servos would oscillate faster
    # than a 5 ms step integrates (w dt > 2) and the stand check diverged
    from spotter.robots.import_config import MAX_SERVO_W_DT
    from spotter.robots.robot import home_data

    r = load_robot(str(FIXTURES / "mimic_fixed.urdf"))
    m = r.model
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, home_data(m), full)
    free = np.linalg.inv(full)[r.dof_adr, r.dof_adr]  # 1 / each joint's effective inertia, the others free
    w_dt = np.sqrt(r.kp * free) * m.opt.timestep
    ankles = [i for i, j in enumerate(r.joint_names) if "ankle" in j]
    assert w_dt[ankles].max() == pytest.approx(MAX_SERVO_W_DT, rel=0.05)
    assert w_dt.max() < 2.0 and any("timestep integrates" in n for n in r.notes)
    assert stand_test(r).stands
