"""Capture-point walking controller with footstep modification (after Kojio et al., IROS 2019, simplified).

Per control step:
1. the DCM reference of the current step, built backwards from the next planned footsteps (`lipm`);
2. DCM feedback to a desired ZMP, clamped to the support foot's sole (both soles before the first step);
3. a CoM reference that follows the DCM reference (c' = omega (xi_ref - c)) and a CoM command that leans
   against the DCM error (a stiff position-controlled leg turns that offset into ankle torque); the base's
   roll and pitch are fed back the same way;
4. when the DCM predicted at touchdown (under the clamped feedback ZMP) misses the plan by more than a
   deadband, the next footstep moves within the stride limits and within what the real swing foot can reach
   in time, and its touchdown time is chosen (earliest allowed to nominal) to keep the landing near the plan;
   a falling detector says when even the best landing leaves the DCM outside the next sole, and which way;
   a swing foot touching the floor near its target in the second half of the swing ends the step, and the
   stance foot is then where it really landed;
5. swing foot: cubic segments from its current position and velocity, to the apex by mid-step and down onto
   the (possibly moved) target at touchdown, staying up while a moved target is still far;
6. joint targets for both legs by inverse kinematics (the swing leg from the measured base pose, so that it
   lands where it is sent and flat however the body leans; the stance leg from the commanded one, with the
   attitude correction), arms and the rest at the home pose.

It writes the same position targets a learned policy writes, so the torques of the two compare.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from spotter.baseline.footsteps import LEFT, RIGHT, Footstep, plan_footsteps
from spotter.baseline.ik import LegIK, frame_tilt, frame_yaw, quat_mul, yaw_quat
from spotter.baseline.landing import LandingReach, choose_touchdown, predict_dcms, touchdown_candidates
from spotter.baseline.lipm import (
    capture_point,
    dcm_after,
    dcm_end_of_steps,
    dcm_in_step,
    natural_frequency,
    zmp_from_dcm_feedback,
)
from spotter.baseline.support import clamp_to_both_soles, clamp_to_sole, rot2, sole_rect
from spotter.baseline.swing import min_jerk, swing_foot_step
from spotter.baseline.walker_config import StepEvent, WalkerConfig
from spotter.robots import Robot
from spotter.robots.robot import home_data


class CapturePointWalker:
    """Call `reset(data)` once, then `control(data, command)` every control period; it returns joint targets."""

    def __init__(self, robot: Robot, config: WalkerConfig | None = None):
        self.robot, self.model = robot, robot.model
        self.dt = robot.control_dt
        home = home_data(self.model)
        self.feet = robot.foot_bodies
        self.com_height = float(home.subtree_com[1, 2])
        self.omega = natural_frequency(self.com_height)
        self.base_home_pos = home.qpos[:3].copy()
        self.base_home_quat = home.qpos[3:7].copy()
        self.com_to_base = home.qpos[:3] - home.subtree_com[1]  # base position relative to the CoM
        self.foot_home_quat = [home.xquat[f].copy() for f in self.feet]
        self.foot_height = [float(home.xpos[f, 2]) for f in self.feet]  # foot origin over the floor, standing
        self.base_home_tilt = frame_tilt(home.xmat[1].reshape(3, 3))
        self.foot_home_yaw = [frame_yaw(home.xmat[f].reshape(3, 3)) for f in self.feet]
        self.contact_sensors = [robot.sensor("foot_left_contacts"), robot.sensor("foot_right_contacts")]
        self.soles = [sole_rect(self.model, f) for f in self.feet]
        width = float(abs(home.xpos[self.feet[0], 1] - home.xpos[self.feet[1], 1]))
        self.config = config or WalkerConfig.for_robot(self.com_height, width)
        self.ik = LegIK(robot, iterations=self.config.ik_iterations, tolerance=self.config.ik_tolerance * robot.height)
        if self.config.start_time <= 0:
            self.config.start_time = 3.0 / self.omega
        self.q_home = robot.home_joint_pos.copy()

    # ----- state -----
    def reset(self, data: mujoco.MjData) -> None:
        mujoco.mj_comPos(self.model, data)
        self.time = 0.0
        self.q_target = self.q_home.copy()
        self.q_prev = self.q_home.copy()
        self.leg_tilt = [np.zeros(2), np.zeros(2)]  # each leg's IK base frame (see `_leg_frames`)
        self.leg_shift = [np.zeros(3), np.zeros(3)]
        self._tilt_fade = [np.zeros(2), np.zeros(2)]
        self._shift_fade = [np.zeros(3), np.zeros(3)]
        self._leg_swinging = [False, False]
        self.com_ref = data.subtree_com[1, :2].copy()
        self.com_cmd = self.com_ref.copy()
        self.foot_xy = [data.xpos[f, :2].copy() for f in self.feet]
        self.foot_yaw = [0.0, 0.0]
        self.starting = True  # the weight shift before the first step
        self.step_elapsed = 0.0
        self.step_duration = self.config.start_time
        self.stance = RIGHT  # the first swing is the left foot
        self.swing_start = (self.foot_xy[LEFT].copy(), 0.0)
        self.swing_target: Footstep | None = None
        self.swing_pos, self.swing_vel = np.zeros(3), np.zeros(3)
        self.events: list[StepEvent] = []
        self.adjustments = 0
        self.falling = False
        self.falling_direction = np.zeros(2)
        self.steps_taken = 0
        self._adjusted_this_step = False
        self._stance_latched = False
        self.dcm, self.dcm_ref, self.zmp = self.com_cmd.copy(), self.com_cmd.copy(), self.com_cmd.copy()
        self.saturated = False
        self.command = np.zeros(3)  # the command followed now, ramped
        self.tilt = np.zeros(2)
        self._plan_cache: tuple | None = None
        self._reference_cache: tuple | None = None

    def sole_center(self, side: int, xy: np.ndarray | None = None, yaw: float | None = None) -> np.ndarray:
        xy = self.foot_xy[side] if xy is None else xy
        yaw = self.foot_yaw[side] if yaw is None else yaw
        return xy + rot2(yaw) @ self.soles[side][0]

    # ----- planning -----
    def _plan(self, command: tuple[float, float, float]) -> list[Footstep]:
        """The planned footsteps, recomputed only when the stance foot or the followed command changed."""
        c = self.config
        key = (self.stance, *self.foot_xy[self.stance], self.foot_yaw[self.stance], *command)
        if self._plan_cache is None or self._plan_cache[0] != key:
            stance = Footstep(self.stance, self.foot_xy[self.stance], self.foot_yaw[self.stance])
            self._plan_cache = (key, plan_footsteps(stance, command, c.step_time, c.width, c.horizon))
        return self._plan_cache[1]

    # ----- the control step -----
    def control(self, data: mujoco.MjData, command: tuple[float, float, float]) -> np.ndarray:
        c, w, dt = self.config, self.omega, self.dt
        mujoco.mj_subtreeVel(self.model, data)
        com, com_vel = data.subtree_com[1, :2].copy(), data.subtree_linvel[1, :2].copy()
        self.dcm = capture_point(com, com_vel, w)
        self.tilt = frame_tilt(data.xmat[1].reshape(3, 3)) - self.base_home_tilt
        self.swing_actual = data.xpos[self.feet[1 - self.stance], :2].copy()  # the real swing foot
        self._touchdown_from(data)

        step = c.max_accel * dt
        self.command = self.command + np.clip(np.asarray(command, dtype=float) - self.command, -step, step)
        plan = self._plan(tuple(self.command))
        if self.swing_target is None:
            self.swing_target = plan[0]
        zmps, eos = self._reference([self.swing_target] + plan[1:])
        self._track(zmps, eos)
        # the DCM predicted at touchdown is off the plan (the support cannot hold it): move the next footstep
        # (unclamped, the feedback ZMP makes a DCM error decay until touchdown: a small one cannot move the landing
        # by the deadband, so the prediction is skipped)
        off_track = self.saturated or np.linalg.norm(self.dcm - self.dcm_ref) > c.track_band * c.deadband * c.width
        if off_track and not self.starting and c.modify_footsteps and self._modify_footstep(zmps, eos, plan[0]):
            zmps, eos = self._reference([self.swing_target] + plan[1:])
            self._track(zmps, eos)

        # the CoM reference follows the DCM reference (c' = omega (xi_ref - c)), drawn a little towards the
        # measured CoM; the command leans against the DCM error: a stiff position-controlled leg turns that
        # offset into ankle torque, which moves the real ZMP the way the feedback ZMP asks
        self.com_ref += w * (self.dcm_ref - self.com_ref) * dt
        self.com_ref += c.com_pull * (com - self.com_ref)
        self.com_cmd = self.com_ref + c.com_feedback * (self.dcm_ref - self.dcm)

        self._advance(dt)
        return self._joint_targets(data)

    def _touchdown_from(self, data: mujoco.MjData) -> None:
        """An early touchdown (`early_touchdown`): the swing foot on the floor in the second half of its swing
        ends the step now."""
        c = self.config
        swing = 1 - self.stance
        late = self.step_elapsed > 0.5 * self.step_duration and self.step_elapsed < self.step_duration - self.dt
        if self.swing_target is not None:  # and on its way down near the target, not caught on the way there
            foot_xy = data.xpos[self.feet[swing], :2]  # the real foot: it lags the sent one after a late change
            near = np.linalg.norm(foot_xy - self.swing_target.xy) < c.touchdown_radius * c.width
            late = late and near and self.swing_pos[2] - self.foot_height[swing] < 0.5 * c.step_height
        if c.early_touchdown and not self.starting and late and data.sensordata[self.contact_sensors[swing]][0] > 0:
            self.step_duration = self.step_elapsed + self.dt
        self._latch_stance(data)

    def _latch_stance(self, data: mujoco.MjData) -> None:
        """The stance foot is where it really landed (joint compliance moves landings off their targets): its
        position is read at the first control step of the step on which it touches the floor, then held."""
        if self.starting or self._stance_latched or not self.config.measured_landing:
            return
        foot = self.feet[self.stance]
        if data.sensordata[self.contact_sensors[self.stance]][0] > 0:
            self.foot_xy[self.stance] = data.xpos[foot, :2].copy()
            self.foot_yaw[self.stance] = frame_yaw(data.xmat[foot].reshape(3, 3)) - self.foot_home_yaw[self.stance]
            self._stance_latched = True

    def _track(self, zmps: np.ndarray, eos: np.ndarray) -> None:
        """The DCM reference now and the feedback ZMP, clamped to the support (`saturated` when clamped)."""
        c, w = self.config, self.omega
        time_left = max(self.step_duration - self.step_elapsed, 0.0)
        self.dcm_ref = dcm_in_step(zmps[0], eos[0], time_left, w)
        wanted = zmp_from_dcm_feedback(zmps[0], self.dcm, self.dcm_ref, w, c.dcm_gain)
        self.zmp = self._clamp_to_support(wanted)
        self.saturated = bool(np.linalg.norm(wanted - self.zmp) > 0.02 * c.width)

    def _reference(self, steps: list[Footstep]) -> tuple[np.ndarray, np.ndarray]:
        """ZMP of the current step and the planned ones, and the DCM at the end of each (built backwards).

        Before the first step the ZMP rests between the feet while the DCM moves towards the first stance foot.
        Cached: the end-of-step DCMs do not depend on the current step's duration.
        """
        key = (self.starting, self.stance, *self.foot_xy[0], *self.foot_xy[1], *self.foot_yaw)
        key += tuple(v for f in steps for v in (*f.xy, f.yaw))
        if self._reference_cache is None or self._reference_cache[0] != key:
            self._reference_cache = (key, self._build_reference(steps))
        return self._reference_cache[1]

    def _build_reference(self, steps: list[Footstep]) -> tuple[np.ndarray, np.ndarray]:
        c = self.config
        if self.starting:
            zmps = [0.5 * (self.sole_center(LEFT) + self.sole_center(RIGHT)), self.sole_center(self.stance)]
        else:
            zmps = [self.sole_center(self.stance)]
        zmps += [self.sole_center(f.side, f.xy, f.yaw) for f in steps]
        durations = [self.step_duration] + [c.step_time] * (len(zmps) - 1)
        zmps = np.asarray(zmps)
        return zmps, dcm_end_of_steps(zmps, np.asarray(durations), self.omega)

    def _clamp_to_support(self, zmp: np.ndarray) -> np.ndarray:
        if self.starting:
            return clamp_to_both_soles(zmp, self.soles, self.foot_xy, self.foot_yaw, self.config.sole_margin)
        side = self.stance
        return clamp_to_sole(zmp, self.soles[side], self.foot_xy[side], self.foot_yaw[side], self.config.sole_margin)

    def _modify_footstep(self, zmps: np.ndarray, eos: np.ndarray, nominal: Footstep) -> bool:
        """Move the next footstep and choose its touchdown time so that the DCM predicted at touchdown is held.

        Over touchdown times from the earliest allowed to the nominal one, the landing that captures the
        predicted DCM is clamped to the stride limits; the time chosen minimises the landing's distance from the
        nominal footstep, the change of timing and (heavily) what the stride limits leave uncaptured: a push is
        answered by an earlier, moderate step rather than a late, huge one. Returns whether anything changed."""
        c = self.config
        time_left = max(self.step_duration - self.step_elapsed, 0.0)
        changed = False
        target = self.swing_target
        candidates = touchdown_candidates(c, self.step_elapsed, time_left, self.dt)
        reach = self._landing_reach(zmps, eos, np.unique(np.append(candidates, time_left)))
        wanted, reachable = reach.at(time_left)
        if np.linalg.norm(wanted - target.xy) <= c.deadband * c.width:
            return False  # on track: the planned footstep holds the DCM
        chosen, wanted, reachable = choose_touchdown(reach, candidates, time_left, nominal.xy, c, (wanted, reachable))
        if abs(chosen - time_left) > 0.5 * self.dt:
            if chosen < time_left:
                self.events.append(StepEvent(self.time, "shorten", {"time_left": round(chosen, 3)}))
            self.step_duration = self.step_elapsed + chosen
            changed = True
        self._detect_falling(target, wanted, reachable)
        moved = float(np.linalg.norm(reachable - target.xy))
        if moved > 1e-4:
            if moved > c.adjust_tolerance * c.width and not self._adjusted_this_step:
                self.adjustments += 1
                self._adjusted_this_step = True
                self.events.append(StepEvent(self.time, "adjust", {"moved_m": round(moved, 4)}))
            self.swing_target = Footstep(target.side, reachable, target.yaw)
            changed = True
        return changed

    def _landing_reach(self, zmps: np.ndarray, eos: np.ndarray, times: np.ndarray) -> LandingReach:
        """Where the next foot should land and can land for a touchdown some seconds ahead: the DCM predicted under
        the clamped feedback ZMP (one path over `times`, the candidate touchdown times) or, without
        `predict_with_feedback`, under the ZMP held at the support foot's centre."""
        c, w = self.config, self.omega
        target = self.swing_target
        if c.predict_with_feedback:
            remaining = self.step_duration - self.step_elapsed
            dcms = predict_dcms(self.dcm, zmps[0], eos[0], times, remaining, w, c, self._clamp_to_support)
            path = dict(zip(times.tolist(), dcms))

            def predicted(seconds: float) -> np.ndarray:
                return path[float(seconds)]

        else:

            def predicted(seconds: float) -> np.ndarray:
                return dcm_after(self.dcm, zmps[0], seconds, w)

        return LandingReach(
            predicted_dcm=predicted,
            dcm_offset=eos[0] - zmps[1],  # the nominal DCM offset from the next ZMP at touchdown
            sole_offset=rot2(target.yaw) @ self.soles[target.side][0],
            limits=c.limits,
            stance_xy=self.foot_xy[self.stance],
            stance_yaw=self.foot_yaw[self.stance],
            side=target.side,
            swing_xy=self.swing_actual,
            swing_speed=c.swing_speed * self.com_height,
            free=self.starting,
        )

    def _detect_falling(self, target: Footstep, wanted: np.ndarray, reachable: np.ndarray) -> None:
        """Falling, once: what the landing misses, the next support's ZMP cannot take (it is outside the sole)."""
        c = self.config
        tolerance = 0.05 * c.width
        miss_local = rot2(target.yaw).T @ (wanted - reachable)
        half = (1.0 - c.sole_margin) * self.soles[target.side][1]
        capturable = bool(np.all(np.abs(miss_local) <= np.maximum(half, 2 * tolerance)))
        if not capturable and not self.falling:
            self.falling = True
            direction = self.dcm - self.sole_center(self.stance)
            self.falling_direction = direction / max(np.linalg.norm(direction), 1e-9)
            miss = round(float(np.linalg.norm(wanted - reachable)), 3)
            detail = {"direction": self.falling_direction.round(3).tolist(), "miss_m": miss}
            self.events.append(StepEvent(self.time, "falling", detail))

    def _advance(self, dt: float) -> None:
        self._move_swing_foot(dt)
        self.time += dt
        self.step_elapsed += dt
        if self.step_elapsed < self.step_duration - 1e-9:
            return
        if not self.starting:  # touchdown: the swing foot is where it was sent; it becomes the stance foot
            t = self.swing_target
            self.foot_xy[t.side], self.foot_yaw[t.side] = t.xy.copy(), t.yaw
            self.stance = t.side
            self.steps_taken += 1
        self.starting = False
        self.step_elapsed = 0.0
        self.step_duration = self.config.step_time
        swing = RIGHT if self.stance == LEFT else LEFT
        self.swing_start = (self.foot_xy[swing].copy(), self.foot_yaw[swing])
        self.swing_pos = np.array([*self.foot_xy[swing], self.foot_height[swing]])
        self.swing_vel = np.zeros(3)
        self.swing_target = None
        self._adjusted_this_step = False
        self._stance_latched = False
        if self.falling and np.linalg.norm(self.dcm - self.sole_center(self.stance)) < self.config.width:
            self.falling = False

    # ----- kinematics -----
    def _foot_poses(self) -> tuple[list[np.ndarray], list[float]]:
        pos, yaw = [], []
        for side in (LEFT, RIGHT):
            if self.starting or side == self.stance or self.swing_target is None:
                pos.append(np.array([*self.foot_xy[side], self.foot_height[side]]))
                yaw.append(self.foot_yaw[side])
                continue
            pos.append(self.swing_pos.copy())
            phase = min(self.step_elapsed / max(self.step_duration, 1e-6), 1.0)
            start_yaw = self.swing_start[1]
            yaw.append(start_yaw + min_jerk(phase) * (self.swing_target.yaw - start_yaw))
        return pos, yaw

    def _move_swing_foot(self, dt: float) -> None:
        """The swing foot `dt` on (`swing_foot_step`): to the apex by mid-step, then down onto the target at
        touchdown, staying up while a moved target is still far."""
        if self.starting or self.swing_target is None:
            return
        c = self.config
        time_left = max(self.step_duration - self.step_elapsed, 0.0)
        goal = np.array([*self.swing_target.xy, self.foot_height[self.swing_target.side]])
        # a moved target still farther than the nominal swing would have left: stay up until the foot is over it
        nominal_left = 2.0 * float(np.hypot(*self.command[:2])) * time_left + c.apex_radius * c.width
        to_apex = 0.5 * c.step_time - self.step_elapsed
        self.swing_pos, self.swing_vel = swing_foot_step(
            self.swing_pos, self.swing_vel, goal, c.step_height, time_left, to_apex, nominal_left, dt
        )

    def _leg_frames(self, data: mujoco.MjData, base_pos: np.ndarray) -> None:
        """Each leg's base frame for the IK, as a tilt (roll, pitch) and a position offset from the commanded
        base: the stance leg's is the attitude correction (-gain x measured tilt, at the commanded position: it
        drives the body upright), the swing leg's the measured base tilt (so that its foot lands where it is sent
        and flat however the body leans). When the legs swap roles, the jump between the two fades out with time
        constant `frame_blend_time`, so that the joint targets stay continuous."""
        c = self.config
        fade = math.exp(-self.dt / max(c.frame_blend_time, 1e-9))
        roles = []
        for side in (LEFT, RIGHT):
            swinging = c.swing_from_measured and not self.starting and side != self.stance
            tilt = self.tilt if swinging else -c.attitude_gain * self.tilt
            shift = data.qpos[:3] - base_pos if swinging and c.swing_measured_position else np.zeros(3)
            roles.append(swinging)
            if swinging != self._leg_swinging[side]:  # role change: keep the frame where it was, then fade
                self._tilt_fade[side] = self.leg_tilt[side] - tilt
                self._shift_fade[side] = self.leg_shift[side] - shift
            self._tilt_fade[side] *= fade
            self._shift_fade[side] *= fade
            self.leg_tilt[side] = tilt + self._tilt_fade[side]
            self.leg_shift[side] = shift + self._shift_fade[side]
        self._leg_swinging = roles

    def _joint_targets(self, data: mujoco.MjData) -> np.ndarray:
        foot_pos, foot_yaw = self._foot_poses()
        base_yaw = 0.5 * (foot_yaw[0] + foot_yaw[1])
        offset = np.zeros(3)
        offset[:2] = rot2(base_yaw) @ self.com_to_base[:2]
        base_pos = np.array([*self.com_cmd, self.com_height]) + offset
        base_pos[2] = self.base_home_pos[2]
        self._leg_frames(data, base_pos)
        foot_quat = [quat_mul(yaw_quat(y), q) for y, q in zip(foot_yaw, self.foot_home_quat)]
        bases = []
        for side in (LEFT, RIGHT):
            tilt = np.zeros(4)
            mujoco.mju_euler2Quat(tilt, np.array([*self.leg_tilt[side], 0.0]), "xyz")
            quat = quat_mul(yaw_quat(base_yaw), quat_mul(tilt, self.base_home_quat))
            bases.append((base_pos + self.leg_shift[side], quat))
        guess = self.q_target + (self.q_target - self.q_prev)  # the last motion continued: fewer iterations
        self.q_prev = self.q_target
        self.q_target = self.ik.solve_legs(guess, bases, foot_pos, foot_quat)
        return self.q_target
