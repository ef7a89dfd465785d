"""PNGs of a calibration: the loss over evaluations, and q_sim against q_real before and after."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from spotter.files import save_figure  # noqa: E402


def plot_loss(losses: list[float], path: Path, method: str, searched: int) -> Path:
    """Each evaluation's loss and the best so far; evaluations after `searched` are the sensitivity probes."""
    fig, ax = plt.subplots(figsize=(7, 4))
    x = np.arange(1, len(losses) + 1)
    ax.scatter(x[:searched], losses[:searched], s=8, color="tab:blue", label=f"{method} candidates")
    if len(losses) > searched:
        ax.scatter(x[searched:], losses[searched:], s=8, color="tab:gray", label="sensitivity probes")
    ax.plot(x[:searched], np.minimum.accumulate(losses[:searched]), color="tab:red", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("loss  sum_t |q_sim - q_real|  [rad]")
    ax.set_title("calibration loss (seed eq. 10)")
    ax.legend()
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def main_leg_joints(q: np.ndarray, names: list[str], leg_mask: np.ndarray, count: int = 4) -> list[int]:
    """The leg joints that move most in the log (their standard deviation), in actuator order."""
    legs = np.flatnonzero(leg_mask)
    moving = legs[np.argsort(-q[:, legs].std(axis=0))[:count]]
    return sorted(int(i) for i in moving)


def plot_joints(
    time: np.ndarray,
    q_real: np.ndarray,
    q_before: np.ndarray,
    q_after: np.ndarray,
    joints: list[int],
    names: list[str],
    path: Path,
) -> Path:
    fig, axes = plt.subplots(len(joints), 1, figsize=(8, 2.0 * len(joints)), sharex=True, squeeze=False)
    for ax, j in zip(axes[:, 0], joints):
        ax.plot(time, np.degrees(q_real[:, j]), color="black", lw=1.2, label="log (real)")
        ax.plot(time, np.degrees(q_before[:, j]), color="tab:orange", lw=1.0, ls="--", label="sim, nominal")
        ax.plot(time, np.degrees(q_after[:, j]), color="tab:blue", lw=1.0, label="sim, calibrated")
        ax.set_ylabel(f"{names[j]}\n[deg]", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, ncol=3, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle("joint positions: log against simulation before and after calibration")
    return save_figure(fig, path)
