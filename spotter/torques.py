"""Joint torques of a controller: recording one unassisted episode, the averages the seed compares, and the
torque-over-time figure per joint group (the seed's Fig. 3, 11 and 13).

Averages over a torque log tau (T steps x n joints), in N m:
  norm  = mean over time of ||tau_t||_2 (the Euclidean norm of the joint torque vector);
  abs   = mean over time of sum_j |tau_t,j| (the sum-of-absolute-values variant);
each for all joints and for the leg joints only, and the legs' share norm_legs / norm_total; given the servos'
limits, also the share of the leg joints' time at their limit (`spotter.gait.at_torque_limit`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spotter.gait import at_torque_limit


@dataclass
class TorqueLog:
    time: np.ndarray  # (T,) [s]
    torque: np.ndarray  # (T, n) [N m], actuator forces of the simulated joints
    joint_names: list[str]
    leg_mask: np.ndarray  # (n,) bool
    airborne: np.ndarray | None = None  # (T,) bool: no foot on the floor (jumps)
    fell_at: float | None = None  # [s], None: stayed up

    def __post_init__(self) -> None:
        self.torque = np.asarray(self.torque, dtype=float).reshape(len(self.time), -1)
        if self.torque.shape[1] != len(self.joint_names) or len(self.leg_mask) != len(self.joint_names):
            raise ValueError(
                f"torque log has {self.torque.shape[1]} columns for {len(self.joint_names)} joint names "
                f"and a leg mask of {len(self.leg_mask)}"
            )


def torque_averages(log: TorqueLog, limit: np.ndarray | None = None) -> dict[str, float]:
    """The time means defined in the module docstring (N m); `limit` (n,) the servos' torque limits [N m] in the
    log's joint order, for `legs_saturated_share`."""
    tau, legs = log.torque, np.asarray(log.leg_mask, dtype=bool)
    if len(tau) == 0:
        raise ValueError("empty torque log")
    norm_total = float(np.linalg.norm(tau, axis=1).mean())
    norm_legs = float(np.linalg.norm(tau[:, legs], axis=1).mean()) if legs.any() else 0.0
    saturated = {}
    if limit is not None and legs.any():
        saturated = {"legs_saturated_share": float(at_torque_limit(tau[:, legs], np.asarray(limit)[legs]).mean())}
    return saturated | {
        "torque_norm_total": norm_total,
        "torque_norm_legs": norm_legs,
        "torque_abs_total": float(np.abs(tau).sum(axis=1).mean()),
        "torque_abs_legs": float(np.abs(tau[:, legs]).sum(axis=1).mean()),
        "legs_share": norm_legs / norm_total if norm_total > 0 else 0.0,
        "duration_s": float(log.time[-1] - log.time[0]) if len(log.time) > 1 else 0.0,
    }


def record_policy_torques(
    policy, robot, task, command: tuple[float, ...], duration_s: float, seed: int = 0
) -> TorqueLog:
    """One unassisted episode of a trained policy at a fixed command in the training environment."""
    from spotter.evaluate import unassisted_env
    from spotter.rollout import policy_steps

    env = unassisted_env(robot, task, command, duration_s, seed=seed)
    steps = int(round(duration_s / env.dt))
    times, torques, airborne, fell_at = [], [], [], None
    for k, done, extras in policy_steps(policy, env, steps):
        if done[0]:  # the state is already the reset one: stop before it
            if bool(extras["fallen"][0]) or bool(extras["diverged"][0]):
                fell_at = (k + 1) * env.dt
            break
        times.append((k + 1) * env.dt)
        torques.append(env.state.torque[0].copy())
        airborne.append(bool(env.flight.airborne[0]))
    return TorqueLog(
        np.array(times),
        np.array(torques).reshape(len(times), robot.model.nu),
        list(robot.joint_names),
        np.asarray(robot.leg_mask, dtype=bool),
        np.array(airborne, dtype=bool),
        fell_at,
    )


def plot_torques(logs: dict[str, TorqueLog], out: Path, title: str = "") -> Path:
    """One column per controller, one row per joint group (legs, upper body): every joint's torque over time,
    flight phases shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spotter.files import save_figure

    groups = [("legs", True), ("upper body", False)]
    groups = [(name, leg) for name, leg in groups if any((log.leg_mask == leg).any() for log in logs.values())]
    fig, axes = plt.subplots(
        len(groups), len(logs), figsize=(5.5 * len(logs), 3.0 * len(groups)), squeeze=False, sharex="col"
    )
    for col, (label, log) in enumerate(logs.items()):
        for row, (group, leg) in enumerate(groups):
            ax = axes[row, col]
            cols = np.flatnonzero(log.leg_mask == leg)
            for j in cols:
                ax.plot(log.time, log.torque[:, j], lw=0.8, label=log.joint_names[j])
            if log.airborne is not None and log.airborne.any():
                ax.fill_between(
                    log.time, 0, 1, where=log.airborne, transform=ax.get_xaxis_transform(), color="grey", alpha=0.2
                )
            if log.fell_at is not None:
                ax.axvline(log.fell_at, color="red", lw=1, ls="--")
            ax.set_title(f"{label}: {group}", fontsize=9)
            ax.set_ylabel("torque [N m]")
            if 0 < len(cols) <= 14:
                ax.legend(fontsize=6, ncol=2, loc="upper right")
        axes[-1, col].set_xlabel("time [s]" + (" (grey: in the air)" if log.airborne is not None else ""))
    fig.suptitle(title)
    fig.tight_layout()
    return save_figure(fig, out)
