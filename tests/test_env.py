import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from spotter.errors import SpotterError
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.sim.policy_io import HeadingTracker, steered_yaw_rate
from spotter.skills import RewardTerm, make_task
from spotter.skills import rewards as R


def make_env(robot, num_envs=8, seed=0):
    return SpotterEnv(robot, make_task("walk", robot), EnvConfig(num_envs=num_envs, seed=seed))


@pytest.mark.parametrize("name", ["kxr", "jaxon", "atlas"])
def test_contract_shapes_dtypes_finite(robots, name):
    env = make_env(robots[name], num_envs=4)
    obs = env.get_observations()
    assert set(obs.keys()) == {"policy", "critic"}
    n_policy = sum(size for _, size, _ in env.observation_layout())
    assert obs["policy"].shape == (4, n_policy) and obs["policy"].dtype == torch.float32
    assert obs["critic"].shape[1] > n_policy
    for _ in range(25):
        obs, rew, done, extras = env.step(0.5 * torch.randn(4, env.num_actions))
        assert rew.shape == (4,) and rew.dtype == torch.float32
        assert done.shape == (4,) and extras["time_outs"].shape == (4,)
        assert torch.isfinite(obs["policy"]).all() and torch.isfinite(obs["critic"]).all()
        assert torch.isfinite(rew).all()
    assert env.episode_length_buf.shape == (4,)
    assert env.max_episode_length == int(round(20.0 / env.dt))


def test_same_seed_same_trajectory(robots):
    def rollout(seed):
        env = make_env(robots["kxr"], num_envs=6, seed=seed)
        gen = torch.Generator().manual_seed(1)
        out = []
        for _ in range(40):
            obs, rew, done, _ = env.step(torch.randn(6, env.num_actions, generator=gen))
            out.append(np.concatenate([obs["critic"].numpy().ravel(), rew.numpy(), done.numpy()]))
        return np.stack(out)

    a, b, c = rollout(3), rollout(3), rollout(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)  # the seed draws the commands


def test_injected_nan_resets_only_that_env_and_counts(robots):
    env = make_env(robots["kxr"], num_envs=4)
    zero = torch.zeros(4, env.num_actions)
    for _ in range(5):
        env.step(zero)
    before = env.sim.qpos.copy()
    env.sim.qvel[2, 0] = np.nan
    obs, rew, done, extras = env.step(zero)
    assert extras["diverged"].tolist() == [False, False, True, False]
    assert done[2] == 1 and rew[2] == 0.0
    assert env.diverged_count.tolist() == [0, 0, 1, 0]
    assert env.episode_step[2] == 0 and env.episode_step[0] == 6
    np.testing.assert_allclose(env.sim.qpos[2], robots["kxr"].qpos_home)  # back home
    assert not np.allclose(env.sim.qpos[0], before[0]) or np.isfinite(env.sim.qpos[0]).all()
    assert torch.isfinite(obs["policy"]).all()
    assert extras["log"]["Env/diverged_total"] == 1.0


def test_exploding_velocity_counts_as_divergence(robots):
    env = make_env(robots["kxr"], num_envs=3)
    env.sim.qvel[1, env.robot.dof_adr[0]] = 1e4  # finite but impossible
    _, _, done, extras = env.step(torch.zeros(3, env.num_actions))
    assert bool(extras["diverged"][1]) and done[1] == 1 and env.diverged_count[1] == 1


def test_fall_terminates_and_logs_terms(robots):
    env = make_env(robots["kxr"], num_envs=4)
    env.sim.qpos[:, 2] = 0.05  # torso on the floor
    _, _, done, extras = env.step(torch.zeros(4, env.num_actions))
    assert done.all() and extras["fallen"].all() and not extras["time_outs"].any()
    log = extras["log"]
    assert log["Episode/fall_rate"] == 1.0
    assert {"Episode_Reward/command_tracking", "Episode_Reward/energy", "Episode_Reward/alive"} <= set(log)


def test_servo_speed_limit_and_joint_range(robots):
    env = make_env(robots["kxr"], num_envs=2)
    env.step(torch.full((2, env.num_actions), 5.0))
    step = np.abs(env.target - env.home)
    assert np.all(step <= env.robot.velocity_limit * env.dt + 1e-12)
    assert np.all(env.target <= env.hi + 1e-12) and np.all(env.target >= env.lo - 1e-12)


def test_joint_target_filter_low_passes_the_policy_targets(robots):
    # a small constant action (the servo's speed limit does not bind): the target approaches home + scale * a as
    # 1 - (1 - alpha)^k, alpha = dt / (tau + dt); the deployment runner uses the same filter
    robot = robots["kxr"]
    env = SpotterEnv(robot, replace(make_task("walk", robot), target_filter_s=0.06), EnvConfig(num_envs=2))
    a = torch.zeros(2, env.num_actions)
    a[:, : env.num_joint_actions] = 0.1
    alpha = env.dt / (0.06 + env.dt)
    j = env.action_index[0]
    want = np.clip(env.home[j] + env.task.action_scale * 0.1, env.lo[j], env.hi[j]) - env.home[j]
    for k in range(1, 4):
        env.step(a)
        np.testing.assert_allclose(env.target[:, j] - env.home[j], want * (1 - (1 - alpha) ** k), rtol=1e-6)
    assert make_task("walk", robot).target_filter_s > 0  # the walk's own filter


def test_smoothness_before_the_filter_sees_the_policys_alternation(robots):
    # an action alternating +-0.05 every step: the policy's targets step by 0.1 x scale on each driven joint, the
    # filtered ones by alpha / (2 - alpha) of it once settled; eq. 2 with before_filter reads the first
    robot = robots["kxr"]
    env = SpotterEnv(robot, make_task("walk", robot), EnvConfig(num_envs=2))
    a = torch.zeros(2, env.num_actions)
    for k in range(40):
        a[:, : env.num_joint_actions] = 0.05 * (-1) ** k
        env.step(a)
    ctx = SimpleNamespace(
        target=env.target,
        prev_target=env.prev_target,
        policy_target=env.policy_target,
        prev_policy_target=env.prev_policy_target,
    )
    n = len(env.action_index)
    raw = R.action_smoothness(ctx, before_filter=True)
    np.testing.assert_allclose(raw, 0.1 * env.task.action_scale * np.sqrt(n), rtol=1e-6)
    alpha = env.dt / (env.task.target_filter_s + env.dt)
    np.testing.assert_allclose(R.action_smoothness(ctx), raw * alpha / (2 - alpha), rtol=1e-3)


@pytest.mark.parametrize("name", ["kxr", "jaxon"])
def test_leg_torque_term_reads_the_legs_torques_over_the_robots_own_limits(robots, name):
    # the environment hands the term each leg joint's limit and nothing for the arms: the logged term equals
    # weight x dt x sum over the leg joints of (torque / limit)^2, computed here from the robot's facts
    robot = robots[name]
    task = make_task("walk", robot)
    task = replace(task, rewards={**task.rewards, "leg_torque": RewardTerm("leg_torque", -2.0)})
    env = SpotterEnv(robot, task, EnvConfig(num_envs=3))
    for _ in range(5):
        env.step(0.5 * torch.randn(3, env.num_actions))
    legs = np.asarray(robot.leg_mask, dtype=bool)
    assert legs.any() and not legs.all() and (robot.torque_limit[legs] > 0).all()
    by_hand = ((env.state.torque[:, legs] / robot.torque_limit[legs]) ** 2).sum(axis=1)
    assert (by_hand > 0).all()
    np.testing.assert_allclose(env.last_terms["leg_torque"], -2.0 * env.dt * by_hand, rtol=1e-12)


def test_gymnasium_registration():
    import gymnasium as gym

    env = gym.make("spotter.sim.gym_env:Spotter/kxr-walk-v0")
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and "critic" in info
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample() * 0.0)
    assert np.isfinite(obs).all() and isinstance(reward, float)
    # a learner in another library trains as `spotter train` does: without the walk's heading hold
    assert env.unwrapped.env.task.heading_gain == 0.0
    env.close()
    held = gym.make("spotter.sim.gym_env:Spotter/kxr-walk-v0", heading_hold=True)
    assert held.unwrapped.env.task.heading_hold() is not None
    held.close()


def test_walk_clock_variant_adds_a_gait_clock_and_the_default_has_none(robots):
    robot = robots["kxr"]
    plain = make_env(robot, num_envs=2)
    clock = SpotterEnv(robot, make_task("walk_clock", robot), EnvConfig(num_envs=2, seed=0))
    assert "gait_clock_sin_cos" not in [name for name, _, _ in plain.observation_layout()]
    assert plain.task.gait_period_s is None and "gait_schedule" not in plain.task.rewards
    assert clock.observation_layout()[-1][:2] == ("gait_clock_sin_cos", 2)
    obs = clock.get_observations()["policy"]
    np.testing.assert_allclose(obs[:, -2:].numpy(), [[0.0, 1.0], [0.0, 1.0]], atol=1e-6)  # phase 0 at reset
    for _ in range(6):
        obs = clock.step(torch.zeros(2, clock.num_actions))[0]["policy"]
    phase = 2 * np.pi * clock.episode_step * clock.dt / clock.task.gait_period_s
    np.testing.assert_allclose(obs[:, -2:].numpy(), np.stack([np.sin(phase), np.cos(phase)], 1), atol=1e-6)


def test_jump_critic_sees_the_flight_history_and_the_walk_critic_does_not(robots):
    from dataclasses import replace

    robot = robots["kxr"]
    task = make_task("jump", robot)
    assert task.critic_flight_state and not make_task("walk", robot).critic_flight_state
    jump = SpotterEnv(robot, task, EnvConfig(num_envs=2, seed=0))
    without = SpotterEnv(robot, replace(task, critic_flight_state=False), EnvConfig(num_envs=2, seed=0))
    assert jump.get_observations()["critic"].shape[1] == without.get_observations()["critic"].shape[1] + 5
    f = jump.flight  # one completed flight of 2 cm apex, landed 0.5 s ago, 90 degrees turned in the air
    f.flights[0], f.jump_apex[0], f.since_landing[0], f.yaw_in_air[0] = 1, 0.02, 0.5, np.pi / 2
    tail = jump._observations()["critic"][:, -5:].numpy()
    np.testing.assert_allclose(tail[0], [0.0, 0.5, 0.25, 0.02 / jump.scale.leg_length, 0.5], rtol=1e-6)
    np.testing.assert_allclose(tail[1], [0.0, 0.0, 1.0, 0.0, 0.0])  # not jumped yet: no landing, capped time


def test_continuous_rotation_jumping_starts_a_round_with_each_command(robots):
    """Each round of `spin_jump_continuous` is a rotation jump of its own: at the round's first step the heading
    the policy sees and the round's flight figures start again; the episode's stay."""
    robot = robots["kxr"]
    task = make_task("spin_jump_continuous", robot)
    assert task.restart_each_command and task.episode_length_s == pytest.approx(4 * task.command_resample_s)
    env = SpotterEnv(robot, task, EnvConfig(num_envs=2, seed=0))
    every = round(task.command_resample_s / env.dt)
    zero = torch.zeros(2, env.num_actions)
    for _ in range(every - 1):
        env.step(zero)
    env.heading.turned[:] = np.pi  # as if the first round had turned 180 degrees in one flight
    env.flight.yaw_in_air[:], env.flight.episode_yaw_in_air[:], env.flight.flights[:] = np.pi, np.pi, 1
    env.flight.episode_flights[:] = 1
    env.step(zero)  # the round's last step: a new command, a new round
    assert env.flight.rounds.tolist() == [2, 2] and env.flight.flights.tolist() == [0, 0]
    assert np.abs(env.heading.turned).max() < 0.05 and env.flight.yaw_in_air.tolist() == [0.0, 0.0]
    assert env.flight.episode_flights.tolist() == [1, 1] and np.allclose(
        env.flight.episode_yaw_in_air, np.pi, atol=0.05
    )
    # the walk keeps its heading over a new command
    walk = make_env(robot, num_envs=2)
    walk.heading.turned[:] = 1.0
    walk.episode_step[:] = round(walk.task.command_resample_s / walk.dt) - 1
    walk.step(torch.zeros(2, walk.num_actions))
    assert np.allclose(walk.heading.turned, 1.0, atol=0.05)


@pytest.mark.parametrize("name", ["kxr", "atlas"])
def test_an_evaluation_shows_the_policy_its_command_as_training_did(robots, name):
    """A fixed evaluation command is scaled by the training range's width, not by its own zero span (atlas's
    jump command looked 2.5 times larger in evaluation than in training)."""
    from spotter.evaluate import unassisted_env
    from spotter.skills import make_task

    robot = robots[name]
    task = make_task("jump", robot)
    train = SpotterEnv(robot, task, EnvConfig(num_envs=1))
    command = (0.5 * (task.command_low[0] + task.command_high[0]),)
    evaluation = unassisted_env(robot, task, command, 1.0)
    np.testing.assert_allclose(evaluation.command_scale, train.command_scale)
    train.command[:] = command
    train._obs = train._observations()
    np.testing.assert_allclose(
        evaluation.get_observations()["policy"].numpy(), train.get_observations()["policy"].numpy(), atol=1e-6
    )


def test_steered_yaw_rate_adds_the_heading_error_times_the_gain_within_the_limit():
    steered = steered_yaw_rate(np.array([0.1, 0.0, -0.2]), np.array([0.1, -1.0, 0.3]), 0.5, 0.25)
    np.testing.assert_allclose(steered, [0.15, -0.25, -0.05])


def test_the_heading_hold_steers_what_the_policy_sees_from_the_heading_turned(robots):
    """The policy sees wz + gain (commanded heading - heading turned), clipped; the user's command stays."""
    robot = robots["kxr"]
    task = make_task("walk", robot, heading_gain=0.5)
    env = SpotterEnv(robot, task, EnvConfig(num_envs=2, seed=3))
    env.command[:] = np.array([[0.1, 0.0, 0.1], [0.1, 0.0, 0.0]])
    env.sim.qvel[:, 5] = [0.0, 2.0]  # env 1 turns left unasked
    for _ in range(3):
        env.step(torch.zeros(2, env.num_actions))
    np.testing.assert_allclose(env.commanded_heading, [0.3 * env.dt, 0.0])
    expected = np.clip(env.command[:, 2] + 0.5 * (env.commanded_heading - env.heading.turned), -0.25, 0.25)
    np.testing.assert_allclose(env.seen_command[:, 2], expected)
    assert env.seen_command[1, 2] < -0.01 and env.command[1, 2] == 0.0  # steered right, the command unchanged
    column = [n for n, _, _ in env.observation_layout()].index("command_over_range")
    start = sum(size for _, size, _ in env.observation_layout()[:column]) + 2
    np.testing.assert_allclose(env.get_observations()["policy"][:, start].numpy(), expected / 0.5, rtol=1e-6)


def _without_heading_hold(tmp_path):
    """The committed kxr walk's ONNX as an export from before the heading hold wrote its metadata."""
    import onnx

    from conftest import ZOO

    model = onnx.load(str(ZOO / "walk-kxr" / "policy.onnx"))
    for entry in model.metadata_props:
        if entry.key == "spotter":
            meta = json.loads(entry.value)
            for key in ("heading_gain", "heading_max_rate"):
                meta.pop(key, None)
            entry.value = json.dumps(meta)
    path = tmp_path / "policy.onnx"
    onnx.save(model, str(path))
    return path


def test_the_learner_trains_without_the_heading_hold_that_evaluation_and_deployment_use(tmp_path):
    from spotter.config.run import resolve_run
    from spotter.deploy import PolicyRunner
    from spotter.train.trainer import build_env

    cfg = resolve_run("walk", robot="kxr")
    cfg = replace(cfg, env=replace(cfg.env, num_envs=2))
    assert cfg.skill.heading_gain == 0.5 and build_env(cfg).task.heading_gain == 0.5
    assert build_env(cfg, training=True).task.heading_gain == 0.0
    # `--heading-gain` replaces the task's gain; not given, the task keeps its own
    assert cfg.skill.with_heading_gain(None) is cfg.skill
    assert cfg.skill.for_learning().with_heading_gain(1.0).heading_gain == 1.0
    # a policy exported before the hold gets one on request, limited by its yaw-rate range
    runner = PolicyRunner(str(_without_heading_hold(tmp_path)))
    assert not runner.meta.get("heading_gain")
    runner.set_heading_gain(0.5)
    assert (runner.meta["heading_gain"], runner.meta["heading_max_rate"]) == (0.5, 0.25)
    # the same check for both: a negative gain is refused
    with pytest.raises(ValueError, match="at least 0"):
        cfg.skill.with_heading_gain(-0.1)
    with pytest.raises(SpotterError, match="at least 0"):
        runner.set_heading_gain(-0.1)


def test_heading_tracker_unwraps_the_yaw_across_pi():
    h = HeadingTracker(2)
    h.reset(np.arange(2), np.array([3.0, 0.0]))
    h.update(np.array([-3.0, 0.5]))  # env 0 turned +0.283 rad through +-pi
    h.update(np.array([-2.5, 0.2]))
    np.testing.assert_allclose(h.turned, [2 * np.pi - 6.0 + 0.5, 0.2])
    h.reset(np.array([1]), np.array([1.0]))
    np.testing.assert_allclose(h.turned, [2 * np.pi - 5.5, 0.0])


def test_rotation_jump_policy_sees_the_heading_it_turned(robots):
    robot = robots["kxr"]
    task = make_task("spin_jump", robot)
    assert task.observe_heading and not make_task("walk", robot).observe_heading
    plain = SpotterEnv(robot, replace(task, observe_heading=False), EnvConfig(num_envs=2, seed=0))
    env = SpotterEnv(robot, task, EnvConfig(num_envs=2, seed=0))  # the skill's choice
    assert env.observation_layout()[-1][:2] == ("heading_turned", 1)
    assert env.get_observations()["policy"].shape[1] == plain.get_observations()["policy"].shape[1] + 1
    np.testing.assert_allclose(env.get_observations()["policy"][:, -1].numpy(), 0.0)
    start = env.state.euler[:, 2].copy()
    env.sim.qvel[:, 5] = 10.0  # spin the floating base about z (the feet's friction stops it soon)
    for _ in range(3):
        obs = env.step(torch.zeros(2, env.num_actions))[0]["policy"]
    turned = env.state.euler[:, 2] - start
    assert (turned > 0.02).all()
    np.testing.assert_allclose(env.heading.turned, turned, atol=1e-9)
    np.testing.assert_allclose(obs[:, -1].numpy(), turned / np.pi, atol=1e-6)


def test_an_evaluation_of_continuous_rotation_jumping_counts_its_rounds(robots):
    """The evaluation's fixed command still starts the rounds: a policy that holds still over one episode was
    commanded the turn in each of the four rounds, and made none."""
    from spotter.evaluate import evaluate

    robot = robots["kxr"]
    task = make_task("spin_jump_continuous", robot)
    command = (task.command_low[0], task.command_low[1])

    outputs = SpotterEnv(robot, task, EnvConfig(num_envs=1)).num_joint_actions

    def hold(obs):
        return torch.zeros(obs["policy"].shape[0], outputs)

    result = evaluate(hold, robot, task, command, episodes=2)
    assert result["rounds_mean"] == 4.0 and result["turns_completed_mean"] == 0.0 and result["success_rate"] == 0.0
