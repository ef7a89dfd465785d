"""The capture-point baseline: LIPM/DCM math, inverse kinematics, walking, footstep changes, the CLI."""

import numpy as np
import pytest

from spotter.baseline.footsteps import LEFT, RIGHT, Footstep, StepLimits, plan_footsteps
from spotter.baseline.ik import LegIK
from spotter.baseline.lipm import capture_point, dcm_end_of_steps, dcm_in_step, lipm_step, natural_frequency
from spotter.baseline.simulate import Push, log_columns, walk
from spotter.cli import main
from spotter.robots import load_builtin

OMEGA = natural_frequency(0.8)


def test_dcm_recursion_matches_integrated_lipm():
    zmps = np.array([[0.0, 0.1], [0.2, -0.1], [0.4, 0.1], [0.6, -0.1], [0.6, 0.0]])
    durations = np.array([0.6, 0.6, 0.6, 0.6, 0.6])
    eos = dcm_end_of_steps(zmps, durations, OMEGA)
    np.testing.assert_allclose(eos[-1], zmps[-1])
    h = 1e-4
    for i, (p, duration) in enumerate(zip(zmps, durations)):
        # each step begins where the previous one ended (continuity of the reference) ...
        start = dcm_in_step(p, eos[i], duration, OMEGA)
        if i > 0:
            np.testing.assert_allclose(start, eos[i - 1], atol=1e-12)
        # ... and the LIPM under that step's ZMP, integrated numerically (c'' = omega^2 (c - p)), ends on eos[i]
        com, vel = start.copy(), np.zeros(2)  # a CoM at rest on the DCM: xi = c + c' / omega = start
        for _ in range(int(round(duration / h))):
            acc = OMEGA**2 * (com - p)
            com, vel = com + vel * h + 0.5 * acc * h * h, vel + acc * h
        np.testing.assert_allclose(capture_point(com, vel, OMEGA), eos[i], atol=1e-3)


def test_exact_lipm_step_matches_fine_integration():
    com, vel, p = np.array([0.05, -0.02]), np.array([0.3, 0.1]), np.array([0.0, 0.0])
    exact = lipm_step(com, vel, p, OMEGA, 0.2)
    c, v, h = com.copy(), vel.copy(), 1e-5
    for _ in range(20000):
        acc = OMEGA**2 * (c - p)
        c, v = c + v * h + 0.5 * acc * h * h, v + acc * h
    np.testing.assert_allclose(exact[0], c, atol=1e-5)
    np.testing.assert_allclose(exact[1], v, atol=1e-4)


def test_footsteps_alternate_and_advance_with_the_command():
    stance = Footstep(RIGHT, np.array([0.0, -0.1]), 0.0)
    steps = plan_footsteps(stance, (0.2, 0.0, 0.0), 0.5, 0.2, 4)
    assert [s.side for s in steps] == [LEFT, RIGHT, LEFT, RIGHT]
    np.testing.assert_allclose([s.xy[0] for s in steps], [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose([s.xy[1] for s in steps], [0.1, -0.1, 0.1, -0.1])
    limits = StepLimits(max_forward=0.3, max_backward=0.2, min_width=0.15, max_width=0.4)
    # a target across the stance foot is clamped to the minimum width on the swing side
    clamped = limits.clamp(np.zeros(2), 0.0, LEFT, np.array([0.5, -0.3]))
    np.testing.assert_allclose(clamped, [0.3, 0.15])


@pytest.mark.parametrize("name", ["kxr", "jaxon", "atlas"])
def test_inverse_kinematics_round_trip(name):
    robot = load_builtin(name)
    ik = LegIK(robot, iterations=50, tolerance=1e-6)  # from the home pose; the controller warm-starts and needs few
    base_pos, base_quat = robot.qpos_home[:3], robot.qpos_home[3:7]
    rng = np.random.default_rng(0)
    for _ in range(3):
        q = robot.home_joint_pos.copy()
        for leg in ik.legs:
            q[leg] += rng.uniform(-0.15, 0.15, len(leg))
        targets = ik.forward(q, base_pos, base_quat)
        solved = ik.solve(robot.home_joint_pos, base_pos, base_quat, [t[0] for t in targets], [t[1] for t in targets])
        reached = ik.forward(solved, base_pos, base_quat)
        for (p, _), (want, _) in zip(reached, targets):
            np.testing.assert_allclose(p, want, atol=2e-4 * robot.height)


@pytest.mark.parametrize("name,speed", [("kxr", 0.1), ("jaxon", 0.2), ("atlas", 0.2)])
def test_walks_ten_seconds_without_falling(name, speed):
    result = walk(load_builtin(name), speed, 10.0)
    assert result.falls == 0
    assert result.steps >= 10
    assert result.distance_m > 0.6 * speed * 10.0  # it walks, not steps in place
    assert result.gait["failed"] == []  # a gait by the learned policies' criteria: the band's check


def test_a_push_moves_the_next_footstep():
    robot = load_builtin("jaxon")
    calm = walk(robot, 0.2, 5.0)
    pushed = walk(robot, 0.2, 5.0, pushes=(Push(250.0, 3.0, 0.1, (0.0, -1.0)),))
    assert pushed.footstep_adjustments > calm.footstep_adjustments


def test_jaxon_survives_a_backward_push_by_changing_its_footsteps():
    # the seed's push, 500 N for 0.1 s on the torso, backward, at 0.2 m/s (METHOD.md section 6)
    robot = load_builtin("jaxon")
    pushed = walk(robot, 0.2, 5.6, pushes=(Push(500.0, 2.6, 0.1, (-1.0, 0.0)),))
    assert pushed.falls == 0
    calm = walk(robot, 0.2, 5.6)
    assert pushed.footstep_adjustments + pushed.shortened_steps > calm.footstep_adjustments + calm.shortened_steps


def test_sideways_push_towards_the_swing_or_support_foot():
    robot = load_builtin("jaxon")
    swing = walk(robot, 0.2, 2.0, pushes=(Push(1.0, 1.5, 0.1, towards="swing"),))
    support = walk(robot, 0.2, 2.0, pushes=(Push(1.0, 1.5, 0.1, towards="support"),))
    np.testing.assert_allclose(np.abs(swing.pushes[0]["direction"]), [0.0, 1.0], atol=1e-3)
    np.testing.assert_allclose(swing.pushes[0]["direction"], -np.asarray(support.pushes[0]["direction"]), atol=1e-6)


def test_cli_walk_json_log_and_errors(tmp_path, capsys):
    log = tmp_path / "walk.csv"
    assert (
        main(["baseline", "walk", "--robot", "kxr", "--speed", "0.1", "--duration", "1", "--json", "--log", str(log)])
        == 0
    )
    import json

    out = json.loads(capsys.readouterr().out)
    assert {"falls", "distance_m", "speed_mean", "duration_s", "real_time_factor"} <= set(out)
    gait = {"steps_per_s", "foot_slip_m_per_s", "single_support_s", "swing_clearance_m", "cost_of_transport"}
    assert gait | {"high_freq_share", "leg_torque_norm_nm", "criteria"} <= set(out["gait"])
    lines = log.read_text().splitlines()
    assert lines[0] == "# spotter log, robot=kxr"
    assert lines[1].split(",") == log_columns(load_builtin("kxr"))
    assert len(lines) == 2 + 50  # one row per control step
    with pytest.raises(SystemExit) as err:
        main(["baseline", "walk", "--push", "500"])
    assert err.value.code == 2
    assert main(["baseline", "walk", "--robot", "kxr", "--duration", "1", "--log", str(tmp_path / "x.txt")]) == 2
    assert not (tmp_path / "x.txt").exists()
