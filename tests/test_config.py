"""The configuration tree: presets reproduce the settings the code gave before it (fixtures recorded at c8590f0),
keys and values are checked with one-line errors, and a run's recorded tree round-trips through TOML."""

import json
from dataclasses import asdict
from pathlib import Path

import pytest

from spotter.config import presets
from spotter.config.legacy import DELETED_OFF
from spotter.config.run import BudgetConfig, RunConfig, resolve_run
from spotter.config.tree import ConfigError, parse_set, to_dict

FIXTURES = Path(__file__).parent / "fixtures" / "refactor"
REMOVED_TASK_FIELDS = ("action_noise_std", "assist_init_support", "assist", "curriculum")
# what changed on purpose since c8590f0: the mirror of the commands (fa4c3b3), PPO's symmetry augmentation on in
# kxr's walk (7a63d79), jaxon's gait weights (results/gait/README.md, "jaxon's gait"), also atlas's ("atlas with
# jaxon's gait settings")
ADDED_TASK_FIELDS = ("command_mirror",)
# the heading hold on the walks' yaw-rate command, (gain, limit) ("The heading hold")
WALK_HEADING_HOLD = (0.5, 0.25)
SYMMETRY_ON = ("walk/kxr",)
# PPO's Lipschitz gradient penalty (added since; off where not named): kxr's jump ("A Lipschitz-constrained jump")
# and spin jump ("The penalty on kxr's spin jump")
LIPSCHITZ_COEF = {"jump/kxr": 0.02, "spin_jump/kxr": 0.02}
JAXON_GAIT_WEIGHTS = {"foot_slip": -1.67, "contact_switch": -2.0}  # contact switching -1 until "at -2"
ATLAS_GAIT_WEIGHTS = {"foot_slip": -1.67, "contact_switch": -1.0}  # jaxon's as atlas's seed ran them
# walk_clock/R extends walk/R
CHANGED_REWARD_WEIGHTS = {key: JAXON_GAIT_WEIGHTS for key in ("walk/jaxon", "walk_clock/jaxon")}
CHANGED_REWARD_WEIGHTS |= {key: ATLAS_GAIT_WEIGHTS for key in ("walk/atlas", "walk_clock/atlas")}
# the chatter ("The jumps' chatter", "atlas's jump with the weight")
CHANGED_REWARD_WEIGHTS["jump/kxr"] = CHANGED_REWARD_WEIGHTS["jump/atlas"] = {"action_smoothness": -0.1}
# kxr's walk: eq. 2 on the policy's own targets ("Eq. 2 before the filter"); walk_clock/kxr extends it
CHANGED_REWARD_PARAMS = {key: {"action_smoothness": {"before_filter": True}} for key in ("walk/kxr", "walk_clock/kxr")}
CHANGED_REWARD_WEIGHTS |= {key: {"action_smoothness": -0.5} for key in ("walk/kxr", "walk_clock/kxr")}
# atlas's jump: eq. 2 counted again after the landing, the height hint gated ("The height hint gated")
CHANGED_REWARD_PARAMS["jump/atlas"] = {"jump_height": {"until_jumped": True}}
ADDED_REWARD_TERMS = {
    "jump/atlas": {
        "landed_smoothness": {"func": "action_smoothness", "weight": -1.0, "params": {"after_landing": True}}
    }
}
# jaxon's and atlas's walks train with the seed's disturbances (--robust), as jaxon's push target needs; walk_clock
# extends them
ROBUST_ON = ("walk/jaxon", "walk_clock/jaxon", "walk/atlas", "walk_clock/atlas")
# the walks of the built-in robots, kxr's and atlas's jumps and kxr's spin jump budget PPO iterations (what their
# measured seeds ran), not 30 minutes; walk_clock extends the walks
CHANGED_BUDGETS = {"walk/kxr": {"iterations": 3000}, "walk_clock/kxr": {"iterations": 3000}}
CHANGED_BUDGETS |= {"walk/jaxon": {"iterations": 3600}, "walk_clock/jaxon": {"iterations": 3600}}
CHANGED_BUDGETS |= {"walk/atlas": {"iterations": 2600}, "walk_clock/atlas": {"iterations": 2600}}
CHANGED_BUDGETS["jump/kxr"] = CHANGED_BUDGETS["jump/atlas"] = {"iterations": 2300}
CHANGED_BUDGETS["spin_jump/kxr"] = {"iterations": 3000}


def plain(x):
    return json.loads(json.dumps(x))


@pytest.mark.parametrize("key", sorted(json.loads((FIXTURES / "defaults.json").read_text())))
def test_presets_reproduce_the_defaults_of_c8590f0(key):
    """`spotter train SKILL --robot R` resolves to what `spotter train --robot R --skill SKILL` trained before."""
    old = json.loads((FIXTURES / "defaults.json").read_text())[key]
    skill, robot = key.split("/")
    cfg = resolve_run(skill, robot=robot)
    old_task, old_train = old["task"], old["train"]
    new_task = plain(asdict(cfg.skill))
    assert new_task.pop("params") == plain(to_dict(cfg.skill.params))
    for name in ADDED_TASK_FIELDS:
        new_task.pop(name)
    hold = WALK_HEADING_HOLD if skill.startswith("walk") else (0.0, 0.0)
    assert (new_task.pop("heading_gain"), new_task.pop("heading_max_rate")) == hold
    for term, weight in CHANGED_REWARD_WEIGHTS.get(key, {}).items():
        old_task["rewards"][term]["weight"] = weight
    for term, params in CHANGED_REWARD_PARAMS.get(key, {}).items():
        old_task["rewards"][term]["params"] |= params
    old_task["rewards"] |= ADDED_REWARD_TERMS.get(key, {})
    assert new_task == {k: v for k, v in old_task.items() if k not in REMOVED_TASK_FIELDS}
    old_curriculum = dict(old_train["curriculum"])
    old_assist = old_train["assist"] | {"mode": old_curriculum.pop("mode")}
    for section, values in (("assist", old_assist), ("curriculum", old_curriculum)):  # the deleted variants were off
        for name in [k for k in values if f"{section}.{k}" in DELETED_OFF]:
            assert plain(values.pop(name)) == plain(DELETED_OFF[f"{section}.{name}"])
    assert plain(asdict(cfg.assist)) == old_assist
    assert plain(asdict(cfg.curriculum)) == old_curriculum
    ppo = old_train["ppo"] | {
        "init_std": old_task["action_noise_std"],
        "assist_init_support": old_task["assist_init_support"],
    }
    new_ppo = plain(asdict(cfg.ppo))
    assert new_ppo.pop("symmetry") == (key in SYMMETRY_ON)
    assert new_ppo.pop("lipschitz_coef") == LIPSCHITZ_COEF.get(key, 0.0)
    assert new_ppo == ppo
    env = dict(old_train["env"])
    assert (env.pop("observe_heading"), env.pop("target_filter_s")) == (
        cfg.skill.observe_heading,
        cfg.skill.target_filter_s,
    )
    new_env = plain(asdict(cfg.env))
    if key in ROBUST_ON:
        for part in ("noise", "pushes", "randomization"):
            env["robustness"][part]["enabled"] = True
    assert (new_env.pop("backend"), new_env.pop("device")) == ("mujoco", "auto")  # added since: the physics engine
    assert new_env == env
    assert cfg.robot.lock_joints == old_train["lock_joints"] and cfg.robot.name == old_train["robot"]
    old_budget = CHANGED_BUDGETS.get(key, {"minutes": old_train["max_wall_s"] / 60})
    assert {k: v for k, v in asdict(cfg.budget).items() if v is not None} == old_budget
    assert cfg.eval.every == old_train["eval_every"]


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
    penalty (with it the one-flight reward lost on seed 0: results/gait/README.md)."""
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
    assert resolve_run("jump", robot="jaxon").budget == BudgetConfig(minutes=30.0)  # none in its files: 30 minutes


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
