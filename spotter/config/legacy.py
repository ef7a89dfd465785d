"""Runs from before the config tree (a `config.json` of the flat TrainConfig, a checkpoint's `train_config`): the
task was not recorded then, so it is rebuilt as that code built it (the skill's builder and the robot's preset,
with the recorded reward weights and observation switches). Settings deleted since, and the weights of reward
terms deleted since, are dropped: evaluation is unassisted and pays no reward, so they do not change how such a run
evaluates, exports or plays; a run that recorded one cannot resume, whatever its value.
"""

from __future__ import annotations

from dataclasses import fields, replace

from spotter.assist import AssistConfig
from spotter.assist.curriculum import CurriculumConfig
from spotter.config.tree import ConfigError, from_dict
from spotter.robustness import RobustnessConfig
from spotter.sim.env import EnvConfig
from spotter.skills.base import TaskConfig
from spotter.train.ppo import PPOConfig


def _known(cls, values: dict, section: str, dropped: dict) -> dict:
    """`values` of the fields `cls` has; the others go to `dropped` under `section`."""
    return _kept(values, {f.name for f in fields(cls)}, section, dropped)


def _known_weights(task: TaskConfig, weights: dict, dropped: dict) -> dict:
    """The recorded weights of the terms `task` has; those of terms deleted since go to `dropped`."""
    return _kept(weights, set(task.rewards), "skill.rewards", dropped)


def _kept(values: dict, names: set[str], section: str, dropped: dict) -> dict:
    for k, v in values.items():
        if k not in names:
            dropped[f"{section}.{k}"] = v
    return {k: v for k, v in values.items() if k in names}


def from_legacy(d: dict) -> "RunConfig":  # noqa: F821 (spotter.config.run imports this module)
    from spotter.config.run import BudgetConfig, EvalConfig, RobotConfig, RunConfig, preset_task
    from spotter.robots.source import RobotSource

    dropped: dict = {}
    robot_cfg = RobotConfig(
        name=d["robot"],
        config=d.get("robot_config"),
        sha256=d.get("robot_sha256"),
        config_sha256=d.get("robot_config_sha256"),
        lock_joints=list(d.get("lock_joints", [])),
    )
    source = RobotSource(robot_cfg.name, robot_cfg.config, robot_cfg.sha256, robot_cfg.config_sha256)
    robot = source.load(lock=robot_cfg.lock_joints)
    env = dict(d["env"])
    observe_heading = bool(env.pop("observe_heading", None) or False)  # runs from before the heading observation
    target_filter_s = float(env.pop("target_filter_s", None) or 0.0)  # and before the joint-target filter
    env["robustness"] = RobustnessConfig.from_dict(env.get("robustness"))
    task = preset_task(d["skill"], robot, robot_cfg.name)
    task = replace(
        task.with_weights(_known_weights(task, d.get("reward_weights", {}), dropped)),
        observe_heading=observe_heading,
        target_filter_s=target_filter_s,
        heading_gain=0.0,  # and before the heading hold
    )
    curriculum = dict(d["curriculum"])
    mode = curriculum.pop("mode", d["assist"].get("mode", "learned"))
    assist = _known(AssistConfig, {**d["assist"], "mode": mode}, "assist", dropped)
    ppo = _known(PPOConfig, dict(d["ppo"]), "ppo", dropped)
    if ppo.get("init_std") is None:  # resolved at the start of training; older records may lack it
        ppo.pop("init_std", None)
    if ppo.get("assist_init_support") is None:
        ppo.pop("assist_init_support", None)
    minutes = d.get("max_wall_s")
    cfg = RunConfig(
        preset=f"legacy:{d['skill']}",
        seed=int(d.get("seed", 0)),
        checkpoint_every=int(d.get("checkpoint_every", 50)),
        robot=robot_cfg,
        skill=task,
        env=from_dict(EnvConfig, _known(EnvConfig, env, "env", dropped), "env"),
        assist=from_dict(AssistConfig, assist, "assist"),
        curriculum=from_dict(
            CurriculumConfig, _known(CurriculumConfig, curriculum, "curriculum", dropped), "curriculum"
        ),
        ppo=from_dict(PPOConfig, ppo, "ppo"),
        budget=BudgetConfig(d.get("max_iterations"), d.get("max_env_steps"), None if minutes is None else minutes / 60),
        eval=EvalConfig(
            every=int(d.get("eval_every", 50)),
            episodes=int(d.get("eval_episodes", 16)),
            duration_s=d.get("eval_duration_s"),
            command=None if d.get("eval_command") is None else tuple(d["eval_command"]),
        ),
    )
    cfg.legacy_dropped = dropped
    if not d.get("reward_weights"):  # older runs recorded only the changed weights: today's would be guessed
        cfg.legacy_dropped["skill.rewards"] = "not recorded"
    return cfg


def require_resumable(cfg) -> None:
    """A ConfigError when a legacy run used a setting that no longer exists."""
    used = getattr(cfg, "legacy_dropped", {})
    if used:
        key, value = next(iter(used.items()))
        raise ConfigError(
            f"this run recorded {key} = {value!r}, a setting deleted since; it evaluates, exports and plays, but "
            "cannot resume"
        )
