"""How still a jump policy stands over an episode's last two seconds (where the success asks it to stand): the leg
targets' mean |change| per control step [rad] and the share of leg servos at their torque limit (`spotter.gait.at_torque_limit`), over 16
episodes at the evaluation command, unassisted; episodes that fell or were still in the air are left out.

    .venv/bin/python results/gait/kxr-spin-seed0-raw/still.py CHECKPOINT
"""
import sys

import numpy as np

from spotter.evaluate import unassisted_env
from spotter.gait import at_torque_limit
from spotter.rollout import policy_steps
from spotter.train.checkpoint import load_policy

policy = load_policy(sys.argv[1])
robot, task = policy.robot, policy.task
duration = 6.0
env = unassisted_env(robot, task, tuple(policy.eval_command()), duration, num_envs=16, seed=0)
legs = np.asarray(robot.leg_mask, bool)
limit = np.asarray(robot.torque_limit)[legs]
steps = int(duration / env.dt)
tail = int(2.0 / env.dt)
targets, saturated, ended, airborne = [], [], np.zeros(16, bool), np.zeros(16, bool)
for k, done, _ in policy_steps(policy, env, steps):
    ended |= done
    if k >= steps - tail - 1:
        targets.append(np.asarray(env.policy_target)[:, legs].copy())
        saturated.append(at_torque_limit(np.asarray(env.state.torque)[:, legs], limit))
        airborne |= np.asarray(env.flight.airborne)
keep = ~ended & ~airborne
change = np.abs(np.diff(np.array(targets), axis=0))[:, keep].mean()
at_limit = np.array(saturated)[:, keep].mean()
print(f"{keep.sum()} of 16 episodes standing over the last 2 s: leg targets {change:.4f} rad a step, "
      f"leg servos at the limit {100 * at_limit:.1f} %")
