"""Observation and initial noise, pushes and domain randomisation: statistics, bodies, ranges, seeding."""

import numpy as np
import pytest
import torch

from spotter.robustness import DEG, NoiseConfig, PushConfig, RandomizationConfig, RobustnessConfig
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import make_task


def env_with(robot, n=16, seed=0, **parts):
    cfg = RobustnessConfig(**parts)
    return SpotterEnv(robot, make_task("walk", robot), EnvConfig(num_envs=n, seed=seed, robustness=cfg))


def test_observation_noise_mean_std_on_policy_only(robots):
    env = env_with(robots["kxr"], n=64, noise=NoiseConfig(enabled=True, level=1.0))
    clean = env._observations  # the same state, observed many times
    samples_p, samples_c = [], []
    for _ in range(60):
        obs = clean()
        samples_p.append(obs["policy"].numpy())
        samples_c.append(obs["critic"].numpy())
    p, c = np.stack(samples_p), np.stack(samples_c)
    layout = env.observation_layout()
    offsets = np.cumsum([0] + [size for _, size, _ in layout])
    blocks = {name: slice(offsets[i], offsets[i + 1]) for i, (name, _, _) in enumerate(layout)}
    expected = {"gyro": 5 * DEG * 0.25, "roll_pitch": 3 * DEG, "joint_pos_minus_home": 3 * DEG}
    for name, std in expected.items():
        d = p[:, :, blocks[name]] - p[:, :, blocks[name]].mean(axis=0, keepdims=True)
        assert abs(d.std() / std - 1.0) < 0.05, name
        assert abs((p[:, :, blocks[name]] - c[:, :, blocks[name]]).mean()) < 0.1 * std
    np.testing.assert_array_equal(c[0], c[1])  # the critic is clean
    np.testing.assert_array_equal(p[0, :, blocks["joint_vel"]], c[0, :, blocks["joint_vel"]])


def test_initial_joint_noise(robots):
    robot = robots["kxr"]
    env = env_with(robot, n=256, noise=NoiseConfig(enabled=True, initial_joint_std=4 * DEG))
    q = env.sim.qpos[:, robot.qpos_adr] - robot.home_joint_pos
    inside = (robot.home_joint_pos - robot.joint_range[:, 0] > 0.2) & (
        robot.joint_range[:, 1] - robot.home_joint_pos > 0.2
    )
    assert abs(q[:, inside].std() / (4 * DEG) - 1.0) < 0.05
    assert abs(q[:, inside].mean()) < 0.005


@pytest.mark.slow
def test_pushes_bodies_magnitude_and_gaps(robots):
    robot = robots["kxr"]
    env = env_with(robot, n=64, pushes=PushConfig(enabled=True, duration_s=0.1))
    pushes = env.robust.pushes
    seen = set()
    for _ in range(500):  # 10 s
        env.step(torch.zeros(env.num_envs, env.num_actions))
        active = np.flatnonzero(pushes.remaining > 0)
        for i in active[:4]:
            body = pushes.target_bodies[pushes.target[i]]
            seen.add(int(body))
            np.testing.assert_allclose(
                np.linalg.norm(env.sim.xfrc_applied[i, body, :3]), 0.15 * robot.weight, rtol=1e-9
            )
    assert seen == {robot.pelvis_body, *robot.hand_bodies}
    gaps = np.array(pushes.gaps)
    assert len(gaps) > 300 and abs(gaps.mean() - 1.0) < 0.12


def test_randomization_ranges_change_and_seed(robots):
    robot = robots["kxr"]
    cfg = RandomizationConfig(enabled=True)
    env = env_with(robot, n=32, randomization=cfg)
    dr = env.robust.dr
    fr = dr.values["friction"].copy()
    assert fr.min() >= cfg.friction[0] and fr.max() <= cfg.friction[1] and fr.std() > 0.1
    mass = env.sim.batch.expanded("body_mass")
    scale = mass[:, 1:] / robot.model.body_mass[1:]
    assert scale.min() >= cfg.mass_scale[0] - 1e-9 and scale.max() <= cfg.mass_scale[1] + 1e-9
    kp = env.sim.batch.expanded("actuator_gainprm")[:, :, 0] / robot.kp
    assert kp.min() >= cfg.kp_scale[0] - 1e-9 and kp.max() <= cfg.kp_scale[1] + 1e-9
    assert set(np.unique(dr.latency)) <= {0, 1}
    env._reset_envs(np.arange(32))
    assert not np.allclose(dr.values["friction"], fr)  # redrawn each episode
    other = env_with(robot, n=32, randomization=cfg)
    np.testing.assert_array_equal(other.robust.dr.values["friction"], fr)  # same seed, same draws


def test_randomized_masses_keep_derived_quantities(robots):
    robot = robots["kxr"]
    env = env_with(robot, n=4, randomization=RandomizationConfig(enabled=True, mass_scale=(1.2, 1.2)))
    model = env.sim.batch.get_model(0)
    assert model.body_subtreemass[1] == pytest.approx(1.2 * robot.mass, rel=1e-6)


def test_latency_delays_targets(robots):
    env = env_with(robots["kxr"], n=2, randomization=RandomizationConfig(enabled=True, latency_steps=(1, 1)))
    a = torch.full((2, env.num_actions), 1.0)
    env.step(a)
    np.testing.assert_allclose(env.sim.ctrl, np.tile(env.home, (2, 1)))  # one step late
    env.step(a)
    assert not np.allclose(env.sim.ctrl, np.tile(env.home, (2, 1)))


def test_parameter_file_sets_nominal(tmp_path, robots):
    path = tmp_path / "params.json"
    path.write_text('{"params": {"friction": 1.2, "kp_scale": 0.9}}')
    cfg = RandomizationConfig(enabled=True, nominal_file=str(path), friction=(1.0, 1.0), kp_scale=(0.5, 0.5))
    env = env_with(robots["kxr"], n=8, randomization=cfg)
    np.testing.assert_allclose(env.robust.dr.values["friction"], 1.2)
    np.testing.assert_allclose(env.robust.dr.values["kp_scale"], 0.9)


def test_evaluations_start_each_episode_apart_with_clean_observations(robots):
    """Without randomness an evaluation runs one episode N times: `evaluate` perturbs the initial joints only."""
    from spotter.evaluate import with_initial_noise
    from spotter.robustness import NoiseConfig, RobustnessConfig

    robot = robots["kxr"]
    cfg = with_initial_noise(None, 1.0)
    env = SpotterEnv(robot, make_task("walk", robot), EnvConfig(num_envs=64, robustness=cfg))
    offset = env.sim.qpos[:, robot.qpos_adr] - env.home
    assert env.robust.noise is None  # observations stay clean
    assert np.degrees(offset.std()) == pytest.approx(1.0, rel=0.2)
    noisy = RobustnessConfig(noise=NoiseConfig(enabled=True))
    assert with_initial_noise(noisy, 1.0) is noisy  # --obs-noise brings its own initial noise
    assert not with_initial_noise(None, 0.0).noise.enabled
