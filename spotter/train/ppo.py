"""PPO's settings and rsl-rl-lib's runner built from them."""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass

import torch

from spotter.config.tree import checked


@dataclass
class PPOConfig:
    learning_rate: float = checked(1e-3, gt=0)
    num_learning_epochs: int = checked(4, gt=0)
    num_mini_batches: int = checked(4, gt=0)
    clip_param: float = checked(0.2, gt=0)
    gamma: float = checked(0.99, gt=0, le=1)
    lam: float = checked(0.95, ge=0, le=1)
    entropy_coef: float = checked(0.004, ge=0)
    desired_kl: float = checked(0.01, gt=0)
    max_grad_norm: float = checked(1.0, gt=0)
    actor_hidden: tuple[int, ...] = checked((128, 128), gt=0)
    critic_hidden: tuple[int, ...] = checked((128, 128), gt=0)
    # exploration noise of the joint actions at the start (std in action units; the target moves by the skill's
    # action_scale x that in rad). The jumps start lower (their presets): at 0.3 the unassisted Stage-2
    # environments fell on nearly every landing and the policy gave jumping up
    init_std: float = checked(0.3, gt=0)
    assist_init_std: float = checked(0.1, gt=0)  # exploration noise of the 6 assist outputs: no random shoves
    # each assist point's initial upward force over m g: the spotter starts by holding (the policy then learns
    # where it can let go; 0 starts it idle, which lets early episodes end in falls as without help)
    assist_init_support: float = checked(0.25, ge=0)
    num_steps_per_env: int = checked(24, gt=0)
    # rsl-rl-lib's symmetry augmentation: every mini-batch also holds its left-right mirror (`spotter.sim.mirror`),
    # so the policy and value learn both sides of each gait from one side's samples (the skill must have a mirror)
    symmetry: bool = False
    # the gradient penalty of Lipschitz-constrained policies (`spotter.train.lipschitz`): coef x E ||d mu/d o||_F^2
    # on the joint actions, over the normalised observation; 0 trains without it. 0.02 in kxr's jump, where it
    # ended the targets' step-to-step alternation that held the servos at their limit
    lipschitz_coef: float = checked(0.0, ge=0)


def rsl_config(p: PPOConfig) -> dict:
    symmetry = {"use_data_augmentation": True, "data_augmentation_func": mirror_augmentation} if p.symmetry else None
    return {
        "num_steps_per_env": p.num_steps_per_env,
        "save_interval": 10**9,  # checkpoints are written by the trainer, atomically
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "algorithm": {
            "class_name": "PPO",
            "learning_rate": p.learning_rate,
            "num_learning_epochs": p.num_learning_epochs,
            "num_mini_batches": p.num_mini_batches,
            "clip_param": p.clip_param,
            "gamma": p.gamma,
            "lam": p.lam,
            "entropy_coef": p.entropy_coef,
            "desired_kl": p.desired_kl,
            "max_grad_norm": p.max_grad_norm,
            "schedule": "adaptive",
            "symmetry_cfg": symmetry,
        },
        "actor": {
            "class_name": "MLPModel",
            "hidden_dims": list(p.actor_hidden),
            "activation": "elu",
            "obs_normalization": True,
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": p.init_std},
        },
        "critic": {
            "class_name": "MLPModel",
            "hidden_dims": list(p.critic_hidden),
            "activation": "elu",
            "obs_normalization": True,
        },
    }


def mirror_augmentation(env, obs=None, actions=None):
    """rsl-rl-lib's symmetry hook: the batch followed by its mirror (observations and actions, where given)."""
    mirror = env.mirror()
    if obs is not None:
        mirrored = obs.clone()
        for key, perm in (("policy", mirror.policy), ("critic", mirror.critic)):
            mirrored[key] = _apply(perm, obs[key])
        obs = torch.cat([obs, mirrored], dim=0)
    if actions is not None:
        actions = torch.cat([actions, _apply(mirror.actions, actions)], dim=0)
    return obs, actions


def _apply(perm, x: torch.Tensor) -> torch.Tensor:
    index = torch.as_tensor(perm.index, device=x.device)
    return x[:, index] * torch.as_tensor(perm.sign, dtype=x.dtype, device=x.device)


def make_ppo(env, ppo: PPOConfig, multi_gpu: dict | None = None, device: str = "cpu"):
    """rsl-rl-lib's PPO (models, storage) for the environment, as its OnPolicyRunner builds it (without its model
    printout on stdout); `multi_gpu`: its data-parallel configuration (`spotter.train.distributed`)."""
    from rsl_rl.algorithms import PPO

    cfg = rsl_config(ppo) | {"multi_gpu": multi_gpu}
    with contextlib.redirect_stdout(io.StringIO()):
        return PPO.construct_algorithm(env.get_observations(), env, cfg, device)
