"""Run an exported policy from raw robot signals: NumPy and onnxruntime only (no PyTorch).

    runner = PolicyRunner("policy.onnx")
    runner.reset()
    targets = runner.act(gyro, imu_quat, joint_pos, joint_vel, command)   # joint position targets [rad]

The observation is built by `spotter.sim.policy_io`, the same code the training environment uses, with the
layout and scales from the file's metadata; the servo's speed limit stays with the robot (or its simulation).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from spotter.errors import SpotterError
from spotter.sim.policy_io import (
    HeadingTracker,
    TargetFilter,
    gait_clock,
    heading_hold_setting,
    joint_targets,
    policy_observation,
    quat_to_euler,
    steered_yaw_rate,
    yaw_rate_range,
)

METADATA_KEY = "spotter"


def read_metadata(path: str | Path) -> dict:
    import onnx

    try:
        proto = onnx.load(str(path), load_external_data=False)
    except Exception as err:
        raise SpotterError(f"cannot read ONNX file {path}: {str(err).splitlines()[0]}") from None
    for entry in proto.metadata_props:
        if entry.key == METADATA_KEY:
            return json.loads(entry.value)
    raise SpotterError(f"{path} has no Spotter metadata (export it with `spotter export`)")


class PolicyRunner:
    def __init__(self, path: str | Path):
        import onnxruntime

        self.path = Path(path)
        if not self.path.is_file():
            raise SpotterError(f"policy file not found: {self.path}")
        self.meta = read_metadata(self.path)
        self.session = onnxruntime.InferenceSession(str(self.path), providers=["CPUExecutionProvider"])
        m = self.meta
        self.joint_names = m["joint_names"]
        self.home = np.asarray(m["default_pose"])
        self.action_index = np.array([self.joint_names.index(n) for n in m["action_joints"]])
        rng = np.asarray(m["joint_range"])
        self.low, self.high = rng[:, 0], rng[:, 1]
        self.command_scale = np.asarray(m["command_scale"])
        self.scales = m["obs_scales"]
        self.heading_hold = self._heading_hold()
        self.reset()

    def _heading_hold(self) -> tuple[int, float, float] | None:
        """(the yaw-rate command's column, the gain [1/s], the steered rate's limit [rad/s]) of the heading hold, as
        `TaskConfig.heading_hold`, or None without one (policies exported before the hold had none)."""
        m = self.meta
        gain = float(m.get("heading_gain") or 0.0)
        if not gain:
            return None
        column = yaw_rate_range(m["skill"], m["command_names"], m["command_low"], m["command_high"])[0]
        return column, gain, float(m["heading_max_rate"])

    def set_heading_gain(self, gain: float) -> None:
        """Replace the heading hold's gain (`spotter play --heading-gain`; 0: none); a policy exported before the
        hold takes its limit from its yaw-rate range."""
        m = self.meta
        try:
            m["heading_gain"], m["heading_max_rate"] = heading_hold_setting(
                gain, m["skill"], m["command_names"], m["command_low"], m["command_high"], m.get("heading_max_rate")
            )
        except ValueError as err:
            raise SpotterError(str(err)) from None
        self.heading_hold = self._heading_hold()

    def reset(self) -> None:
        self.last_action = np.zeros((1, len(self.action_index)))
        self.steps = 0  # control steps since reset (the gait clock's time, where the policy has one)
        self.heading = HeadingTracker(1)  # the heading turned since reset, where the policy sees or holds it
        self.commanded_heading = np.zeros(1)  # the yaw-rate command integrated since reset (the heading hold)
        self.last_yaw_rate_command = np.zeros(1)
        # the joint-target filter the policy was trained with (policies exported before it had none)
        self.target_filter = TargetFilter(
            1, self.home, float(self.meta.get("target_filter_s") or 0.0), self.meta["control_dt"]
        )

    def observation(self, gyro, imu_quat, joint_pos, joint_vel, command) -> np.ndarray:
        """(1, obs) float32 from one robot's signals: gyro (3) [rad/s], IMU w-x-y-z quaternion (4), joint
        positions and velocities in `joint_names` order, the command in `command_names` order. Call it once per
        control step (`act` does): where the policy sees its heading, it tracks the IMU's yaw from the reset on."""
        euler = quat_to_euler(np.asarray(imu_quat, dtype=float)[None])
        roll_pitch = euler[:, :2]
        command = np.asarray(command, dtype=float)[None]
        if self.meta.get("observe_heading") or self.heading_hold:
            if self.steps == 0:
                self.heading.reset(np.arange(1), euler[:, 2])
            else:
                self.heading.update(euler[:, 2])
        turned = self.heading.turned if self.meta.get("observe_heading") else None
        if self.heading_hold:
            i, gain, limit = self.heading_hold
            if self.steps > 0:  # the command of the step that just ended turned the commanded heading
                self.commanded_heading += self.last_yaw_rate_command * self.meta["control_dt"]
            self.last_yaw_rate_command = command[:, i].copy()
            command = command.copy()
            error = self.commanded_heading - self.heading.turned
            command[:, i] = steered_yaw_rate(command[:, i], error, gain, limit)
        obs = policy_observation(
            np.asarray(gyro, dtype=float)[None],
            roll_pitch,
            np.asarray(joint_pos, dtype=float)[None],
            np.asarray(joint_vel, dtype=float)[None],
            self.home,
            self.last_action,
            command,
            self.command_scale,
            self.scales,
            clock=self._clock(),
            heading_turned=turned,
        )
        return obs.astype(np.float32)

    def _clock(self) -> np.ndarray | None:
        period = self.meta.get("gait_period_s")
        return None if period is None else gait_clock(np.array([self.steps * self.meta["control_dt"]]), period)

    def actions(self, obs: np.ndarray) -> np.ndarray:
        return self.session.run(None, {"obs": np.asarray(obs, dtype=np.float32)})[0]

    def act(self, gyro, imu_quat, joint_pos, joint_vel, command) -> np.ndarray:
        """Joint position targets (nu,) [rad] for the robot's position servos."""
        a = self.actions(self.observation(gyro, imu_quat, joint_pos, joint_vel, command)).astype(float)
        clip = self.meta["action_clip"]
        a = np.clip(np.nan_to_num(a), -clip, clip)
        self.last_action = a
        self.steps += 1
        desired = joint_targets(a, self.home, self.action_index, self.meta["action_scale"], self.low, self.high)
        return self.target_filter(desired)[0]
