"""The Lipschitz gradient penalty: its value against the policy's exact Jacobian, and its gradient in PPO's step."""

import pytest
import torch

from spotter.assist import AssistConfig
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import make_task
from spotter.train.lipschitz import GradientPenalty
from spotter.train.ppo import PPOConfig, make_ppo


@pytest.fixture
def ppo_and_env(robots):
    torch.manual_seed(0)
    robot = robots["kxr"]
    env = SpotterEnv(robot, make_task("jump", robot), EnvConfig(num_envs=4), assist=AssistConfig(mode="learned"))
    assert env.num_actions > env.num_joint_actions  # the assist outputs follow the joint actions
    return make_ppo(env, PPOConfig(num_steps_per_env=4, num_mini_batches=2)), env


def exact_jacobian_norm(alg, obs, outputs: int) -> torch.Tensor:
    actor = alg.actor
    latent = actor.get_latent(obs).detach()
    jac = torch.func.vmap(torch.func.jacrev(lambda x: actor.mlp(x)))(latent)[:, :outputs]
    return jac.pow(2).sum(dim=(1, 2)).mean().detach()


def test_the_penalty_estimates_the_squared_frobenius_norm_of_the_joint_actions_jacobian(ppo_and_env):
    alg, env = ppo_and_env
    penalty = GradientPenalty(alg, coef=1.0, num_joint_actions=env.num_joint_actions)
    obs = env.get_observations()
    exact = exact_jacobian_norm(alg, obs, env.num_joint_actions)
    many = obs[torch.zeros(20000, dtype=torch.long)]  # one observation, 20000 random projections
    assert float(penalty.penalty(many).detach()) == pytest.approx(
        float(exact_jacobian_norm(alg, obs[:1], env.num_joint_actions)), rel=0.05
    )
    # the assist outputs are left out: the whole Jacobian is larger
    assert float(exact_jacobian_norm(alg, obs, env.num_actions)) > float(exact)


def test_each_optimizer_step_adds_the_penalty_s_gradient_and_lowers_the_policy_s_gain(ppo_and_env):
    alg, env = ppo_and_env
    obs = env.get_observations()
    with torch.inference_mode():  # a rollout in the storage for the penalty's mini-batches
        for _ in range(4):
            actions = alg.act(obs)
            obs, rewards, dones, extras = env.step(actions)
            alg.process_env_step(obs, rewards, dones, extras)
    before = exact_jacobian_norm(alg, obs, env.num_joint_actions)
    penalty = GradientPenalty(alg, coef=1.0, num_joint_actions=env.num_joint_actions)
    for _ in range(20):  # no PPO loss: the steps follow the penalty's gradient alone
        alg.optimizer.zero_grad()
        alg.optimizer.step()
    assert penalty.count == 20 and penalty.pop_mean() > 0 and penalty.count == 0
    assert float(exact_jacobian_norm(alg, obs, env.num_joint_actions)) < 0.8 * float(before)
    penalty.handle.remove()
