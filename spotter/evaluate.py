"""Unassisted evaluation of a policy with its skill's success criteria (always without the assistive force).

The rollout records per-episode arrays (survival, displacement, the gait recorder's figures, the flight
bookkeeping); the skill (`spotter.skills.Skill`) says how long an episode lasts and turns the arrays into its
figures and success rate: the walk's gait criteria (`spotter.skills.walk`), the jumps' flights and landings
(`spotter.skills.jump`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict

from spotter.assist import AssistConfig
from spotter.gait import GaitRecorder
from spotter.robots import Robot
from spotter.robustness import NoiseConfig, RobustnessConfig
from spotter.rollout import policy_steps
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import TaskConfig, skill_named
from spotter.skills.walk import walk_metrics  # noqa: F401 (the baseline harness's walk figures import it from here)

Policy = Callable[[TensorDict], torch.Tensor]
MAX_BATCH = 64


def fixed_command_task(task: TaskConfig, command: tuple[float, ...]) -> TaskConfig:
    if len(command) != len(task.command_names):
        raise ValueError(
            f"{task.name} takes {len(task.command_names)} command values "
            f"({', '.join(task.command_names)}), got {len(command)}"
        )
    # the kernel widths stay those of the training range: the policy sees each command over its width, and a
    # fixed range's span would be 0 (floored at 0.05): atlas's jump command looked 2.5 times larger than in
    # training, and every atlas evaluation fell
    return replace(
        task,
        command_low=tuple(command),
        command_high=tuple(command),
        standing_fraction=0.0,
        # the command stays; a skill in rounds (`restart_each_command`) still starts its rounds
        command_resample_s=task.command_resample_s if task.restart_each_command else 1e9,
        tracking_widths=tuple(float(w) for w in task.command_scale()),
    )


def unassisted_env(
    robot: Robot, task: TaskConfig, command: tuple[float, ...], duration_s: float, num_envs: int = 1, **env_cfg
) -> SpotterEnv:
    """Environments without the assistive force at a fixed command, episodes a second longer than `duration_s`
    (so no time-out ends a rollout of that length)."""
    fixed = replace(fixed_command_task(task, command), episode_length_s=duration_s + 1.0)
    return SpotterEnv(robot, fixed, EnvConfig(num_envs=num_envs, **env_cfg), assist=AssistConfig(mode="none"))


def evaluate(
    policy: Policy,
    robot: Robot,
    task: TaskConfig,
    command: tuple[float, ...],
    episodes: int = 32,
    duration_s: float | None = None,
    seed: int = 12345,
    env_overrides: dict | None = None,
    initial_noise_deg: float = 1.0,
) -> dict:
    """Run `episodes` unassisted episodes of `duration_s` (default: the skill's, `default_duration`) at a fixed
    command; return the skill's metrics."""
    skill = skill_named(task.name)
    duration_s = skill.eval_seconds(task.episode_length_s) if duration_s is None else duration_s
    overrides = dict(env_overrides or {})
    overrides["robustness"] = with_initial_noise(overrides.get("robustness"), initial_noise_deg)
    ep = rollout_episodes(policy, robot, task, command, episodes, duration_s, seed, overrides)
    metrics = skill.metrics(ep, command, robot.base_height)
    initial = overrides["robustness"].noise
    return metrics | {
        "skill": task.name,
        "robot": robot.name,
        "episodes": int(episodes),
        "duration_s": duration_s,
        "initial_joint_noise_deg": float(np.degrees(initial.level * initial.initial_joint_std))
        if initial.enabled
        else 0.0,
    }


def rollout_episodes(
    policy: Policy,
    robot: Robot,
    task: TaskConfig,
    command: tuple[float, ...],
    episodes: int,
    duration_s: float,
    seed: int = 12345,
    env_overrides: dict | None = None,
) -> dict[str, np.ndarray]:
    """Per-episode arrays (net displacement `dx`, `survived`, `slip`, the gait figures, ...) of `episodes`
    unassisted episodes at a fixed command, in batches of at most `MAX_BATCH` environments."""
    per_episode: list[dict[str, np.ndarray]] = []
    done_episodes = 0
    while done_episodes < episodes:
        n = min(MAX_BATCH, episodes - done_episodes)
        env = unassisted_env(robot, task, command, duration_s, n, seed=seed + done_episodes, **(env_overrides or {}))
        per_episode.append(_rollout(policy, env, duration_s))
        done_episodes += n
    return {k: np.concatenate([b[k] for b in per_episode]) for k in per_episode[0]}


def with_initial_noise(robustness: RobustnessConfig | None, deg: float) -> RobustnessConfig:
    """Without observation noise, each episode still starts from the home pose with N(0, deg) on every joint:
    an evaluation without any randomness runs the same episode N times."""
    r = robustness or RobustnessConfig()
    if r.noise.enabled or deg <= 0:
        return r
    return replace(r, noise=NoiseConfig(enabled=True, initial_joint_std=np.radians(deg), initial_only=True))


def default_duration(task: TaskConfig) -> float:
    """Seconds per evaluation episode, the skill's (20 s of walking, a jump's training episode)."""
    return skill_named(task.name).eval_seconds(task.episode_length_s)


def summary_line(result: dict) -> str:
    """One line of an evaluation's headline metrics (progress output of the periodic evaluations)."""
    head = f"fall {result['fall_rate']:.0%}, success {result['success_rate']:.0%}"
    return f"{head}, {skill_named(result['skill']).headline(result)}"


def _rollout(policy: Policy, env: SpotterEnv, duration_s: float) -> dict[str, np.ndarray]:
    n, steps, dt = env.num_envs, int(round(duration_s / env.dt)), env.dt
    alive = np.ones(n, dtype=bool)
    fall_time = np.full(n, duration_s)
    start_xy = env.sim.qpos[:, :2].copy()
    last_xy = start_xy.copy()
    end_xy = start_xy.copy()
    path = np.zeros(n)
    gait = GaitRecorder(n, dt, env.robot.leg_mask, env.state.foot_pos[0, :, 2], env.robot.torque_limit)
    yaw = np.zeros(n)
    flights, apex, yaw_air, flight_yaw = np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n), np.zeros(n)
    rounds = np.ones(n, dtype=np.int64)
    since_landing = np.full(n, np.inf)
    for k, done, extras in policy_steps(policy, env, steps):
        s = env.state  # note: for an env that just ended, this is already its reset state
        ended = done & alive
        fall_time[ended & extras["fallen"]] = (k + 1) * dt
        fell_or_diverged = ended & (extras["fallen"] | extras["diverged"])
        live = alive & ~ended
        xy = env.sim.qpos[:, :2]
        path[live] += np.linalg.norm(xy[live] - last_xy[live], axis=1)
        last_xy[live] = xy[live]
        end_xy[live] = xy[live]
        gait.record(live, s.foot_contact, s.foot_pos, s.foot_linvel, s.torque, s.joint_vel, env.target)
        yaw[live] = s.euler[live, 2]
        f = env.flight
        flights[live] = f.episode_flights[live]
        apex[live] = np.maximum(apex[live], np.where(f.airborne, f.rise, 0.0)[live])
        yaw_air[live] = f.episode_yaw_in_air[live]
        larger = live & (np.abs(f.max_flight_yaw) > np.abs(flight_yaw))  # the round's, over the episode's rounds
        flight_yaw[larger] = f.max_flight_yaw[larger]
        if k + 1 < steps:  # a round begun at the rollout's last step has had no time (4 rounds in 4 rounds' time)
            rounds[live] = f.rounds[live]
        since_landing[live] = f.since_landing[live]
        alive &= ~fell_or_diverged
        alive &= ~ended
    survived = fall_time >= duration_s
    time_up = np.where(survived, duration_s, fall_time)
    dx = end_xy[:, 0] - start_xy[:, 0]
    return gait.metrics(dx / np.maximum(time_up, 1e-6), env.robot.weight) | {
        "survived": survived,
        "time": time_up,
        "dx": dx,
        "dy": end_xy[:, 1] - start_xy[:, 1],
        "path": path,
        "yaw": yaw,
        "flights": flights,
        "apex": apex,
        "yaw_in_air": yaw_air,
        "max_flight_yaw": flight_yaw,
        "rounds": rounds,
        "since_landing": since_landing,
    }
