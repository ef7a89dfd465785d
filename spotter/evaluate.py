"""Unassisted evaluation of a policy with each skill's success criteria (always without the assistive force).

Walk: fall rate, mean forward speed (net displacement, not stepping in place) against the command, lateral and
yaw drift, net distance over path length, the contact pattern and the gait figures of `spotter.gait` (step
frequency, single support, foot slip, swing clearance, cost of transport, high-frequency share, leg torque and
the share of the leg servos' time at their torque limit).
An episode succeeds when it is a gait (`spotter.gait.walk_criteria`): no fall, speed within 25 % of the
command, a natural step frequency, feet that do not slide, swings that clear the floor.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict

from spotter.assist import AssistConfig
from spotter.gait import GaitRecorder, cadence_band, walk_criteria
from spotter.robots import Robot
from spotter.robustness import NoiseConfig, RobustnessConfig
from spotter.rollout import policy_steps
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import TaskConfig
from spotter.skills.flight import APEX_TOLERANCE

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
        walk_metrics(ep, command, robot.base_height)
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
            f"{result['steps_per_s']:.2f} steps/s, slip {result['foot_slip_m_per_s']:.3f} m/s"
            + (f"; not a gait: {', '.join(result['failed'])}" if result.get("failed") else "")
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
    gait = GaitRecorder(n, dt, env.robot.leg_mask, env.state.foot_pos[0, :, 2], env.robot.torque_limit)
    yaw = np.zeros(n)
    flights, apex, yaw_air, flight_yaw = np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n), np.zeros(n)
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
        flights[live] = f.flights[live]
        apex[live] = np.maximum(apex[live], np.where(f.airborne, f.rise, 0.0)[live])
        yaw_air[live] = f.yaw_in_air[live]
        flight_yaw[live] = f.max_flight_yaw[live]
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
        "since_landing": since_landing,
    }


def finite_mean(x: np.ndarray, mask: np.ndarray | None = None) -> float | None:
    """Mean of the finite entries of `x` (those under `mask`); None when there are none."""
    x = np.asarray(x, dtype=float) if mask is None else np.asarray(x, dtype=float)[mask]
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if len(x) else None


def walk_metrics(ep: dict[str, np.ndarray], command: tuple[float, ...], leg_length: float) -> dict:
    """An evaluation's walk figures from per-episode arrays (`_rollout`, `spotter play`, the baseline harness):
    means over the episodes, the success criteria by name (`criteria`, on the means; `failed` names the unmet
    ones) and the share of episodes meeting every criterion (`success_rate`)."""
    vx_cmd, _, wz_cmd = (list(command) + [0.0, 0.0, 0.0])[:3]
    t = np.maximum(ep["time"], 1e-6)
    speed = ep["dx"] / t  # net forward speed [m/s]
    net = np.hypot(ep["dx"], ep["dy"])
    surv = ep["survived"]
    per_episode = [
        walk_criteria(
            {
                "survived": surv[i],
                "speed": speed[i],
                "steps_per_s": ep["steps_per_s"][i],
                "slip": ep["slip"][i],
                "clearance": ep["clearance"][i],
            },
            vx_cmd,
            leg_length,
        )
        for i in range(len(surv))
    ]
    success = np.array([all(c.values()) for c in per_episode])

    # a gait is judged on the episodes that walked to the end (a fall's last second is not a gait)
    on = surv if surv.any() else np.ones_like(surv)
    speed_mean = finite_mean(speed, on)
    figures = {
        "steps_per_s": finite_mean(ep["steps_per_s"], on),
        "single_support_s": finite_mean(ep["single_support_s"], on),
        "foot_slip_m_per_s": finite_mean(ep["slip"], on),
        "swing_clearance_m": finite_mean(ep["clearance"], on),
        "cost_of_transport": finite_mean(ep["cost_of_transport"], on),
        "high_freq_share": finite_mean(ep["high_freq_share"], on),
        "leg_torque_norm_nm": finite_mean(ep["leg_torque_norm"], on),
        "leg_torque_saturated_share": finite_mean(ep["torque_saturated"], on),
    }
    fall_rate = float(1.0 - surv.mean())
    criteria = walk_criteria(
        {
            "survived": None,
            "speed": speed_mean,
            "steps_per_s": figures["steps_per_s"],
            "slip": figures["foot_slip_m_per_s"],
            "clearance": figures["swing_clearance_m"],
        },
        vx_cmd,
        leg_length,
        fall_rate=fall_rate,
    )
    slip, clearance = figures["foot_slip_m_per_s"], figures["swing_clearance_m"]
    return {
        "command": [float(c) for c in command],
        "fall_rate": fall_rate,
        "success_rate": float(success.mean()),
        "criteria": criteria,
        "failed": [name for name, ok in criteria.items() if not ok],
        "criteria_share": {k: float(np.mean([c[k] for c in per_episode])) for k in criteria},
        "speed_cmd": float(vx_cmd),
        "speed_mean": speed_mean,
        "speed_mean_all": finite_mean(speed),
        "speed_error_rel": abs(speed_mean - vx_cmd) / abs(vx_cmd) if (vx_cmd and surv.any()) else None,
        "lateral_drift_m_per_s": finite_mean(np.abs(ep["dy"]) / t),
        "yaw_drift_rad": finite_mean(np.abs(ep["yaw"] - wz_cmd * t)),
        **figures,
        "foot_slip_share": slip / abs(speed_mean) if slip is not None and speed_mean else None,
        "swing_clearance_share": clearance / leg_length if clearance is not None else None,
        "step_frequency_band": list(cadence_band(leg_length)),
        "net_over_path": finite_mean(net / np.maximum(ep["path"], 1e-6)),
        "single_support": finite_mean(ep["single"]),
        "double_support": finite_mean(ep["double"]),
        "flight": finite_mean(ep["flight"]),
        "mean_survival_s": finite_mean(ep["time"]),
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
    apex_ok = np.abs(ep["apex"] - rise_cmd) <= APEX_TOLERANCE * rise_cmd
    out = {
        "command": [float(c) for c in command],
        "fall_rate": float(1.0 - surv.mean()),
        "flight_rate": float(flew.mean()),
        "apex_rise_mean_m": float(ep["apex"][flew].mean()) if flew.any() else 0.0,
        "apex_rise_cmd_m": rise_cmd,
        "flights_mean": float(ep["flights"].mean()),
        "mean_survival_s": float(ep["time"].mean()),
        # the chatter of the joint targets and the torque it costs (the walk's figures, on every skill)
        "high_freq_share": finite_mean(ep["high_freq_share"]),
        "leg_torque_norm_nm": float(ep["leg_torque_norm"].mean()),
        "leg_torque_saturated_share": finite_mean(ep["torque_saturated"]),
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
        if skill != "spin_jump_continuous":
            # the turn summed over the flights counts five 36-degree hops as a 180-degree rotation jump; these say
            # whether one flight made the turn (the largest turn of a single flight, towards the command)
            one_flight = np.sign(turn) * ep["max_flight_yaw"]
            out |= {
                "largest_flight_turn_deg": float(np.degrees(one_flight[flew].mean())) if flew.any() else None,
                "one_flight_success_rate": float((success & (np.abs(one_flight - abs(turn)) <= yaw_tolerance)).mean()),
            }
    out["success_rate"] = float(success.mean())
    return out
