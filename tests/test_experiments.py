"""The experiments' metrics on data with known answers, and each experiment command end to end at tiny sizes."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
import torch

from spotter.assist import AssistConfig
from spotter.cli import main
from spotter.errors import SpotterError
from spotter.experiments.assist_trend import stage_table
from spotter.experiments.push import gait_cycle_s, push_direction, push_times, swing_side
from spotter.sim.env import EnvConfig, SpotterEnv
from spotter.skills import make_task
from spotter.torques import TorqueLog, torque_averages

ROOT = Path(__file__).resolve().parents[1]
KXR_WALK = ROOT / "zoo" / "walk-kxr" / "checkpoint.pt"


def test_torque_averages_of_a_constant_log():
    t = np.arange(50) * 0.02
    tau = np.tile([3.0, -4.0, 12.0], (50, 1))  # legs (3, -4): norm 5; all three: norm 13
    avg = torque_averages(TorqueLog(t, tau, ["hip", "knee", "elbow"], np.array([True, True, False])))
    assert avg["torque_norm_total"] == pytest.approx(13.0)
    assert avg["torque_norm_legs"] == pytest.approx(5.0)
    assert avg["torque_abs_total"] == pytest.approx(19.0)
    assert avg["torque_abs_legs"] == pytest.approx(7.0)
    assert avg["legs_share"] == pytest.approx(5.0 / 13.0)
    assert "legs_saturated_share" not in avg  # no limits given
    # limits 3.1 and 5 N m: the hip at 97 % of its limit is saturated, the knee at 80 % is not; the elbow not a leg
    limited = torque_averages(TorqueLog(t, tau, ["hip", "knee", "elbow"], np.array([True, True, False])), [3.1, 5, 1])
    assert limited["legs_saturated_share"] == pytest.approx(0.5)
    with pytest.raises(ValueError):
        TorqueLog(t, tau, ["hip", "knee"], np.array([True, True]))


def test_swing_side_and_push_directions():
    left = np.array([1, 1, 1, 0, 0, 1, 1, 1])
    right = np.array([1, 0, 0, 1, 1, 1, 1, 0])
    assert swing_side(left, right, 1) == 1  # right foot in the air
    assert swing_side(left, right, 3) == 0  # left foot in the air
    assert swing_side(left, right, 6) == 1  # double support: the right foot has stood longer (rows 3-6)
    back = push_direction("backward", np.pi / 2, 0)  # heading +y: backward is -y
    np.testing.assert_allclose(back, [0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(push_direction("swing side", 0.0, 0), [0.0, 1.0], atol=1e-12)  # left swing: +y
    np.testing.assert_allclose(push_direction("support side", 0.0, 0), [0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(push_direction("swing side", 0.0, 1), [0.0, -1.0], atol=1e-12)


def test_gait_cycle_and_push_times():
    t = np.arange(300) * 0.01
    left = ((t % 0.8) < 0.5).astype(float)  # touchdown every 0.8 s
    assert gait_cycle_s(t, left, 0.0) == pytest.approx(0.8, abs=0.011)
    planted = np.ones_like(left)  # a shuffle: the left foot never lifts, the right one does
    assert gait_cycle_s(t, planted, 0.0, left) == pytest.approx(0.8, abs=0.011)
    with pytest.raises(SpotterError):
        gait_cycle_s(t, planted, 0.0, planted)
    np.testing.assert_allclose(push_times(5.0, 0.8, 4), [5.0, 5.2, 5.4, 5.6])


def test_scripted_push_moves_the_centre_of_mass_as_newton_says(robots):
    """An upward external force of 2 m g on the torso: the CoM rises 0.5 (F / m - g) t^2 once the feet are off."""
    robot = robots["kxr"]
    env = SpotterEnv(robot, make_task("walk", robot), EnvConfig(num_envs=2), assist=AssistConfig(mode="none"))
    env.external_force = np.zeros_like(env.sim.xfrc_applied)
    env.external_force[0, robot.torso_body, 2] = 2.0 * robot.weight  # env 1: no push
    z0 = env.state.com_pos[:, 2].copy()
    steps = 5
    hold = torch.zeros(2, env.num_actions)
    for _ in range(steps):
        env.step(hold)
    t = steps * env.dt
    rise = env.state.com_pos[:, 2] - z0
    assert rise[0] == pytest.approx(0.5 * 9.81 * t * t, rel=0.15)
    assert abs(rise[1]) < 0.005


def test_assist_trend_stage_table():
    rows = []
    for it in range(1, 31):
        stage = 1 if it <= 10 else (2 if it <= 20 else 3)
        f = 0.4 if stage == 1 else (0.4 - 0.04 * (it - 10) if stage == 2 else 0.0)
        rows.append(
            {
                "iteration": it,
                "env_steps": it * 100,
                "Curriculum/stage": stage,
                "Curriculum/assist_left_over_mg": f,
                "Curriculum/assist_right_over_mg": f,
            }
        )
    table = stage_table(rows, 0.10)
    assert table[0][1] == "1-10" and table[0][4] is None
    assert table[1][4] == 18  # 0.4 - 0.04 * 8 = 0.08, the first under 10 %
    assert table[2][4] == 21 and table[2][5] == 3000


@pytest.mark.skipif(not KXR_WALK.is_file(), reason="the committed kxr walk policy is missing")
def test_torque_and_push_experiments_and_the_report(tmp_path, capsys):
    policy = ["--policy", str(KXR_WALK)]
    assert (
        main(
            [
                "experiment",
                "torque",
                "--robot",
                "kxr",
                "--speed",
                "0.15",
                "--duration",
                "2",
                "--out",
                str(tmp_path),
                *policy,
            ]
        )
        == 0
    )
    res = json.loads((tmp_path / "torque" / "results.json").read_text())
    assert res["rows"][0][0].startswith("model-based") and res["rows"][1][1] > 0
    assert (tmp_path / "torque" / "torques.png").is_file()
    assert {"cpu", "simd", "openblas_coretype", "spotter_commit"} <= set(res["meta"])  # the host: results part by CPU
    args = ["--robot", "kxr", "--speed", "0.1", "--trials", "2", "--start", "2.5", "--after", "1"]
    # the committed walk was exported with the heading hold: no note says it lacks one
    assert not any("(no heading hold)" in note for note in res["notes"])
    # the learned walk steered with the heading hold, as `spotter eval --heading-gain`
    assert main(["experiment", "push", *args, "--heading-gain", "0.5", "--out", str(tmp_path), *policy]) == 0
    res = json.loads((tmp_path / "push" / "results.json").read_text())
    assert len(res["rows"]) == 6 and all(r[2] == 2 for r in res["rows"])
    assert len(res["data"]["trials"]) == 12 and any("(heading hold 0.5/s)" in note for note in res["notes"])
    assert main(["report", "--out", str(tmp_path)]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "## torque" in report and "## push" in report and "Not run yet: terrain, friction, asymmetric, assist-trend" in report


def test_experiment_errors(tmp_path, capsys):
    assert main(["experiment", "torque", "--policy", str(tmp_path / "nope.pt"), "--out", str(tmp_path)]) == 2
    assert "no checkpoint" in capsys.readouterr().err
    assert main(["experiment", "push", "--heading-gain", "-1", "--out", str(tmp_path)]) == 2
    assert "heading_gain" in capsys.readouterr().err
    assert main(["report", "--out", str(tmp_path / "empty")]) == 2
    with pytest.raises(SystemExit) as e:
        main(["experiment", "nonsense"])
    assert e.value.code == 2


def test_pipes_rest_on_the_floor_and_keep_the_robot_layout(robots):
    import mujoco

    from spotter.sim.terrain import pipe_field_for, with_terrain

    robot = robots["kxr"]
    field = pipe_field_for(robot, 1.0, seed=3)
    rough = with_terrain(robot, field, sole_friction=1.7)
    pipes = (rough.model.nq - robot.model.nq) // 7
    assert pipes >= 3 and rough.model.nq == robot.model.nq + 7 * pipes
    assert rough.torso_body == robot.torso_body and rough.model.nsensordata == robot.model.nsensordata
    sole = [g for g in range(rough.model.ngeom) if rough.model.geom_bodyid[g] == robot.foot_bodies[0]]
    assert max(rough.model.geom_friction[g][0] for g in sole) == pytest.approx(1.7)
    d = mujoco.MjData(rough.model)
    mujoco.mj_resetDataKeyframe(rough.model, d, 0)
    np.testing.assert_allclose(d.qpos[: robot.model.nq], robot.qpos_home)
    for _ in range(100):
        mujoco.mj_step(rough.model, d)
    z = d.qpos[robot.model.nq + 2 :: 7]
    np.testing.assert_allclose(z, field.radius, atol=0.1 * field.radius)  # lying on the floor, not sunk or flung


@pytest.mark.skipif(not KXR_WALK.is_file(), reason="the committed kxr walk policy is missing")
def test_terrain_experiment(tmp_path):
    args = ["--layouts", "1", "--duration", "2", "--out", str(tmp_path), "--policy", str(KXR_WALK)]
    assert main(["experiment", "terrain", *args]) == 0
    res = json.loads((tmp_path / "terrain" / "results.json").read_text())
    assert {(r[0], r[1]) for r in res["rows"]} == {
        ("capture point", "pipes"),
        ("learned", "pipes"),
        ("capture point", "flat"),
        ("learned", "flat"),
    }
    assert all(r[6] > 0 for r in res["rows"])  # everyone stepped
    # each controller at its own speed: the capture point's default, the policy's evaluation command
    assert res["data"]["speeds"] == {"capture point": 0.1, "learned": 0.15}
    assert (
        res["figures"] == ["terrain_walks.png"] and (tmp_path / "terrain" / "terrain_walks.png").stat().st_size > 1000
    )


def test_sole_friction_is_the_contacts_friction(robots):
    import mujoco

    from spotter.sim.terrain import contact_friction, with_sole_friction

    robot = robots["kxr"]
    # kxr's soles say 0.8 and the floor 1.0: MuJoCo's contacts take the larger, so its feet meet the floor at 1.0
    assert contact_friction(robot) == pytest.approx(1.0)
    for mu, spin in ((0.3, False), (1.8, True)):
        soled = with_sole_friction(robot, mu, spin=spin)
        d = mujoco.MjData(soled.model)
        mujoco.mj_resetDataKeyframe(soled.model, d, 0)
        for _ in range(20):
            mujoco.mj_step(soled.model, d)
        feet = set(robot.foot_bodies)
        sole = [c for c in d.contact[: d.ncon] if {int(soled.model.geom_bodyid[g]) for g in c.geom} & feet]
        assert sole, "the feet stand on the floor"
        for c in sole:  # what the solver uses, whatever the floor's own coefficient
            assert c.friction[0] == pytest.approx(mu)
            assert c.dim == (6 if spin else 3)
            if spin:  # torsional friction scaled with the sliding one from MuJoCo's default 0.005
                assert c.friction[2] == pytest.approx(0.005 * mu / 1.0)


@pytest.mark.skipif(not KXR_WALK.is_file(), reason="the committed kxr walk policy is missing")
def test_friction_experiment_on_a_short_sweep(tmp_path, capsys):
    args = ["--points", "2", "--seeds", "2", "--duration", "1.5", "--out", str(tmp_path), "--policy", str(KXR_WALK)]
    assert main(["experiment", "friction", *args, "--swing-height", "0.5"]) == 0
    res = json.loads((tmp_path / "friction" / "results.json").read_text())
    assert any("swing apex 0.5 x its tuned height" in note for note in res["notes"])
    # the sweep's two ends and the model's own value, for each controller
    assert res["data"]["frictions"] == [0.2, 1.0, 2.0]
    assert [(r[0], r[1]) for r in res["rows"]] == [(c, mu) for c in ("capture point", "learned") for mu in (0.2, 1.0, 2.0)]
    assert all(r[3] == 2 and 0 <= r[4] <= 2 for r in res["rows"])
    assert all(r[5] > 0 for r in res["rows"] if r[4] == 0)  # a walk that did not fall went forward
    walks = res["data"]["per_walk"]["capture point"]["1"]
    assert walks[0]["distance_m"] != walks[1]["distance_m"]  # the walks of a point start differently
    assert (tmp_path / "friction" / "friction_sweep.png").stat().st_size > 1000
    # a sweep the wrong way round: one line, exit 2, before anything is written
    assert main(["experiment", "friction", "--low", "2", "--high", "1", "--out", str(tmp_path / "bad")]) == 2
    assert "must be below" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    assert main(["experiment", "friction", "--robot", str(tmp_path / "nope.xml"), "--out", str(tmp_path / "bad")]) == 2
    assert "robot file not found" in capsys.readouterr().err and not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_asymmetric_trains_its_policy_and_assist_trend_reads_the_run(tmp_path):
    """No --policy: the experiment trains (a few seconds here), evaluates, and assist-trend reads that run."""
    args = ["--episodes", "2", "--no-video", "--minutes", "0.05", "--out", str(tmp_path)]
    assert main(["experiment", "asymmetric", *args]) == 0
    run = tmp_path / "policies" / "kxr-walk-lock-l_knee"
    assert tomllib.loads((run / "config.toml").read_text())["robot"]["lock_joints"][0] == "l_knee"
    res = json.loads((tmp_path / "asymmetric" / "results.json").read_text())
    assert res["rows"][0][1] == "l_knee" and res["data"]["eval"]["episodes"] == 2
    assert main(["experiment", "assist-trend", "--run", str(run), "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "assist-trend" / "results.json").read_text())
    assert res["rows"][0][0] == 1 and res["rows"][0][1].startswith("1-")
    assert (tmp_path / "assist-trend" / "assist_trend.png").is_file()


def test_a_run_folder_gives_its_best_evaluated_checkpoint(tmp_path):
    from spotter.train.checkpoint import best_checkpoint

    ckpts = tmp_path / "checkpoints"
    ckpts.mkdir()
    (ckpts / "latest.pt").write_bytes(b"x")
    assert best_checkpoint(tmp_path) == (ckpts / "latest.pt", None)  # no evaluations yet
    evals = [(50, 0.5, 0.0), (100, 0.9, 0.1), (150, 0.9, 0.0), (200, 0.2, 0.0), (250, 0.9, 0.1)]
    for it, _, _ in evals:
        if it != 150:  # its checkpoint was not kept
            (ckpts / f"model_{it}.pt").write_bytes(b"x")
    lines = [json.dumps({"iteration": it, "success_rate": s, "fall_rate": f}) for it, s, f in evals]
    (tmp_path / "evals.jsonl").write_text("\n".join(lines) + "\n")
    ckpt, result = best_checkpoint(tmp_path)
    assert ckpt == ckpts / "model_250.pt" and result["iteration"] == 250  # ties go to the later iteration
    # a checkpoint that met the target (a gait) comes before any that did not, whatever their success rates
    lines[3] = json.dumps({"iteration": 200, "success_rate": 0.2, "fall_rate": 0.0, "meets_target": True})
    (tmp_path / "evals.jsonl").write_text("\n".join(lines) + "\n")
    assert best_checkpoint(tmp_path)[0] == ckpts / "model_200.pt"


def test_experiments_train_a_robot_file_with_its_config(tmp_path, monkeypatch):
    """learned_policy trains a robot file with its --robot-config in-process and names the run by the file's stem;
    every experiment takes the shared robot arguments."""
    from types import SimpleNamespace

    import spotter.config.run as run_config
    import spotter.train.trainer as trainer
    from spotter.cli import build_parser
    from spotter.experiments import common

    calls = []

    def fake_resolve(preset, **kwargs):
        calls.append((preset, kwargs))
        return SimpleNamespace(preset=preset, budget=run_config.BudgetConfig(**(kwargs["budget"] or {"iterations": 9})))

    def fake_trainer(cfg, run, resume=False):
        (run / "checkpoints").mkdir(parents=True)
        (run / "checkpoints" / "latest.pt").write_bytes(b"x")
        return run

    monkeypatch.setattr(run_config, "resolve_run", fake_resolve)
    monkeypatch.setattr(trainer, "Trainer", fake_trainer)
    monkeypatch.setattr(trainer, "run_trainer", lambda t: {"stopped_early": False})
    ckpt = common.learned_policy(tmp_path, "robots/bot.xml", "walk", None, {"minutes": 1.0}, robot_config="bot.json")
    assert ckpt == tmp_path / "bot-walk" / "checkpoints" / "latest.pt"
    preset, kwargs = calls[0]
    assert preset == "walk" and (kwargs["robot"], kwargs["robot_config"]) == ("robots/bot.xml", "bot.json")
    assert kwargs["budget"] == {"minutes": 1.0}
    common.learned_policy(tmp_path, "jaxon", "walk", None)  # no budget given: the preset's (a budget of iterations)
    assert calls[1][1]["budget"] is None
    parser = build_parser()
    for name in ("torque", "push", "terrain", "friction", "asymmetric", "assist-trend"):
        args = parser.parse_args(["experiment", name, "--robot", "bot.xml", "--robot-config", "bot.json"])
        assert (args.robot, args.robot_config) == ("bot.xml", "bot.json")


def test_an_experiment_trains_with_the_presets_budget_unless_told():
    """No budget flag: the preset's PPO iterations (asymmetric: the 4000 its locked-knee gait needed); the flags
    give iterations, minutes or both (the first reached stops)."""
    from spotter.cli import build_parser
    from spotter.cli.experiment import settings_from_args
    from spotter.experiments import EXPERIMENTS

    parser = build_parser()

    def budget(*argv: str) -> dict:
        args = parser.parse_args(["experiment", *argv])
        return settings_from_args(EXPERIMENTS[argv[0]].module.Settings, args, policies="p").budget()

    assert budget("torque") == {} and budget("push") == {}
    assert budget("asymmetric") == {"iterations": 4000}
    assert budget("torque", "--iterations", "10", "--minutes", "2") == {"iterations": 10, "minutes": 2.0}
    assert budget("asymmetric", "--minutes", "5") == {"iterations": 4000, "minutes": 5.0}
    from spotter.report import _budget_words

    assert _budget_words({"train_budget": {"iterations": 4000, "minutes": 5.0}}) == "4000 iterations or 5 min"
    assert _budget_words({"train_budget": {}}) == "the preset's budget"
    assert _budget_words({"train_minutes_budget": 40.0}) == "a budget of 40 min"  # results written before
