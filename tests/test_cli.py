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
    cfg = _train_config(build_parser().parse_args(["train", "--ppo", "entropy_coef=0", "--ppo", "num_mini_batches=2"]))
    assert cfg.ppo.entropy_coef == 0.0 and cfg.ppo.num_mini_batches == 2 and isinstance(cfg.ppo.num_mini_batches, int)
    assert isinstance(cfg.curriculum.stage1_max_iterations, int)
    args = build_parser().parse_args(["train", "--assist-init-support", "0", "--init-std", "0.2", "--iterations", "1"])
    cfg = _train_config(args)
    assert cfg.ppo.assist_init_support == 0.0 and cfg.ppo.init_std == 0.2
    assert cfg.assist.horizontal_share == 0.3  # the default
    cfg = _train_config(build_parser().parse_args(["train", "--assist-horizontal", "0", "--iterations", "1"]))
    assert cfg.assist.horizontal_share == 0.0
    cfg = _train_config(build_parser().parse_args(["train", "--assist-catch", "15,35", "--iterations", "1"]))
    assert cfg.assist.catch_tilt_deg == (15.0, 35.0)


def test_the_skills_spotter_and_rewards_are_the_defaults_and_flags_override_them():
    from spotter.commands_train import _train_config
    from spotter.cli import build_parser
    from spotter.skills.walk import WALK_ASSIST, WALK_CURRICULUM

    def config(*flags: str):
        return _train_config(build_parser().parse_args(["train", *flags, "--iterations", "1"]))

    walk = config()  # kxr walk: the learned correction to the PD hold, rights roll only, leads at 8/s
    assert (walk.assist.prior, walk.assist.pd_tilt_roll_only, walk.assist.pd_lead_gain) == ("pd", True, 8.0)
    assert WALK_ASSIST == {"prior": "pd", "pd_tilt_roll_only": True, "pd_lead_gain": 8.0}
    assert all(getattr(walk.curriculum, k) == v for k, v in WALK_CURRICULUM.items())
    assert walk.reward_weights["alive"] == -2.0 and walk.reward_weights["command_tracking"] == 4.0  # every term
    plain = config("--assist", "none")  # plain PPO: the same rewards, no prior recorded
    assert plain.assist.prior == "none" and plain.reward_weights == walk.reward_weights
    scheduled = config("--assist", "pd")  # the scheduled hold: the same hold, without the learned correction
    assert (scheduled.assist.prior, scheduled.assist.pd_lead_gain, scheduled.assist.pd_tilt_roll_only) == (
        "none",
        8.0,
        True,
    )
    old = config("--assist-prior", "none", "--reward", "alive=0.5")  # no PD hold in use: none of its settings
    assert (old.assist.prior, old.assist.pd_tilt_roll_only, old.assist.pd_lead_gain) == ("none", False, 0.0)
    assert old.reward_weights["alive"] == 0.5
    assert not config("--assist", "pd", "--no-pd-tilt-roll").assist.pd_tilt_roll_only
    jaxon = config("--robot", "jaxon")  # measured with the learned force alone and an alive bonus (round 24)
    assert (jaxon.assist.prior, jaxon.assist.pd_lead_gain, jaxon.reward_weights["alive"]) == ("none", 0.0, 0.5)
    assert jaxon.curriculum.handover_max == 0.75 and jaxon.curriculum.ramp_iterations == 300
    jump = config("--skill", "jump")  # a skill without its own spotter settings: AssistConfig's defaults
    assert (jump.assist.prior, jump.assist.pd_lead_gain, jump.assist.pd_tilt_roll_only) == ("none", 0.0, False)
    assert config("--skill", "jump", "--beta", "0.4").assist.beta == 0.4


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
