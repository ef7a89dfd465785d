"""The warp backend (WarpSim on Warp's cpu device) against BatchSim, and PPO end to end on it.

Skipped where mujoco-warp is not installed (pip install 'spotter[gpu]'). The first run compiles Warp's cpu
kernels (about 50 s for the three robots on one core; cached under Warp's kernel cache afterwards).
"""

import numpy as np
import pytest
import torch

pytest.importorskip("mujoco_warp")

from spotter.sim.arrays import host
from spotter.sim.physics import BatchSim
from spotter.sim.warp_physics import WarpSim

# Warp computes in float32, BatchSim in float64. Measured in this test (10 control steps, 40 substeps, all three
# robots): at most 2.4e-5 apart (qvel), 7e-6 in sensordata, 5e-7 in qpos and site positions. Other seeds of
# such targets part them by up to 2.5e-4 (kxr's qvel, when a contact starts a substep apart). 1e-3 (relative,
# and absolute for values near zero) leaves a margin of 4x over that and still catches a real disagreement (a
# wrong force, frame or sensor is off by 1e-2 or more within a step). Large or rapidly changing targets that make
# the feet strike each other part the two by up to 1e-1 in qvel: both solvers stop at their tolerance at
# different iterations on that stiff new contact (float32 here), so such motion is not compared.
RTOL = ATOL = 1e-3
STEPS = 10
N = 3  # world 0 stands at home; worlds 1 and 2 get random joint targets and a force at a point


def _write(array, values):
    """Host values into a simulation's array (WarpSim's are torch tensors on Warp's device)."""
    array[...] = values if isinstance(array, np.ndarray) else torch.as_tensor(values, dtype=array.dtype)


def _drive(sim, robot, targets, force, body, site):
    _write(sim.ctrl, targets)
    xfrc = np.zeros(sim.xfrc_applied.shape)
    arm = host(sim.site_xpos)[:, site] - host(sim.xipos)[:, body]  # the force acts at the site: add its moment
    xfrc[:, body, :3] = force
    xfrc[:, body, 3:] = np.cross(arm, force)
    _write(sim.xfrc_applied, xfrc)


def _compare(w, b, worlds, what):
    for name in ("qpos", "qvel", "sensordata", "site_xpos"):
        np.testing.assert_allclose(
            host(getattr(w, name))[worlds], getattr(b, name)[worlds], rtol=RTOL, atol=ATOL, err_msg=f"{what}: {name}"
        )


@pytest.mark.slow
@pytest.mark.parametrize("name", ["kxr", "jaxon", "atlas"])
def test_warp_cpu_reproduces_batchsim(robots, name):
    robot = robots[name]
    m = robot.model
    b = BatchSim(robot, N, nthread=1)
    b.forward()
    w = WarpSim(robot, N, device="cpu")
    assert w.qpos.dtype == torch.float32 and w.qpos.shape == b.qpos.shape
    assert w.xfrc_applied.shape == b.xfrc_applied.shape and w.site_xpos.shape == b.site_xpos.shape
    _compare(w, b, slice(None), "home")
    rng = np.random.default_rng(0)
    lo, hi = robot.joint_range[:, 0], robot.joint_range[:, 1]
    targets = np.tile(robot.home_joint_pos, (N, 1))
    targets[1:] = np.clip(targets[1:] + 0.05 * rng.standard_normal((N - 1, robot.nu)), lo, hi)
    force = np.zeros((N, 3))
    force[1:] = 0.1 * robot.weight * rng.standard_normal((N - 1, 3))
    site = 0
    body = int(m.site_bodyid[site])
    for k in range(STEPS):
        for sim in (b, w):
            _drive(sim, robot, targets, force, body, site)
        assert not b.step(robot.config.substeps).any()
        assert not w.step(robot.config.substeps).any()
        _compare(w, b, slice(None), f"{name} step {k}")
    np.testing.assert_allclose(host(w.time), b.time, rtol=1e-6)
    assert np.abs(host(w.qpos)[1:] - host(w.qpos)[0]).max() > 1e-3  # the driven worlds moved away from standing

    # a diverging world is flagged and put back at home; the others go on as before
    for sim in (b, w):
        sim.qvel[1] = float("nan")
        _drive(sim, robot, targets, force, body, site)
    diverged_b = b.step(robot.config.substeps)
    diverged_w = w.step(robot.config.substeps)
    assert diverged_b.tolist() == diverged_w.tolist() == [False, True, False]
    _compare(w, b, [0, 2], f"{name} beside a diverged world")
    np.testing.assert_array_equal(host(w.qpos[1]), host(w.home_state["qpos"]))
    assert float(w.time[1]) == 0.0 and np.isfinite(host(w.sensordata[1])).all()

    w.reset_home()
    b.reset_home()
    w.forward()
    b.forward()
    _compare(w, b, slice(None), f"{name} after reset_home")


def test_forward_refreshes_only_what_was_written(robots):
    robot = robots["kxr"]
    w = WarpSim(robot, 2, device="cpu")
    w.qpos[1, 2] += 0.05  # lift world 1's base
    w.forward(np.array([1]))
    z = robot.torso_body
    assert abs(float(w.xipos[1, z, 2] - w.xipos[0, z, 2]) - 0.05) < 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("skill", ["walk", "jump"])
def test_ppo_iterations_on_warp_cpu(tmp_path, skill, capsys):
    from spotter.cli import main

    argv = [
        "train", f"{skill}/kxr", "--backend", "warp", "--device", "cpu", "--iterations", "2", "--num-envs", "4",
        "--set", "eval.every=0", "--runs", str(tmp_path), "--name", "w",
    ]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "finished: 2 iterations" in out
    config = (tmp_path / "w" / "config.toml").read_text()
    assert 'backend = "warp"' in config and 'device = "cpu"' in config


@pytest.mark.slow
def test_bench_warp_rows(robots):
    from spotter.bench import bench_robot, format_table

    r = bench_robot(robots["kxr"], 2, 0.2, backend="warp", device="cpu", replay_steps=3, warmup_steps=3)
    row = r.as_dict()
    assert row["backend"] == "warp" and row["device"] == "cpu" and "WarpSim.step" in row["ceiling"]
    assert row["env_sps"] > 0 and row["ceiling_sps"] > 0 and row["standing_sps"] > 0
    assert "WarpSim.step" in format_table([r])


def test_warp_refuses_domain_randomisation(robots):
    from spotter.config.run import preset_task
    from spotter.errors import SpotterError
    from spotter.robustness import RobustnessConfig
    from spotter.sim.env import EnvConfig, SpotterEnv

    robot = robots["kxr"]
    cfg = EnvConfig(num_envs=2, backend="warp", device="cpu", robustness=RobustnessConfig.seed_defaults())
    with pytest.raises(SpotterError, match="domain randomisation"):
        SpotterEnv(robot, preset_task("walk", robot), cfg)


def test_an_unsupported_model_option_is_named(robots):
    import copy

    import mujoco

    from spotter.errors import SpotterError

    robot = robots["kxr"]
    model = copy.copy(robot.model)
    model.opt.solver = mujoco.mjtSolver.mjSOL_PGS  # mujoco_warp runs CG and Newton only
    with pytest.raises(SpotterError, match="mjSOL_PGS") as err:
        WarpSim(robot, 2, device="cpu", model=model)
    assert "\n" not in str(err.value)


def test_the_torch_environment_on_warp_matches_the_numpy_one_on_mujoco(robots):
    """The whole step on both paths (physics, assist forces, rewards, observations, trackers): the warp backend's
    torch arrays against the MuJoCo backend's NumPy ones, at a fixed command (so that both random streams give the
    same commands), within the float32 physics tolerance."""
    from spotter.assist import AssistConfig
    from spotter.config.run import preset_task
    from spotter.evaluate import fixed_command_task
    from spotter.sim.env import EnvConfig, SpotterEnv

    robot = robots["kxr"]
    task = fixed_command_task(preset_task("walk", robot), (0.15, 0.0, 0.0))
    assist = AssistConfig(prior="pd", pd_tilt_roll_only=True, pd_lead_gain=8.0)
    envs = [
        SpotterEnv(robot, task, EnvConfig(num_envs=3, nthread=1, backend=backend, device="cpu"), assist=assist)
        for backend in ("mujoco", "warp")
    ]
    assert envs[1].arrays.xp is not np and isinstance(envs[1].state.qpos, torch.Tensor)
    gen = torch.Generator().manual_seed(0)
    for k in range(8):
        actions = 0.1 * torch.randn(3, envs[0].num_actions, generator=gen)
        (obs_np, rew_np, done_np, _), (obs_t, rew_t, done_t, _) = (env.step(actions) for env in envs)
        for group in ("policy", "critic"):
            np.testing.assert_allclose(obs_t[group].numpy(), obs_np[group].numpy(), rtol=1e-3, atol=2e-3)
        np.testing.assert_allclose(rew_t.numpy(), rew_np.numpy(), rtol=1e-3, atol=1e-4, err_msg=f"reward, step {k}")
        assert done_t.tolist() == done_np.tolist()
    np.testing.assert_allclose(host(envs[1].assist_force), envs[0].assist_force, rtol=1e-3, atol=1e-3)
