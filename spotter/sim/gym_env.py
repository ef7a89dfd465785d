"""Gymnasium registration, for users of other RL libraries:

    gymnasium.make("spotter.sim.gym_env:Spotter/kxr-walk-v0")   # or import spotter.sim.gym_env first


One robot per environment (a `SpotterEnv` with num_envs=1). The observation is the `policy` group; the
privileged `critic` group is in `info["critic"]`. The batched env resets a fallen robot itself, so the
observation returned with terminated=True is already the first one of the next episode; `reset()` starts a
fresh episode as usual.

The environment is the learner's, as `spotter train` builds it: a walk without the heading hold
(`TaskConfig.for_learning`). `heading_hold=True` steers the command with it, as `spotter eval` does a trained walk.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from spotter.robots import BUILTIN, load_robot
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import SKILLS


class SpotterGymEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        robot: str = "kxr",
        skill: str = "walk",
        seed: int = 0,
        render_mode: str | None = None,
        lock_joints: list[str] | None = None,
        robot_config: str | None = None,
        heading_hold: bool = False,
    ):
        from spotter.config.run import preset_task

        self.robot = load_robot(robot, lock=lock_joints, config_path=robot_config)
        self.skill = skill
        task = preset_task(skill, self.robot, robot)  # the skill's preset for this robot, as `spotter train`
        self.task = task if heading_hold else task.for_learning()
        self._seed = seed
        self.render_mode = render_mode
        self._renderer = None
        self.env = self._make_env(seed)
        obs_dim = self.env.get_observations()["policy"].shape[1]
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(obs_dim,), dtype=np.float32)
        clip = self.env.env_cfg.action_clip
        self.action_space = gym.spaces.Box(-clip, clip, shape=(self.env.num_actions,), dtype=np.float32)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.env.dt))}

    def _make_env(self, seed: int) -> SpotterEnv:
        return SpotterEnv(self.robot, self.task, EnvConfig(num_envs=1, nthread=1, seed=seed))

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.env = self._make_env(seed)
        obs, _ = self.env.reset()
        return obs["policy"][0].numpy(), {"critic": obs["critic"][0].numpy()}

    def step(self, action):
        obs, reward, done, extras = self.env.step(torch.as_tensor(np.asarray(action, dtype=np.float32)[None]))
        truncated = bool(extras["time_outs"][0])
        terminated = bool(done[0]) and not truncated
        info = {
            "critic": obs["critic"][0].numpy(),
            "fallen": bool(extras["fallen"][0]),
            "diverged": bool(extras["diverged"][0]),
        }
        return obs["policy"][0].numpy(), float(reward[0]), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from spotter.render import open_renderer, render_frame

        if self._renderer is None:
            self._renderer = open_renderer(self.robot.model, 320, 240)
        data = self.env.sim.batch.get_data(0)
        return render_frame(self.robot.model, data, self.robot.height, renderer=self._renderer)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def register_envs() -> None:
    """Register Spotter/<robot>-<skill>-v0 for every built-in robot and skill (idempotent)."""
    for robot in BUILTIN:
        for skill in SKILLS:
            env_id = f"Spotter/{robot}-{skill}-v0"
            if env_id not in gym.registry:
                gym.register(
                    id=env_id, entry_point="spotter.sim.gym_env:SpotterGymEnv", kwargs={"robot": robot, "skill": skill}
                )


register_envs()
