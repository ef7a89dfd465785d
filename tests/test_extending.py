"""The worked example of docs/extending.md, run: a reward term added to the walk is computed, weighted and logged
like the built-in ones."""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import RewardTerm, make_task
from spotter.skills import rewards as rewards_module

DOC = Path(__file__).resolve().parents[1] / "docs" / "extending.md"


def _example_term():
    """The term's code as the page shows it, executed in the rewards module's namespace."""
    code = re.search(r"```python\n(def feet_apart.*?)```", DOC.read_text(), re.S).group(1)
    namespace = dict(vars(rewards_module))
    exec(code, namespace)
    return namespace["feet_apart"]


def test_the_documented_reward_term_is_computed_weighted_and_logged(robots, monkeypatch):
    feet_apart = _example_term()
    monkeypatch.setitem(rewards_module.TERMS, "feet_apart", feet_apart)
    robot = robots["kxr"]
    task = make_task("walk", robot)
    # min_share 1.0: wider than any stance, so the term is positive and checkable by hand
    task = replace(task, rewards={**task.rewards, "feet_apart": RewardTerm("feet_apart", -1.0, {"min_share": 1.0})})
    env = SpotterEnv(robot, task, EnvConfig(num_envs=2, seed=0))
    env.step(torch.zeros(2, env.num_actions))
    feet = np.asarray(env.state.foot_pos)  # (N, 2, 3): the state the step's rewards read
    gap = np.abs(feet[:, 0, 1] - feet[:, 1, 1]) / env.scale.leg_length
    expected = -1.0 * np.clip(1.0 - gap, 0, None) * env.dt
    np.testing.assert_allclose(np.asarray(env.last_terms["feet_apart"]), expected, rtol=1e-6)
    env.sim.qpos[:, 2] = 0.05  # a fall ends the episodes: the term's episode sum is logged
    _, _, _, extras = env.step(torch.zeros(2, env.num_actions))
    assert "Episode_Reward/feet_apart" in extras["log"]
