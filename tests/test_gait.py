"""Gait metrics against scripted trajectories whose answers are known by hand."""

import math

import numpy as np
import pytest

from spotter.gait import GaitRecorder, cadence_band, spectral_share_above, walk_criteria
from spotter.skills.walk import walk_metrics

DT = 0.02
GROUND = 0.05  # standing height of both sole sites [m]


def scripted(steps: int, left_contact, left_z=None, foot_vel=(0.0, 0.0), torque=None, qvel=None, target=None):
    """Record `steps` control steps of one robot with 4 joints (0, 1 legs); the right foot always stands."""
    legs = np.array([True, True, False, False])
    rec = GaitRecorder(1, DT, legs, np.array([GROUND, GROUND]))
    for k in range(steps):
        contact = np.array([[left_contact(k), True]])
        pos = np.zeros((1, 2, 3))
        pos[0, :, 2] = GROUND
        if left_z is not None:
            pos[0, 0, 2] = left_z(k)
        vel = np.zeros((1, 2, 3))
        vel[0, :, 0] = foot_vel
        tau = np.zeros((1, 4)) if torque is None else np.asarray(torque(k), float)[None]
        qd = np.zeros((1, 4)) if qvel is None else np.asarray(qvel(k), float)[None]
        tgt = np.zeros((1, 4)) if target is None else np.asarray(target(k), float)[None]
        rec.record(np.ones(1, bool), contact, pos, vel, tau, qd, tgt)
    return rec


def test_a_tapping_foot_gives_its_touchdowns_single_support_and_apex():
    # the left foot stands 5 steps, swings 5 steps (0.1 s) at 3 cm above its standing height, over 2 s
    rec = scripted(100, lambda k: (k // 5) % 2 == 0, left_z=lambda k: GROUND + (0.0 if (k // 5) % 2 == 0 else 0.03))
    m = rec.metrics(np.array([0.1]), weight=10.0)
    assert m["steps_per_s"][0] == pytest.approx(9 / 2.0)  # touchdowns at steps 10, 20, ..., 90
    assert m["single_support_s"][0] == pytest.approx(0.1)
    assert m["clearance"][0] == pytest.approx(0.03)
    assert m["single"][0] == pytest.approx(0.5) and m["double"][0] == pytest.approx(0.5)


def test_feet_that_swap_within_a_control_step_end_a_single_support_phase():
    # left stands 10 steps, right 10 steps, ..., never both: 0.2 s phases over 2 s, 9 touchdowns
    legs = np.array([True])
    rec = GaitRecorder(1, DT, legs, np.array([GROUND, GROUND]))
    for k in range(100):
        left = (k // 10) % 2 == 0
        pos = np.full((1, 2, 3), GROUND)
        z = np.zeros((1, 1))
        rec.record(np.ones(1, bool), np.array([[left, not left]]), pos, np.zeros((1, 2, 3)), z, z, z)
    m = rec.metrics(np.array([0.1]), weight=10.0)
    assert m["single_support_s"][0] == pytest.approx(0.2) and m["steps_per_s"][0] == pytest.approx(9 / 2.0)


def test_feet_dragged_at_a_known_speed_slip_at_that_speed():
    rec = scripted(50, lambda k: True, foot_vel=(0.12, 0.04))
    m = rec.metrics(np.array([0.1]), weight=10.0)
    assert m["slip"][0] == pytest.approx(0.08)  # the mean over the feet in contact
    assert m["steps_per_s"][0] == 0.0 and m["clearance"][0] == 0.0


def test_cost_of_transport_and_leg_torque_from_constant_power():
    # legs: 3 N m and 4 N m (norm 5); joint 2 (not a leg) does 1 N m x 2 rad/s, joint 0 3 N m x 1 rad/s
    rec = scripted(
        20,
        lambda k: True,
        torque=lambda k: [3.0, 4.0, 1.0, 0.0],
        qvel=lambda k: [1.0, 0.0, -2.0, 0.0],
    )
    m = rec.metrics(np.array([0.1]), weight=10.0)
    assert m["cost_of_transport"][0] == pytest.approx((3.0 + 2.0) / (10.0 * 0.1))
    assert m["leg_torque_norm"][0] == pytest.approx(5.0)
    assert np.isnan(rec.metrics(np.array([0.0]), weight=10.0)["cost_of_transport"][0])  # standing: undefined


def test_high_frequency_share_of_two_tones():
    # 2 Hz at amplitude 1 and 10 Hz at amplitude 0.5 on the leg joints (both on FFT bins over 2 s): 0.25 / 1.25
    def tones(k):
        t = k * DT
        x = math.sin(2 * math.pi * 2 * t) + 0.5 * math.sin(2 * math.pi * 10 * t)
        return [x, x, 5.0 * math.sin(2 * math.pi * 11 * t), 0.0]  # joint 2 is not a leg: ignored

    rec = scripted(100, lambda k: True, target=tones)
    assert rec.high_freq_share()[0] == pytest.approx(0.2, abs=1e-6)  # targets kept as float32
    assert spectral_share_above(np.ones((50, 2)), DT, 5.0) == 0.0


def test_steps_after_an_episode_ended_are_not_recorded():
    rec = GaitRecorder(2, DT, np.array([True]), np.array([0.0, 0.0]))
    for k in range(10):
        live = np.array([True, k < 5])
        contact = np.array([[True, True], [k % 2 == 0, True]])
        vel = np.zeros((2, 2, 3))
        vel[1, :, 0] = 1.0
        rec.record(live, contact, np.zeros((2, 2, 3)), vel, np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1)))
    assert list(rec.steps) == [10, 5]
    assert rec.metrics(np.zeros(2), 1.0)["steps_per_s"][1] == pytest.approx(2 / (5 * DT))  # steps 2 and 4


def test_the_cadence_band_is_pendulum_scaled_and_holds_the_capture_point_walk():
    lo, hi = cadence_band(0.18)
    assert (lo, hi) == pytest.approx((0.27 * math.sqrt(9.81 / 0.18), 0.68 * math.sqrt(9.81 / 0.18)))
    assert lo == pytest.approx(2.0, abs=0.15) and hi == pytest.approx(5.0, abs=0.35)  # kxr: about 2-5 steps/s
    jaxon = cadence_band(0.98)
    assert jaxon[0] < 26 / 20.0 < jaxon[1]  # the capture-point controller's 26 steps in 20 s on jaxon


def test_walk_criteria_name_each_failure():
    good = {"survived": True, "speed": 0.14, "steps_per_s": 3.0, "slip": 0.02, "clearance": 0.01}
    assert all(walk_criteria(good, 0.15, 0.18).values())
    tapping = good | {"steps_per_s": 13.0, "slip": 0.1, "clearance": 0.002}
    failed = [k for k, ok in walk_criteria(tapping, 0.15, 0.18).items() if not ok]
    assert failed == ["step_frequency", "foot_slip", "swing_clearance"]
    assert walk_criteria({"survived": False, "speed": 0.0}, 0.0, 0.18) == {"no_fall": False, "speed": True}


def test_walk_metrics_judge_the_means_and_each_episode():
    ep = {
        "survived": np.array([True, True]),
        "time": np.array([20.0, 20.0]),
        "dx": np.array([3.0, 3.0]),
        "dy": np.zeros(2),
        "path": np.array([3.0, 3.0]),
        "yaw": np.zeros(2),
        "steps_per_s": np.array([3.0, 12.0]),
        "single_support_s": np.array([0.2, 0.04]),
        "slip": np.array([0.01, 0.02]),
        "clearance": np.array([0.01, 0.01]),
        "cost_of_transport": np.array([1.0, np.nan]),
        "high_freq_share": np.array([0.1, 0.3]),
        "leg_torque_norm": np.array([1.0, 2.0]),
        "torque_saturated": np.array([0.2, 0.4]),
        "single": np.array([0.5, 0.5]),
        "double": np.array([0.5, 0.5]),
        "flight": np.zeros(2),
    }
    m = walk_metrics(ep, (0.15, 0.0, 0.0), 0.18)
    assert m["success_rate"] == 0.5  # the second episode taps at 12 steps/s
    assert m["criteria_share"]["step_frequency"] == 0.5
    assert m["steps_per_s"] == pytest.approx(7.5) and m["failed"] == ["step_frequency"]
    assert m["cost_of_transport"] == pytest.approx(1.0)  # undefined episodes left out
    assert m["foot_slip_share"] == pytest.approx(0.015 / 0.15)
    assert m["leg_torque_saturated_share"] == pytest.approx(0.3)


def test_servos_at_their_limit_count_as_saturated_by_the_share_of_leg_joints_and_time():
    # 4 joints, legs 0 and 1 with limits 1 and 2 N m: leg 0 at 0.96 N m (saturated) on even steps, 0.5 on odd ones;
    # leg 1 at 1.8 N m (90 %, not saturated); the arms' torques never count
    legs = np.array([True, True, False, False])
    rec = GaitRecorder(1, DT, legs, np.array([GROUND, GROUND]), torque_limit=np.array([1.0, 2.0, 0.1, 0.1]))
    pos, vel = np.full((1, 2, 3), GROUND), np.zeros((1, 2, 3))
    for k in range(10):
        tau = np.array([[0.96 if k % 2 == 0 else 0.5, -1.8, 5.0, 5.0]])
        rec.record(np.ones(1, bool), np.ones((1, 2), bool), pos, vel, tau, np.zeros((1, 4)), np.zeros((1, 4)))
    m = rec.metrics(np.array([0.0]), weight=10.0)
    assert m["torque_saturated"][0] == pytest.approx(0.5 * 0.5)  # one leg joint of two, half of the time
    no_limits = GaitRecorder(1, DT, legs, np.array([GROUND, GROUND]))
    assert np.isnan(no_limits.metrics(np.array([0.0]), weight=10.0)["torque_saturated"][0])


def test_the_walk_target_needs_every_criterion():
    from spotter.skills import meets_target

    result = {"skill": "walk", "fall_rate": 0.0, "speed_cmd": 0.15, "criteria": {"no_fall": True, "speed": True}}
    assert meets_target(result)
    assert not meets_target(result | {"criteria": {"no_fall": True, "step_frequency": False}})
    assert not meets_target(result | {"fall_rate": 0.2})
    assert not meets_target({"skill": "walk", "fall_rate": 0.0, "speed_cmd": 0.15})  # evaluated before criteria


def test_spin_jump_metrics_tell_one_flight_from_a_turn_over_hops():
    from spotter.skills import SKILLS

    deg = math.radians
    ep = {
        # one 180-degree flight; three hops summing 170 (the largest 60); one flight, then a fall; no flight
        "survived": np.array([True, True, False, True]),
        "flights": np.array([1, 3, 1, 0]),
        "yaw_in_air": np.array([deg(180), deg(170), deg(180), 0.0]),
        "max_flight_yaw": np.array([deg(180), deg(60), deg(180), 0.0]),
        "since_landing": np.array([3.0, 2.5, 0.5, np.inf]),
        "apex": np.array([0.03, 0.02, 0.03, 0.0]),
        "time": np.array([6.0, 6.0, 2.0, 6.0]),
        "high_freq_share": np.full(4, 0.1),
        "leg_torque_norm": np.ones(4),
        "torque_saturated": np.zeros(4),
    }
    out = SKILLS["spin_jump"].metrics(ep, (0.03, math.pi), leg_length=0.2)
    assert out["success_rate"] == 0.5  # the summed turn counts the hops
    assert out["one_flight_success_rate"] == 0.25
    assert out["largest_flight_turn_deg"] == pytest.approx((180 + 60 + 180) / 3)
    assert out["landed_yaw_error_deg"] == pytest.approx(10 / 3)
    # continuous rotation jumping: rounds of their own; episodes 0-2 as above, the turn commanded in 1, 2, 1 and
    # 4 rounds
    ep["rounds"] = np.array([1, 2, 1, 4])
    continuous = SKILLS["spin_jump_continuous"].metrics(ep, (0.03, math.pi), leg_length=0.2)
    assert "one_flight_success_rate" not in continuous
    # whole half turns: 180 -> 1, 170 (within 20 degrees) -> 1, 180 -> 1, none -> 0
    assert continuous["turns_completed_mean"] == pytest.approx(3 / 4)
    assert continuous["rounds_mean"] == pytest.approx(2.0)
    # success: every round's turn made, no fall: only episode 0 (1 turned of 2 rounds; a fall; no flight)
    assert continuous["success_rate"] == 0.25


def test_each_skill_declares_its_evaluation():
    """Episode length, default command and target come from the skill object, not from its name."""
    from spotter.robots import load_robot
    from spotter.skills import SKILLS, make_task
    from spotter.skills.walk import baseline_speed

    kxr = load_robot("kxr")
    walk, jump = make_task("walk", kxr, max_forward_speed=0.2), make_task("jump", kxr)
    assert SKILLS["walk_clock"].eval_seconds(walk.episode_length_s) == 20.0  # the walk targets' 20 s
    assert SKILLS["walk"].default_eval_command(walk) == (0.15, 0.0, 0.0)  # 3/4 of kxr's 0.2 m/s top speed
    assert SKILLS["jump"].eval_seconds(jump.episode_length_s) == jump.episode_length_s
    middle = 0.5 * (jump.command_low[0] + jump.command_high[0])
    assert SKILLS["jump"].default_eval_command(jump) == pytest.approx((middle,))
    assert SKILLS["spin_jump"].meets_target({"success_rate": 0.7})
    assert not SKILLS["spin_jump"].meets_target({"success_rate": 0.69})
    # the capture-point baseline's benchmark speeds of the built-in robots (kxr's measured figures are at 0.1 m/s)
    assert [baseline_speed(load_robot(name)) for name in ("kxr", "jaxon", "atlas")] == [0.1, 0.2, 0.2]
