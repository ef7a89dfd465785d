"""ONNX export with metadata, the torch-free deployment runner, and replay in a fresh simulation."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spotter.cli import main


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    runs = tmp_path_factory.mktemp("runs")
    assert (
        main(
            [
                "train",
                "--iterations",
                "2",
                "--num-envs",
                "8",
                "--set",
                "eval.every=0",
                "--runs",
                str(runs),
                "--name",
                "p",
            ]
        )
        == 0
    )
    run = runs / "p"
    assert main(["export", str(run)]) == 0
    return run


def test_onnx_matches_pytorch_on_random_observations(trained):
    from spotter.deploy import PolicyRunner
    from spotter.export import torch_actions

    runner = PolicyRunner(trained / "policy.onnx")
    meta = runner.meta
    obs_dim = sum(block["size"] for block in meta["obs_layout"])
    obs = np.random.default_rng(0).normal(size=(1000, obs_dim)).astype(np.float32)
    np.testing.assert_allclose(runner.actions(obs), torch_actions(str(trained), obs), atol=1e-5)
    assert runner.actions(obs).shape == (1000, len(meta["action_joints"]))  # joint outputs only, no assistance
    for key in (
        "robot",
        "joint_names",
        "kp",
        "kd",
        "default_pose",
        "action_scale",
        "obs_layout",
        "control_dt",
        "physics_dt",
        "skill",
        "command_names",
    ):
        assert key in meta, key


def test_runner_matches_the_training_observation(trained, robots):
    """The runner's observation from raw signals equals the environment's policy observation, step by step from
    the reset: the default walk's heading hold steers the yaw-rate command in both from the IMU's yaw."""
    import torch

    from spotter.deploy import PolicyRunner
    from spotter.train.checkpoint import load_policy

    p = load_policy(str(trained))
    env = p.env
    env.reset()
    runner = PolicyRunner(trained / "policy.onnx")
    assert runner.meta["heading_gain"] == env.task.heading_gain > 0
    env.sim.qvel[:, 5] = 3.0  # a turn the command did not ask for, so that the hold steers
    for _ in range(5):
        s = env.state
        obs = runner.observation(s.gyro[0], s.torso_quat[0], s.joint_pos[0], s.joint_vel[0], env.command[0])
        np.testing.assert_allclose(obs[0], env.get_observations()["policy"][0].numpy(), atol=1e-6)
        env.step(0.3 * torch.randn(1, env.num_actions))
        runner.last_action = env.last_action.copy()
        runner.steps += 1
    assert abs(float(env.seen_command[0, 2] - env.command[0, 2])) > 0.01


@pytest.mark.slow
def test_runner_tracks_the_heading_as_the_rotation_jump_was_trained(tmp_path):
    """A rotation jump's policy sees the heading it turned: the runner integrates it from the IMU the same way."""
    import torch

    from spotter.deploy import PolicyRunner
    from spotter.train.checkpoint import load_policy

    args = ["train", "spin_jump", "--iterations", "2", "--num-envs", "4", "--set", "eval.every=1"]
    assert main(args + ["--set", "eval.episodes=2", "--runs", str(tmp_path), "--name", "s"]) == 0  # evaluations too
    assert main(["eval", str(tmp_path / "s"), "--episodes", "2"]) == 0
    assert main(["export", str(tmp_path / "s")]) == 0
    p = load_policy(str(tmp_path / "s"))
    env = p.env
    assert env.task.observe_heading and env.observation_layout()[-1][0] == "heading_turned"  # recorded
    runner = PolicyRunner(tmp_path / "s" / "policy.onnx")
    assert runner.meta["observe_heading"]
    env.sim.qvel[:, 5] = 10.0
    for step in range(4):
        s = env.state
        obs = runner.observation(s.gyro[0], s.torso_quat[0], s.joint_pos[0], s.joint_vel[0], env.command[0])
        np.testing.assert_allclose(obs[0], env.get_observations()["policy"][0].numpy(), atol=1e-6)
        env.step(torch.zeros(1, env.num_actions))
        runner.steps += 1
    assert env.heading.turned[0] > 0.02


def test_runner_works_without_pytorch(trained):
    code = f"""
import sys
sys.modules["torch"] = None  # any import of PyTorch fails
from spotter.deploy import PolicyRunner
r = PolicyRunner({str(trained / "policy.onnx")!r})
n = len(r.joint_names)
t = r.act([0, 0, 0], [1, 0, 0, 0], r.home, [0.0] * n, [0.15, 0, 0])
assert t.shape == (n,) and "torch" not in [m for m in sys.modules if sys.modules[m] is not None]
print("ok")
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


@pytest.mark.slow
def test_play_json_halved_dt_latency_and_video(trained, tmp_path, capsys):
    capsys.readouterr()
    assert (
        main(
            ["play", str(trained / "policy.onnx"), "--duration", "1", "--sim-dt", "0.0025", "--latency", "1", "--json"]
        )
        == 0
    )
    result = json.loads(capsys.readouterr().out)
    assert result["substeps"] == 8 and result["physics_dt"] == 0.0025 and result["latency_steps"] == 1
    assert {"fall_rate", "success_rate", "speed_mean", "episodes"} <= set(result)
    video = tmp_path / "play.mp4"
    assert main(["play", str(trained / "policy.onnx"), "--duration", "1", "--video", str(video)]) == 0
    import imageio.v3 as iio

    frames = iio.imread(video)
    assert frames.shape == (25, 240, 320, 3)  # 1 s at 50 Hz, every second frame
    assert frames.std() > 1.0


def test_play_bad_inputs(tmp_path, trained, capsys):
    assert main(["play", str(tmp_path / "none.onnx")]) == 2
    assert main(["play", str(trained / "policy.onnx"), "--sim-dt", "0.003"]) == 2
    assert main(["play", str(trained / "policy.onnx"), "--command", "1,2"]) == 2
    assert capsys.readouterr().err.count("spotter: error:") == 3


@pytest.mark.parametrize("name", ["walk-kxr", "spin-jump-kxr"])
def test_committed_zoo_policy_onnx_matches_its_checkpoint(name):
    from conftest import ZOO

    from spotter.deploy import PolicyRunner
    from spotter.export import torch_actions

    runner = PolicyRunner(ZOO / name / "policy.onnx")
    obs_dim = sum(block["size"] for block in runner.meta["obs_layout"])
    obs = np.random.default_rng(1).normal(size=(1000, obs_dim)).astype(np.float32)
    np.testing.assert_allclose(runner.actions(obs), torch_actions(str(ZOO / name / "checkpoint.pt"), obs), atol=1e-5)


def test_replays_use_the_skills_fall_test(trained, robots):
    from spotter.deploy import PolicyRunner
    from spotter.rollout import MjEpisode
    from spotter.skills.base import TaskConfig

    meta = PolicyRunner(str(trained / "policy.onnx")).meta
    assert (meta["fall_height"], meta["fall_up_z"]) == (TaskConfig.fall_height, TaskConfig.fall_up_z)
    with MjEpisode(robots["kxr"]) as ep:  # standing at home
        assert not ep.fallen()
        assert ep.fallen(fall_height=1.01)  # a stricter skill calls the torso at 100 % of its height fallen
        assert ep.fallen(fall_up_z=1.01)
