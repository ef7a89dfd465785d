"""Unassisted evaluation of a policy with each skill's success criteria (always without the assistive force).

Walk: fall rate, mean forward speed (net displacement, not stepping in place) against the command, lateral and
yaw drift, foot slip, net distance over path length, and the contact pattern (steps per second, single and
double support). An episode succeeds when the robot does not fall, its forward speed is within
`speed_tolerance` of the command and it takes steps.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict

from spotter.assist import AssistConfig
from spotter.robots import Robot
from spotter.robustness import NoiseConfig, RobustnessConfig
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import TaskConfig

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
    # training, and every atlas evaluation fell (results/README.md, atlas jump round 16)
    return replace(
        task,
        command_low=tuple(command),
        command_high=tuple(command),
        standing_fraction=0.0,
        command_resample_s=1e9,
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
    speed_tolerance: float = 0.25,
    env_overrides: dict | None = None,
    initial_noise_deg: float = 1.0,
) -> dict:
    """Run `episodes` unassisted episodes of `duration_s` (default: the skill's, `default_duration`) at a fixed
    command; return the metrics."""
    duration_s = default_duration(task) if duration_s is None else duration_s
    overrides = dict(env_overrides or {})
    overrides["robustness"] = with_initial_noise(overrides.get("robustness"), initial_noise_deg)
    per_episode: list[dict[str, np.ndarray]] = []
    done_episodes = 0
    while done_episodes < episodes:
        n = min(MAX_BATCH, episodes - done_episodes)
        env = unassisted_env(robot, task, command, duration_s, n, seed=seed + done_episodes, **overrides)
        per_episode.append(_rollout(policy, env, duration_s))
        done_episodes += n
    ep = {k: np.concatenate([b[k] for b in per_episode]) for k in per_episode[0]}
    metrics = (
        _walk_metrics(ep, command, duration_s, speed_tolerance)
        if task.name.startswith("walk")
        else _jump_metrics(ep, task.name, command)
    )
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


def with_initial_noise(robustness: RobustnessConfig | None, deg: float) -> RobustnessConfig:
    """Without observation noise, each episode still starts from the home pose with N(0, deg) on every joint:
    an evaluation without any randomness runs the same episode N times."""
    r = robustness or RobustnessConfig()
    if r.noise.enabled or deg <= 0:
        return r
    return replace(r, noise=NoiseConfig(enabled=True, initial_joint_std=np.radians(deg), initial_only=True))


def default_duration(task: TaskConfig) -> float:
    """Seconds per evaluation episode: 20 s of walking (the targets' definition); a jump's training episode."""
    return 20.0 if task.name.startswith("walk") else float(task.episode_length_s)


def summary_line(result: dict) -> str:
    """One line of the skill's headline metrics (progress output of the periodic evaluations)."""
    head = f"fall {result['fall_rate']:.0%}, success {result['success_rate']:.0%}"
    if str(result.get("skill", "")).startswith("walk"):
        return (
            f"{head}, speed {result['speed_mean']:.3f} / {result['speed_cmd']:.3f} m/s, "
            f"{result['steps_per_s']:.2f} steps/s"
        )
    line = f"{head}, flights {result['flight_rate']:.0%}, apex {result['apex_rise_mean_m']:.3f} / {result['apex_rise_cmd_m']:.3f} m"
    if result.get("landed_yaw_error_deg") is not None:
        line += f", landed yaw error {result['landed_yaw_error_deg']:.0f} deg"
    return line


def _rollout(policy: Policy, env: SpotterEnv, duration_s: float) -> dict[str, np.ndarray]:
    n, steps, dt = env.num_envs, int(round(duration_s / env.dt)), env.dt
    alive = np.ones(n, dtype=bool)
    fall_time = np.full(n, duration_s)
    start_xy = env.sim.qpos[:, :2].copy()
    last_xy = start_xy.copy()
    end_xy = start_xy.copy()
    path = np.zeros(n)
    slip_sum, contact_steps = np.zeros(n), np.zeros(n)
    switches = np.zeros(n)
    single, double, flight = np.zeros(n), np.zeros(n), np.zeros(n)
    yaw = np.zeros(n)
    flights, apex, yaw_air = np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n)
    since_landing = np.full(n, np.inf)
    obs = env.get_observations()
    with torch.inference_mode():
        for k in range(steps):
            actions = policy(obs)[:, : env.num_actions]
            prev_contact = env.state.foot_contact
            obs, _, done, extras = env.step(actions)
            s = env.state  # note: for an env that just ended, this is already its reset state
            ended = done.numpy().astype(bool) & alive
            fall_time[ended & extras["fallen"]] = (k + 1) * dt
            fell_or_diverged = ended & (extras["fallen"] | extras["diverged"])
            live = alive & ~ended
            xy = env.sim.qpos[:, :2]
            path[live] += np.linalg.norm(xy[live] - last_xy[live], axis=1)
            last_xy[live] = xy[live]
            end_xy[live] = xy[live]
            contact = s.foot_contact
            nc = contact.sum(axis=1)
            single[live] += nc[live] == 1
            double[live] += nc[live] == 2
            flight[live] += nc[live] == 0
            switches[live] += (contact[live] != prev_contact[live]).sum(axis=1)
            v_tan = np.linalg.norm(s.foot_linvel[:, :, :2], axis=2) * contact
            slip_sum[live] += v_tan[live].sum(axis=1)
            contact_steps[live] += nc[live]
            yaw[live] = s.euler[live, 2]
            f = env.flight
            flights[live] = f.flights[live]
            apex[live] = np.maximum(apex[live], np.where(f.airborne, f.rise, 0.0)[live])
            yaw_air[live] = f.yaw_in_air[live]
            since_landing[live] = f.since_landing[live]
            alive &= ~fell_or_diverged
            alive &= ~ended
    survived = fall_time >= duration_s
    time_up = np.where(survived, duration_s, fall_time)
    return {
        "survived": survived,
        "time": time_up,
        "dx": end_xy[:, 0] - start_xy[:, 0],
        "dy": end_xy[:, 1] - start_xy[:, 1],
        "path": path,
        "yaw": yaw,
        "slip": slip_sum / np.maximum(contact_steps, 1),
        "switches": switches,
        "single": single / np.maximum(1, time_up / dt),
        "double": double / np.maximum(1, time_up / dt),
        "flight": flight / np.maximum(1, time_up / dt),
        "flights": flights,
        "apex": apex,
        "yaw_in_air": yaw_air,
        "since_landing": since_landing,
    }


def _walk_metrics(ep: dict[str, np.ndarray], command: tuple[float, ...], duration_s: float, tol: float) -> dict:
    vx_cmd, vy_cmd, wz_cmd = (list(command) + [0.0, 0.0, 0.0])[:3]
    t = np.maximum(ep["time"], 1e-6)
    speed = ep["dx"] / t  # net forward speed [m/s]
    steps_per_s = ep["switches"] / 2.0 / t  # one step = lift-off + touch-down of a foot
    net = np.hypot(ep["dx"], ep["dy"])
    ok_speed = np.abs(speed - vx_cmd) <= tol * max(abs(vx_cmd), 1e-3) if vx_cmd != 0 else np.abs(speed) < 0.05
    stepping = steps_per_s >= 0.5 if vx_cmd != 0 else np.ones_like(speed, dtype=bool)
    success = ep["survived"] & ok_speed & stepping
    surv = ep["survived"]

    def mean(x: np.ndarray, mask: np.ndarray | None = None) -> float:
        x = x if mask is None else x[mask]
        return float(np.mean(x)) if len(x) else float("nan")

    return {
        "command": [float(c) for c in command],
        "fall_rate": float(1.0 - surv.mean()),
        "success_rate": float(success.mean()),
        "speed_cmd": float(vx_cmd),
        "speed_mean": mean(speed, surv) if surv.any() else mean(speed),
        "speed_mean_all": mean(speed),
        "speed_error_rel": abs(mean(speed, surv) - vx_cmd) / abs(vx_cmd) if (vx_cmd and surv.any()) else None,
        "lateral_drift_m_per_s": mean(np.abs(ep["dy"]) / t),
        "yaw_drift_rad": mean(np.abs(ep["yaw"] - wz_cmd * t)),
        "foot_slip_m_per_s": mean(ep["slip"]),
        "net_over_path": mean(net / np.maximum(ep["path"], 1e-6)),
        "steps_per_s": mean(steps_per_s),
        "single_support": mean(ep["single"]),
        "double_support": mean(ep["double"]),
        "flight": mean(ep["flight"]),
        "mean_survival_s": mean(ep["time"]),
    }


def _jump_metrics(
    ep: dict[str, np.ndarray],
    skill: str,
    command: tuple[float, ...],
    yaw_tolerance: float = np.radians(20.0),
    stand_after_s: float = 2.0,
) -> dict:
    """Jump: success = a flight with apex rise within 50 % of the command, then standing >= 2 s after landing.
    Spin jumps: success = a flight, landed yaw within 20 degrees of the command, standing >= 2 s after."""
    surv = ep["survived"]
    flew = ep["flights"] > 0
    stood = surv & (ep["since_landing"] >= stand_after_s)
    rise_cmd = float(command[0])
    apex_ok = np.abs(ep["apex"] - rise_cmd) <= 0.5 * rise_cmd
    out = {
        "command": [float(c) for c in command],
        "fall_rate": float(1.0 - surv.mean()),
        "flight_rate": float(flew.mean()),
        "apex_rise_mean_m": float(ep["apex"][flew].mean()) if flew.any() else 0.0,
        "apex_rise_cmd_m": rise_cmd,
        "flights_mean": float(ep["flights"].mean()),
        "mean_survival_s": float(ep["time"].mean()),
    }
    if skill == "jump":
        success = flew & apex_ok & stood
    else:
        turn = float(command[1])
        target = turn * (np.maximum(ep["flights"], 1) if skill == "spin_jump_continuous" else 1.0)
        yaw_err = np.abs(ep["yaw_in_air"] - target)
        success = flew & (yaw_err <= yaw_tolerance) & stood
        out |= {
            "turn_cmd_rad": turn,
            "landed_yaw_error_deg": float(np.degrees(yaw_err[flew].mean())) if flew.any() else None,
            "yaw_in_air_mean_deg": float(np.degrees(ep["yaw_in_air"].mean())),
        }
    out["success_rate"] = float(success.mean())
    return out
