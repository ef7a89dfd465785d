"""`spotter bench`: the physics ceiling against the full environment, per robot, on the machine at hand.

env_sps: `SpotterEnv.step` with random actions (falls and resets included), control steps per second summed
over environments. ceiling_sps: the same model stepped by `mujoco.batch` alone on all cores, at the same
substeps, from the very states and joint targets the environment produced (recorded in an untimed pass and
replayed), with no observation, reward or reset logic: the difference is the environment's own cost.
standing_sps: the same N robots stepped alone in their home pose, for reference. On the mujoco backend the
environment and the ceiling are timed in `rounds` alternating rounds of `seconds / rounds` each (medians).

backend="warp" (MuJoCo Warp, on `device`): the environment runs on `WarpSim`, and the ceiling is `WarpSim.step`
alone (its divergence checks included) replaying the recorded state rows, since
mujoco.batch is not what that environment steps; the JSON's "ceiling" key and the table say which was timed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import mujoco
import numpy as np
import torch

from spotter.robots import Robot, load_robot
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.sim.physics import BatchSim


@dataclass
class BenchResult:
    robot: str
    num_envs: int
    ceiling_sps: float
    env_sps: float
    standing_sps: float
    backend: str = "mujoco"
    device: str = "cpu"

    @property
    def ceiling(self) -> str:
        """What ceiling_sps timed."""
        if self.backend == "warp":
            return f"WarpSim.step on Warp's {self.device} device, replaying recorded state rows"
        return "mujoco.batch replaying recorded state rows"

    @property
    def ratio(self) -> float:
        return self.env_sps / self.ceiling_sps

    def as_dict(self) -> dict:
        return {
            "robot": self.robot,
            "num_envs": self.num_envs,
            "ceiling_sps": round(self.ceiling_sps, 1),
            "env_sps": round(self.env_sps, 1),
            "ratio": round(self.ratio, 3),
            "standing_sps": round(self.standing_sps, 1),
            "backend": self.backend,
            "device": self.device,
            "ceiling": self.ceiling,
        }


def _timed_loop(step, seconds: float, warmup: int = 5) -> float:
    """Calls per second of `step` over about `seconds` of wall time."""
    for _ in range(warmup):
        step()
    calls, start = 0, time.perf_counter()
    while True:
        step()
        calls += 1
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return calls / elapsed


def bench_robot(
    robot: Robot | str,
    num_envs: int = 64,
    seconds: float = 3.0,
    nthread: int = 0,
    skill: str = "walk",
    env_cfg_overrides: dict | None = None,
    seed: int = 0,
    replay_steps: int = 200,
    warmup_steps: int = 250,
    backend: str = "mujoco",
    device: str = "auto",
    rounds: int = 3,
) -> BenchResult:
    if isinstance(robot, str):
        robot = load_robot(robot)
    substeps = robot.config.substeps
    cfg = EnvConfig(
        num_envs=num_envs, nthread=nthread, seed=seed, backend=backend, device=device, **(env_cfg_overrides or {})
    )
    from spotter.config.run import preset_task

    env = SpotterEnv(robot, preset_task(skill, robot), cfg)
    gen = torch.Generator().manual_seed(seed)
    # on the environment's device (Warp's GPU): the policy's actions are there too
    actions = [0.3 * torch.randn(num_envs, env.num_actions, generator=gen).to(env.device) for _ in range(64)]
    counter = iter(range(10**12))

    def env_step() -> None:
        env.step(actions[next(counter) % len(actions)])

    for _ in range(warmup_steps):  # past the synchronised first falls, into a steady mix of episodes
        env_step()
    # untimed pass: record the state rows (state, targets, applied forces) the physics starts each step from
    recorded: list = []
    physics_step = env.sim.step
    warp = backend == "warp"

    def recording_step(n: int) -> np.ndarray:
        recorded.append(env.sim.get_state() if warp else env.sim.batch.state.copy())
        return physics_step(n)

    env.sim.step = recording_step  # type: ignore[method-assign]
    for _ in range(replay_steps):
        env_step()
    env.sim.step = physics_step  # type: ignore[method-assign]

    if warp:
        env_rate = _timed_loop(env_step, seconds) * num_envs
        return _bench_warp_ceiling(env, recorded, env_rate, seconds)
    replay = BatchSim(robot, num_envs, nthread=nthread)
    dr = env.robust.dr
    if dr is not None:  # the same per-simulation model parameters as the environment's
        for field_name, values in dr.fields.items():
            replay.batch.expand(field_name)[:] = values
        replay.batch.set_const()
    rows = iter(range(10**12))

    def replay_step() -> None:
        replay.batch.state[:] = recorded[next(rows) % len(recorded)]
        replay.batch.step(nstep=substeps, stage=mujoco.mjtStage.mjSTAGE_VEL)

    # the two timed in alternating rounds, so that a slow spell of the machine (another process, the clock)
    # weighs on both alike; the medians of the rounds
    env_rates, ceilings = [], []
    for _ in range(rounds):
        env_rates.append(_timed_loop(env_step, seconds / rounds) * num_envs)
        ceilings.append(_timed_loop(replay_step, seconds / rounds) * num_envs)
    env_rate, ceiling = float(np.median(env_rates)), float(np.median(ceilings))
    replay.reset_home()
    replay.ctrl[:] = robot.home_joint_pos
    standing = _timed_loop(lambda: replay.batch.step(nstep=substeps), seconds) * num_envs
    return BenchResult(robot.name, num_envs, ceiling, env_rate, standing)


def _bench_warp_ceiling(env: SpotterEnv, recorded: list, env_rate: float, seconds: float) -> BenchResult:
    """The warp backend's ceiling: WarpSim.step alone from the recorded rows, then standing at home."""
    from spotter.sim.warp_physics import WarpSim

    robot, n, substeps = env.robot, env.num_envs, env.substeps
    replay = WarpSim(robot, n, device=env.sim.device)
    rows = iter(range(10**12))

    def replay_step() -> None:
        replay.set_state(recorded[next(rows) % len(recorded)])
        replay.step(substeps)

    ceiling = _timed_loop(replay_step, seconds) * n
    replay.reset_home()
    replay.ctrl[:] = torch.as_tensor(robot.home_joint_pos, device=replay.torch_device)
    standing = _timed_loop(lambda: replay.step(substeps), seconds) * n
    return BenchResult(robot.name, n, ceiling, env_rate, standing, backend="warp", device=replay.device)


def format_table(results: list[BenchResult]) -> str:
    lines = [
        f"{'robot':<8} {'envs':>5} {'ceiling steps/s':>16} {'env steps/s':>12} {'ratio':>6} {'standing steps/s':>17}"
    ]
    for r in results:
        lines.append(
            f"{r.robot:<8} {r.num_envs:>5} {r.ceiling_sps:>16,.0f} {r.env_sps:>12,.0f} {r.ratio:>6.2f} "
            f"{r.standing_sps:>17,.0f}"
        )
    lines += sorted({f"ceiling ({r.backend}): {r.ceiling}" for r in results if r.backend != "mujoco"})
    return "\n".join(lines)
