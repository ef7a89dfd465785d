"""Load a trained policy from a run folder or a checkpoint file, with everything needed to run it."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from spotter.errors import SpotterError

if TYPE_CHECKING:
    from spotter.config.run import RunConfig


@dataclass
class LoadedPolicy:
    model: object  # rsl-rl MLPModel, in eval mode
    env: object  # a 1-environment SpotterEnv built as in training (for layouts and scales)
    robot: object
    task: object
    config: object  # RunConfig
    infos: dict
    path: Path

    def __call__(self, obs):
        return self.model(obs)

    def eval_command(self) -> tuple[float, ...]:
        """The command of the run's periodic evaluations (recorded in the checkpoint), else the skill's default."""
        from spotter.skills import skill_named

        return tuple(self.infos.get("eval_command") or skill_named(self.task.name).default_eval_command(self.task))


def checkpoint_path(path_text: str) -> Path:
    path = Path(path_text)
    ckpt = path / "checkpoints" / "latest.pt" if path.is_dir() else path
    if not ckpt.is_file():
        raise SpotterError(f"no checkpoint at {ckpt}")
    return ckpt


def read_checkpoint(ckpt: Path) -> dict:
    """A checkpoint's contents; a truncated or foreign file is a SpotterError naming it."""
    import torch

    try:
        data = torch.load(ckpt, weights_only=False, map_location="cpu")
    except Exception as err:  # torch's zip and pickle readers raise RuntimeError, EOFError, UnpicklingError, ...
        first = (str(err).splitlines() or [type(err).__name__])[0].split(". ")[0]  # torch's advice runs on
        raise SpotterError(f"cannot read checkpoint {ckpt} (truncated?): {first}") from None
    if not isinstance(data, dict) or not isinstance(data.get("infos"), dict):
        raise SpotterError(f"{ckpt} is not a Spotter checkpoint (it has no infos)")
    return data


@dataclass
class RunFolder:
    """A run folder that `check_run_folder` passed."""

    path: Path
    config: RunConfig  # config.toml, or a config.json from before the tree
    checkpoint: Path  # checkpoints/latest.pt
    data: dict  # its contents

    def done(self) -> dict[str, float]:
        """What the run has trained, in the budget's terms (iterations, env_steps, minutes)."""
        infos = self.data["infos"]
        return {
            "iterations": int(self.data.get("iter", 0)),
            "env_steps": int(infos.get("env_steps", 0)),
            "minutes": float(infos.get("wall_s", 0.0)) / 60.0,
        }


def check_run_folder(path: str | Path) -> RunFolder:
    """A run folder as eval, export, play, --resume and the experiments load it, checked before any work: its
    config, the robot that config names (built, its files against their recorded hashes) and its latest checkpoint
    (readable, of that robot's joints). A SpotterError naming the folder and what is wrong otherwise: a policy alone
    carries its config and robot, so a broken folder would quietly evaluate and then fail to resume."""
    from spotter.config.run import load_run_config

    run = Path(path)
    if not run.is_dir():
        raise SpotterError(f"not a run folder: {run}")
    try:
        cfg = load_run_config(run)
    except SpotterError as err:
        raise SpotterError(f"run folder {run}: {err}") from None
    try:
        robot = cfg.load_robot()
    except SpotterError as err:
        raise SpotterError(f"run folder {run}: its robot {cfg.robot.source().stem}: {err}") from None
    ckpt = checkpoint_path(str(run))
    data = read_checkpoint(ckpt)
    joints = data["infos"].get("joint_names")  # recorded since checkpoints name their robot's joints
    if joints is not None and list(joints) != list(robot.joint_names):
        raise SpotterError(
            f"run folder {run}: {ckpt.name} was trained on other joints than {cfg.robot.source().stem} of its config"
        )
    return RunFolder(run, cfg, ckpt, data)


def policy_config(path_text: str) -> RunConfig:
    """The recorded config of a run folder (checked whole: `check_run_folder`) or of a checkpoint file."""
    path = Path(path_text)
    if path.is_dir():
        return check_run_folder(path).config
    return checkpoint_config(read_checkpoint(checkpoint_path(path_text))["infos"])


def best_checkpoint(run: Path) -> tuple[Path, dict | None]:
    """The run's checkpoint whose periodic unassisted evaluation scored best (the skill's target met, then the success
    rate, then fewer falls, then the later iteration), with that evaluation; the latest checkpoint and None when no
    evaluated one is kept. A policy can lose a skill late in training (a robust kxr walk stood at its end)."""
    import json

    best, best_key = None, None
    evals = run / "evals.jsonl"
    for n, line in enumerate(evals.read_text().splitlines() if evals.is_file() else [], 1):
        try:
            result = json.loads(line)
        except json.JSONDecodeError as err:
            raise SpotterError(f"{evals}, line {n}: not JSON ({err})") from None
        ckpt = run / "checkpoints" / f"model_{result.get('iteration')}.pt"
        met = bool(result.get("meets_target", result.get("meets_walk_target", False)))
        key = (met, result.get("success_rate", 0.0), -result.get("fall_rate", 1.0), result.get("iteration", 0))
        if ckpt.is_file() and (best_key is None or key > best_key):
            best, best_key = (ckpt, result), key
    return best if best is not None else (checkpoint_path(str(run)), None)


def checkpoint_config(infos: dict):
    """The run's tree from a checkpoint's infos: recorded whole (`run_config`), or a run from before the tree."""
    from spotter.config.legacy import from_legacy
    from spotter.config.run import RunConfig

    if "run_config" in infos:
        return RunConfig.from_record(infos["run_config"])
    return from_legacy(infos["train_config"])


def load_policy(path_text: str) -> LoadedPolicy:
    """The policy of a checkpoint (its actor: the critic is for training; some older runs' critics saw other
    inputs), with its robot, task and config."""
    from spotter.train.ppo import make_ppo
    from spotter.train.trainer import build_env

    ckpt = checkpoint_path(path_text)
    data = read_checkpoint(ckpt)
    infos = data["infos"]
    cfg = checkpoint_config(infos)
    robot = cfg.load_robot()
    # the policy's layouts and scales only: one MuJoCo environment, whatever backend the run trained on
    env = build_env(replace(cfg, env=replace(cfg.env, num_envs=1, backend="mujoco")), robot)
    alg = make_ppo(env, cfg.ppo)
    try:
        alg.load(data, {"actor": True}, True)
    except (KeyError, RuntimeError) as err:  # weights of another shape or layout than its recorded config builds
        first = str(err).splitlines()[0]
        raise SpotterError(f"checkpoint {ckpt} does not fit the networks of its recorded config: {first}") from None
    alg.eval_mode()
    model = alg.get_policy()
    return LoadedPolicy(model, env, robot, env.task, cfg, data["infos"], ckpt)
