"""The configuration of a training run, one typed tree: robot, skill (the task with every reward term), env,
assist, curriculum, ppo, budget, eval.

A new run resolves it from a preset (`spotter/presets/<skill>/<name>.toml` over `<skill>/_base.toml`), the user's
files (`-c`) and `--set section.key=value`, in that order; the skill's builder turns the robot's geometry into
the task's defaults (leg-length-scaled commands and times) before the files' `skill` values apply. The run folder
records the resolved tree as `config.toml`, and eval, export, play, `--resume` and the experiments rebuild the run
from it alone: a later change of a default does not change how an old run loads.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field, replace
from pathlib import Path

from spotter.assist import AssistConfig
from spotter.assist.curriculum import CurriculumConfig
from spotter.config import presets
from spotter.config.tree import ConfigError, checked, coerce, from_dict, merge, parse_set, read_toml, to_dict
from spotter.robots.source import RobotSource
from spotter.sim.env import EnvConfig
from spotter.skills import SKILLS
from spotter.skills.base import TaskConfig
from spotter.train.ppo import PPOConfig

CONFIG_FILE = "config.toml"


@dataclass
class RobotConfig:
    name: str = presets.DEFAULT_ROBOT  # a built-in name or a robot file (absolute once resolved)
    config: str | None = None  # the robot file's names, gains and home angles (JSON)
    sha256: str | None = None  # the files' SHA-256, recorded: eval, export, play and --resume check them
    config_sha256: str | None = None
    lock_joints: list[str] = field(default_factory=list)  # welded at home (resolved: the skill's held joints too)
    keep_held_joints: bool = False  # simulate the joints the skill holds still instead of welding them (slower)

    def source(self) -> RobotSource:
        return RobotSource(self.name, self.config, self.sha256, self.config_sha256)


@dataclass
class BudgetConfig:
    """When training stops: the first budget reached (none in the files or flags: 30 minutes)."""

    iterations: int | None = checked(None, gt=0)
    env_steps: int | None = checked(None, gt=0)
    minutes: float | None = checked(None, gt=0)

    def resolved(self) -> "BudgetConfig":
        if self.iterations is None and self.env_steps is None and self.minutes is None:
            return replace(self, minutes=30.0)
        return self


@dataclass
class EvalConfig:
    """The periodic unassisted evaluation with the skill's success criteria."""

    every: int = checked(50, ge=0)  # iterations between evaluations (0: never)
    episodes: int = checked(16, gt=0)
    duration_s: float | None = checked(None, gt=0)  # None: the skill's (20 s of walking, a jump's episode)
    command: tuple[float, ...] | None = None  # None: the skill's default evaluation command


@dataclass
class RunConfig:
    preset: str = "walk"  # what the run was resolved from (a record; the sections below are what it uses)
    seed: int = checked(0, ge=0, le=2**32 - 1)  # NumPy's legacy seeding takes no more (spotter.cli.args.MAX_SEED)
    checkpoint_every: int = checked(50, ge=0)  # iterations between kept checkpoints (every evaluated one is kept)
    robot: RobotConfig = field(default_factory=RobotConfig)
    skill: TaskConfig | None = None  # the task, resolved for the robot
    env: EnvConfig = field(default_factory=lambda: EnvConfig(num_envs=128))
    assist: AssistConfig = field(default_factory=AssistConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    budget: BudgetConfig = field(default_factory=BudgetConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)

    def load_robot(self):
        """The run's robot (its files checked against the recorded hashes), with the run's welded joints."""
        return self.robot.source().load(lock=self.robot.lock_joints)

    def to_dict(self) -> dict:
        return to_dict(self)

    def to_toml(self) -> str:
        from spotter.config.tree import toml_text

        return toml_text(self.to_dict())

    @staticmethod
    def from_record(data: dict) -> "RunConfig":
        """A resolved tree as recorded (config.toml, a checkpoint): the task is taken as written, not rebuilt."""
        cfg = from_dict(RunConfig, _without_removed_params(data))
        if cfg.skill is None:
            raise ConfigError("skill: a recorded run needs its resolved task")
        return cfg


def _without_removed_params(data: dict) -> dict:
    """A recorded tree without the reward-term params that their functions no longer take (a run recorded before
    a param was removed still evaluates, exports and plays: evaluation pays no reward)."""
    from spotter.skills.base import term_params
    from spotter.skills.rewards import TERMS

    rewards = (data.get("skill") or {}).get("rewards") or {}
    if not isinstance(rewards, dict):
        return data
    kept = {}
    for name, term in rewards.items():
        if isinstance(term, dict) and term.get("func") in TERMS and isinstance(term.get("params"), dict):
            accepted = term_params(term["func"])
            term = {**term, "params": {k: v for k, v in term["params"].items() if k in accepted}}
        kept[name] = term
    return {**data, "skill": {**data["skill"], "rewards": kept}}


def build_task(name: str, robot, params: dict) -> TaskConfig:
    """The skill's task for this robot: its builder with the preset's `skill.params` (checked by name)."""
    if name not in SKILLS:
        raise ConfigError(f"skill.name: unknown skill {name!r}; skills: {', '.join(SKILLS)}")
    builder = SKILLS[name]
    accepted = {p for p in inspect.signature(builder).parameters if p != "robot"}
    unknown = sorted(set(params) - accepted)
    if unknown:
        raise ConfigError(
            f"skill.params.{unknown[0]}: unknown key; {name} takes {', '.join(sorted(accepted)) or 'no params'}"
        )
    try:
        return builder(robot, **params)
    except (TypeError, ValueError) as err:  # a value the builder refuses (a negative speed, a wrong type)
        raise ConfigError(f"skill.params: {err}") from None


def override_task(task: TaskConfig, values: dict) -> TaskConfig:
    """`task` with a file's `skill` values laid over it (reward terms merged term by term)."""
    if not values:
        return task
    rewards = values.get("rewards", {})
    if not isinstance(rewards, dict):
        raise ConfigError(f"skill.rewards: must be a table of terms, got {rewards!r}")
    for name, term in rewards.items():
        if name not in task.rewards and not (isinstance(term, dict) and "func" in term):
            raise ConfigError(
                f"skill.rewards.{name}: {task.name} has no such term (terms: {', '.join(task.rewards)}); a new "
                "term needs its func and weight"
            )
    return coerce(merge(to_dict(task), values), TaskConfig, "skill")


def skill_task(skill: dict, robot) -> TaskConfig:
    """The task of a merged `skill` table on a loaded robot: its builder with `skill.params`, then the table's other
    values laid over the builder's defaults."""
    if not isinstance(skill, dict):
        raise ConfigError(f"skill: must be a table, got {skill!r}")
    skill = dict(skill)
    name = skill.pop("name", None)
    if name is None:
        raise ConfigError("skill.name: no skill given")
    params = skill.pop("params", {}) or {}
    if not isinstance(params, dict):
        raise ConfigError(f"skill.params: must be a table, got {params!r}")
    return override_task(replace(build_task(name, robot, params), params=dict(params)), skill)


def preset_task(preset: str, robot, robot_name: str | None = None) -> TaskConfig:
    """The task of `preset` (`SKILL` picks the robot's own file, as `spotter train` does) on a loaded robot, without
    the rest of a run (the gymnasium wrapper, the benchmark, runs from before the tree)."""
    skill: dict = {}
    for layer in presets.layers(presets.pick(preset, robot_name or robot.name)):
        skill = merge(skill, layer.get("skill", {}))
    return skill_task(skill, robot)


def resolve_layers(layers: list[dict], sections: dict | None = None) -> RunConfig:
    """A new run's tree from layered partial trees (preset files, then user files, then --set), then whole
    `sections` that replace the layers' (a budget from a command's flags replaces the preset's whole budget)."""
    raw: dict = {}
    for layer in layers:
        raw = merge(raw, layer)
    raw.update(sections or {})
    raw.pop("extends", None)
    robot_cfg = from_dict(RobotConfig, raw.pop("robot", {}), "robot")
    skill_raw = raw.pop("skill", {})
    if isinstance(raw.get("env"), dict) and "seed" in raw["env"]:
        raise ConfigError("env.seed: the environments are seeded from the run's seed (the top-level key `seed`)")
    source = RobotSource.of(robot_cfg.name, robot_cfg.config)  # paths made absolute, files hashed
    robot = source.load(lock=robot_cfg.lock_joints)  # fails early, one line, on a bad robot or joint
    task = skill_task(skill_raw, robot)
    held = [] if robot_cfg.keep_held_joints else task.held_joint_names(robot.joint_names)
    robot_cfg = replace(
        robot_cfg,
        name=source.robot,
        config=source.config,
        sha256=source.robot_sha256,
        config_sha256=source.config_sha256,
        lock_joints=list(robot_cfg.lock_joints) + [j for j in held if j not in robot_cfg.lock_joints],
    )
    cfg = from_dict(RunConfig, raw)
    cfg = replace(cfg, robot=robot_cfg, skill=task, budget=cfg.budget.resolved())
    check_run(cfg)
    return cfg


def check_run(cfg: RunConfig) -> None:
    """Checks across sections (each value's own check is in its field)."""
    a = cfg.assist
    if a.mode != "learned" and a.prior != "none":
        # the prior is the learned spotter's starting point; a preset's prior does not carry to another mode
        cfg.assist = replace(a, prior="none")
    if a.mode == "learned" and cfg.ppo.assist_init_support >= a.beta:
        raise ConfigError(
            f"ppo.assist_init_support: must be below assist.beta ({a.beta:g}), got {cfg.ppo.assist_init_support:g}"
        )
    for key in ("actor_hidden", "critic_hidden"):
        if not getattr(cfg.ppo, key):
            raise ConfigError(f"ppo.{key}: needs at least one layer")
    batch = cfg.env.num_envs * cfg.ppo.num_steps_per_env  # each process's rollout (rsl-rl splits it)
    if cfg.ppo.num_mini_batches > batch:
        raise ConfigError(
            f"ppo.num_mini_batches: at most the rollout's {batch} samples (env.num_envs {cfg.env.num_envs} x "
            f"ppo.num_steps_per_env {cfg.ppo.num_steps_per_env}), got {cfg.ppo.num_mini_batches}"
        )
    if cfg.env.backend == "mujoco" and cfg.env.device == "cuda":  # it would be ignored: the physics is on the CPU
        raise ConfigError(
            "env.device: cuda is Warp's device; the mujoco backend simulates on the CPU cores (--backend warp, or "
            "--device auto)"
        )
    t = cfg.skill
    for key in ("command_low", "command_high"):
        if len(getattr(t, key)) != len(t.command_names):
            raise ConfigError(
                f"skill.{key}: {t.name} takes {len(t.command_names)} values ({', '.join(t.command_names)}), "
                f"got {len(getattr(t, key))}"
            )
    if cfg.eval.command is not None and len(cfg.eval.command) != len(cfg.skill.command_names):
        raise ConfigError(
            f"eval.command: {cfg.skill.name} takes {len(cfg.skill.command_names)} values "
            f"({', '.join(cfg.skill.command_names)}), got {len(cfg.eval.command)}"
        )


def resolve_run(
    preset: str,
    robot: str | None = None,
    robot_config: str | None = None,
    lock_joints: tuple[str, ...] = (),
    files: tuple[str, ...] = (),
    sets: tuple[str, ...] = (),
    robustness=None,
    **top: dict,
) -> RunConfig:
    """A new run's tree: the preset, then --robot/--robot-config/--lock-joint and `robustness` (--robust, --params),
    then the files, then the --set values, then `top`: whole sections from command flags that replace the
    layers' (e.g. budget={"minutes": 10} stops at 10 minutes whatever the preset's budget)."""
    name = presets.pick(preset, robot)
    layers = presets.layers(name) + [{"preset": name}]
    robot_layer: dict = {}
    if robot is not None:
        robot_layer["name"] = robot
    if robot_config is not None:
        robot_layer["config"] = robot_config
    if lock_joints:
        robot_layer["lock_joints"] = list(lock_joints)
    if robot_layer:
        layers.append({"robot": robot_layer})
    if robustness is not None:  # the parts a flag switched on; the others stay as the preset has them (walk/jaxon's on)
        switched_on = {part: v for part, v in to_dict(robustness).items() if v["enabled"]}
        layers.append({"env": {"robustness": switched_on}})
    layers += [read_toml(Path(f)) for f in files]
    layers += [parse_set(s) for s in sets]
    return resolve_layers(layers, {k: v for k, v in top.items() if v})


def load_run_config(run_dir: Path) -> RunConfig:
    """A run folder's tree: its config.toml, or a run from before the config tree (config.json)."""
    toml_path = Path(run_dir) / CONFIG_FILE
    if toml_path.is_file():
        return RunConfig.from_record(read_toml(toml_path))
    json_path = Path(run_dir) / "config.json"
    if json_path.is_file():
        import json

        from spotter.config.legacy import from_legacy

        try:
            return from_legacy(json.loads(json_path.read_text()))
        except (json.JSONDecodeError, KeyError, TypeError) as err:
            raise ConfigError(f"{json_path}: not a run's config ({type(err).__name__}: {err})") from None
    raise ConfigError(f"not a run folder (no {CONFIG_FILE}): {run_dir}")


def recorded_tree(run_dir: Path) -> dict:
    """A run folder's recorded settings as plain data, without building anything (plots read a value or two):
    config.toml, or a run's config.json from before the tree; {} when there is neither."""
    toml_path, json_path = Path(run_dir) / CONFIG_FILE, Path(run_dir) / "config.json"
    if toml_path.is_file():
        return read_toml(toml_path)
    if json_path.is_file():
        import json

        return json.loads(json_path.read_text())
    return {}
