"""Footstep modification: the DCM predicted at touchdown, and the landing place and touchdown time that hold it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from spotter.baseline.footsteps import StepLimits
from spotter.baseline.lipm import dcm_after, dcm_in_step, zmp_from_dcm_feedback
from spotter.baseline.walker_config import WalkerConfig


def predict_dcms(
    dcm: np.ndarray,
    zmp_ref: np.ndarray,
    dcm_eos: np.ndarray,
    times: np.ndarray,
    remaining: float,
    omega: float,
    config: WalkerConfig,
    clamp: Callable[[np.ndarray], np.ndarray],
) -> list[np.ndarray]:
    """The DCM at each of the ascending `times` ahead under the same feedback ZMP, clamped to the support by `clamp`
    as it goes (integrated exactly for the ZMP held over substeps of at most `predict_step`); `remaining`: the
    seconds left of the current step."""
    dcm, t, out = dcm.copy(), 0.0, []
    for until in times:
        while t < until - 1e-9:
            h = min(config.predict_step, until - t)
            ref = dcm_in_step(zmp_ref, dcm_eos, max(remaining - t, 0.0), omega)
            zmp = clamp(zmp_from_dcm_feedback(zmp_ref, dcm, ref, omega, config.dcm_gain))
            dcm = dcm_after(dcm, zmp, h, omega)
            t += h
        out.append(dcm.copy())
    return out


def touchdown_candidates(config: WalkerConfig, step_elapsed: float, time_left: float, dt: float) -> np.ndarray:
    """The touchdown times [s from now] tried when a footstep moves: from the earliest allowed to the nominal one."""
    earliest = max(config.min_step_time * config.step_time - step_elapsed, dt)
    latest = max(time_left, config.step_time - step_elapsed)
    return np.linspace(earliest, latest, config.timing_candidates) if latest > earliest else np.array([])


@dataclass(frozen=True)
class LandingReach:
    """For a touchdown some seconds ahead: where the next foot should land to hold the DCM predicted then (`wanted`),
    and the nearest place it can reach (within the stride limits and, unless `free`, what the swing foot covers by
    then)."""

    predicted_dcm: Callable[[float], np.ndarray]  # the DCM at touchdown, by seconds ahead
    dcm_offset: np.ndarray  # the nominal DCM offset from the next ZMP at touchdown
    sole_offset: np.ndarray  # the sole centre from the foot origin, in the world frame
    limits: StepLimits
    stance_xy: np.ndarray
    stance_yaw: float
    side: int  # the landing foot
    swing_xy: np.ndarray  # where the real swing foot is now
    swing_speed: float  # [m/s] how fast the swing foot can be redirected
    free: bool  # no swing foot yet (before the first step): only the stride limits

    def at(self, seconds: float) -> tuple[np.ndarray, np.ndarray]:
        """(wanted, reachable) landing points for a touchdown `seconds` ahead."""
        wanted = self.predicted_dcm(seconds) - self.dcm_offset - self.sole_offset
        reach = self.limits.clamp(self.stance_xy, self.stance_yaw, self.side, wanted)
        # and where the swing foot can get to by then
        move = reach - self.swing_xy
        radius = self.swing_speed * seconds
        if not self.free and np.linalg.norm(move) > radius > 0:
            reach = self.swing_xy + move * (radius / np.linalg.norm(move))
        return wanted, reach


def choose_touchdown(
    reach: LandingReach,
    candidates: np.ndarray,
    time_left: float,
    nominal_xy: np.ndarray,
    config: WalkerConfig,
    fallback: tuple[np.ndarray, np.ndarray],
) -> tuple[float, np.ndarray, np.ndarray]:
    """The touchdown time (of `candidates`, else `time_left`) whose landing costs least, with its wanted and
    reachable landing points (`fallback`'s if none has a finite cost). The cost: the landing's distance from the
    nominal footstep, the change of timing and (heavily) what the stride limits leave uncaptured, so that a push is
    answered by an earlier, moderate step rather than a late, huge one."""
    c = config
    wanted, reachable = fallback
    best, chosen = np.inf, time_left
    for seconds in candidates if len(candidates) else [time_left]:
        want, reach_xy = reach.at(seconds)
        cost = (
            (np.linalg.norm(reach_xy - nominal_xy) / c.width) ** 2
            + c.timing_weight * ((seconds - time_left) / c.step_time) ** 2
            + 100.0 * (np.linalg.norm(want - reach_xy) / c.width) ** 2
        )
        if cost < best:
            best, chosen, wanted, reachable = cost, float(seconds), want, reach_xy
    return chosen, wanted, reachable
