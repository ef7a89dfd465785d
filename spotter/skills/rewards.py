"""Reward terms: the seed's eq. 1-9, each a plain function `f(ctx, **params) -> (num_envs,)`.

The weight k_* lives in the task config (negative for penalties); the environment sums weight * term and
logs each term separately as `Episode_Reward/<name>`. Quantities are normalised by the robot's size
(`ctx.scale`) so that one set of weights serves a 1.7 kg and a 174 kg robot.

Array-API code (`spotter.sim.arrays`): `ctx.xp` is NumPy on the MuJoCo backend and torch on the Warp backend.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any


from spotter.sim.arrays import namespace, vector_norm
from spotter.sim.state import SimState
from spotter.skills.flight import APEX_TOLERANCE, FlightTracker, FootTimer


@dataclass(frozen=True)
class RobotScale:
    weight: float  # m g [N]
    leg_length: float  # hip to sole in the home pose [m]
    height: float  # standing height [m]
    base_height: float  # root height in the home pose [m]


@dataclass
class RewardContext:
    """Everything a term may read: the state now, the previous step's, actions, commands and assist forces."""

    state: SimState
    prev_foot_contact: Any  # (N, 2) bool
    target: Any  # (N, nu) joint targets sent this step [rad]
    prev_target: Any  # (N, nu)
    command: Any  # (N, ncmd)
    command_scale: Any  # (ncmd,) width of each command's range, for the kernels
    assist_force: Any  # (N, 2, 3) world-frame assist forces applied this step [N]
    scale: RobotScale
    dt: float  # control period [s]
    flight: "FlightTracker | None" = None  # jumping skills: airborne phases, apex, yaw turned in the air
    # (N, 3) heading-frame vx, vy and yaw rate, low-pass filtered (see SpotterEnv.velocity_filter_s)
    filtered_velocity: Any | None = None
    feet: "FootTimer | None" = None  # per-foot swing times (walking)
    episode_time: Any | None = None  # (N,) [s] since the episode began
    assist_cap: Any | None = None  # (N,) the largest |F1| + |F2| the assistance cap allows now [N]
    # (N, nu) the policy's own targets this step and the last, before the joint-target filter and the servo's slew
    policy_target: Any | None = None
    prev_policy_target: Any | None = None
    # (nu,) 1 / each leg joint's torque limit [1/(N m)] (1 / (m g L) where the file gives none), 0 off the legs
    leg_torque_scale: Any | None = None

    @functools.cached_property
    def xp(self) -> Any:
        """The arrays' namespace (NumPy, or torch on the Warp backend)."""
        return namespace(self.command)

    def per_env(self, value: float) -> Any:
        """(N,) `value` in the arrays' float dtype and device."""
        return self.xp.full_like(self.command[:, 0], value)


def _commanded_motion(ctx: RewardContext) -> Any:
    """(N,) bool: a linear motion is commanded."""
    return vector_norm(ctx.command[:, :2], axis=1) > 1e-3


@functools.cache
def _columns(axes: tuple[int, ...]) -> slice | list[int]:
    """Index for the chosen columns: a slice where they are contiguous (no index array to build)."""
    contiguous = list(axes) == list(range(axes[0], axes[-1] + 1))
    return slice(axes[0], axes[-1] + 1) if contiguous else list(axes)


# eq. 1: command tracking k_cmd * exp(-k_e_cmd * |delta s_cmd|^2), each error in units of its kernel width.
# s is the base velocity low-pass filtered over ~0.2 s where the env provides it: the instantaneous velocity of a
# small robot under exploration noise is mostly foot chatter, which drowned the term
def command_tracking(ctx: RewardContext, kernel: float = 4.0, axes: tuple[int, ...] = (0, 1, 2)) -> Any:
    """exp(-kernel |err|^2) over the chosen command axes (0 vx, 1 vy, 2 yaw rate), each error over its width."""
    s, xp = ctx.state, ctx.xp
    measured = (
        ctx.filtered_velocity
        if ctx.filtered_velocity is not None
        else xp.stack([s.base_linvel_heading[:, 0], s.base_linvel_heading[:, 1], s.yaw_rate], axis=1)
    )
    idx = _columns(tuple(axes))
    err = (measured[:, idx] - ctx.command[:, idx]) / ctx.command_scale[idx]
    return xp.exp(-kernel * xp.sum(err * err, axis=1))


# eq. 2: action smoothness |theta_d - theta_d_prev| [rad]. `before_filter`: of the policy's own targets; the walk's
# joint-target filter passes a step-to-step alternation at a fifth of its size, so the sent targets hide it.
# `after_landing` (the jumps, `jump/atlas`): counted only on the ground after a flight, where the jumps'
# targets chattered while standing, so that a weight large enough to still them does not also slow the take-off;
# counted in the air too after the first landing, it made atlas give up jumping on one seed of three
def action_smoothness(ctx: RewardContext, before_filter: bool = False, after_landing: bool = False) -> Any:
    if before_filter:
        change = vector_norm(ctx.policy_target - ctx.prev_policy_target, axis=1)
    else:
        change = vector_norm(ctx.target - ctx.prev_target, axis=1)
    return change * _landed(ctx) if after_landing else change


# eq. 3: energy |tau . qdot| [W], per unit of m g times leg length per second (dimensionless)
def energy(ctx: RewardContext) -> Any:
    s, xp = ctx.state, ctx.xp
    power = xp.abs(xp.sum(s.torque * s.joint_vel, axis=1))
    return power / (ctx.scale.weight * ctx.scale.leg_length)


# not in the seed: the leg joints' torques, each over its own limit, squared and summed. Reason: eq. 3 prices
# power, and holding the robot up at a standstill costs no power, so nothing in the seed's rewards asks for low
# torque; the seed compares its learned legs' torque with the model-based controller's. Over the limits, one weight
# reads the same on a 1.7 kg and a 174 kg robot
def leg_torque(ctx: RewardContext) -> Any:
    if ctx.leg_torque_scale is None:
        return ctx.per_env(0.0)
    scaled = ctx.state.torque * ctx.leg_torque_scale
    return ctx.xp.sum(scaled * scaled, axis=1)


# eq. 4: foot parallel to the ground during contact, exp(-k |zeta_f|^2) summed over feet in contact
def foot_parallel(ctx: RewardContext, kernel: float = 20.0) -> Any:
    s, xp = ctx.state, ctx.xp
    tilt = s.foot_tilt  # zeta_f [rad]
    return xp.sum(xp.exp(-kernel * tilt * tilt) * s.foot_contact, axis=1)


# eq. 5: contact switching |f_c - f_c_prev| (binary contact vector)
def contact_switch(ctx: RewardContext) -> Any:
    xp = ctx.xp
    return xp.astype(xp.sum(ctx.state.foot_contact != ctx.prev_foot_contact, axis=1), ctx.command.dtype)


# eq. 6: tangential foot velocity during contact, |v_l^tan| + |v_r^tan|, in leg lengths per second
def foot_slip(ctx: RewardContext) -> Any:
    s = ctx.state
    v_tan = vector_norm(s.foot_linvel[:, :, :2], axis=2) * s.foot_contact
    return ctx.xp.sum(v_tan, axis=1) / ctx.scale.leg_length


# eq. 7: torso angular velocity |omega| [rad/s]; rotation jumps leave out the commanded yaw motion
def torso_angular_velocity(ctx: RewardContext, exclude_yaw: bool = False) -> Any:
    w = ctx.state.gyro
    if exclude_yaw:
        w = w[:, :2]
    return vector_norm(w, axis=1)


# eq. 8: foot clearance sum_i exp(-k |f_d_i - h_d|^2) over feet in the air (a foot on the floor is not
# "dragging"; paying both feet always would pay hopping); h_d as a fraction of leg length. Paid for the first
# `max_swing_s` of each swing only: paid for as long as a foot stays up, the term taught standing on one leg
# with the other at h_d (a walk trained so stood in single support 99 % of the time, at speed 0)
def foot_clearance(
    ctx: RewardContext, height: float = 0.08, kernel: float = 400.0, max_swing_s: float | None = None
) -> Any:
    s, xp = ctx.state, ctx.xp
    h = s.foot_pos[:, :, 2] / ctx.scale.leg_length
    paid = ~s.foot_contact
    if max_swing_s is not None and ctx.feet is not None:
        paid = paid & (ctx.feet.air_time <= max_swing_s)
    return xp.sum(xp.exp(-kernel * (h - height) ** 2) * paid, axis=1)


# not in the seed: single stance held, paid every step while exactly one foot stands, as the shorter of the stance
# foot's time on the floor and the swing foot's time in the air, capped at `max_s`, when a motion is commanded
# (Isaac Lab's and mjlab's biped air-time term). Reason: a step reward paid per touchdown pays short swings as long
# as they pass its minimum, and the walks trained with one tapped at 12-19 steps/s (a penalty on the short swings,
# the widely used air-time form, did not end it); this term pays a gait by how long each single stance lasts, so
# tapping (stances and swings of a few control steps) earns almost nothing and a pendulum-length stance the most.
# Nothing once the swing foot has been up `until_s`: paid for as long as it lasts, a robot learnt to stand on one
# leg for whole episodes (as eq. 8 taught without its `max_swing_s`).
def single_stance(ctx: RewardContext, max_s: float = 0.2, until_s: float = 0.5) -> Any:
    f, xp = ctx.feet, ctx.xp
    if f is None:
        return ctx.per_env(0.0)
    contact = ctx.state.foot_contact
    in_mode = xp.where(contact, f.contact_time, f.air_time)
    single = (xp.sum(contact, axis=1) == 1) & (xp.max(f.air_time, axis=1) <= until_s)
    return xp.clip(xp.min(in_mode, axis=1), None, max_s) * single * _commanded_motion(ctx) / max_s


# the jump: one foot on the floor and the other in the air. A jump leaves and lands on both feet, so it pays this
# for a control step or two; stepping or skipping in place, the local optimum the heavier public humanoids found
# (G1 and Apollo hopped from one foot to the other, 6-21 flights of 3-4 cm in 6 s), pays it half the time
def single_support(ctx: RewardContext) -> Any:
    return ctx.xp.astype(ctx.xp.sum(ctx.state.foot_contact, axis=1) == 1, ctx.command.dtype)


# not in the seed, and not reference-free: the labelled gait-clock variant (`walk_clock`) only. The share of
# feet whose contact matches a fixed alternating schedule (left stands in the first half of each period, right
# in the second), paid when a motion is commanded. METHOD.md section 8: with it plain PPO walked in 15 minutes.
def gait_schedule(ctx: RewardContext, period_s: float = 0.5) -> Any:
    xp = ctx.xp
    if ctx.episode_time is None:
        return ctx.per_env(0.0)
    left_stance = (ctx.episode_time / period_s) % 1.0 < 0.5
    wanted = xp.stack([left_stance, ~left_stance], axis=1)
    matched = xp.astype(ctx.state.foot_contact == wanted, ctx.command.dtype)
    return xp.mean(matched, axis=1) * _commanded_motion(ctx)


# eq. 9: assistance (|F_T[0:3]| + |F_T[3:6]|) / (m g)
def assistance(ctx: RewardContext) -> Any:
    return ctx.xp.sum(vector_norm(ctx.assist_force, axis=2), axis=1) / ctx.scale.weight


# not in the seed: the largest value eq. 9 can take under the current cap, paid to the assisted environments with
# the weight of k_T (times `CurriculumConfig.penalty_allowance`), so that assistance and allowance together,
# k_T (cap - |F|) / (m g), are never negative. Reason: mid-way through the Stage-2 ramp the largest penalty
# (k_T 1.9 x cap 0.7 m g) outweighs the alive pay (0.5) of a robot that has not yet jumped, so ending the
# episode by a fall could pay. (It was not what made the jumps' Stage 2 collapse, which came with it too; the
# spotter's starting support did.) The allowance is a constant per environment and iteration, so the gradient
# towards less force is that of eq. 9.
def assist_allowance(ctx: RewardContext) -> Any:
    if ctx.assist_cap is None:
        return ctx.per_env(0.0)
    return ctx.assist_cap / ctx.scale.weight


# not in the seed: a constant per step alive. Reason: every seed term but eq. 1 is a penalty or small, so
# without it ending the episode early by falling is the cheapest policy.
def alive(ctx: RewardContext) -> Any:
    return ctx.per_env(1.0)


# not in the seed as such: the apex-rise error while airborne, a dense hint towards leaving the ground (the jump's
# eq. 1, `jump_tracking`, pays only after the landing). Paid in every flight: paid only until the first flight was
# complete, the rotation jump never found jumping. `until_turned` (the rotation jumps): only until the commanded
# turn is done; paid in every flight, the robot hopped on after turning and seldom stood the 2 s that success asks
# for. `until_jumped` (`jump/atlas`): only until a completed flight rose high enough to count as the jump; there
# the hint paid every hop, and with eq. 2 counted on the ground after a landing, atlas's seed 2 hopped on instead
# of standing (in the base jump with the cost of hopping on, Berkeley no longer jumped by iteration 850 with it)
def jump_height(ctx: RewardContext, kernel: float = 4.0, until_turned: bool = False, until_jumped: bool = False) -> Any:
    f, xp = ctx.flight, ctx.xp
    target = _commanded_rise(ctx)
    short = _turn_short(ctx) if until_turned else True
    if until_jumped:
        short = short & ~_jumped(ctx, target)
    return xp.exp(-kernel * ((f.rise - target) / target) ** 2) * f.airborne * short


def _turn_short(ctx: RewardContext) -> Any:
    """Whether the yaw turned in the air is still short of the commanded turn (command column 1)."""
    xp = ctx.xp
    return ctx.flight.yaw_in_air * xp.sign(ctx.command[:, 1]) < xp.abs(ctx.command[:, 1])


def _landed(ctx: RewardContext) -> Any:
    """(N,) on the ground after a flight."""
    return ~ctx.flight.airborne & (ctx.flight.flights > 0)


def _landed_kernel(ctx: RewardContext, relative_error: Any, kernel: float) -> Any:
    """Eq. 1's kernel exp(-kernel e^2) on an error relative to the command, paid on the ground after a flight."""
    return ctx.xp.exp(-kernel * relative_error**2) * _landed(ctx)


# eq. 1 for the jump: the command is the apex rise; paid on the ground after a flight, for as long as the robot
# stays up (landing and standing count, as for the rotation jump), error of the episode's best apex relative to
# the command. Paid for the rise while airborne, the assisted policy jumped and fell, and gave jumping up when the
# assistance went; paid for the last flight's apex, it hopped 4-8 times an episode and seldom stood the 2 s that
# success asks for; paid for the first jump only, it never found jumping. With the best apex another hop can only
# cost (no pay in the air, the risk of a fall) once a good jump is done, and trying again higher still pays while
# learning
def jump_tracking(ctx: RewardContext, kernel: float = 4.0) -> Any:
    target = _commanded_rise(ctx)
    return _landed_kernel(ctx, (ctx.flight.jump_apex - target) / target, kernel)


# not in the seed: airborne after a completed flight rose high enough to count as the jump (the base jump's
# `hop_after_jump`, a cost). Success asks the robot to stand 2 s after its landing; without this H1 rose to 0.14 m
# of its 0.17 m command and hopped on (10 flights in 6 s after 2300 iterations, no success), the airborne steps of
# a hop costing it only the tracking they do not earn. It changes nothing before the jump, so leaving the ground
# is explored as before (eq. 1 paid in proportion to the time stood since the landing instead: G1, H1 and
# Berkeley never left the ground)
def airborne_after_jump(ctx: RewardContext) -> Any:
    return ctx.xp.astype(ctx.flight.airborne & _jumped(ctx, _commanded_rise(ctx)), ctx.command.dtype)


def _commanded_rise(ctx: RewardContext) -> Any:
    """(N,) the commanded apex rise [m] (command column 0), floored at 1 mm for the relative errors."""
    return ctx.xp.clip(ctx.command[:, 0], 1e-3, None)


def _jumped(ctx: RewardContext, target: Any) -> Any:
    """(N,) a completed flight of the episode rose within `APEX_TOLERANCE` of the commanded rise `target`: the
    jump counts."""
    return ctx.flight.jump_apex >= (1.0 - APEX_TOLERANCE) * target


# eq. 1 for the rotation jump: the command is the yaw turn in the air; paid on the ground after a flight,
# for as long as the robot stays up (so landing and standing count), error relative to the command
def spin_tracking(ctx: RewardContext, kernel: float = 4.0) -> Any:
    target = ctx.command[:, 1]
    return _landed_kernel(ctx, (ctx.flight.yaw_in_air - target) / ctx.xp.clip(ctx.xp.abs(target), 1e-3, None), kernel)


# not in the seed: eq. 1 on the turn of the single flight that turned most. Reason: `spin_tracking` pays the turn
# summed over the flights, which a turn split into several hops meets as well as one rotation jump; paid beside
# it (the sum gives small hops a path to the full turn: eq. 1 on one flight alone never found jumping).
# With it kxr's hops merged into one flight of 150-180 degrees (spin_jump/kxr-one-flight)
def flight_turn(ctx: RewardContext, kernel: float = 4.0) -> Any:
    f, xp = ctx.flight, ctx.xp
    target = xp.abs(ctx.command[:, 1])
    return _landed_kernel(
        ctx, (f.max_flight_yaw * xp.sign(ctx.command[:, 1]) - target) / xp.clip(target, 1e-3, None), kernel
    )


# not in the seed: yaw rate towards the commanded turn while airborne. Reason: the turn is paid only after
# landing; without a dense hint the first rotation is a rare event. `until_turned`: only while the yaw turned in
# the air is short of the command (paid always, the robot turned 270-390 degrees in 10-16 hops)
def spin_rate(ctx: RewardContext, rate: float = 6.0, until_turned: bool = False) -> Any:
    f, xp = ctx.flight, ctx.xp
    direction = xp.sign(ctx.command[:, 1])
    short = _turn_short(ctx) if until_turned else True
    return xp.clip(ctx.state.yaw_rate * direction / rate, 0.0, 1.0) * f.airborne * short


TERMS = {
    f.__name__: f
    for f in (
        command_tracking,
        action_smoothness,
        energy,
        leg_torque,
        foot_parallel,
        contact_switch,
        foot_slip,
        torso_angular_velocity,
        foot_clearance,
        single_stance,
        single_support,
        gait_schedule,
        assistance,
        assist_allowance,
        alive,
        jump_height,
        jump_tracking,
        airborne_after_jump,
        spin_tracking,
        flight_turn,
        spin_rate,
    )
}
