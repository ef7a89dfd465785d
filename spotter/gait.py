"""Gait quality: what a roboticist reads before putting a walk on a robot, on one scale for every controller.

`GaitRecorder` takes the signals of N simulations once per control step (the batched training env's state, or
one MjData of `spotter play` and the capture-point baseline as N = 1) and `GaitRecorder.metrics` turns them into
per-episode figures: touchdowns per second, single-support duration, foot slip in contact, swing apex clearance,
cost of transport, the high-frequency share of the joint targets, the leg-torque norm and the share of the leg
joints' time spent at their torque limit. `walk_criteria` is
the walk's success test on them: a walk succeeds only when it is a gait.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from spotter.sim.policy_io import quat_yaw

if TYPE_CHECKING:
    import mujoco

    from spotter.robots import Robot

GRAVITY = 9.81
# step frequency band in units of sqrt(g / L): human cadence (about 1.4-2.2 steps/s at leg length 0.9 m over slow
# to brisk walking, widened to 0.27-0.68) pendulum-scaled: kxr (0.18 m) 2.0-5.0, jaxon (0.98 m) 0.85-2.1 steps/s
CADENCE_BAND = (0.27, 0.68)
HIGH_FREQ_HZ = 5.0  # joint-target power above this is chatter for a legged robot's servos
SLIP_SHARE_MAX = 0.25  # foot slip in contact at most this share of the commanded speed
CLEARANCE_SHARE_MIN = 0.03  # swing apex at least this share of the leg length
SPEED_TOLERANCE = 0.25  # net forward speed within this share of the command
MAX_FALL_RATE = 0.10  # the walk target: falls in at most this share of the episodes
# a servo whose torque is within 5 % of its limit is saturated: kxr's reach it at 1.5 degrees of error (kp 25,
# 0.656 N m), so a target ripple too small to see in the high-frequency share swings them from limit to limit
SATURATED = 0.95


def at_torque_limit(torque: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """bool, torque's shape: each |tau| within 5 % of its servo's limit (`SATURATED`; limits broadcast)."""
    return np.abs(torque) >= SATURATED * np.asarray(limit, dtype=float)


def cadence_band(leg_length: float) -> tuple[float, float]:
    """Natural step frequencies [steps/s] of a leg of `leg_length` [m]."""
    w = math.sqrt(GRAVITY / leg_length)
    return CADENCE_BAND[0] * w, CADENCE_BAND[1] * w


def mjdata_feet(robot: Robot, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One MjData's foot signals as a batch of one: contact (1, 2), sole-site position and velocity (1, 2, 3)."""
    sd = d.sensordata
    sides = ("left", "right")
    contact = np.array([[sd[robot.sensor(f"foot_{s}_contacts")][0] > 0 for s in sides]])
    pos = np.stack([sd[robot.sensor(f"foot_{s}_pos")] for s in sides])[None]
    vel = np.stack([sd[robot.sensor(f"foot_{s}_linvel")] for s in sides])[None]
    return contact, pos, vel


def mjdata_episode(
    gait: GaitRecorder,
    robot: Robot,
    d: mujoco.MjData,
    start_xy: np.ndarray,
    path: float,
    time_s: float,
    survived: bool,
) -> dict[str, float]:
    """One MjData's walk episode as `spotter eval` records each of its own (`spotter play`, the capture-point
    baseline): root displacement, path, heading and the gait figures."""
    dx, dy = (float(v) for v in d.qpos[:2] - start_xy)
    figures = {k: float(v[0]) for k, v in gait.metrics(np.array([dx / time_s]), robot.weight).items()}
    yaw = float(quat_yaw(d.qpos[3:7]))
    return figures | {"survived": survived, "time": time_s, "dx": dx, "dy": dy, "path": path, "yaw": yaw}


class GaitRecorder:
    """Per-step gait signals of N simulations; steps after an environment's episode ended are not recorded."""

    def __init__(
        self,
        num_envs: int,
        dt: float,
        leg_mask: np.ndarray,
        foot_ground_z: np.ndarray,
        torque_limit: np.ndarray | None = None,
    ):
        """`torque_limit` (nu,) [N m]: the servos' limits, for the saturated share (None: not measured)."""
        self.n, self.dt = num_envs, dt
        self.leg_mask = np.asarray(leg_mask, dtype=bool)
        self.leg_limit = None if torque_limit is None else np.asarray(torque_limit, dtype=float)[self.leg_mask]
        self.saturated_sum = np.zeros(num_envs)
        self.ground_z = np.asarray(foot_ground_z, dtype=float).reshape(1, -1)  # (1, 2) sole sites standing [m]
        self.steps = np.zeros(num_envs, dtype=np.int64)
        self._prev_contact: np.ndarray | None = None
        self.touchdowns = np.zeros(num_envs)
        self.single_steps, self.single_phases = np.zeros(num_envs), np.zeros(num_envs)
        self.double_steps, self.flight_steps = np.zeros(num_envs), np.zeros(num_envs)
        self._prev_single = np.zeros(num_envs, dtype=bool)
        self.slip_sum, self.contact_steps = np.zeros(num_envs), np.zeros(num_envs)
        self.swing_apex = np.full((num_envs, 2), -np.inf)  # highest point of each foot's current swing
        self.apex_sum, self.swings = np.zeros(num_envs), np.zeros(num_envs)
        self.power_sum, self.leg_torque_sum = np.zeros(num_envs), np.zeros(num_envs)
        self._targets: list[np.ndarray] = []  # (N, legs) per step, float32
        self._live: list[np.ndarray] = []

    def record(
        self,
        live: np.ndarray,
        contact: np.ndarray,
        foot_pos: np.ndarray,
        foot_vel: np.ndarray,
        torque: np.ndarray,
        joint_vel: np.ndarray,
        target: np.ndarray,
    ) -> None:
        """One control step: `live` (N,) environments still in their episode; contact (N, 2) bool; foot_pos and
        foot_vel (N, 2, 3) sole sites in world [m, m/s]; torque, joint_vel, target (N, nu) [N m, rad/s, rad]."""
        live = np.asarray(live, dtype=bool)
        contact = np.asarray(contact, dtype=bool)
        prev = contact if self._prev_contact is None else self._prev_contact
        touchdown = contact & ~prev & live[:, None]
        self.touchdowns += touchdown.sum(axis=1)
        # a swing ends at its touchdown: its apex counts once, as a height above the standing sole site
        landed = touchdown & np.isfinite(self.swing_apex)
        self.apex_sum += np.where(landed, self.swing_apex - self.ground_z, 0.0).sum(axis=1)
        self.swings += landed.sum(axis=1)
        height = foot_pos[:, :, 2]
        self.swing_apex = np.where(contact, -np.inf, np.maximum(self.swing_apex, height))
        feet_down = contact.sum(axis=1)
        single = (feet_down == 1) & live
        self.single_steps += single
        self.double_steps += (feet_down == 2) & live
        self.flight_steps += (feet_down == 0) & live
        # a phase begins on entering single support, or where the feet swap within one control step
        self.single_phases += single & (~self._prev_single | (contact != prev).any(axis=1))
        self._prev_single = single
        slip = np.linalg.norm(foot_vel[:, :, :2], axis=2) * contact
        self.slip_sum += np.where(live, slip.sum(axis=1), 0.0)
        self.contact_steps += np.where(live, contact.sum(axis=1), 0)
        self.power_sum += np.where(live, np.abs(torque * joint_vel).sum(axis=1), 0.0)
        self.leg_torque_sum += np.where(live, np.linalg.norm(torque[:, self.leg_mask], axis=1), 0.0)
        if self.leg_limit is not None and len(self.leg_limit):
            at_limit = at_torque_limit(torque[:, self.leg_mask], self.leg_limit).mean(axis=1)
            self.saturated_sum += np.where(live, at_limit, 0.0)
        self._targets.append(target[:, self.leg_mask].astype(np.float32))
        self._live.append(live.copy())
        self.steps += live
        self._prev_contact = contact

    @classmethod
    def for_mjdata(cls, robot: Robot, d: mujoco.MjData, control_dt: float) -> GaitRecorder:
        """A recorder for one MjData at its home pose (the standing sole heights read from it)."""
        return cls(1, control_dt, robot.leg_mask, mjdata_feet(robot, d)[1][0, :, 2], robot.torque_limit)

    def record_mjdata(self, robot: Robot, d: mujoco.MjData, target: np.ndarray) -> None:
        """One control step of one MjData (`target` the joint targets sent)."""
        contact, pos, vel = mjdata_feet(robot, d)
        qvel = d.qvel[robot.dof_adr][None]
        self.record(np.ones(1, dtype=bool), contact, pos, vel, d.actuator_force[None], qvel, np.asarray(target)[None])

    def metrics(self, forward_speed: np.ndarray, weight: float) -> dict[str, np.ndarray]:
        """Per-episode gait figures; `forward_speed` (N,) net forward speed [m/s], `weight` m g [N]."""
        t = np.maximum(self.steps * self.dt, 1e-9)
        v = np.abs(np.asarray(forward_speed, dtype=float))
        mean_power = self.power_sum / np.maximum(self.steps, 1)
        with np.errstate(divide="ignore", invalid="ignore"):
            cot = np.where(v > 1e-3, mean_power / (weight * v), np.nan)
        steps = np.maximum(self.steps, 1)
        return {
            "single": self.single_steps / steps,  # shares of the time in single and double support, in flight
            "double": self.double_steps / steps,
            "flight": self.flight_steps / steps,
            "steps_per_s": self.touchdowns / t,
            "single_support_s": np.where(
                self.single_phases > 0, self.single_steps * self.dt / np.maximum(self.single_phases, 1), 0.0
            ),
            "slip": self.slip_sum / np.maximum(self.contact_steps, 1),
            "clearance": np.where(self.swings > 0, self.apex_sum / np.maximum(self.swings, 1), 0.0),
            "cost_of_transport": cot,
            "high_freq_share": self.high_freq_share(),
            "leg_torque_norm": self.leg_torque_sum / np.maximum(self.steps, 1),
            # share of the leg joints' time at their torque limit; NaN where the limits were not given
            "torque_saturated": self.saturated_sum / steps if self.leg_limit is not None else np.full(self.n, np.nan),
        }

    def high_freq_share(self, cutoff_hz: float = HIGH_FREQ_HZ) -> np.ndarray:
        """(N,) share of the leg joint targets' signal power (mean removed) above `cutoff_hz`, per episode."""
        out = np.full(self.n, np.nan)
        if not self._targets:
            return out
        series, live = np.stack(self._targets), np.stack(self._live)  # (T, N, legs), (T, N)
        for i in range(self.n):
            x = series[live[:, i], i].astype(float)
            if len(x) < 8 or x.shape[1] == 0:
                continue
            out[i] = spectral_share_above(x, self.dt, cutoff_hz)
        return out


def spectral_share_above(x: np.ndarray, dt: float, cutoff_hz: float) -> float:
    """Share of the power of (T, channels) signals (each channel's mean removed) at frequencies above
    `cutoff_hz`; 0 for constant signals."""
    x = x - x.mean(axis=0, keepdims=True)
    power = np.abs(np.fft.rfft(x, axis=0)) ** 2
    freq = np.fft.rfftfreq(x.shape[0], dt)
    total = power[1:].sum()
    return float(power[freq > cutoff_hz].sum() / total) if total > 1e-18 else 0.0


def walk_criteria(
    fig: dict[str, float | None], command_speed: float, leg_length: float, fall_rate: float | None = None
) -> dict[str, bool]:
    """The walk's success criteria by name, applied to one episode's figures (`fall_rate` None: the episode's
    `survived`) or to an evaluation's means (with its `fall_rate`): no fall, forward speed within 25 % of the
    command, steps taken, a step frequency in the leg's natural band, foot slip at most 25 % of the commanded
    speed, a swing apex of at least 3 % of the leg length. A zero command asks for standing: speed under 0.05
    m/s and nothing else."""
    speed = fig["speed"]
    no_fall = bool(fig["survived"]) if fall_rate is None else fall_rate <= MAX_FALL_RATE
    if command_speed == 0:
        return {"no_fall": no_fall, "speed": speed is not None and abs(speed) < 0.05}
    lo, hi = cadence_band(leg_length)
    steps = fig["steps_per_s"] or 0.0
    slip, clearance = fig["slip"], fig["clearance"]
    return {
        "no_fall": no_fall,
        "speed": speed is not None and abs(speed - command_speed) <= SPEED_TOLERANCE * abs(command_speed),
        "steps": steps >= 0.5,
        "step_frequency": lo <= steps <= hi,
        "foot_slip": slip is not None and slip <= SLIP_SHARE_MAX * abs(command_speed),
        "swing_clearance": clearance is not None and clearance >= CLEARANCE_SHARE_MIN * leg_length,
    }
