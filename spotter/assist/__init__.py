"""The assistive force: a spotter holding the robot up while it learns (METHOD.md section 1).

`LearnedAssistant`: 6 extra policy outputs become two world-frame forces at the two assist points,
F_i = level * beta * m g * tanh(a_i), applied every physics substep of the control step through
`xfrc_applied` (as a force at the point: the torque about the body's centre of mass follows).
`level` in [0, 1] is the curriculum's cap on the force itself; `assisted` picks the environments
that get help at all (the curriculum hands over by growing the unassisted share). In Stage 3 both are zero, so the
forces are exactly zero.

`PDAssistant` (the `assist.mode = "pd"` ablation): no extra outputs; a scheduled, non-learned PD hold of torso height
and orientation whose gain `level` decays to zero.

`prior="pd"` (`assist.prior`): the learned force is a correction added to that PD hold, so zero assist outputs
hold the robot the way the PD ablation does from the first step, and letting go (cancelling the hold under the
penalty) is what the policy learns; the force applied, penalised and switched on is the sum.

Array-API code (`spotter.sim.arrays`): the forces are computed in the environment's arrays, where the physics is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from spotter.config.tree import checked
from spotter.sim.arrays import Arrays
from spotter.sim.state import heading_direction, quat_z_axis

if TYPE_CHECKING:
    from spotter.sim.env import SpotterEnv


@dataclass
class AssistConfig:
    mode: Literal["learned", "pd", "none"] = "learned"  # the one place the assist mode is set
    beta: float = checked(0.5, gt=0)  # each force is bounded by beta * m g
    # horizontal components are bounded by this share of the bound: the spotter holds the robot up and rights
    # it, but cannot carry it along (a fully 3-D assistant propelled METHOD.md's prototype, "walking" suspended)
    horizontal_share: float = checked(0.3, ge=0, le=1)
    # pd mode: lift per point = m g / 2 * gain * height error / (10 % of the home torso height), and a push back
    # over the hips of m g / 2 * tilt gain * (horizontal part of the torso's z axis)
    pd_height_gain: float = checked(1.0, ge=0)
    pd_tilt_gain: float = checked(1.0, ge=0)
    # pd: the tilt push rights the sideways lean only (the heading frame's lateral part of the torso's tilt), so the
    # held gait keeps its own pitch balance and cannot lunge forward on the spotter (every held kxr walk did)
    pd_tilt_roll_only: bool = False
    pd_damping: float = checked(0.2, ge=0)  # [s] velocity feedback, as a time constant
    # [1/s] pd mode: also lead the robot at the commanded velocity, a pull of m x gain x (v_cmd - v) on the
    # heading-frame vx, vy shared by the two points (a parent walking a toddler by the hands); 0: hold only
    pd_lead_gain: float = checked(0.0, ge=0)
    # learned mode: none | pd. "pd": the 6 outputs are a correction added to the PD hold above (each axis of the sum
    # clipped to +-beta m g), so the spotter holds a sagging or tilting robot before the policy has learned to ask
    # (with a zero-mean learned force, held robots under a cost of living fell like the unheld ones)
    prior: Literal["none", "pd"] = "none"


class AssistState:
    """Per-environment assistance switches shared by both assistant kinds."""

    def __init__(self, num_envs: int, arrays: Arrays | None = None):
        a = arrays or Arrays.numpy()
        self.level = 1.0  # cap on the force as a share of its bound
        self.assisted = a.bools(num_envs, True)  # the environments the curriculum hands help to

    def gain(self) -> Any:
        """(N, 1, 1) factor: level where assisted, 0 elsewhere."""
        return (self.level * self.assisted)[:, None, None]


def apply_point_forces(env: "SpotterEnv", bodies: Any, sites: Any, forces: Any) -> None:
    """Add (N, 2, 3) world forces acting at the two sites to xfrc_applied (force + moment about the CoM);
    the environment clears xfrc_applied at every control step."""
    sim, xp = env.sim, env.arrays.xp
    xfrc = sim.xfrc_applied
    arm = sim.site_xpos[:, sites] - sim.xipos[:, bodies]  # (N, 2, 3)
    moments = xp.linalg.cross(arm, forces)
    for k in range(2):  # two points, possibly on one body; `bodies` as host integers (no read-back)
        body = int(env.robot.assist_bodies[k])
        xfrc[:, body, :3] += forces[:, k]
        xfrc[:, body, 3:] += moments[:, k]


class _PointAssistant:
    """Shared set-up: the switches, the two points and the bound beta m g on each force."""

    num_actions = 0

    def __init__(self, cfg: AssistConfig, env: "SpotterEnv"):
        self.cfg = cfg
        self.arrays = env.arrays
        self.state = AssistState(env.num_envs, env.arrays)
        # the two points: the robot's shoulders (its assist sites); other points were measured not to help
        self.bodies = env.arrays.constant(np.array(env.robot.assist_bodies))
        self.sites = env.arrays.constant(np.array(env.robot.assist_sites))
        self.weight = env.robot.weight  # [N]
        self.bound = cfg.beta * self.weight
        self.largest_point_force = self.bound  # [N] the largest |F| of one point at level 1
        self.z_home = env.home_torso_z  # [m] the PD hold's target torso height

    def largest_force(self) -> Any:
        """(N,) the largest |F1| + |F2| [N] the current cap allows (0 where unassisted)."""
        return 2.0 * self.largest_point_force * self.state.level * self.state.assisted


class LearnedAssistant(_PointAssistant):
    num_actions = 6

    def __init__(self, cfg: AssistConfig, env: "SpotterEnv"):
        super().__init__(cfg, env)
        if cfg.prior not in ("none", "pd"):
            raise ValueError(f"unknown assist prior {cfg.prior!r}")
        axis_bound = self.bound * np.array([cfg.horizontal_share, cfg.horizontal_share, 1.0])
        # the bound of each axis of the applied force: the outputs' own, or with the PD prior the hold's (beta m g)
        force_bound = np.full(3, self.bound) if cfg.prior == "pd" else axis_bound
        self.largest_point_force = float(np.linalg.norm(force_bound))
        self.axis_bound, self.force_bound = env.arrays.constant(axis_bound), env.arrays.constant(force_bound)

    def forces(self, actions: Any, env: "SpotterEnv") -> Any:
        xp = env.arrays.xp
        f = self.axis_bound * xp.tanh(xp.reshape(actions, (-1, 2, 3)))
        if self.cfg.prior == "pd":
            f += pd_hold_forces(self.cfg, env, self.weight, self.z_home)
            f = xp.clip(f, -self.force_bound, self.force_bound)
        f *= self.state.gain()  # the curriculum's cap scales the force
        apply_point_forces(env, self.bodies, self.sites, f)
        return f


def pd_hold_forces(cfg: AssistConfig, env: "SpotterEnv", weight: float, z_home: float) -> Any:
    """(N, 2, 3) world forces of the PD hold at full gain, each axis within +-beta m g: each point lifts half the
    weight times the height error (PD) and pushes back over the hips by the tilt; plus the lead, if any."""
    s, xp = env.state, env.arrays.xp
    scale = 0.1 * z_home  # [m] height error that asks for the full gain
    error = cfg.pd_height_gain * (z_home - s.torso_pos[:, 2]) - cfg.pd_damping * env.sim.qvel[:, 2]  # [m]
    lift = 0.5 * weight * error / scale
    tilt = quat_z_axis(s.torso_quat)[:, :2]  # horizontal part of the torso's z axis = tilt direction
    # the heading as a direction, not an angle: the forces act on the physics, and NumPy's atan2, sin and cos
    # round differently by CPU (a kxr run then parts between CPUs with and without AVX-512)
    heading = heading_direction(s.torso_quat)
    if cfg.pd_tilt_roll_only:
        lateral = xp.stack([-heading[:, 1], heading[:, 0]], axis=1)
        tilt = xp.sum(tilt * lateral, axis=1, keepdims=True) * lateral
    f = env.arrays.zeros((env.num_envs, 2, 3))
    f[:, :, 0] = (-0.5 * cfg.pd_tilt_gain * weight * tilt[:, 0])[:, None]
    f[:, :, 1] = (-0.5 * cfg.pd_tilt_gain * weight * tilt[:, 1])[:, None]
    f[:, :, 2] = xp.clip(lift, 0.0, None)[:, None]
    if cfg.pd_lead_gain > 0.0:
        f[:, :, :2] += _lead(cfg, env, heading)[:, None, :]
    bound = cfg.beta * weight
    return xp.clip(f, -bound, bound)


def _lead(cfg: AssistConfig, env: "SpotterEnv", heading: Any) -> Any:
    """(N, 2) world-frame horizontal pull per point towards the commanded heading-frame vx, vy; `heading`: (N, 2)
    cos and sin of the heading (`heading_direction`)."""
    xp = env.arrays.xp
    cos, sin = heading[:, 0], heading[:, 1]
    vx, vy = env.state.qvel[:, 0], env.state.qvel[:, 1]  # the root's world velocity, into the heading frame:
    v_heading = xp.stack([cos * vx + sin * vy, -sin * vx + cos * vy], axis=1)
    pull = 0.5 * env.robot.mass * cfg.pd_lead_gain * (env.command[:, :2] - v_heading)  # [N] per point
    return xp.stack([cos * pull[:, 0] - sin * pull[:, 1], sin * pull[:, 0] + cos * pull[:, 1]], axis=1)


class PDAssistant(_PointAssistant):
    def forces(self, actions: Any, env: "SpotterEnv") -> Any:
        f = pd_hold_forces(self.cfg, env, self.weight, self.z_home) * self.state.gain()
        apply_point_forces(env, self.bodies, self.sites, f)
        return f


class NoAssistant:
    """`assist.mode = "none"`: plain PPO with the same rewards; no extra outputs, no forces."""

    num_actions = 0

    def __init__(self, cfg: AssistConfig, env: "SpotterEnv"):
        self.cfg = cfg
        self.arrays = env.arrays
        self.state = AssistState(env.num_envs, env.arrays)
        self.state.level = 0.0
        self.state.assisted[:] = False

    def forces(self, actions: Any, env: "SpotterEnv") -> Any:
        return self.arrays.zeros((env.num_envs, 2, 3))

    def largest_force(self) -> Any:
        return self.arrays.zeros(self.state.assisted.shape[0])


ASSISTANTS = {"learned": LearnedAssistant, "pd": PDAssistant, "none": NoAssistant}
