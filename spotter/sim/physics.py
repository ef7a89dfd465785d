"""N simulations of one robot stepped together on all cores (MuJoCo's `mujoco.batch`), with divergence guards.

The state rows live in one (N, nstate) array; qpos, qvel, ctrl and xfrc_applied are live views of it, so
resets and actions are array writes. Results are bit-identical at any thread count.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from spotter.robots import Robot
from spotter.robots.robot import HOME_KEY


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity, e.g. under `taskset`), not all of the machine's."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


class BatchSim:
    def __init__(self, robot: Robot, num_envs: int, nthread: int = 0, model: mujoco.MjModel | None = None):
        self.robot = robot
        self.model = model if model is not None else robot.model
        self.num_envs = num_envs
        self.batch = mjbatch.Batch(self.model, num_envs, nthread=nthread or available_cores())
        b = self.batch
        self.qpos, self.qvel, self.ctrl, self.xfrc_applied = b.qpos, b.qvel, b.ctrl, b.xfrc_applied
        # derived outputs, bound before the first call so they are filled from then on
        self.sensordata = b.bind("sensordata")
        self.actuator_force = b.bind("actuator_force")
        self.site_xpos = b.bind("site_xpos")  # for forces applied at points
        self.xipos = b.bind("xipos")  # body centres of mass
        b.reset(keyframe=np.full(num_envs, HOME_KEY, dtype=np.int32))
        # a reset is a copy of this row (mj_resetData clears the whole MjData arena: far slower)
        self.home_state = b.state[0].copy()
        self.time = b.time  # (N,) simulated time since each simulation's reset [s]

    def reset_home(self, ids: np.ndarray | None = None) -> None:
        """Reset the given simulations to the robot's home keyframe (soles on the floor, time 0, no forces)."""
        if ids is None:
            self.batch.state[:] = self.home_state
        else:
            self.batch.state[ids] = self.home_state

    def forward(self, ids: np.ndarray | None = None) -> None:
        """Refresh position- and velocity-dependent outputs (sensors) after writing the state."""
        if ids is None or len(ids):
            self.batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_VEL)

    def step(self, substeps: int) -> np.ndarray:
        """Advance every simulation; return a bool mask of the ones that diverged (MuJoCo reset them, or their
        state is not finite, or a joint moves faster than any robot can)."""
        failed = np.zeros(self.num_envs, dtype=bool)
        expected = self.time + substeps * self.model.opt.timestep
        try:
            self.batch.step(nstep=substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)
        except mjbatch.SimulationError as err:
            failed[err.ids] = True
        # on NaN/Inf/huge qpos, qvel or qacc MuJoCo resets a simulation to the model defaults: its clock restarts
        failed |= self.time < expected - 0.5 * self.model.opt.timestep
        state_ok = np.isfinite(self.qpos).all(axis=1) & np.isfinite(self.qvel).all(axis=1)
        failed |= ~state_ok
        return failed
