"""Per-episode flight bookkeeping for the jumping skills: airborne phases, apex rise, yaw turned in the air.

Array-API code (`spotter.sim.arrays`): the trackers hold arrays of the environment's kind and update them with
masks, so nothing is read back per step.
"""

from __future__ import annotations

import math
from typing import Any

from spotter.sim.arrays import Arrays
from spotter.sim.state import SimState


# [s] both feet off the floor for less than this (a control step or so: a shuffle, a foot chattering) is no flight
MIN_FLIGHT_S = 0.04
# a jump counts when its apex rise is within this share of the commanded rise (evaluation, and the gated hint)
APEX_TOLERANCE = 0.5


class FlightTracker:
    """Updated once per control step; reset per environment with the episode."""

    def __init__(
        self,
        num_envs: int,
        home_com_z: float,
        dt: float,
        min_flight_s: float = MIN_FLIGHT_S,
        arrays: Arrays | None = None,
    ):
        a = arrays or Arrays.numpy()
        self.xp = a.xp
        self.home_com_z, self.dt, self.min_flight_s = home_com_z, dt, min_flight_s
        self.airborne = a.bools(num_envs)  # no foot on the floor
        self.flights = a.ints(num_envs)  # completed flights (take-off to landing, >= min_flight_s)
        self.jump_apex = a.zeros(num_envs)  # [m] highest apex rise of the episode's completed flights
        self.air_time = a.zeros(num_envs)  # [s] of the current or last flight
        self.rise = a.zeros(num_envs)  # [m] current CoM height over the home CoM height
        self.apex = a.zeros(num_envs)  # [m] highest rise in the current or last flight
        self.yaw_in_air = a.zeros(num_envs)  # [rad] yaw turned during all flights of the episode
        # a rotation jump turns in one flight; the sum above cannot tell it from a turn split over several hops
        self.flight_yaw = a.zeros(num_envs)  # [rad] yaw turned in the current or last flight
        self.max_flight_yaw = a.zeros(num_envs)  # [rad] the completed flight that turned most (signed)
        self.since_landing = a.full(num_envs, math.inf)  # [s] since the last completed flight's landing
        self.just_landed = a.bools(num_envs)  # a completed flight landed this step
        # the figures above from `flights` to `max_flight_yaw` are per round (`restart`); these per episode
        self.rounds = a.ints(num_envs) + 1  # rounds begun, this one included
        self.episode_flights = a.ints(num_envs)
        self.episode_yaw_in_air = a.zeros(num_envs)  # [rad]

    def update(self, s: SimState) -> None:
        xp = self.xp
        airborne = ~xp.any(s.foot_contact, axis=1)
        took_off = airborne & ~self.airborne
        landed = self.airborne & ~airborne
        self.rise = s.com_pos[:, 2] - self.home_com_z
        self.apex = xp.where(took_off, 0.0, self.apex)
        self.air_time = xp.where(took_off, 0.0, self.air_time)
        self.air_time = xp.where(airborne, self.air_time + self.dt, self.air_time)
        self.apex = xp.where(airborne, xp.maximum(self.apex, self.rise), self.apex)
        turned = xp.where(airborne, s.yaw_rate * self.dt, 0.0)
        self.yaw_in_air += turned
        self.flight_yaw = xp.where(took_off, 0.0, self.flight_yaw) + turned
        self.just_landed = landed & (self.air_time >= self.min_flight_s - 1e-9)
        most = self.just_landed & (xp.abs(self.flight_yaw) > xp.abs(self.max_flight_yaw))
        self.max_flight_yaw = xp.where(most, self.flight_yaw, self.max_flight_yaw)
        self.flights += self.just_landed
        self.episode_flights += self.just_landed
        self.episode_yaw_in_air += turned
        self.jump_apex = xp.where(self.just_landed, xp.maximum(self.jump_apex, self.apex), self.jump_apex)
        self.since_landing = xp.where(self.just_landed, 0.0, self.since_landing + self.dt)
        self.airborne = airborne

    def reset(self, ids: Any) -> None:
        """A new episode."""
        self.restart(ids)
        self.airborne[ids] = False
        self.air_time[ids] = 0.0
        self.apex[ids] = 0.0
        self.rise[ids] = 0.0
        self.since_landing[ids] = math.inf
        self.just_landed[ids] = False
        self.rounds[ids] = 1
        self.episode_flights[ids] = 0
        self.episode_yaw_in_air[ids] = 0.0

    def restart(self, ids: Any) -> None:
        """A new round of the skill within the episode: the round's flights, best apex and turns start again (a
        flight under way counts to the new round when it lands)."""
        self.flights[ids] = 0
        self.jump_apex[ids] = 0.0
        self.yaw_in_air[ids] = 0.0
        self.flight_yaw[ids] = 0.0
        self.max_flight_yaw[ids] = 0.0
        self.rounds[ids] += 1


class FootTimer:
    """Per-foot swing bookkeeping for walking: how long each foot has been in the air, and on the floor."""

    def __init__(self, num_envs: int, dt: float, arrays: Arrays | None = None):
        a = arrays or Arrays.numpy()
        self.xp = a.xp
        self.dt = dt
        self.air_time = a.zeros((num_envs, 2))  # [s] the foot has been off the floor (0 while in contact)
        self.contact_time = a.zeros((num_envs, 2))  # [s] the foot has been on the floor (0 while in the air)

    def update(self, s: SimState) -> None:
        xp = self.xp
        contact = s.foot_contact
        self.air_time = xp.where(contact, 0.0, self.air_time + self.dt)
        self.contact_time = xp.where(contact, self.contact_time + self.dt, 0.0)

    def reset(self, ids: Any) -> None:
        self.air_time[ids] = 0.0
        self.contact_time[ids] = 0.0
