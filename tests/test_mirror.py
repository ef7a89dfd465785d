"""The left-right mirror (`spotter.sim.mirror`) against the physics: a state and its reflection, stepped with an
action and its mirror, give observations that are each other's mirror; and rsl-rl-lib's PPO trains with the
symmetry augmentation."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from spotter.assist import AssistConfig
from spotter.config.run import preset_task
from spotter.robots import load_builtin
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.sim.mirror import AXIAL, VECTOR, SignedPermutation, joint_mirror
from spotter.train.ppo import mirror_augmentation


@pytest.mark.parametrize("name", ["kxr", "jaxon", "atlas"])
def test_every_joint_has_its_partner_on_the_other_side(name):
    robot = load_builtin(name)
    m = joint_mirror(robot)
    assert (m.index[m.index] == np.arange(robot.nu)).all()  # an involution
    assert (m.sign * m.sign[m.index] == 1).all()
    for i, joint in enumerate(robot.joint_names):
        partner = robot.joint_names[m.index[i]]
        if joint.startswith(("l_", "r_")):
            assert partner == {"l": "r", "r": "l"}[joint[0]] + joint[1:]
        else:
            assert partner == joint  # on the sagittal plane: its own partner
    names = robot.joint_names
    # roll and yaw axes flip in a reflection, pitch axes do not (every built-in robot names them so)
    for i, joint in enumerate(names):
        if any(k in joint for k in ("hip_roll", "ankle_roll", "hip_yaw", "chest_yaw", "leg_hpx", "leg_hpz")):
            assert m.sign[i] == -1, joint
        if any(k in joint for k in ("hip_pitch", "knee", "ankle_pitch", "leg_hpy", "leg_kny")):
            assert m.sign[i] == 1, joint
    # the home pose is its own mirror, so mirrored offsets from home are mirrored poses
    np.testing.assert_allclose(m(robot.home_joint_pos[None])[0], robot.home_joint_pos, atol=1e-9)


def test_an_imported_urdf_gets_its_mirror_from_its_geometry():
    from conftest import ATLAS_URDF
    from spotter.robots import load_robot

    if not ATLAS_URDF.is_file():
        pytest.skip("needs ../shared/robots/atlas_v5_simple_shapes.urdf")
    robot = load_robot(str(ATLAS_URDF))
    m = joint_mirror(robot)
    names = robot.joint_names
    # its wrist has two pitch joints on one anchor and axis at home: told apart by their depth in the chain
    assert names[m.index[names.index("l_arm_wry2")]] == "r_arm_wry2"
    assert all(
        names[m.index[i]] == {"l": "r", "r": "l"}[n[0]] + n[1:] for i, n in enumerate(names) if n[:2] in ("l_", "r_")
    )


def test_signed_permutations_compose_by_blocks():
    p = SignedPermutation.concat([SignedPermutation.signs(-1.0, 1.0), SignedPermutation.swap_pairs(VECTOR)])
    x = np.arange(8.0)[None]
    np.testing.assert_array_equal(p(x)[0], [-0.0, 1.0, 5.0, -6.0, 7.0, 2.0, -3.0, 4.0])
    np.testing.assert_array_equal(p(p(x)), x)


def _reflect_state(env: SpotterEnv, src: int, dst: int) -> None:
    """World reflected through the x-z plane: environment `dst` gets environment `src`'s state mirrored."""
    sim, robot, joints = env.sim, env.robot, joint_mirror(env.robot)
    q, v = sim.qpos[src].copy(), sim.qvel[src].copy()
    out_q, out_v = q.copy(), v.copy()
    out_q[:3] = q[:3] * VECTOR
    out_q[3:7] = q[3:7] * np.r_[1.0, AXIAL]  # a quaternion's vector part is an axial vector
    out_v[:3] = v[:3] * VECTOR
    out_v[3:6] = v[3:6] * AXIAL
    out_q[robot.qpos_adr] = joints(q[robot.qpos_adr][None])[0]
    out_v[robot.dof_adr] = joints(v[robot.dof_adr][None])[0]
    sim.qpos[dst], sim.qvel[dst] = out_q, out_v


@pytest.mark.parametrize(("preset", "prior"), [("walk/kxr", "pd"), ("walk/jaxon", "none"), ("jump/kxr", "none")])
def test_a_mirrored_state_stepped_with_mirrored_actions_observes_the_mirror(preset, prior):
    robot = load_builtin(preset.split("/")[1])
    task = preset_task(preset, robot)
    env = SpotterEnv(robot, task, EnvConfig(num_envs=2, nthread=1), assist=AssistConfig(mode="learned", prior=prior))
    mirror = env.mirror()
    rng = np.random.default_rng(3)
    # an asymmetric start: home plus a random pose and velocity, a little off the floor
    env.sim.qpos[0, 2] += 0.01
    env.sim.qpos[0, robot.qpos_adr] += rng.normal(0, 0.05, robot.nu)
    env.sim.qvel[0] = rng.normal(0, 0.1, env.sim.qvel.shape[1])
    _reflect_state(env, 0, 1)
    env.sim.forward()
    env.state = env._read()
    command = np.asarray(task.command_high, dtype=float)
    env.command[0] = command
    env.command[1] = command * np.asarray(task.command_mirror)
    for step in range(10):
        a0 = rng.normal(0, 0.5, env.num_actions)[None]
        actions = torch.from_numpy(np.concatenate([a0, mirror.actions(a0)]).astype(np.float32))
        obs, _, dones, _ = env.step(actions)
        assert not dones.any()
        for key, perm in (("policy", mirror.policy), ("critic", mirror.critic)):
            o = obs[key].numpy().astype(float)
            np.testing.assert_allclose(perm(o[:1])[0], o[1], atol=2e-4, err_msg=f"{key}, step {step}")


def test_the_augmentation_doubles_the_batch_with_its_mirror():
    robot = load_builtin("kxr")
    env = SpotterEnv(robot, preset_task("walk/kxr", robot), EnvConfig(num_envs=4, nthread=1))
    obs = env.get_observations()
    actions = torch.randn(4, env.num_actions)
    aug_obs, aug_actions = mirror_augmentation(env, obs, actions)
    assert aug_obs.batch_size[0] == aug_actions.shape[0] == 8
    twice_obs, twice_actions = mirror_augmentation(env, aug_obs[4:], aug_actions[4:])
    torch.testing.assert_close(twice_obs[4:]["policy"], obs["policy"])  # the mirror of the mirror
    torch.testing.assert_close(twice_actions[4:], actions)


def test_a_skill_without_a_mirror_is_refused_in_one_line():
    robot = load_builtin("kxr")
    env = SpotterEnv(robot, preset_task("walk_clock/kxr", robot), EnvConfig(num_envs=2, nthread=1))
    with pytest.raises(ValueError, match="gait clock"):
        env.mirror()


def test_an_asymmetric_robot_with_symmetry_on_is_refused_before_its_run_folder(tmp_path, capsys):
    """kxr with its left knee locked has no mirror: train says so in one line, exit 2, and writes nothing."""
    from spotter.cli import main

    args = ["train", "walk/kxr", "--lock-joint", "l_knee", "--iterations", "1", "--runs", str(tmp_path)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "no mirror partner" in err and "ppo.symmetry=false" in err
    assert not any(tmp_path.iterdir())
