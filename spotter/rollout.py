"""Rolling a controller out: one loop per kind of simulation, shared by every caller.

`policy_steps` steps N simulations of the batched `SpotterEnv` under a trained policy: `spotter eval`, the push
and terrain experiments, the torque record, scripts/held_gait.py. `MjEpisode` is one MjData from the robot's home
pose, stepped one control step at a time, with what `spotter eval` records of an episode (the gait figures, the
path walked, the fall test) and the video frames: `spotter play` (the exported policy through the deployment
runner) and the capture-point baseline step it. The two kinds stay apart: the env resets, reads and judges its N
simulations itself, where a MjData loop does each by hand around a controller that is not a batched policy.
"""

from __future__ import annotations

import time
from collections import deque
from typing import TYPE_CHECKING, Callable, Iterator

import mujoco
import numpy as np

from spotter.errors import SpotterError
from spotter.gait import GaitRecorder, mjdata_episode
from spotter.robots.robot import home_data
from spotter.sim.falls import mjdata_fallen
from spotter.skills.base import TaskConfig

if TYPE_CHECKING:
    from spotter.robots import Robot
    from spotter.sim.env import SpotterEnv


def policy_steps(
    policy: Callable, env: SpotterEnv, steps: int, before_step: Callable[[int], None] | None = None
) -> Iterator[tuple[int, np.ndarray, dict]]:
    """Step `env` `steps` control steps under `policy` (its first `env.num_actions` outputs, no autograd) and
    yield (k, done, extras) after step k, `done` (N,) bool. `before_step(k)`, where given, runs before step k's
    actions are chosen (a command, scripted pushes). An environment that just ended has been reset already:
    `env.state` is its new episode's first state."""
    import torch

    obs = env.get_observations()
    for k in range(steps):
        if before_step is not None:
            before_step(k)
        with torch.inference_mode():
            obs, _, done, extras = env.step(policy(obs)[:, : env.num_actions])
        yield k, done.numpy().astype(bool), extras


class DelayLine:
    """Values on their way (joint targets to the servos): each comes out `steps` calls after it went in, `initial`
    until then; 0 steps passes each on at once."""

    def __init__(self, steps: int, initial: np.ndarray):
        self.queue = deque([np.array(initial)] * steps)

    def __call__(self, value: np.ndarray) -> np.ndarray:
        self.queue.append(value)
        return self.queue.popleft()


class MjEpisode:
    """One MjData of `model` (default the robot's) from the home pose, `substeps` physics steps a control step
    (default the robot's). `forward`: positions and sensors are computed again after each step (the next
    control step reads them fresh; else they are those MuJoCo computed before the last substep). `video_size`
    (width, height): `capture` renders frames. A context manager: leaving it closes the renderer and viewer."""

    def __init__(
        self,
        robot: Robot,
        model: mujoco.MjModel | None = None,
        substeps: int | None = None,
        forward: bool = False,
        video_size: tuple[int, int] | None = None,
    ):
        self.robot = robot
        self.model = robot.model if model is None else model
        self.substeps = robot.config.substeps if substeps is None else substeps
        self.control_dt = self.substeps * self.model.opt.timestep
        self.forward = forward
        self.data = d = home_data(self.model)
        self.gait = GaitRecorder.for_mjdata(robot, d, self.control_dt)
        self.start_xy = d.qpos[:2].copy()
        self.last_xy, self.path = self.start_xy.copy(), 0.0  # root xy and the path length walked [m]
        self.home_torso_z = float(d.xpos[robot.torso_body, 2])
        self.physics_s = 0.0  # wall seconds inside mj_step
        self.frames: list[np.ndarray] = []
        self.renderer = None
        self.viewer = None
        if video_size is not None:
            from spotter.render import open_renderer

            self.renderer = open_renderer(self.model, *video_size)

    def __enter__(self) -> MjEpisode:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None

    def step(self, ctrl: np.ndarray, target: np.ndarray | None = None) -> None:
        """One control step: `ctrl` to the servos, the physics substeps, the step recorded (`target`: the joint
        targets the controller sent, where a delay makes them other than `ctrl`)."""
        m, d = self.model, self.data
        d.ctrl[:] = ctrl
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=self.substeps)
        self.physics_s += time.perf_counter() - t0
        if self.forward:
            mujoco.mj_forward(m, d)
        self.gait.record_mjdata(self.robot, d, ctrl if target is None else target)
        self.path += float(np.linalg.norm(d.qpos[:2] - self.last_xy))
        self.last_xy = d.qpos[:2].copy()

    def fallen(self, fall_height: float = TaskConfig.fall_height, fall_up_z: float = TaskConfig.fall_up_z) -> bool:
        """The fall test with the skill's thresholds (`TaskConfig.fall_height`, `TaskConfig.fall_up_z`)."""
        return mjdata_fallen(self.robot, self.data, self.home_torso_z, fall_height, fall_up_z)

    def capture(self) -> None:
        """One video frame of the current state (with `video_size`; else nothing)."""
        if self.renderer is not None:
            from spotter.render import render_frame

            self.frames.append(render_frame(self.model, self.data, self.robot.height, renderer=self.renderer))

    def open_viewer(self) -> None:
        """MuJoCo's passive viewer on the simulation (`sync_viewer` shows each step)."""
        from mujoco import viewer as mj_viewer

        try:
            self.viewer = mj_viewer.launch_passive(self.model, self.data)
        except Exception as err:
            raise SpotterError(f"cannot open MuJoCo's viewer (no display?): {str(err).splitlines()[0]}") from None

    def sync_viewer(self) -> bool:
        """Show the current state in the viewer, where one is open; False once its window was closed."""
        if self.viewer is None:
            return True
        if not self.viewer.is_running():
            return False
        self.viewer.sync()
        return True

    def record(self, time_s: float, survived: bool) -> dict[str, float]:
        """The episode as `spotter eval` records each of its own (`spotter.gait.mjdata_episode`)."""
        return mjdata_episode(self.gait, self.robot, self.data, self.start_xy, self.path, time_s, survived)
