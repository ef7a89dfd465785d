"""Per-episode flight bookkeeping for the jumping skills: airborne phases, apex rise, yaw turned in the air."""

from __future__ import annotations

import numpy as np

from spotter.sim.state import SimState


# [s] both feet off the floor for less than this (a control step or so: a shuffle, a foot chattering) is no flight
MIN_FLIGHT_S = 0.04


class FlightTracker:
    """Updated once per control step; reset per environment with the episode."""

    def __init__(self, num_envs: int, home_com_z: float, dt: float, min_flight_s: float = MIN_FLIGHT_S):
        self.home_com_z, self.dt, self.min_flight_s = home_com_z, dt, min_flight_s
        self.airborne = np.zeros(num_envs, dtype=bool)  # no foot on the floor
        self.flights = np.zeros(num_envs, dtype=np.int64)  # completed flights (take-off to landing, >= min_flight_s)
        self.jump_apex = np.zeros(num_envs)  # [m] highest apex rise of the episode's completed flights
        self.air_time = np.zeros(num_envs)  # [s] of the current or last flight
        self.rise = np.zeros(num_envs)  # [m] current CoM height over the home CoM height
        self.apex = np.zeros(num_envs)  # [m] highest rise in the current or last flight
        self.yaw_in_air = np.zeros(num_envs)  # [rad] yaw turned during all flights of the episode
        self.since_landing = np.full(num_envs, np.inf)  # [s] since the last completed flight's landing
        self.just_landed = np.zeros(num_envs, dtype=bool)  # a completed flight landed this step

    def update(self, s: SimState) -> None:
        airborne = ~s.foot_contact.any(axis=1)
        took_off = airborne & ~self.airborne
        landed = self.airborne & ~airborne
        self.rise = s.com_pos[:, 2] - self.home_com_z
        self.apex[took_off] = 0.0
        self.air_time[took_off] = 0.0
        self.air_time[airborne] += self.dt
        self.apex = np.where(airborne, np.maximum(self.apex, self.rise), self.apex)
        self.yaw_in_air += np.where(airborne, s.yaw_rate * self.dt, 0.0)
        self.just_landed = landed & (self.air_time >= self.min_flight_s - 1e-9)
        self.flights += self.just_landed
        self.jump_apex = np.where(self.just_landed, np.maximum(self.jump_apex, self.apex), self.jump_apex)
        self.since_landing = np.where(self.just_landed, 0.0, self.since_landing + self.dt)
        self.airborne = airborne

    def reset(self, ids: np.ndarray) -> None:
        self.airborne[ids] = False
        self.flights[ids] = 0
        self.air_time[ids] = 0.0
        self.apex[ids] = 0.0
        self.jump_apex[ids] = 0.0
        self.rise[ids] = 0.0
        self.yaw_in_air[ids] = 0.0
        self.since_landing[ids] = np.inf
        self.just_landed[ids] = False


class FootTimer:
    """Per-foot swing bookkeeping for walking: time in the air, and the swing that just ended at a touchdown."""

    def __init__(self, num_envs: int, dt: float):
        self.dt = dt
        self.air_time = np.zeros((num_envs, 2))  # [s] the foot has been off the floor (0 while in contact)
        self.contact_time = np.zeros((num_envs, 2))  # [s] the foot has been on the floor (0 while in the air)
        self.touchdown = np.zeros((num_envs, 2), dtype=bool)  # landed this step
        self.last_swing = np.zeros((num_envs, 2))  # [s] duration of the swing that ended at the touchdown
        self.contact = np.zeros((num_envs, 2), dtype=bool)

    def update(self, s: SimState) -> None:
        contact = s.foot_contact
        self.touchdown = contact & ~self.contact
        self.last_swing = np.where(self.touchdown, self.air_time, self.last_swing)
        self.air_time = np.where(contact, 0.0, self.air_time + self.dt)
        self.contact_time = np.where(contact, self.contact_time + self.dt, 0.0)
        self.contact = contact.copy()

    def reset(self, ids: np.ndarray) -> None:
        self.air_time[ids] = 0.0
        self.contact_time[ids] = 0.0
        self.touchdown[ids] = False
        self.last_swing[ids] = 0.0
        self.contact[ids] = True  # episodes start standing on both feet
