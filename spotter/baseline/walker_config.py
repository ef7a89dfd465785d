"""The capture-point walker's settings (`WalkerConfig`, with the command limits they imply) and its `StepEvent`s."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from spotter.baseline.footsteps import StepLimits
from spotter.baseline.lipm import natural_frequency


@dataclass
class WalkerConfig:
    step_time: float  # [s] single support per step
    step_height: float  # [m] swing apex over the floor
    width: float  # [m] foot centre to centre
    limits: StepLimits
    dcm_gain: float = 3.0  # [1/s] DCM error decay rate of the ZMP feedback
    com_pull: float = 0.02  # share of the gap from the CoM reference to the measured CoM closed per control step
    com_feedback: float = 0.5  # CoM command offset per unit DCM error (negative feedback through the legs)
    sole_margin: float = 0.1  # share of the sole's half size kept free when clamping the ZMP
    deadband: float = 0.3  # share of the step width the predicted landing may miss before the footstep moves
    adjust_tolerance: float = 0.25  # footstep moves above this share of the step width count as adjustments
    min_step_time: float = 0.5  # share of step_time: the earliest touchdown of a shortened step
    apex_radius: float = 0.25  # share of the step width: a swing foot farther from its target stays up
    ik_iterations: int = 2  # Newton steps per control step (warm-started from the last motion continued)
    ik_tolerance: float = 3e-4  # foot position error the IK stops at, per metre of robot height
    track_band: float = 1.0  # share of the deadband: unclamped DCM errors below it skip the footstep test
    swing_speed: float = 1.0  # [CoM heights / s] how fast a swing foot can be redirected
    predict_step: float = 0.1  # [s] substep of the DCM prediction
    timing_candidates: int = 7  # touchdown times tried when a footstep moves
    timing_weight: float = 1.0  # cost of a timing change (per step time, squared) against a footstep move
    start_time: float = 0.0  # [s] initial shift of the weight onto the first stance foot (0: 3 / omega)
    horizon: int = 4  # planned footsteps ahead
    predict_with_feedback: bool = True  # DCM at touchdown under the clamped feedback ZMP (else: ZMP at the centre)
    measured_landing: bool = True  # plan from where the stance foot landed, not where it was sent
    max_accel: float = 0.2  # [m/s^2, rad/s^2] the followed command ramps towards the given one
    attitude_gain: float = 1.0  # base roll/pitch command opposite to the measured tilt, per unit tilt
    early_touchdown: bool = True  # the swing foot's contact in its second half ends the step
    touchdown_radius: float = 0.5  # ... when it is sent within this share of the step width of its target
    modify_footsteps: bool = True  # off: the plain DCM tracker on fixed footsteps (an ablation)
    swing_from_measured: bool = True  # swing leg joints from the measured base pose (else the commanded one)
    swing_measured_position: bool = True  # ... its position too (else only its tilt)
    frame_blend_time: float = 0.1  # [s] time constant of each leg's IK base frame (see `_leg_frames`)

    def top_speeds(self) -> dict[str, float]:
        """The largest commands [m/s] the footstep limits allow: one longest step per step time (sideways, one
        widest step per two, since every other step closes the stance back to the nominal width)."""
        return {
            "forward": self.limits.max_forward / self.step_time,
            "backward": self.limits.max_backward / self.step_time,
            "sideways": (self.limits.max_width - self.width) / (2.0 * self.step_time),
        }

    def check_command(self, speed: float, lateral: float) -> None:
        """A ValueError for a command past `top_speeds` (the controller would clamp every step and fall behind)."""
        top = self.top_speeds()
        limit = top["forward"] if speed >= 0 else top["backward"]
        if abs(speed) > limit:
            raise ValueError(
                f"speed {speed:g} m/s is past what this robot's footstep limits allow "
                f"({-top['backward']:.3f} to {top['forward']:.3f} m/s)"
            )
        if abs(lateral) > top["sideways"]:
            raise ValueError(f"lateral {lateral:g} m/s is past the footstep limits (at most {top['sideways']:.3f} m/s)")

    @staticmethod
    def for_robot(com_height: float, width: float) -> "WalkerConfig":
        """Step timing from the pendulum's frequency, lengths from the CoM height (standing in for leg length)."""
        omega, leg = natural_frequency(com_height), com_height
        return WalkerConfig(
            step_time=float(np.clip(2.2 / omega, 0.25, 0.8)),
            step_height=0.06 * leg,
            width=width,
            limits=StepLimits(
                max_forward=0.5 * leg, max_backward=0.35 * leg, min_width=0.8 * width, max_width=width + 0.4 * leg
            ),
        )


@dataclass
class StepEvent:
    time: float
    kind: str  # "adjust" (footstep moved), "shorten" (earlier touchdown), "falling"
    detail: dict = field(default_factory=dict)
