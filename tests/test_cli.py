import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import ZOO

from spotter.cli import build_parser, main


def _subcommand_paths(parser, prefix=()):
    for action in parser._actions:
        if action.__class__.__name__ == "_SubParsersAction":
            for name, sub in action.choices.items():
                yield prefix + (name,)
                yield from _subcommand_paths(sub, prefix + (name,))


def test_every_subcommand_has_help(capsys):
    paths = list(_subcommand_paths(build_parser()))
    assert ("robots", "show") in paths and ("bench",) in paths
    for path in [()] + paths:
        with pytest.raises(SystemExit) as exc:
            main(list(path) + ["--help"])
        assert exc.value.code == 0
        assert "usage:" in capsys.readouterr().out


def test_robots_show_json(capsys):
    assert main(["robots", "show", "atlas", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert {"name", "mass_kg", "height_m", "dof", "joints"} <= set(info)
    assert 171 <= info["mass_kg"] <= 177 and info["dof"] == 30 == len(info["joints"])
    assert {"name", "range_rad", "torque_nm", "velocity_rad_s", "home_rad"} <= set(info["joints"][0])


def test_robots_list_and_lock(capsys):
    assert main(["robots", "list"]) == 0
    out = capsys.readouterr().out
    assert "kxr" in out and "jaxon" in out and "atlas" in out
    assert main(["robots", "show", "kxr", "--lock-joint", "l_knee", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 29 and info["locked_joints"] == ["l_knee"]


def test_bad_values_exit_2(capsys):
    assert main(["robots", "show", "nobody"]) == 2
    assert main(["robots", "show", "kxr", "--lock-joint", "nope"]) == 2
    assert main(["bench", "--num-envs", "0"]) == 2
    assert main(["train", "--set", "skill.rewards.no_such_term.weight=1", "--iterations", "1"]) == 2
    assert main(["train", "--set", "curriculum.no_such_setting=1", "--iterations", "1"]) == 2
    assert main(["train", "--set", "curriculum.stage1_max_iterations=2.5", "--iterations", "1"]) == 2
    assert main(["train", "--set", "ppo.assist_init_support=0.5", "--iterations", "1"]) == 2  # not below beta 0.5
    assert main(["train", "walk/kxr", "-c", "no_such.toml"]) == 2
    assert main(["baseline", "walk", "--robot", "kxr", "--speed", "99"]) == 2  # past its footstep limits
    err = capsys.readouterr().err
    assert err.count("spotter: error:") == 9 and "Traceback" not in err
    assert "past what this robot's footstep limits allow" in err
    assert "curriculum.no_such_setting: unknown key; keys: stage1_penalty" in err and "whole number" in err
    assert "skill.rewards.no_such_term: walk has no such term" in err
    assert main(["train", "--set", "alive"]) == 2 and "KEY=VALUE" in capsys.readouterr().err
    assert main(["train", "--resume", str(ZOO / "walk-kxr"), "--seed", "3"]) == 2  # a resumed run keeps its settings
    assert "not --seed" in capsys.readouterr().err
    assert main(["train", "--steps", "0.5"]) == 2 and "budget.env_steps: must be > 0" in capsys.readouterr().err
    assert main(["eval", str(ZOO / "jump-kxr" / "checkpoint.pt"), "--heading-gain", "0.5", "--episodes", "1"]) == 2
    assert "jump has no yaw-rate command to hold a heading with" in capsys.readouterr().err
    bad_argvs = (["eval", "RUN", "--command", "nan,0,0"], ["train", "--seed", "x"], ["train", "--minutes", "inf"])
    for argv in bad_argvs + (["play", "RUN", "--heading-gain", "-1"],):
        with pytest.raises(SystemExit) as bad:
            main(argv)
        assert bad.value.code == 2


def test_settings_reach_the_run_config():
    from spotter.cli import build_parser
    from spotter.cli.train import run_config_from_args

    def config(*argv: str):
        return run_config_from_args(build_parser().parse_args(["train", *argv, "--iterations", "1"]))

    cfg = config("--set", "curriculum.stage1_penalty=2", "--set", "curriculum.stage1_max_iterations=100")
    assert cfg.curriculum.stage1_penalty == 2.0 and cfg.curriculum.stage1_max_iterations == 100
    assert isinstance(cfg.curriculum.stage1_max_iterations, int) and cfg.budget.iterations == 1
    cfg = config("--set", "ppo.entropy_coef=0", "--set", "ppo.num_mini_batches=2", "--seed", "3", "--num-envs", "8")
    assert cfg.ppo.entropy_coef == 0.0 and cfg.ppo.num_mini_batches == 2 and isinstance(cfg.ppo.num_mini_batches, int)
    assert cfg.seed == 3 and cfg.env.num_envs == 8 and cfg.budget.minutes is None
    cfg = config(
        "--set", "ppo.assist_init_support=0", "--set", "ppo.init_std=0.2", "--set", "assist.horizontal_share=0"
    )
    assert cfg.ppo.assist_init_support == 0.0 and cfg.ppo.init_std == 0.2 and cfg.assist.horizontal_share == 0.0
    assert config("--robust").env.robustness.pushes.enabled


def test_the_presets_give_each_robot_and_skill_its_measured_settings():
    from spotter.cli import build_parser
    from spotter.cli.train import run_config_from_args

    def config(*argv: str):
        return run_config_from_args(build_parser().parse_args(["train", *argv, "--iterations", "1"]))

    walk = config()  # kxr walk: the learned correction to the PD hold, rights roll only, leads at 8/s
    assert walk.preset == "walk/kxr"
    assert (walk.assist.prior, walk.assist.pd_tilt_roll_only, walk.assist.pd_lead_gain) == ("pd", True, 8.0)
    assert (walk.curriculum.stage1_max_iterations, walk.curriculum.handover_max) == (30, 0.0)
    assert walk.skill.rewards["alive"].weight == -2.0 and walk.skill.rewards["command_tracking"].weight == 4.0
    plain = config("walk/kxr-plain")  # plain PPO: the same rewards and PPO, no prior recorded
    assert plain.assist.mode == "none" and plain.assist.prior == "none" and plain.skill.rewards == walk.skill.rewards
    assert walk.ppo.symmetry and plain.ppo == walk.ppo
    scheduled = config("walk/kxr-pd")  # the scheduled hold: the same hold, without the learned correction
    assert (scheduled.assist.mode, scheduled.assist.prior, scheduled.assist.pd_lead_gain) == ("pd", "none", 8.0)
    jaxon = config("--robot", "jaxon")  # measured with the learned force alone and an alive bonus
    assert jaxon.preset == "walk/jaxon" and jaxon.skill.command_high[0] == 0.3
    assert (jaxon.assist.prior, jaxon.assist.pd_lead_gain, jaxon.skill.rewards["alive"].weight) == ("none", 0.0, 0.5)
    assert jaxon.curriculum.handover_max == 0.75 and jaxon.curriculum.ramp_iterations == 300
    jump = config("jump/atlas")  # a built-in robot without its own jump file: the jump's base on it
    assert jump.robot.name == "atlas" and (jump.ppo.init_std, jump.ppo.assist_init_support) == (0.15, 0.1)
    assert config("jump", "--set", "assist.beta=0.4").assist.beta == 0.4
    spin = config("spin_jump_360")
    assert spin.skill.name == "spin_jump_360" and spin.curriculum.ramp_iterations == 900


def test_print_config_shows_the_resolved_tree(capsys):
    import tomllib

    assert main(["train", "walk/kxr", "--print-config", "--set", "ppo.learning_rate=3e-4"]) == 0
    tree = tomllib.loads(capsys.readouterr().out)
    assert tree["ppo"]["learning_rate"] == 3e-4 and tree["skill"]["rewards"]["alive"]["weight"] == -2.0
    assert main(["presets", "walk"]) == 0
    assert "walk/kxr-plain" in capsys.readouterr().out


def test_bench_json_keys(capsys):
    assert main(["bench", "--robots", "kxr", "--num-envs", "4", "--seconds", "0.2", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["robot"] == "kxr" and rows[0]["num_envs"] == 4
    assert {"ceiling_sps", "env_sps", "ratio"} <= set(rows[0]) and rows[0]["env_sps"] > 0


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "spotter.cli", "robots", "list"], capture_output=True, text=True)
    assert out.returncode == 0 and "atlas" in out.stdout


def test_render_png(tmp_path):
    pytest.importorskip("PIL")
    from PIL import Image

    path = tmp_path / "kxr.png"
    code = main(["robots", "render", "kxr", "--out", str(path), "--width", "160", "--height", "120"])
    assert code == 0
    image = Image.open(path)
    assert image.size == (160, 120)
    assert len(np.unique(np.asarray(image).reshape(-1, 3), axis=0)) > 10  # not a blank frame
