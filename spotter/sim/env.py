"""The batched environment: rsl-rl-lib 5.x's VecEnv contract over `BatchSim`.

One control step: actions -> joint targets (home + scale * a, clipped to the joint range, moved at most the
servo speed per step) and optional assist forces -> physics substeps on all cores -> one state snapshot ->
reward terms, terminations, resets, observations. Everything is (num_envs, ...) array code; no Python loop
runs over environments. The arrays are `self.arrays`' (`spotter.sim.arrays`): NumPy on the MuJoCo backend, torch
on Warp's device on the warp backend, where the physics already is, so a GPU run keeps its state on the GPU.

Observation groups: `policy` holds what a real robot measures (gyro, roll/pitch, joint positions and
velocities, last action, command); `critic` adds privileged state (base velocity, height, contacts, foot
heights, assist forces: `spotter.sim.critic`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Literal

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from spotter.assist import ASSISTANTS, AssistConfig
from spotter.config.tree import checked
from spotter.robots import Robot
from spotter.robots.robot import action_joint_index, com_height_at_home, torso_height_at_home
from spotter.robustness import Robustness, RobustnessConfig
from spotter.sim.arrays import Array, Arrays, Random
from spotter.sim.critic import critic_observation
from spotter.sim.falls import fallen
from spotter.sim.mirror import EnvMirror, env_mirror
from spotter.sim.physics import BatchSim
from spotter.sim.policy_io import (
    OBS_SCALES,
    HeadingTracker,
    TargetFilter,
    gait_clock,
    joint_targets,
    policy_layout,
    policy_observation,
    servo_slew,
    steered_yaw_rate,
)
from spotter.sim.state import SimState, StateReader
from spotter.skills.base import TaskConfig
from spotter.skills.flight import FlightTracker, FootTimer
from spotter.skills.rewards import TERMS, RewardContext, RobotScale


@dataclass
class EnvConfig:
    num_envs: int = checked(64, gt=0)
    nthread: int = checked(0, ge=0)  # simulation threads; 0: every core this process may use (its CPU affinity)
    seed: int = 0
    action_clip: float = checked(5.0, gt=0)  # policy outputs are clipped to +-this before scaling
    max_joint_velocity: float = checked(200.0, gt=0)  # [rad/s] beyond this a simulation counts as diverged
    obs_scales: dict[str, float] = field(default_factory=lambda: dict(OBS_SCALES))
    robustness: RobustnessConfig = field(default_factory=RobustnessConfig)  # noise, pushes, randomisation
    velocity_filter_s: float = checked(0.2, gt=0)  # [s] time constant of the base velocity filter tracking reads
    backend: Literal["mujoco", "warp"] = "mujoco"  # physics: mujoco.batch on the CPU cores, or MuJoCo Warp
    device: Literal["auto", "cpu", "cuda"] = "auto"  # Warp's device (auto: cuda when present); unused by mujoco


class SpotterEnv(VecEnv):
    """N copies of one robot learning one skill, as an rsl_rl.env.VecEnv."""

    def __init__(
        self,
        robot: Robot,
        task: TaskConfig,
        cfg: EnvConfig | None = None,
        assist: AssistConfig | None = None,
        device: str = "cpu",
    ):
        cfg = cfg or EnvConfig()
        self.robot, self.task, self.env_cfg = robot, task, cfg
        self.cfg = {"robot": robot.name, "task": task.name, "env": asdict(self.env_cfg)}
        self.device = device
        self.num_envs = self.env_cfg.num_envs
        self.assist_cfg = assist or AssistConfig(mode="none")
        assistant_class = ASSISTANTS[self.assist_cfg.mode]
        self.action_index = action_joint_index(robot, task.action_joints)  # joints the policy drives
        self.num_joint_actions = len(self.action_index)
        self.num_actions = self.num_joint_actions + assistant_class.num_actions
        self.dt = robot.control_dt
        self.substeps = robot.config.substeps
        self.max_episode_length = int(round(task.episode_length_s / self.dt))
        if cfg.backend == "warp":
            from spotter.sim.warp_physics import WarpSim, require_supported

            require_supported(cfg)
            self.sim = WarpSim(robot, self.num_envs, device=cfg.device)
            self.arrays = Arrays.tensors(self.sim.torch_device)
            self.device = str(self.sim.torch_device)  # the learner works where the environment's tensors are
        else:
            self.sim = BatchSim(robot, self.num_envs, nthread=self.env_cfg.nthread)
            self.arrays = Arrays.numpy()
        a = self.arrays
        self.home_torso_z = torso_height_at_home(robot)
        self.action_index = a.constant(self.action_index)
        self.assistant = assistant_class(self.assist_cfg, self)
        self.reader = StateReader(robot, a)
        self.rng = Random(a, self.env_cfg.seed)
        self.scale = RobotScale(
            weight=robot.weight, leg_length=robot.base_height, height=robot.height, base_height=robot.base_height
        )
        self.command_scale = task.command_scale()  # host copy (exports record it)
        self._command_scale = a.constant(self.command_scale)
        self._command_low = a.constant(np.asarray(task.command_low, dtype=float))
        self._command_span = a.constant(np.asarray(task.command_high, dtype=float)) - self._command_low
        self.reward_terms = {k: replace(t, params=dict(t.params)) for k, t in task.rewards.items()}
        n = self.num_envs
        self.home = a.constant(robot.home_joint_pos)
        self.lo, self.hi = a.constant(robot.joint_range[:, 0]), a.constant(robot.joint_range[:, 1])
        # servo speed limit per control step [rad]
        self.max_target_step = a.constant(robot.velocity_limit * self.dt)
        self.target = a.xp.tile(self.home, (n, 1))
        self.target_filter = TargetFilter(n, self.home, task.target_filter_s, self.dt)
        self.prev_target = a.copy(self.target)
        self.policy_target, self.prev_policy_target = a.copy(self.target), a.copy(self.target)
        self.last_action = a.zeros((n, self.num_joint_actions))  # joint part only: what a deployed policy sees
        self.command = a.zeros((n, len(task.command_names)))
        self.assist_force = a.zeros((n, 2, 3))
        # (N, nbody, 6) world-frame force and torque added to every body each control step (scripted pushes of
        # the experiments); None: none
        self.external_force = None
        self.episode_step = a.ints(n)
        self.episode_sums = {k: a.zeros(n) for k in self.reward_terms}
        self.prev_foot_contact = a.bools((n, 2))
        self.diverged_count = a.ints(n)  # per environment, since construction
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=self.device)
        self.last_terms: dict[str, Array] = {}
        self.flight = FlightTracker(n, com_height_at_home(robot), self.dt, arrays=a)
        self.feet = FootTimer(n, self.dt, arrays=a)
        self.filtered_velocity = a.zeros((n, 3))  # heading-frame vx, vy, yaw rate, low-pass filtered
        self._filter_alpha = min(1.0, self.dt / max(self.env_cfg.velocity_filter_s, 1e-9))
        leg = self.scale.leg_length
        limit = np.where(robot.torque_limit > 0, robot.torque_limit, robot.weight * leg)
        self._leg_torque_scale = a.constant(np.where(np.asarray(robot.leg_mask, dtype=bool), 1.0 / limit, 0.0))
        self._filtered_velocity_scale = a.constant(np.array([leg, leg, 1.0]))
        self.robust = Robustness(self.env_cfg.robustness, self)
        self.state: SimState
        # the heading turned since the episode start, tracked only where the policy sees it or holds it
        self._heading_hold = task.heading_hold()
        tracked = task.observe_heading or self._heading_hold is not None
        self.heading = HeadingTracker(a.zeros(n)) if tracked else None
        self.commanded_heading = a.zeros(n)  # [rad] the yaw-rate command integrated since the episode start
        # the command the policy sees and eq. 1 tracks: `command`, its yaw rate steered by the heading hold
        self.seen_command = a.copy(self.command)
        self._mirror: EnvMirror | None = None
        self._reset_envs(a.arange(n))
        self.state = self._read()
        self._reset_heading(a.arange(n))
        self._obs = self._observations()

    # ----- the VecEnv contract -----
    def get_observations(self) -> TensorDict:
        return self._obs

    def reset(self) -> tuple[TensorDict, dict]:
        # on torch as in `step`: the arrays a step rebinds are inference tensors, so resets write them there too
        with torch.inference_mode(not self.arrays.on_numpy):
            return self._reset_all()

    def _reset_all(self) -> tuple[TensorDict, dict]:
        self._reset_envs(self.arrays.arange(self.num_envs))
        self.state = self._read()
        self._reset_heading(self.arrays.arange(self.num_envs))
        self._obs = self._observations()
        return self._obs, {}

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        # torch arrays made in a step are inference tensors when the trainer steps under inference mode: every step
        # runs in it, so that no later step or reset writes one outside it (an error in torch)
        with torch.inference_mode(not self.arrays.on_numpy):
            return self._step(actions)

    def _step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        xp = self.arrays.xp
        a = self.arrays.from_torch(actions)
        a = xp.where(xp.isfinite(a), a, 0.0)  # a NaN action (a diverged policy) holds the home pose
        a = xp.clip(a, -self.env_cfg.action_clip, self.env_cfg.action_clip)
        self.prev_target, self.prev_policy_target = self.target, self.policy_target
        self.policy_target, self.target = self._joint_targets(a[:, : self.num_joint_actions])
        self.sim.ctrl[:] = self.robust.delay(self.target)
        self.sim.xfrc_applied[:] = 0.0
        self.assist_force = self.assistant.forces(a[:, self.num_joint_actions :], self)
        if self.robust.pushes is not None:
            self.robust.pushes.step(self)
        if self.external_force is not None:
            self.sim.xfrc_applied[:] += self.external_force
        self.last_action = a[:, : self.num_joint_actions]
        self.prev_foot_contact = self.state.foot_contact
        diverged = self.sim.step(self.substeps)
        self.state = self._read()
        if self.heading is not None:
            self.heading.update(self.state.euler[:, 2])
        if self._heading_hold is not None:
            self.commanded_heading += self.command[:, self._heading_hold[0]] * self.dt
        self.flight.update(self.state)
        self.feet.update(self.state)
        s = self.state
        measured = xp.stack([s.base_linvel_heading[:, 0], s.base_linvel_heading[:, 1], s.yaw_rate], axis=1)
        self.filtered_velocity += self._filter_alpha * (measured - self.filtered_velocity)
        diverged |= xp.max(xp.abs(self.state.joint_vel), axis=1) > self.env_cfg.max_joint_velocity
        self.episode_step += 1

        reward, terms = self._rewards()
        reward = xp.where(diverged, 0.0, reward)
        fallen = self._fallen(self.state) & ~diverged
        time_out = (self.episode_step >= self.max_episode_length) & ~fallen & ~diverged
        done = fallen | time_out | diverged
        log = self._episode_log(done, fallen, diverged, terms)
        self.diverged_count += diverged
        ids = self.arrays.nonzero(done)
        if ids.shape[0]:
            self._reset_envs(ids)
            self.state = self._read()
            self._reset_heading(ids)
        self._resample_due_commands()
        self.episode_length_buf = self.arrays.to_torch(self.episode_step, torch.int64, copy=True)
        self._obs = self._observations()
        to_torch = self.arrays.to_torch
        extras = {"time_outs": to_torch(time_out, torch.bool), "log": log, "fallen": fallen, "diverged": diverged}
        return self._obs, to_torch(reward), to_torch(done, torch.int64), extras

    # ----- pieces -----
    def _joint_targets(self, a) -> tuple[Array, Array]:
        """The policy's own targets and the ones sent to the servos (low-passed, then slewed)."""
        policy = joint_targets(a, self.home, self.action_index, self.task.action_scale, self.lo, self.hi)
        return policy, servo_slew(self.prev_target, self.target_filter(policy), self.max_target_step)

    def _read(self) -> SimState:
        return self.reader.read(self.sim.sensordata, self.sim.qpos, self.sim.qvel, self.sim.actuator_force)

    def _fallen(self, s: SimState) -> Array:
        t = self.task
        return fallen(s.torso_pos[:, 2], s.up_z, s.nonfoot_contact, self.home_torso_z, t.fall_height, t.fall_up_z)

    def _rewards(self) -> tuple[Array, dict[str, Array]]:
        ctx = RewardContext(
            state=self.state,
            prev_foot_contact=self.prev_foot_contact,
            target=self.target,
            prev_target=self.prev_target,
            policy_target=self.policy_target,
            prev_policy_target=self.prev_policy_target,
            command=self.seen_command,
            command_scale=self._command_scale,
            assist_force=self.assist_force,
            scale=self.scale,
            dt=self.dt,
            flight=self.flight,
            feet=self.feet,
            episode_time=self._episode_time(),
            filtered_velocity=self.filtered_velocity,
            assist_cap=self.assistant.largest_force(),
            leg_torque_scale=self._leg_torque_scale,
        )
        total = self.arrays.zeros(self.num_envs)
        terms = {}
        for name, term in self.reward_terms.items():
            if term.weight == 0.0:
                continue
            value = term.weight * TERMS[term.func](ctx, **term.params) * self.dt
            terms[name] = value
            total += value
            self.episode_sums[name] += value
        self.last_terms = terms
        return total, terms

    def _episode_log(self, done: Array, fallen: Array, diverged: Array, terms: dict[str, Array]) -> dict[str, float]:
        xp = self.arrays.xp
        log: dict[str, float] = {"Env/diverged_total": float(xp.sum(self.diverged_count) + xp.sum(diverged))}
        if bool(xp.any(done)):
            seconds = self.task.episode_length_s
            for name in self.reward_terms:
                log[f"Episode_Reward/{name}"] = float(xp.mean(self.episode_sums[name][done]) / seconds)
            log["Episode/length_s"] = float(xp.mean(xp.astype(self.episode_step[done], xp.float64)) * self.dt)
            log["Episode/fall_rate"] = float(xp.mean(xp.astype(fallen[done], xp.float64)))
        return log

    def _reset_envs(self, ids: Array) -> None:
        self.sim.reset_home(ids)
        self.robust.reset(self, ids)
        self.sim.forward(ids)
        self.target[ids] = self.home
        self.target_filter.reset(ids)
        self.prev_target[ids] = self.home
        self.policy_target[ids] = self.home
        self.prev_policy_target[ids] = self.home
        self.last_action[ids] = 0.0
        self.assist_force[ids] = 0.0
        self.episode_step[ids] = 0
        self.flight.reset(ids)
        self.feet.reset(ids)
        self.filtered_velocity[ids] = 0.0
        for v in self.episode_sums.values():
            v[ids] = 0.0
        self._sample_commands(ids)

    def _reset_heading(self, ids: Array) -> None:
        """Start the heading of the environments just reset from their current yaw (after the state was read)."""
        if self.heading is not None:
            self.heading.reset(ids, self.state.euler[ids, 2])
        self.commanded_heading[ids] = 0.0

    def _steer_command(self) -> None:
        """`seen_command` from `command`: its yaw rate steered by the heading hold."""
        self.seen_command[:] = self.command
        if self._heading_hold is not None:
            i, limit = self._heading_hold
            error = self.commanded_heading - self.heading.turned
            self.seen_command[:, i] = steered_yaw_rate(self.command[:, i], error, self.task.heading_gain, limit)

    def _sample_commands(self, ids: Array) -> None:
        draws = self.rng.random((ids.shape[0], self.command.shape[1] + 1))
        cmd = self._command_low + draws[:, 1:] * self._command_span
        cmd *= draws[:, :1] >= self.task.standing_fraction  # a share of episodes stands still
        self.command[ids] = cmd

    def apply_curriculum(
        self,
        level: float,
        unassisted_share: float,
        penalty: float,
        allowance: float = 0.0,
    ) -> None:
        """Set the assistance cap, which environments get help (the first share of them does not), k_T and the
        share of the largest penalty the cap allows that is paid back (`rewards.assist_allowance`)."""
        st = self.assistant.state
        st.level = level
        st.assisted[:] = self.arrays.arange(self.num_envs) >= int(round(unassisted_share * self.num_envs))
        if "assistance" in self.reward_terms:
            self.reward_terms["assistance"].weight = -abs(penalty)
        if "assist_allowance" in self.reward_terms:
            self.reward_terms["assist_allowance"].weight = abs(penalty) * allowance

    def _resample_due_commands(self) -> None:
        every = int(round(self.task.command_resample_s / self.dt))
        due = self.arrays.nonzero((self.episode_step > 0) & (self.episode_step % every == 0))
        if due.shape[0]:
            self._sample_commands(due)
            if self.task.restart_each_command:
                self.flight.restart(due)
                self._reset_heading(due)

    def _observations(self) -> TensorDict:
        self._steer_command()  # what the policy sees now, and the next step's rewards track
        s = self.state
        policy = policy_observation(
            s.gyro,
            s.euler[:, :2],
            s.joint_pos,
            s.joint_vel,
            self.home,
            self.last_action,
            self.seen_command,
            self._command_scale,
            self.env_cfg.obs_scales,
            clock=self._clock(),
            heading_turned=self.heading.turned if self.task.observe_heading else None,
        )
        critic = critic_observation(self, policy)
        if self.robust.noise is not None:
            policy = self.robust.noise.apply(policy)  # the critic keeps the clean values
        to_torch = self.arrays.to_torch
        return TensorDict({"policy": to_torch(policy), "critic": to_torch(critic)}, batch_size=[self.num_envs])

    def _episode_time(self):
        """(N,) [s] since each episode began, in float64 on both paths: in float32 a phase that a half period ends
        on exactly (0.4 s at 0.02 s steps) falls a rounding error short of it."""
        return self.arrays.xp.astype(self.episode_step, self.arrays.xp.float64) * self.dt

    def _clock(self):
        period = self.task.gait_period_s
        if period is None:
            return None
        return self.arrays.xp.astype(gait_clock(self._episode_time(), period), self.arrays.float_dtype)

    def observation_layout(self) -> list[tuple[str, int, float]]:
        """(name, size, scale) of each block of the policy observation, in order (for export)."""
        return policy_layout(
            self.robot.nu,
            self.num_joint_actions,
            len(self.task.command_names),
            self.env_cfg.obs_scales,
            gait_clock=self.task.gait_period_s is not None,
            heading=self.task.observe_heading,
        )

    def mirror(self) -> EnvMirror:
        """The left-right mirror of its observations and actions (`spotter.sim.mirror`), built once."""
        if self._mirror is None:
            self._mirror = env_mirror(self)
        return self._mirror

    def close(self) -> None:
        pass
