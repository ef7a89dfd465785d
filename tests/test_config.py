"""The configuration tree: every preset resolves, builds, steps and trains; keys and values are checked with one-line
errors; a run's recorded tree round-trips through TOML."""

import json
from pathlib import Path

import pytest
import torch

from spotter.config import presets
from spotter.config.run import BudgetConfig, RunConfig, resolve_run
from spotter.config.tree import ConfigError, parse_set, to_dict

FIXTURES = Path(__file__).parent / "fixtures" / "refactor"  # a run recorded before the config tree (c8590f0)
PRESETS = sorted(presets.available())


@pytest.mark.parametrize("key", PRESETS)
def test_every_preset_resolves_builds_and_steps(key):
    """A preset is data: it resolves to a complete tree whose environment builds and steps with finite values."""
    from dataclasses import replace

    from spotter.train.trainer import build_env

    cfg = resolve_run(key)
    assert cfg.skill.rewards and (cfg.budget.iterations or cfg.budget.minutes or cfg.budget.env_steps)
    env = build_env(replace(cfg, env=replace(cfg.env, num_envs=2)), training=True)
    obs = env.get_observations()
    for _ in range(5):
        obs, reward, _, _ = env.step(0.3 * torch.randn(2, env.num_actions))
    assert torch.isfinite(obs["policy"]).all() and torch.isfinite(reward).all()


@pytest.mark.slow
@pytest.mark.parametrize("key", PRESETS)
def test_every_preset_trains_two_iterations(key, tmp_path):
    from spotter.cli import main

    argv = ["train", key, "--iterations", "2", "--num-envs", "4", "--threads", "1", "--set", "eval.every=0"]
    assert main([*argv, "--runs", str(tmp_path), "--name", "r"]) == 0
    rows = (tmp_path / "r" / "metrics.jsonl").read_text().splitlines()
    assert len(rows) == 2 and all(json.loads(row)["iteration"] for row in rows)


def test_a_run_from_before_the_tree_with_deleted_settings_evaluates_but_cannot_resume():
    """Deleted settings and reward terms are dropped from such a run whatever their value, and block its resume."""
    from spotter.config.legacy import from_legacy, require_resumable

    old = json.loads((FIXTURES / "defaults.json").read_text())["walk/kxr"]["train"]
    cfg = from_legacy(old)
    assert "step_air_time" not in cfg.skill.rewards and cfg.skill.rewards["alive"].weight == -2.0
    assert cfg.legacy_dropped["skill.rewards.step_air_time"] == 0.0
    assert cfg.legacy_dropped["assist.vertical_share"] == 1.0  # at the value that meant off, too
    with pytest.raises(ConfigError, match="cannot resume"):
        require_resumable(cfg)


def test_a_deleted_reward_term_is_an_unknown_key():
    with pytest.raises(ConfigError, match="step_air_time"):
        resolve_run("walk/kxr", sets=("skill.rewards.step_air_time.weight=0",))
    with pytest.raises(ConfigError, match="unknown reward term 'tilt_rate'"):
        resolve_run("spin_jump/kxr", sets=('skill.rewards.tilt_rate.func="tilt_rate"',))


def test_a_recorded_tree_round_trips_through_toml(tmp_path):
    import tomllib

    cfg = resolve_run("spin_jump/atlas", sets=("ppo.learning_rate=3e-4", "eval.command=[0.2, 3.0]"))
    again = RunConfig.from_record(tomllib.loads(cfg.to_toml()))
    assert again == cfg
    assert again.ppo.learning_rate == 3e-4 and again.eval.command == (0.2, 3.0)
    walk = resolve_run("walk_clock/kxr")  # tuples in reward parameters, a gait period, the PD prior
    assert RunConfig.from_record(tomllib.loads(walk.to_toml())) == walk


def test_set_values_and_files_lay_over_the_preset(tmp_path):
    mine = tmp_path / "mine.toml"
    mine.write_text("[skill.rewards.alive]\nweight = 1.5\n[curriculum]\nthreshold = 0.05\n")
    cfg = resolve_run("walk/kxr", files=(str(mine),), sets=("skill.rewards.alive.weight=-3", "assist.mode=none"))
    assert cfg.skill.rewards["alive"].weight == -3.0  # --set after the file
    assert cfg.curriculum.threshold == 0.05
    assert cfg.assist.mode == "none" and cfg.assist.prior == "none"  # the preset's prior is the learned spotter's
    assert cfg.curriculum.ramp_iterations == 400  # the kxr preset's, kept


def test_presets_are_data_not_robot_names_in_code():
    """kxr's walk design is its preset file; the base walk on kxr is the skill's builder alone."""
    base = resolve_run("walk", robot="kxr", sets=())  # picks walk/kxr: the robot's own file
    assert base.preset == "walk/kxr" and base.skill.rewards["alive"].weight == -2.0
    plain_walk = resolve_run("walk/kxr-plain")
    assert plain_walk.assist.mode == "none" and plain_walk.skill.rewards["alive"].weight == -2.0
    assert "walk/kxr" in presets.available() and "jump" in presets.skills()


def test_the_one_flight_spin_jump_is_the_spin_jump_with_the_largest_flight_paid():
    """spin_jump/kxr-one-flight differs from spin_jump/kxr only by the flight_turn term, its budget and no Lipschitz
    penalty (with it the one-flight reward lost on seed 0)."""
    spin, one_flight = to_dict(resolve_run("spin_jump", robot="kxr")), to_dict(resolve_run("spin_jump/kxr-one-flight"))
    term = one_flight["skill"]["rewards"].pop("flight_turn")
    assert term["func"] == "flight_turn" and term["weight"] == 3.0
    assert one_flight.pop("budget") == {"iterations": 6000} and spin.pop("budget") == {"iterations": 3000}
    assert (one_flight["ppo"].pop("lipschitz_coef"), spin["ppo"].pop("lipschitz_coef")) == (0.0, 0.02)
    assert (one_flight.pop("preset"), spin.pop("preset")) == ("spin_jump/kxr-one-flight", "spin_jump/kxr")
    assert one_flight == spin


@pytest.mark.parametrize("robot", ["kxr", "jaxon"])
def test_a_plain_ppo_preset_differs_from_its_walk_only_by_the_spotter(robot):
    """The learning benchmark compares like with like: walk/R-plain is walk/R with assist.mode = none."""
    walk, plain_walk = to_dict(resolve_run(f"walk/{robot}")), to_dict(resolve_run(f"walk/{robot}-plain"))
    assert plain_walk.pop("assist")["mode"] == "none" and walk.pop("assist")["mode"] == "learned"
    assert (plain_walk.pop("preset"), walk.pop("preset")) == (f"walk/{robot}-plain", f"walk/{robot}")
    assert plain_walk == walk


@pytest.mark.parametrize(
    "sets, message",
    [
        (("ppo.learning_rat=1",), "ppo.learning_rat: unknown key"),
        (("ppo.learning_rate=-1",), "ppo.learning_rate: must be > 0"),
        (("ppo.num_mini_batches=2.5",), "ppo.num_mini_batches: must be a whole number"),
        (("assist.mode=magic",), "assist.mode: must be one of learned, pd, none"),
        (("curriculum.threshold=1.5",), "curriculum.threshold: must be < 1"),
        (("skill.rewards.alive.wieght=1",), "skill.rewards.alive.wieght: unknown key"),
        (("skill.rewards.new_term.func='no_such'", "skill.rewards.new_term.weight=1"), "unknown reward term"),
        (("skill.rewards.new_term.func='alive'",), "skill.rewards.new_term.weight: a value is needed"),
        (("skill.params.speed=1",), "skill.params.speed: unknown key"),
        (("env.num_envs=0",), "env.num_envs: must be > 0"),
        (("eval.command=[0.1]",), "eval.command: walk takes 3 values"),
        (("ppo.assist_init_support=0.5",), "ppo.assist_init_support: must be below assist.beta"),
        (("seed=nan",), "seed: must be a finite number"),
        (("seed=-5",), "seed: must be >= 0"),
        (("skill=1",), "skill: must be a table"),
        (("skill.params=1",), "skill.params: must be a table"),
        (("skill.params.max_forward_speed=-1",), "skill.params: max_forward_speed must be positive"),
        (("skill.params.heading_gain=-1",), "skill.params: heading_gain must be at least 0"),
        (("skill.params.stance_pendulums=0",), "skill.params: stance_pendulums must be positive"),
        (("skill.rewards.nosuch.weight=1",), "skill.rewards.nosuch: walk has no such term"),
        (("ppo.actor_hidden=[]",), "ppo.actor_hidden: needs at least one layer"),
        (("skill.command_low=[1, 2]",), "skill.command_low: walk takes 3 values"),
        (("env.seed=3",), "env.seed: the environments are seeded from the run's seed"),
    ],
)
def test_bad_keys_and_values_are_one_line_errors_naming_the_key(sets, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace("[", r"\[")):
        resolve_run("walk/kxr", sets=sets)


def test_parse_set_reads_toml_values_and_bare_text():
    assert parse_set("ppo.learning_rate=3e-4") == {"ppo": {"learning_rate": 3e-4}}
    assert parse_set("assist.mode=none") == {"assist": {"mode": "none"}}
    assert parse_set("eval.command=[0.1, 0, 0]") == {"eval": {"command": [0.1, 0, 0]}}
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        parse_set("ppo.learning_rate")


def test_unknown_presets_name_the_alternatives():
    with pytest.raises(ConfigError, match="unknown preset 'wlak'"):
        resolve_run("wlak")
    with pytest.raises(ConfigError, match="presets of walk: walk, walk/atlas"):
        resolve_run("walk/fast")


def test_a_value_of_none_against_a_default_round_trips(tmp_path):
    """TOML has no null: a parameter file without friction (None: the robot's own) must not read back as the
    default randomised range."""
    import tomllib

    from spotter.robustness import RandomizationConfig, RobustnessConfig

    robustness = RobustnessConfig(randomization=RandomizationConfig(enabled=True, friction=None))
    cfg = resolve_run("walk/kxr", robustness=robustness)
    again = RunConfig.from_record(tomllib.loads(cfg.to_toml()))
    assert again.env.robustness.randomization.friction is None and again == cfg


def test_the_spotter_bound_is_checked_only_for_the_learned_spotter():
    assert resolve_run("walk/kxr", sets=("assist.mode=none", "assist.beta=0.1")).assist.beta == 0.1
    with pytest.raises(ConfigError, match="must be below assist.beta"):
        resolve_run("walk/kxr", sets=("assist.beta=0.1",))


def test_a_folder_or_a_broken_file_as_config_is_one_line(tmp_path):
    with pytest.raises(ConfigError, match="cannot read it"):
        resolve_run("walk/kxr", files=(str(tmp_path),))
    broken = tmp_path / "broken.toml"
    broken.write_text("[ppo\nlearning_rate = 1")
    with pytest.raises(ConfigError, match="not TOML"):
        resolve_run("walk/kxr", files=(str(broken),))


def test_a_section_keeps_its_own_defaults_when_one_key_is_set():
    """RunConfig's env holds 128 environments (EnvConfig's own default is 64): setting the threads keeps them."""
    assert resolve_run("walk/kxr").env.num_envs == 128
    assert resolve_run("walk/kxr", sets=("env.nthread=1",)).env.num_envs == 128


def test_a_budget_from_flags_replaces_the_presets_whole_budget():
    """kxr's preset budgets 3000 iterations; an experiment's minutes (a whole section from flags) replace it, where
    --set merges one key into it (the earlier budget reached stops the run)."""
    assert resolve_run("walk/kxr").budget == BudgetConfig(iterations=3000)
    assert resolve_run("walk/kxr", budget={"minutes": 5}).budget == BudgetConfig(minutes=5)
    assert resolve_run("walk/kxr", sets=("budget.minutes=5",)).budget == BudgetConfig(iterations=3000, minutes=5)
    assert resolve_run("jump", robot="jaxon").budget == BudgetConfig(iterations=2300)  # the jump's base
    assert resolve_run("spin_jump", robot="jaxon").budget == BudgetConfig(minutes=30.0)  # none in its files: 30 min


def test_a_robustness_flag_switches_its_part_on_and_leaves_the_presets_others():
    """--pushes on kxr's walk adds pushes alone; on jaxon's walk, which trains with every disturbance, it keeps them."""
    from spotter.robustness import PushConfig, RobustnessConfig

    flags = RobustnessConfig(pushes=PushConfig(enabled=True))
    kxr, jaxon = (
        resolve_run("walk/kxr", robustness=flags).env.robustness,
        resolve_run("walk/jaxon", robustness=flags).env.robustness,
    )
    assert (kxr.noise.enabled, kxr.pushes.enabled, kxr.randomization.enabled) == (False, True, False)
    assert (jaxon.noise.enabled, jaxon.pushes.enabled, jaxon.randomization.enabled) == (True, True, True)


def test_skill_slash_base_is_the_base_alone_on_a_built_in_robot():
    from spotter.config import presets
    from spotter.config.run import preset_task
    from spotter.robots import load_robot

    assert presets.pick("walk", "kxr") == "walk/kxr"
    assert presets.pick("walk/base", "kxr") == "walk/_base"
    kxr = load_robot("kxr")
    base, own = preset_task("walk/base", kxr), preset_task("walk", kxr)
    # the base's weights scaled to kxr's size, not kxr's measured ones
    assert base.rewards["alive"].weight == 0.5 and own.rewards["alive"].weight == -2.0
    assert base.rewards["contact_switch"].weight != own.rewards["contact_switch"].weight


def test_a_recorded_run_with_a_reward_param_removed_since_still_loads(tmp_path):
    """A run recorded before a reward term lost a param (the rotation jump's `continuous`) evaluates as before:
    the param is dropped on load (a new run that sets it is refused: test_bad_inputs)."""
    from spotter.config.run import load_run_config
    from spotter.config.tree import read_toml, toml_text

    record = read_toml(Path(__file__).resolve().parents[1] / "zoo" / "spin-jump-kxr" / "config.toml")
    record["skill"]["rewards"]["spin_tracking"]["params"]["continuous"] = False
    (tmp_path / "config.toml").write_text(toml_text(record))
    cfg = load_run_config(tmp_path)
    assert cfg.skill.rewards["spin_tracking"].params == {"kernel": 4.0}


def test_the_walks_single_stance_pay_scales_with_the_leg_pendulum():
    """One rule for every robot: single stances are paid up to `stance_pendulums` sqrt(L/g), whatever the size."""
    import math

    from spotter.robots import load_robot
    from spotter.skills import make_task

    for name in ("kxr", "atlas"):
        robot = load_robot(name)
        pendulum = math.sqrt(robot.base_height / 9.81)
        for pendulums in (1.3, 2.0):
            term = make_task("walk", robot, stance_pendulums=pendulums).rewards["single_stance"]
            assert term.params["max_s"] == pytest.approx(pendulums * pendulum)
