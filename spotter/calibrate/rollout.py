"""One calibration candidate: simulate the log's experiment with candidate parameters; the seed's loss.

Both modes assume what `spotter baseline walk --log` records and the seed's procedure implies: the log starts
with the robot standing still in its home pose, and row k is the state one control step after command k.
- `controller`: the capture-point controller runs closed loop on the candidate simulator, following the log's
  commands (the seed's eq. 10 setting: the same controller with the same commands);
- `replay`: the logged joint targets are sent open loop (needs `target_*` columns).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import mujoco
import numpy as np

from spotter.calibrate.joint_log import JointLog
from spotter.robots import Robot
from spotter.robots.robot import home_data
from spotter.robustness import with_params

MODES = ("controller", "replay")


@dataclass
class Problem:
    robot: Robot
    log: JointLog
    mode: str = "controller"
    window: np.ndarray | None = None  # row mask of the loss window (None: every row)
    fixed: dict[str, float] | None = None  # parameters held at these values (not calibrated)

    def __post_init__(self) -> None:
        if self.window is None:
            self.window = np.ones(len(self.log.time), dtype=bool)


def simulate(problem: Problem, params: dict[str, float]) -> np.ndarray:
    """Simulated joint positions (T, nu) at the log's rows up to the window's end (NaN after it, and from a
    diverged step on)."""
    values = {**(problem.fixed or {}), **params}
    latency = int(round(values.pop("latency_steps", 0)))
    robot, log = problem.robot, problem.log
    steps = int(np.flatnonzero(problem.window)[-1]) + 1  # nothing after the window's last row matters
    q = np.full((len(log.time), robot.nu), np.nan)
    if problem.mode == "controller":
        from spotter.baseline.simulate import walk

        result = walk(
            robot,
            0.0,
            steps * robot.control_dt,
            sim_params=values,
            latency_steps=latency,
            commands=log.commands[:steps],
            stop_on_fall=False,
            record=True,
        )
        table = result.table[:, 1 : 1 + robot.nu]
        q[: len(table)] = table
    else:
        q[:steps] = replay(robot, log.targets[:steps], values, latency)
    bad = ~np.isfinite(q[:steps]).all(axis=1)
    if bad.any():
        q[int(np.flatnonzero(bad)[0]) :] = np.nan
    return q


def replay(robot: Robot, targets: np.ndarray, params: dict[str, float], latency: int) -> np.ndarray:
    """Open loop: target row k goes to the servos `latency` control steps after step k."""
    m = with_params(robot, params)
    d = home_data(m)
    pending = deque([d.ctrl.copy()] * latency)
    q = np.empty((len(targets), robot.nu))
    for k, target in enumerate(targets):
        pending.append(target)
        d.ctrl[:] = pending.popleft()
        mujoco.mj_step(m, d, nstep=robot.config.substeps)
        if not np.isfinite(d.qpos).all():
            q[k:] = np.nan
            break
        q[k] = d.qpos[robot.qpos_adr]
    return q


def loss(problem: Problem, q_sim: np.ndarray) -> float:
    """The seed's eq. 10 over the window: sum_t |q_sim(t) - q_real(t)| (Euclidean norm over the joints, rad).
    A diverged simulation scores as if every joint were off by pi at every remaining row."""
    w = problem.window
    err = np.linalg.norm(q_sim[w] - problem.log.q[w], axis=1)
    err[~np.isfinite(err)] = np.pi * np.sqrt(problem.robot.nu)
    return float(err.sum())


def evaluate(problem: Problem, params: dict[str, float]) -> float:
    return loss(problem, simulate(problem, params))
