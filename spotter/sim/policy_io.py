"""What goes into and out of a policy, from raw robot signals: one code path for training, evaluation and
deployment.

No MuJoCo, and written against the array API (`spotter.sim.arrays`): the deployment runner calls it with NumPy
arrays, the training environment with NumPy or torch ones, so deployment builds exactly what training built.
The observation's blocks are declared once, in `OBS_BLOCKS` (name, size, scale, value, mirror, noise):
`policy_layout`, `policy_observation`, the observation noise and the symmetry mirror all read them, and the exported
ONNX file carries the layout as metadata. The critic's extra blocks are declared the same way in
`spotter.sim.critic`. `joint_targets` turns actions into joint position targets; `servo_slew` is the servo's speed
limit that the simulated robot applies to them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from spotter.sim.arrays import namespace

OBS_SCALES = {"gyro": 0.25, "joint_vel": 0.05}


@dataclass(frozen=True)
class ObsBlock:
    """One block of the policy observation, declared once: its name, its size for a robot and task, its scale
    (recorded in the layout and the ONNX metadata), and its value from the raw signals, scaled. `reflect` names how
    a left-right mirror maps it (`spotter.sim.mirror`: an "axial" vector, "roll_pitch", the "joints", the
    "joint_actions", the skill's "command", the "heading" turned, the gait "clock"); `noise` names the `NoiseConfig`
    field of its sensor's noise (None: noiseless). `used` says whether a policy has the block at all (the gait clock
    and the heading turned are optional)."""

    name: str
    size: Callable[[dict], int]
    scale: Callable[[dict], float]
    value: Callable[[dict, dict], Any]
    reflect: str
    noise: str | None = None
    used: Callable[[dict], bool] = lambda dims: True


# In order. `dims`: num_joints, num_actions, num_commands, scales, gait_clock, heading; `sig`: the signals that
# `policy_observation` takes. Each value is written as the scale says (a product or, for the command's range and
# the heading, a quotient), so that the same numbers come out as before the blocks were declared.
OBS_BLOCKS = (
    ObsBlock(
        "gyro",
        lambda d: 3,
        lambda d: d["scales"]["gyro"],
        lambda s, d: s["gyro"] * d["scales"]["gyro"],
        "axial",
        "gyro_std",
    ),
    ObsBlock("roll_pitch", lambda d: 2, lambda d: 1.0, lambda s, d: s["roll_pitch"], "roll_pitch", "euler_std"),
    ObsBlock(
        "joint_pos_minus_home",
        lambda d: d["num_joints"],
        lambda d: 1.0,
        lambda s, d: s["joint_pos"] - s["home"],
        "joints",
        "joint_pos_std",
    ),
    ObsBlock(
        "joint_vel",
        lambda d: d["num_joints"],
        lambda d: d["scales"]["joint_vel"],
        lambda s, d: s["joint_vel"] * d["scales"]["joint_vel"],
        "joints",
    ),
    ObsBlock("last_action", lambda d: d["num_actions"], lambda d: 1.0, lambda s, d: s["last_action"], "joint_actions"),
    ObsBlock(
        "command_over_range",
        lambda d: d["num_commands"],
        lambda d: 1.0,
        lambda s, d: s["command"] / s["command_scale"],
        "command",
    ),
    ObsBlock(
        "gait_clock_sin_cos",
        lambda d: 2,
        lambda d: 1.0,
        lambda s, d: s["clock"],
        "clock",
        used=lambda d: d["gait_clock"],
    ),
    ObsBlock(
        "heading_turned",
        lambda d: 1,
        lambda d: 1.0 / np.pi,
        lambda s, d: s["heading_turned"][:, None] / math.pi,
        "heading",
        used=lambda d: d["heading"],
    ),
)
OBS_BLOCK_NAMED = {b.name: b for b in OBS_BLOCKS}


def _dims(num_joints: int, num_actions: int, num_commands: int, scales: dict, gait_clock: bool, heading: bool) -> dict:
    return {
        "num_joints": num_joints,
        "num_actions": num_actions,
        "num_commands": num_commands,
        "scales": scales,
        "gait_clock": gait_clock,
        "heading": heading,
    }


def policy_layout(
    num_joints: int,
    num_actions: int,
    num_commands: int,
    scales: dict[str, float] = OBS_SCALES,
    gait_clock: bool = False,
    heading: bool = False,
) -> list[tuple[str, int, float]]:
    """(name, size, scale) of each block of the policy observation, in order (from `OBS_BLOCKS`)."""
    dims = _dims(num_joints, num_actions, num_commands, scales, gait_clock, heading)
    return [(b.name, b.size(dims), b.scale(dims)) for b in OBS_BLOCKS if b.used(dims)]


def gait_clock(time_s: Any, period_s: float) -> Any:
    """(N, 2) sin and cos of the gait phase 2 pi t / T (the labelled gait-clock variant only)."""
    xp = namespace(time_s)
    time_s = np.asarray(time_s, dtype=float) if xp is np else time_s
    phase = 2 * math.pi * time_s / period_s
    return xp.stack([xp.sin(phase), xp.cos(phase)], axis=1)


def policy_observation(
    gyro: Any,
    roll_pitch: Any,
    joint_pos: Any,
    joint_vel: Any,
    home: Any,
    last_action: Any,
    command: Any,
    command_scale: Any,
    scales: dict[str, float] = OBS_SCALES,
    clock: Any | None = None,
    heading_turned: Any | None = None,
) -> Any:
    """(N, obs) from (N, 3) torso gyro [rad/s], (N, 2) roll and pitch [rad], (N, nu) joint positions [rad] and
    velocities [rad/s], the home pose, (N, na) last actions and (N, nc) commands; where the policy has them, the
    (N, 2) gait clock and the (N,) heading turned since the episode start [rad]. The blocks of `OBS_BLOCKS`."""
    xp = namespace(gyro)
    signals = {
        "gyro": gyro,
        "roll_pitch": roll_pitch,
        "joint_pos": joint_pos,
        "joint_vel": joint_vel,
        "home": home,
        "last_action": last_action,
        "command": command,
        "command_scale": command_scale,
        "clock": clock,
        "heading_turned": heading_turned,
    }
    dims = {"scales": scales, "gait_clock": clock is not None, "heading": heading_turned is not None}
    return xp.concat([b.value(signals, dims) for b in OBS_BLOCKS if b.used(dims)], axis=1)


class HeadingTracker:
    """The heading turned since a reset [rad], unwrapped from the IMU's yaw one control step at a time (a turn of
    more than pi between two steps would alias; a rotation jump turns about 0.4 rad a step)."""

    def __init__(self, num: int | Any):
        """`num`: how many headings (NumPy), or an (N,) float array of zeros of the environment's kind."""
        zeros = np.zeros(num) if isinstance(num, (int, np.integer)) else num
        self.turned = zeros
        self.last_yaw = zeros * 1.0

    def reset(self, ids: Any, yaw: Any) -> None:
        self.turned[ids] = 0.0
        self.last_yaw[ids] = yaw

    def update(self, yaw: Any) -> None:
        xp = namespace(yaw)
        step = yaw - self.last_yaw
        if xp is np:  # the step wrapped to (-pi, pi]; on NumPy as it always was (libm's cexp, bit for bit)
            self.turned += np.angle(np.exp(1j * step))
        else:
            self.turned += xp.atan2(xp.sin(step), xp.cos(step))
        self.last_yaw = yaw * 1.0


def yaw_rate_range(skill: str, command_names, command_low, command_high) -> tuple[int, float]:
    """(the column of the yaw-rate command "wz", its largest commanded magnitude [rad/s]): the heading hold's limit
    for a task or an exported policy recorded before the hold. ValueError for a skill without a yaw rate."""
    if "wz" not in command_names:
        raise ValueError(f"{skill} has no yaw-rate command to hold a heading with")
    i = list(command_names).index("wz")
    return i, max(abs(command_low[i]), abs(command_high[i]))


def heading_hold_setting(
    gain: float, skill: str, command_names, command_low, command_high, max_rate: float | None
) -> tuple[float, float]:
    """(gain [1/s], steered rate's limit [rad/s]) of a heading hold set to `gain` on a task or an exported policy;
    one recorded before the hold (`max_rate` unset) takes its limit from its yaw-rate range. ValueError for a
    negative gain or a skill without a yaw rate."""
    if not gain >= 0:
        raise ValueError(f"the heading gain must be at least 0, got {gain}")
    limit = yaw_rate_range(skill, command_names, command_low, command_high)[1]
    return float(gain), float(max_rate or limit)


def steered_yaw_rate(yaw_rate: Any, heading_error: Any, gain: float, limit: float) -> Any:
    """The heading hold (`TaskConfig.heading_gain`): a commanded yaw rate [rad/s] plus `gain` [1/s] times the
    heading the command has turned through less the heading turned [rad], clipped to +-`limit` [rad/s]."""
    return namespace(yaw_rate).clip(yaw_rate + gain * heading_error, -limit, limit)


def quat_yaw(q: Any) -> Any:
    """Yaw [rad] (the heading, about world z) of (..., 4) w-x-y-z quaternions: (...) angles."""
    xp = namespace(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return xp.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_to_euler(q: Any) -> Any:
    """(N, 4) w-x-y-z quaternions to (N, 3) roll, pitch, yaw [rad]."""
    xp = namespace(q)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = xp.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = xp.asin(xp.clip(2 * (w * y - z * x), -1.0, 1.0))
    return xp.stack([roll, pitch, quat_yaw(q)], axis=1)


def joint_targets(
    actions: Any,
    home: Any,
    action_index: Any,
    action_scale: float,
    low: Any,
    high: Any,
) -> Any:
    """(N, nu) targets: home everywhere, plus scale * action on the driven joints, inside the joint range."""
    xp = namespace(actions)
    desired = xp.tile(home, (actions.shape[0], 1))
    desired[:, action_index] += action_scale * actions
    return xp.clip(desired, low, high)


class TargetFilter:
    """First-order low-pass filter of (N, nu) joint targets, y += dt / (tau + dt) (x - y); tau 0 passes them on.
    The same code filters in training and in deployment (`spotter.deploy.PolicyRunner`)."""

    def __init__(self, num_envs: int, home: Any, time_constant_s: float, dt: float):
        """`home`: (nu,) in the arrays' kind (a list or tuple: NumPy)."""
        self.home = np.asarray(home, dtype=float) if namespace(home) is np else home
        self.alpha = dt / (time_constant_s + dt) if time_constant_s > 0 else 1.0
        self.value = namespace(self.home).tile(self.home, (num_envs, 1))

    def __call__(self, desired: Any) -> Any:
        if self.alpha >= 1.0:
            return desired
        self.value = self.value + self.alpha * (desired - self.value)
        return self.value * 1.0  # a copy

    def reset(self, ids: Any) -> None:
        self.value[ids] = self.home


def servo_slew(previous: Any, desired: Any, max_step: Any) -> Any:
    """The servo's speed limit: its set-point moves at most v_max * dt per control step."""
    return previous + namespace(previous).clip(desired - previous, -max_step, max_step)
