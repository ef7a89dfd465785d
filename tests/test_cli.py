import json
import subprocess
import sys

import numpy as np
import pytest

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
    assert main(["train", "--reward", "no_such_term=1", "--iterations", "1"]) == 2
    assert main(["train", "--curriculum", "no_such_setting=1", "--iterations", "1"]) == 2
    assert main(["train", "--curriculum", "stage1_max_iterations=2.5", "--iterations", "1"]) == 2
    assert main(["train", "--assist-init-support", "0.5", "--iterations", "1"]) == 2  # not below beta 0.5
    err = capsys.readouterr().err
    assert err.count("spotter: error:") == 7 and "Traceback" not in err
    assert "settings: stage1_penalty" in err and "whole number" in err
    with pytest.raises(SystemExit) as bad:
        main(["train", "--reward", "alive"])
    assert bad.value.code == 2


def test_curriculum_settings_reach_the_run_config():
    import argparse

    from spotter.commands_train import _train_config
    from spotter.cli import build_parser

    args = build_parser().parse_args(
        ["train", "--curriculum", "stage1_penalty=2", "--curriculum", "stage1_max_iterations=100", "--iterations", "1"]
    )
    assert isinstance(args, argparse.Namespace)
    cfg = _train_config(args)
    assert cfg.curriculum.stage1_penalty == 2.0 and cfg.curriculum.stage1_max_iterations == 100
    assert isinstance(cfg.curriculum.stage1_max_iterations, int)
    args = build_parser().parse_args(["train", "--assist-init-support", "0", "--init-std", "0.2", "--iterations", "1"])
    cfg = _train_config(args)
    assert cfg.ppo.assist_init_support == 0.0 and cfg.ppo.init_std == 0.2
    assert cfg.assist.horizontal_share == 0.3  # the default
    cfg = _train_config(build_parser().parse_args(["train", "--assist-horizontal", "0", "--iterations", "1"]))
    assert cfg.assist.horizontal_share == 0.0
    cfg = _train_config(build_parser().parse_args(["train", "--assist-catch", "15,35", "--iterations", "1"]))
    assert cfg.assist.catch_tilt_deg == (15.0, 35.0)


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
