"""Each reward term against a hand computation on a constructed state."""

import math

import numpy as np
import pytest

from spotter.skills import rewards as R
from spotter.skills.flight import FlightTracker, FootTimer
from spotter.skills.rewards import RewardContext, RobotScale


class FakeState:
    """The SimState fields the terms read, set by hand."""

    def __init__(self, n=2, nu=3):
        self.base_linvel_heading = np.zeros((n, 3))
        self.yaw_rate = np.zeros(n)
        self.torque = np.zeros((n, nu))
        self.joint_vel = np.zeros((n, nu))
        self.joint_pos = np.zeros((n, nu))
        self.foot_tilt = np.zeros((n, 2))
        self.foot_contact = np.ones((n, 2), dtype=bool)
        self.foot_linvel = np.zeros((n, 2, 3))
        self.foot_pos = np.zeros((n, 2, 3))
        self.gyro = np.zeros((n, 3))
        self.com_pos = np.zeros((n, 3))


SCALE = RobotScale(weight=20.0, leg_length=0.2, height=0.33, base_height=0.2)


def ctx(state, n=2, nu=3, **kw):
    base = dict(
        state=state,
        prev_foot_contact=np.ones((n, 2), dtype=bool),
        target=np.zeros((n, nu)),
        prev_target=np.zeros((n, nu)),
        command=np.zeros((n, 3)),
        command_scale=np.array([0.2, 0.06, 0.5]),
        assist_force=np.zeros((n, 2, 3)),
        scale=SCALE,
        dt=0.02,
    )
    base.update(kw)
    return RewardContext(**base)


def test_command_tracking_eq1():
    s = FakeState()
    s.base_linvel_heading[:, 0] = [0.15, 0.0]
    s.yaw_rate[:] = [0.1, 0.0]
    cmd = np.array([[0.15, 0.0, 0.0], [0.15, 0.0, 0.0]])
    got = R.command_tracking(ctx(s, command=cmd), kernel=4.0)
    expected0 = math.exp(-4.0 * (0.1 / 0.5) ** 2)
    expected1 = math.exp(-4.0 * (0.15 / 0.2) ** 2)  # standing still at a 0.15 m/s command
    np.testing.assert_allclose(got, [expected0, expected1])
    # the walk's split: linear axes ignore the yaw error, the yaw axis ignores the linear one
    linear = R.command_tracking(ctx(s, command=cmd), kernel=4.0, axes=(0, 1))
    np.testing.assert_allclose(linear, [1.0, expected1])
    yaw = R.command_tracking(ctx(s, command=cmd), kernel=4.0, axes=[2])
    np.testing.assert_allclose(yaw, [expected0, 1.0])


def test_action_smoothness_eq2():
    c = ctx(FakeState(), target=np.array([[0.3, 0.4, 0.0], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(R.action_smoothness(c), [0.5, 0.0])


def test_action_smoothness_after_landing_counts_only_on_the_ground_after_a_flight():
    # env 0 stands before any flight, env 1 is in its first flight, env 2 has landed from it, env 3 hops again:
    # the same change of 0.5 rad counts for env 2 alone
    flight = FlightTracker(4, home_com_z=0.2, dt=0.02)
    flight.airborne[:] = [False, True, False, True]
    flight.flights[:] = [0, 0, 1, 1]
    target = np.tile([0.3, 0.4, 0.0], (4, 1))
    c = ctx(FakeState(n=4), n=4, target=target, flight=flight)
    np.testing.assert_allclose(R.action_smoothness(c), [0.5] * 4)
    np.testing.assert_allclose(R.action_smoothness(c, after_landing=True), [0.0, 0.0, 0.5, 0.0])


def test_energy_eq3_is_abs_of_power_over_weight_leg():
    s = FakeState()
    s.torque[0] = [1.0, -2.0, 0.5]
    s.joint_vel[0] = [2.0, 1.0, -4.0]  # power = 2 - 2 - 2 = -2 W
    np.testing.assert_allclose(R.energy(ctx(s)), [2.0 / (20.0 * 0.2), 0.0])


def test_leg_torque_is_the_legs_torques_over_their_limits_squared():
    s = FakeState()
    s.torque[0] = [10.0, -30.0, 5.0]  # the third joint is an arm's: not counted
    scale = np.array([1 / 20.0, 1 / 60.0, 0.0])
    np.testing.assert_allclose(R.leg_torque(ctx(s, leg_torque_scale=scale)), [0.25 + 0.25, 0.0])
    np.testing.assert_allclose(R.leg_torque(ctx(s)), [0.0, 0.0])  # no limits given: nothing


def test_foot_parallel_eq4_only_in_contact():
    s = FakeState()
    s.foot_tilt[0] = [0.1, 0.2]
    s.foot_contact[0] = [True, False]
    got = R.foot_parallel(ctx(s), kernel=20.0)
    np.testing.assert_allclose(got, [math.exp(-20 * 0.01), 2.0])


def test_contact_switch_eq5():
    s = FakeState()
    s.foot_contact[0] = [False, True]
    s.foot_contact[1] = [False, False]
    np.testing.assert_allclose(R.contact_switch(ctx(s)), [1.0, 2.0])


def test_foot_slip_eq6_tangential_during_contact():
    s = FakeState()
    s.foot_linvel[0, 0] = [0.03, 0.04, 1.0]  # 0.05 m/s tangential; vertical ignored
    s.foot_linvel[0, 1] = [0.1, 0.0, 0.0]
    s.foot_contact[0] = [True, False]  # the right foot is in the air
    np.testing.assert_allclose(R.foot_slip(ctx(s)), [0.05 / 0.2, 0.0])


def test_torso_angular_velocity_eq7_and_spin_variant():
    s = FakeState()
    s.gyro[0] = [3.0, 4.0, 12.0]
    np.testing.assert_allclose(R.torso_angular_velocity(ctx(s)), [13.0, 0.0])
    np.testing.assert_allclose(R.torso_angular_velocity(ctx(s), exclude_yaw=True), [5.0, 0.0])


def test_foot_clearance_eq8_swing_feet():
    s = FakeState()
    s.foot_contact[0] = [False, True]
    s.foot_pos[0, 0, 2] = 0.02  # 0.1 leg lengths, the desired height
    s.foot_pos[0, 1, 2] = 0.02
    got = R.foot_clearance(ctx(s), height=0.1, kernel=400.0)
    np.testing.assert_allclose(got, [1.0, 0.0])


def test_foot_clearance_is_paid_for_the_first_part_of_a_swing_only():
    s = FakeState()
    s.foot_contact[:] = [[False, True], [False, True]]
    s.foot_pos[:, 0, 2] = 0.02
    feet = FootTimer(2, 0.02)
    feet.air_time[:, 0] = [0.2, 0.5]  # env 1 has held its foot up too long
    got = R.foot_clearance(ctx(s, feet=feet), height=0.1, kernel=400.0, max_swing_s=0.36)
    np.testing.assert_allclose(got, [1.0, 0.0])


def test_single_stance_pays_the_shorter_of_stance_and_swing_time():
    # env 0: right foot on the floor 0.3 s, left in the air 0.1 s; env 1: the same long enough to hit the cap;
    # env 2: both feet down; env 3: env 0 under a standing command; env 4: the left foot held up past until_s
    feet, s = FootTimer(5, 0.02), FakeState(n=5)
    s.foot_contact[:] = [[False, True], [False, True], [True, True], [False, True], [False, True]]
    feet.contact_time[:] = [[0.0, 0.3], [0.0, 0.5], [0.4, 0.4], [0.0, 0.3], [0.0, 0.9]]
    feet.air_time[:] = [[0.1, 0.0], [0.3, 0.0], [0.0, 0.0], [0.1, 0.0], [0.6, 0.0]]
    command = np.array([[0.1, 0, 0], [0.1, 0, 0], [0.1, 0, 0], [0.0, 0, 0], [0.1, 0, 0]])
    got = R.single_stance(ctx(s, n=5, command=command, feet=feet), max_s=0.2, until_s=0.5)
    np.testing.assert_allclose(got, [0.5, 1.0, 0.0, 0.0, 0.0])  # over max_s: 1 is the most per second


def test_single_support_counts_one_foot_down():
    s = FakeState(n=4)
    s.foot_contact[:] = [[True, True], [True, False], [False, True], [False, False]]
    np.testing.assert_allclose(R.single_support(ctx(s, n=4)), [0.0, 1.0, 1.0, 0.0])


def test_airborne_after_jump_counts_the_air_time_once_a_flight_counted_as_the_jump():
    # env 0 jumped 0.02 for a 0.03 command (within half of it: the jump counts), env 1 only 0.01, env 2 nothing yet;
    # all three in the air now: only env 0 pays the cost; on the ground nobody does
    flight = FlightTracker(3, home_com_z=0.2, dt=0.02)
    s = FakeState(n=3)
    c = ctx(s, n=3, command=np.tile([0.03, 0.0], (3, 1)), flight=flight)
    flight.jump_apex[:] = [0.02, 0.01, 0.0]
    flight.airborne[:] = True
    np.testing.assert_allclose(R.airborne_after_jump(c), [1.0, 0.0, 0.0])
    flight.airborne[:] = False
    np.testing.assert_allclose(R.airborne_after_jump(c), [0.0, 0.0, 0.0])


def test_gait_schedule_matches_contacts_to_the_clock():
    s = FakeState(n=3)
    s.foot_contact[:] = [[True, False], [True, False], [True, True]]
    t = np.array([0.1, 0.3, 0.1])  # period 0.4: left stands for t mod 0.4 < 0.2
    command = np.tile([0.1, 0.0, 0.0], (3, 1))
    got = R.gait_schedule(ctx(s, n=3, command=command, episode_time=t), period_s=0.4)
    np.testing.assert_allclose(got, [1.0, 0.0, 0.5])


def test_assistance_eq9_normalised_by_weight():
    f = np.zeros((2, 2, 3))
    f[0, 0] = [0.0, 3.0, 4.0]  # 5 N
    f[0, 1] = [0.0, 0.0, 10.0]  # 10 N
    np.testing.assert_allclose(R.assistance(ctx(FakeState(), assist_force=f)), [15.0 / 20.0, 0.0])


def test_assist_allowance_is_the_cap_over_the_weight():
    cap = np.array([12.0, 0.0])  # N; env 1 unassisted
    np.testing.assert_allclose(R.assist_allowance(ctx(FakeState(), assist_cap=cap)), [12.0 / 20.0, 0.0])
    np.testing.assert_allclose(R.assist_allowance(ctx(FakeState())), [0.0, 0.0])  # no cap given: nothing


def test_alive():
    np.testing.assert_allclose(R.alive(ctx(FakeState())), [1.0, 1.0])


def test_jump_and_spin_terms():
    flight = FlightTracker(2, home_com_z=0.2, dt=0.02)
    s = FakeState()
    s.foot_contact[:] = False
    s.com_pos[:, 2] = [0.23, 0.2]
    s.yaw_rate = np.array([10.0, 0.0])
    c = ctx(s, command=np.array([[0.03, math.pi], [0.03, math.pi]]), flight=flight)
    for _ in range(3):  # 0.06 s in the air
        flight.update(s)
    np.testing.assert_allclose(R.jump_height(c, kernel=4.0), [1.0, math.exp(-4.0)])
    np.testing.assert_allclose(R.spin_rate(c, rate=5.0), [1.0, 0.0])
    np.testing.assert_allclose(R.jump_tracking(c), [0.0, 0.0])  # paid only after the landing
    # land after turning exactly the command
    flight.yaw_in_air[:] = [math.pi, 0.0]
    s.foot_contact[:] = True
    flight.update(s)
    assert flight.flights.tolist() == [1, 1] and flight.just_landed.all()
    np.testing.assert_allclose(R.spin_tracking(c), [1.0, math.exp(-4.0)])
    s.com_pos[:, 2] = 0.2  # back at home height: the flight's apex (0.03, 0) counts
    np.testing.assert_allclose(R.jump_tracking(c, kernel=4.0), [1.0, math.exp(-4.0)])
    # one control step with both feet up is no flight: nothing changes
    s.foot_contact[:] = False
    flight.update(s)
    s.foot_contact[:] = True
    flight.update(s)
    assert flight.flights.tolist() == [1, 1] and not flight.just_landed.any()
    np.testing.assert_allclose(R.jump_tracking(c, kernel=4.0), [1.0, math.exp(-4.0)])
    # a lower second jump: eq. 1 pays nothing in its flight and the best apex (0.03) after it; the hint pays in it
    s.foot_contact[:] = False
    s.com_pos[:, 2] = 0.215
    for _ in range(2):
        flight.update(s)
    np.testing.assert_allclose(R.jump_tracking(c), [0.0, 0.0])
    np.testing.assert_allclose(R.jump_height(c, kernel=4.0), [math.exp(-4.0 * 0.25), math.exp(-4.0 * 0.25)])
    # the rotation jump's turn hint pays only while the turn in the air is short of the command (env 0 has
    # turned pi, env 1 nothing)
    s.yaw_rate = np.array([10.0, 10.0])
    np.testing.assert_allclose(R.spin_rate(c, rate=5.0, until_turned=True), [0.0, 1.0])
    np.testing.assert_allclose(R.spin_rate(c, rate=5.0), [1.0, 1.0])
    # so does the rotation jump's height hint (both at a rise of 0.015 for 0.03)
    np.testing.assert_allclose(R.jump_height(c, kernel=4.0, until_turned=True), [0.0, math.exp(-4.0 * 0.25)])
    # the jump's gated hint pays only until a completed flight rose to half the command (env 0: 0.03 for 0.03;
    # env 1: its first flight rose 0)
    np.testing.assert_allclose(R.jump_height(c, kernel=4.0, until_jumped=True), [0.0, math.exp(-4.0 * 0.25)])
    s.foot_contact[:] = True
    flight.update(s)
    assert flight.flights.tolist() == [2, 2] and np.allclose(flight.jump_apex, [0.03, 0.015])
    np.testing.assert_allclose(R.jump_tracking(c, kernel=4.0), [1.0, math.exp(-4.0 * 0.25)])
    # a new round (continuous rotation jumping) starts the round's bookkeeping again, not the episode's
    flight.yaw_in_air[:] = [math.pi, 0.0]
    flight.episode_yaw_in_air[:] = [math.pi, 0.0]
    flight.restart(np.array([0]))
    assert flight.flights.tolist() == [0, 2] and flight.rounds.tolist() == [2, 1]
    assert flight.yaw_in_air.tolist() == [0.0, 0.0] and flight.jump_apex[0] == 0.0
    assert flight.episode_flights.tolist() == [2, 2] and flight.episode_yaw_in_air[0] == math.pi
    # nothing is paid for the new round's turn until its own jump has landed
    np.testing.assert_allclose(R.spin_tracking(c, kernel=4.0), [0.0, math.exp(-4.0)])
    flight.reset(np.array([0]))
    assert flight.rounds[0] == 1 and flight.episode_flights[0] == 0 and flight.episode_yaw_in_air[0] == 0.0


def test_unknown_term_name_is_rejected():
    from spotter.skills.base import RewardTerm

    with pytest.raises(ValueError, match="unknown reward term"):
        RewardTerm("no_such_term", 1.0)


def test_the_flight_tracker_keeps_the_turn_of_each_flight():
    # env 0 turns 180 degrees in one 0.1 s flight; env 1 turns 90 degrees in each of two flights: the summed turn
    # (and eq. 1 on it) cannot tell them apart, the largest single flight's turn can
    flight = FlightTracker(2, home_com_z=0.2, dt=0.02)
    s = FakeState()
    c = ctx(s, command=np.array([[0.03, math.pi], [0.03, math.pi]]), flight=flight)

    def fly(airborne: list[bool], yaw_rate: list[float], steps: int = 5) -> None:
        s.foot_contact[:] = ~np.array(airborne)[:, None]
        s.yaw_rate = np.array(yaw_rate)
        for _ in range(steps):
            flight.update(s)

    fly([True, True], [math.pi / 0.1, math.pi / 2 / 0.1])
    fly([False, False], [0.0, 0.0], steps=1)
    np.testing.assert_allclose(flight.max_flight_yaw, [math.pi, math.pi / 2])
    fly([False, True], [0.0, -math.pi / 2 / 0.1], steps=2)  # a turn back, in the air: the current flight's turn
    np.testing.assert_allclose(flight.flight_yaw, [math.pi, -math.pi / 5])
    fly([False, True], [0.0, math.pi / 2 / 0.1], steps=5)
    fly([False, False], [0.0, 0.0], steps=1)
    assert flight.flights.tolist() == [1, 2]
    np.testing.assert_allclose(flight.yaw_in_air, [math.pi, math.pi * 0.8])
    np.testing.assert_allclose(flight.max_flight_yaw, [math.pi, math.pi / 2])  # the second flight turned 0.3 pi
    np.testing.assert_allclose(R.spin_tracking(c), [1.0, math.exp(-4.0 * 0.04)])
    np.testing.assert_allclose(R.flight_turn(c), [1.0, math.exp(-4.0 * 0.25)])  # the largest flight: 0.5 pi
    flight.reset(np.array([0, 1]))
    assert np.all(flight.flight_yaw == 0.0) and np.all(flight.max_flight_yaw == 0.0)
