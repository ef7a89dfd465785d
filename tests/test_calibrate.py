"""Simulation calibration (the seed's eq. 10): logs, both rollout modes, the search methods, the CLI, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from spotter.baseline.simulate import log_columns, walk, write_log
from spotter.calibrate.joint_log import read_log
from spotter.calibrate.parameters import PARAMETERS, from_unit, parse_params
from spotter.calibrate.rollout import Problem, evaluate, simulate
from spotter.calibrate.search import Evaluator, grid_points, sensitivity
from spotter.cli import main
from spotter.calibrate.search import calibrate
from spotter.errors import SpotterError
from spotter.robots import load_builtin

HIDDEN = {"kp_scale": 0.88, "mass_scale": 1.05, "latency_steps": 1}


@pytest.fixture(scope="module")
def kxr():
    return load_builtin("kxr")


def make_log(robot, path, duration=2.5, params=None, noise_deg=0.0):
    """A synthetic "real" log: the controller walking a simulator with hidden parameters, noisy encoders."""
    params = dict(params or {})
    latency = int(params.pop("latency_steps", 0))
    walk(robot, 0.1, duration, sim_params=params or None, latency_steps=latency, log=str(path), log_noise_deg=noise_deg)
    return path


@pytest.fixture(scope="module")
def real_log(kxr, tmp_path_factory):
    return make_log(kxr, tmp_path_factory.mktemp("logs") / "real.csv", params=HIDDEN, noise_deg=0.5)


def test_both_modes_reproduce_a_noise_free_log_exactly(kxr, tmp_path):
    log = read_log(str(make_log(kxr, tmp_path / "clean.npz", duration=1.0, params=HIDDEN)), kxr)
    for mode in ("controller", "replay"):
        problem = Problem(kxr, log, mode)
        assert evaluate(problem, HIDDEN) == pytest.approx(0.0, abs=1e-6)
        assert evaluate(problem, {**HIDDEN, "kp_scale": 1.0}) > 0.05  # and the parameters matter


def test_loss_is_the_sum_over_rows_of_the_joint_error_norm(kxr, real_log):
    log = read_log(str(real_log), kxr)
    problem = Problem(kxr, log, "replay", window=log.window(0.5, 1.0))
    q = simulate(problem, HIDDEN)
    w = (log.time >= 0.5) & (log.time <= 1.0)
    expected = sum(np.linalg.norm(q[i] - log.q[i]) for i in np.flatnonzero(w))
    assert evaluate(problem, HIDDEN) == pytest.approx(expected)
    assert np.isnan(q[w.nonzero()[0][-1] + 1 :]).all()  # nothing simulated past the window


def test_calibration_recovers_the_identifiable_parameters(kxr, real_log):
    """In replay mode (the logged targets, open loop). Closed loop, the capture-point controller's discrete
    decisions (early touchdowns, footstep timing) make the loss rugged around the truth since its push-recovery
    changes, and CMA-ES with a test-sized budget does not find it."""
    params = parse_params("kp_scale,mass_scale,latency_steps")
    problem = Problem(kxr, read_log(str(real_log), kxr), "replay")
    nominal = {"kp_scale": 1.0, "mass_scale": 1.0, "latency_steps": 0}
    budget = 60
    result = calibrate(problem, params, nominal, "cma", budget, seed=0, workers=2, progress=False)
    truth_loss = evaluate(problem, HIDDEN)
    assert result["evaluations"] == budget
    assert result["best_loss"] <= 1.2 * truth_loss
    assert result["nominal_loss"] > 1.5 * truth_loss  # there was something to find
    # identifiable: a move of 10 % of the range off the truth raises the loss by more than 5 %
    with Evaluator(problem, 2, 0, progress=False) as ev:
        rise = sensitivity(params, HIDDEN, truth_loss, ev)
    identifiable = [name for name, r in rise.items() if r > 0.05]
    assert {"kp_scale", "latency_steps"} <= set(identifiable)
    for name in identifiable:
        assert abs(result["best_params"][name] - HIDDEN[name]) <= 0.1 * abs(HIDDEN[name]), (name, result)


def test_search_points_stay_in_range_and_grid_fits_the_budget():
    params = parse_params("kp_scale,latency_steps")
    points = grid_points(params, 20)
    assert len(points) == 20  # 5 kp values x the 4 latencies
    values = [from_unit(params, x) for x in points]
    assert {v["latency_steps"] for v in values} == {0.0, 1.0, 2.0, 3.0}
    assert len(grid_points(params, 8)) == 8  # 2 x 4, then 3 x 4 would not fit
    assert min(v["kp_scale"] for v in values) == PARAMETERS["kp_scale"].low
    assert max(v["kp_scale"] for v in values) == PARAMETERS["kp_scale"].high
    assert from_unit(params, np.array([2.0, -1.0])) == {"kp_scale": 1.3, "latency_steps": 0.0}


@pytest.mark.parametrize("method", ["random", "grid"])
def test_cli_writes_the_parameter_file_plots_and_json(kxr, real_log, tmp_path, capsys, method):
    out = tmp_path / "cal"
    argv = ["calibrate", "--robot", "kxr", "--log", str(real_log), "--params", "kp_scale,latency_steps"]
    argv += ["--method", method, "--budget", "9", "--window", ":1.5", "--workers", "2", "--out", str(out), "--json"]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    assert {"best_params", "best_loss", "evaluations", "wall_s"} <= set(printed)
    assert printed["evaluations"] == 9  # the start, then 8 random points or a 2 x 4 grid
    saved = json.loads((out / "params.json").read_text())
    assert saved["robot"] == "kxr" and saved["params"] == printed["best_params"]
    for name in ("loss.png", "joints.png", "summary.json", "evaluations.csv"):
        assert (out / name).stat().st_size > 0
    rows = len((out / "evaluations.csv").read_text().splitlines()) - 1 - printed["evaluations"]
    assert 2 <= rows <= 4  # after the search, two probes per parameter (fewer at a range's edge)
    # the parameter file drives the baseline's simulator and training's
    assert main(["baseline", "walk", "--robot", "kxr", "--duration", "0.5", "--params", str(out / "params.json")]) == 0


def test_training_env_takes_a_parameter_file_as_its_values(kxr, tmp_path):
    from spotter.robustness import RandomizationConfig, RobustnessConfig
    from spotter.sim.env import EnvConfig, SpotterEnv
    from spotter.skills import make_task

    path = tmp_path / "params.json"
    path.write_text(json.dumps({"robot": "kxr", "params": {"kp_scale": 0.9, "damping_scale": 1.5}}))
    cfg = EnvConfig(num_envs=4, robustness=RobustnessConfig(randomization=RandomizationConfig.fixed(str(path))))
    env = SpotterEnv(kxr, make_task("walk", kxr), cfg)
    gain = env.robust.dr.fields["actuator_gainprm"][:, :, 0]
    np.testing.assert_allclose(gain, np.repeat(kxr.model.actuator_gainprm[None, :, 0] * 0.9, 4, axis=0))
    np.testing.assert_allclose(env.robust.dr.values["damping_scale"], 1.5)
    np.testing.assert_allclose(env.robust.dr.values["mass_scale"], 1.0)
    np.testing.assert_allclose(env.robust.dr.values["friction"], kxr.config.foot_friction)
    assert (env.robust.dr.latency == 0).all()


def _csv_table(path):
    lines = path.read_text().splitlines()
    return lines[0], lines[1].split(","), [line.split(",") for line in lines[2:]]


def _write_csv(path, header, columns, rows):
    path.write_text("\n".join([header, ",".join(columns), *(",".join(r) for r in rows)]) + "\n")
    return path


def test_bad_logs_are_one_line_errors_and_write_nothing(kxr, real_log, tmp_path, capsys):
    header, columns, rows = _csv_table(real_log)
    dropped = [i for i, c in enumerate(columns) if c == "q_l_knee"][0]
    no_knee = _write_csv(
        tmp_path / "no_knee.csv",
        header,
        columns[:dropped] + columns[dropped + 1 :],
        [r[:dropped] + r[dropped + 1 :] for r in rows],
    )
    swapped = [list(r) for r in rows]
    swapped[5][0], swapped[6][0] = swapped[6][0], swapped[5][0]
    backwards = _write_csv(tmp_path / "backwards.csv", header, columns, swapped)
    holes = [list(r) for r in rows]
    holes[3][columns.index("q_l_knee")] = "nan"
    nan = _write_csv(tmp_path / "nan.csv", header, columns, holes)
    other = _write_csv(tmp_path / "other.csv", "# spotter log, robot=jaxon", columns, rows)
    jaxon = load_builtin("jaxon")
    jaxon_log = tmp_path / "jaxon.csv"
    write_log(str(jaxon_log), jaxon, np.zeros((3, len(log_columns(jaxon)))))
    jaxon_log.write_text("\n".join(jaxon_log.read_text().splitlines()[1:]))  # without the robot line
    expected = {
        no_knee: "missing joint columns q_l_knee",
        backwards: "time does not increase at row 7",
        nan: "1 rows with NaN",
        other: "the log is for robot 'jaxon', not 'kxr'",
        jaxon_log: "the log has the joints of robot 'jaxon', not 'kxr'",
    }
    for path, message in expected.items():
        out = tmp_path / f"out-{path.stem}"
        code = main(["calibrate", "--robot", "kxr", "--log", str(path), "--budget", "2", "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and message in err and len(err.splitlines()) == 1, (path.name, err)
        assert not out.exists()
    with pytest.raises(SpotterError, match="no such log"):
        read_log(str(tmp_path / "missing.csv"), kxr)
    for argv, message in (
        (["--params", "kp_scale,wheels"], "unknown parameter 'wheels'"),
        (["--range", "kp_scale=2:1"], "need 0 <= LOW < HIGH"),
        (["--range", "mass_scale=0.9:1.1"], "for a calibrated parameter"),
        (["--window", "9:10"], "no rows in the window"),
    ):
        code = main(["calibrate", "--robot", "kxr", "--log", str(real_log), "--params", "kp_scale", *argv])
        assert code == 2 and message in capsys.readouterr().err
