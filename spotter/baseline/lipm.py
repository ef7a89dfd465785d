"""Linear inverted pendulum (LIPM) and divergent component of motion (DCM) on the horizontal plane.

CoM c at constant height z_c: c'' = omega^2 (c - p), omega = sqrt(g / z_c), p the ZMP. The DCM (capture point)
xi = c + c' / omega obeys xi' = omega (xi - p); c converges to xi: c' = -omega (c - xi).
"""

from __future__ import annotations

import numpy as np


def natural_frequency(com_height: float, gravity: float = 9.81) -> float:
    """omega = sqrt(g / z_c) [1/s]."""
    return float(np.sqrt(gravity / com_height))


def capture_point(com: np.ndarray, com_vel: np.ndarray, omega: float) -> np.ndarray:
    """xi = c + c' / omega."""
    return com + com_vel / omega


def dcm_end_of_steps(zmps: np.ndarray, durations: np.ndarray, omega: float) -> np.ndarray:
    """DCM at the end of each step, built backwards from the planned footsteps.

    zmps: (n, 2) constant ZMP of each step (the support foot's centre); durations: (n,) [s]. The last step ends
    with the DCM on its ZMP (the robot comes to rest there); before it
    xi_eos[i] = p[i+1] + (xi_eos[i+1] - p[i+1]) exp(-omega T[i+1]).
    """
    n = len(zmps)
    eos = np.empty_like(zmps, dtype=float)
    eos[-1] = zmps[-1]
    for i in range(n - 2, -1, -1):
        eos[i] = zmps[i + 1] + (eos[i + 1] - zmps[i + 1]) * np.exp(-omega * durations[i + 1])
    return eos


def dcm_in_step(zmp: np.ndarray, dcm_eos: np.ndarray, time_left: float, omega: float) -> np.ndarray:
    """Reference DCM `time_left` seconds before the end of a step: p + (xi_eos - p) exp(-omega t_left)."""
    return zmp + (dcm_eos - zmp) * np.exp(-omega * time_left)


def dcm_after(dcm: np.ndarray, zmp: np.ndarray, seconds: float, omega: float) -> np.ndarray:
    """Where the DCM will be after `seconds` with the ZMP held at `zmp`: p + (xi - p) exp(omega t)."""
    return zmp + (dcm - zmp) * np.exp(omega * seconds)


def zmp_from_dcm_feedback(
    zmp_ref: np.ndarray, dcm: np.ndarray, dcm_ref: np.ndarray, omega: float, gain: float
) -> np.ndarray:
    """ZMP that makes the DCM error decay at rate `gain`: p = p_ref + (1 + k / omega) (xi - xi_ref)."""
    return zmp_ref + (1.0 + gain / omega) * (dcm - dcm_ref)


def lipm_step(com: np.ndarray, com_vel: np.ndarray, zmp: np.ndarray, omega: float, dt: float):
    """Exact LIPM state after `dt` with the ZMP held: returns (c, c')."""
    ch, sh = np.cosh(omega * dt), np.sinh(omega * dt)
    rel = com - zmp
    return zmp + rel * ch + com_vel * sh / omega, rel * omega * sh + com_vel * ch
