"""What goes into and out of a policy, from raw robot signals: one code path for training, evaluation and
deployment.

NumPy only (no PyTorch, no MuJoCo), so the deployment runner builds exactly what the training environment
built. Observation block order and scales are `policy_layout`'s; the exported ONNX file carries the same
layout as metadata. `joint_targets` turns actions into joint position targets; `servo_slew` is the servo's
speed limit that the simulated robot applies to them.
"""

from __future__ import annotations

import numpy as np

OBS_SCALES = {"gyro": 0.25, "joint_vel": 0.05}


def policy_layout(
    num_joints: int,
    num_actions: int,
    num_commands: int,
    scales: dict[str, float] = OBS_SCALES,
    gait_clock: bool = False,
    heading: bool = False,
) -> list[tuple[str, int, float]]:
    """(name, size, scale) of each block of the policy observation, in order."""
    clock = [("gait_clock_sin_cos", 2, 1.0)] if gait_clock else []
    turned = [("heading_turned", 1, 1.0 / np.pi)] if heading else []
    return (
        [
            ("gyro", 3, scales["gyro"]),
            ("roll_pitch", 2, 1.0),
            ("joint_pos_minus_home", num_joints, 1.0),
            ("joint_vel", num_joints, scales["joint_vel"]),
            ("last_action", num_actions, 1.0),
            ("command_over_range", num_commands, 1.0),
        ]
        + clock
        + turned
    )


def gait_clock(time_s: np.ndarray, period_s: float) -> np.ndarray:
    """(N, 2) sin and cos of the gait phase 2 pi t / T (the labelled gait-clock variant only)."""
    phase = 2 * np.pi * np.asarray(time_s, dtype=float) / period_s
    return np.stack([np.sin(phase), np.cos(phase)], axis=1)


def policy_observation(
    gyro: np.ndarray,
    roll_pitch: np.ndarray,
    joint_pos: np.ndarray,
    joint_vel: np.ndarray,
    home: np.ndarray,
    last_action: np.ndarray,
    command: np.ndarray,
    command_scale: np.ndarray,
    scales: dict[str, float] = OBS_SCALES,
    clock: np.ndarray | None = None,
    heading_turned: np.ndarray | None = None,
) -> np.ndarray:
    """(N, obs) from (N, 3) torso gyro [rad/s], (N, 2) roll and pitch [rad], (N, nu) joint positions [rad] and
    velocities [rad/s], the home pose, (N, na) last actions and (N, nc) commands; where the policy has them, the
    (N, 2) gait clock and the (N,) heading turned since the episode start [rad]."""
    return np.concatenate(
        [
            gyro * scales["gyro"],
            roll_pitch,
            joint_pos - home,
            joint_vel * scales["joint_vel"],
            last_action,
            command / command_scale,
        ]
        + ([clock] if clock is not None else [])
        + ([heading_turned[:, None] / np.pi] if heading_turned is not None else []),
        axis=1,
    )


class HeadingTracker:
    """The heading turned since a reset [rad], unwrapped from the IMU's yaw one control step at a time (a turn of
    more than pi between two steps would alias; a rotation jump turns about 0.4 rad a step)."""

    def __init__(self, num: int):
        self.turned = np.zeros(num)
        self.last_yaw = np.zeros(num)

    def reset(self, ids: np.ndarray, yaw: np.ndarray) -> None:
        self.turned[ids] = 0.0
        self.last_yaw[ids] = yaw

    def update(self, yaw: np.ndarray) -> None:
        self.turned += np.angle(np.exp(1j * (yaw - self.last_yaw)))  # the step wrapped to (-pi, pi]
        self.last_yaw = np.array(yaw, dtype=float)


def quat_yaw(q: np.ndarray) -> np.ndarray:
    """Yaw [rad] (the heading, about world z) of (..., 4) w-x-y-z quaternions: (...) angles."""
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """(N, 4) w-x-y-z quaternions to (N, 3) roll, pitch, yaw [rad]."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return np.stack([roll, pitch, quat_yaw(q)], axis=1)


def joint_targets(
    actions: np.ndarray,
    home: np.ndarray,
    action_index: np.ndarray,
    action_scale: float,
    low: np.ndarray,
    high: np.ndarray,
) -> np.ndarray:
    """(N, nu) targets: home everywhere, plus scale * action on the driven joints, inside the joint range."""
    desired = np.tile(home, (actions.shape[0], 1))
    desired[:, action_index] += action_scale * actions
    return np.clip(desired, low, high)


class TargetFilter:
    """First-order low-pass filter of (N, nu) joint targets, y += dt / (tau + dt) (x - y); tau 0 passes them on.
    The same code filters in training and in deployment (`spotter.deploy.PolicyRunner`)."""

    def __init__(self, num_envs: int, home: np.ndarray, time_constant_s: float, dt: float):
        self.home = np.asarray(home, dtype=float)
        self.alpha = dt / (time_constant_s + dt) if time_constant_s > 0 else 1.0
        self.value = np.tile(self.home, (num_envs, 1))

    def __call__(self, desired: np.ndarray) -> np.ndarray:
        if self.alpha >= 1.0:
            return desired
        self.value = self.value + self.alpha * (desired - self.value)
        return self.value.copy()

    def reset(self, ids: np.ndarray) -> None:
        self.value[ids] = self.home


def servo_slew(previous: np.ndarray, desired: np.ndarray, max_step: np.ndarray) -> np.ndarray:
    """The servo's speed limit: its set-point moves at most v_max * dt per control step."""
    return previous + np.clip(desired - previous, -max_step, max_step)
