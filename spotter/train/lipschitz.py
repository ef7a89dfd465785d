"""A Lipschitz constraint on the policy: the gradient penalty of Lipschitz-constrained policies (Chen et al. 2024,
arXiv 2410.11825), added to rsl-rl-lib's PPO loss.

The penalty is coef x E ||d mu / d o||_F^2: the squared Frobenius norm of the policy mean's Jacobian with respect to
its normalised observation, over the joint actions (the assist outputs are gone by the end of training). A policy
whose targets answer a small change of its input with a large one closes a fast loop with kxr's servos (full
torque at 1.5 degrees of error): its targets alternate from control step to control step, and the torques swing
between the limits. The penalty bounds that gain without a reward term, so it cannot pay a policy to stop moving.

rsl-rl-lib's PPO has no hook for an extra loss term; the penalty's gradient is added to the PPO gradient in an
optimizer step pre-hook, for a mini-batch drawn from the same rollout, so each Adam step sees both (the joint loss
of the paper, with its own sample of the rollout). PPO clips its own gradient's norm before the step, so the
penalty's gradient is not clipped with it. The Frobenius norm is estimated with one random projection a
sample: E_v ||d(v . mu)/d o||^2 = ||J||_F^2 for v ~ N(0, I).
"""

from __future__ import annotations

import torch


class GradientPenalty:
    """Installed on `alg.optimizer`; `pop_mean` gives the mean penalty (before the coefficient) since the last call."""

    def __init__(self, alg, coef: float, num_joint_actions: int):
        self.alg, self.coef, self.num_joint_actions = alg, coef, num_joint_actions
        self.params = [p for p in alg.actor.parameters() if p.requires_grad]
        self.sum, self.count = 0.0, 0
        self.handle = alg.optimizer.register_step_pre_hook(self._add_gradient)

    def penalty(self, obs) -> torch.Tensor:
        """E ||J||_F^2 of the policy mean over the joint actions, for a batch of observations (a TensorDict)."""
        actor = self.alg.actor
        latent = actor.get_latent(obs).detach().requires_grad_(True)
        mean = actor.distribution.deterministic_output(actor.mlp(latent))[:, : self.num_joint_actions]
        projection = torch.randn_like(mean)
        (grad,) = torch.autograd.grad((mean * projection).sum(), latent, create_graph=True)
        return grad.pow(2).sum(dim=1).mean()

    def _mini_batch(self):
        storage = self.alg.storage
        flat = storage.observations.flatten(0, 1)
        size = max(1, flat.batch_size[0] // self.alg.num_mini_batches)
        return flat[torch.randint(flat.batch_size[0], (size,), device=flat.device)]

    def _add_gradient(self, optimizer, args, kwargs) -> None:
        with torch.enable_grad():
            value = self.penalty(self._mini_batch())
            grads = torch.autograd.grad(self.coef * value, self.params, allow_unused=True)
        if self.alg.is_multi_gpu:  # PPO's gradients are averaged over the processes already: so are these
            flat = torch.cat(
                [(g if g is not None else torch.zeros_like(p)).flatten() for g, p in zip(grads, self.params)]
            )
            torch.distributed.all_reduce(flat, op=torch.distributed.ReduceOp.SUM)
            flat /= self.alg.gpu_world_size
            grads = torch.split(flat, [p.numel() for p in self.params])
        for p, g in zip(self.params, grads):
            if g is None:
                continue
            g = g.view_as(p)
            p.grad = g.detach().clone() if p.grad is None else p.grad + g.detach()
        self.sum += float(value.detach())
        self.count += 1

    def pop_mean(self) -> float:
        mean = self.sum / max(self.count, 1)
        self.sum, self.count = 0.0, 0
        return mean
