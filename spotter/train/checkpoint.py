"""Load a trained policy from a run folder or a checkpoint file, with everything needed to run it."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from spotter.errors import SpotterError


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
        from spotter.train.trainer import default_eval_command

        return tuple(self.infos.get("eval_command") or default_eval_command(self.task))


def checkpoint_path(path_text: str) -> Path:
    path = Path(path_text)
    ckpt = path / "checkpoints" / "latest.pt" if path.is_dir() else path
    if not ckpt.is_file():
        raise SpotterError(f"no checkpoint at {ckpt}")
    return ckpt


def best_checkpoint(run: Path) -> tuple[Path, dict | None]:
    """The run's checkpoint whose periodic unassisted evaluation scored best (the skill's target met, then the success
    rate, then fewer falls, then the later iteration), with that evaluation; the latest checkpoint and None when no evaluated one is kept. A
    policy can lose a skill late in training (the robust kxr walk of results/README.md stood at its end)."""
    import json

    best, best_key = None, None
    evals = run / "evals.jsonl"
    for line in evals.read_text().splitlines() if evals.is_file() else []:
        result = json.loads(line)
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
    import torch

    from spotter.train.ppo import make_ppo
    from spotter.train.trainer import build_env

    ckpt = checkpoint_path(path_text)
    try:
        data = torch.load(ckpt, weights_only=False, map_location="cpu")
        infos = data["infos"]
    except Exception as err:
        raise SpotterError(f"cannot read checkpoint {ckpt}: {str(err).splitlines()[0]}") from None
    cfg = checkpoint_config(infos)
    robot = cfg.load_robot()
    # the policy's layouts and scales only: one MuJoCo environment, whatever backend the run trained on
    env = build_env(replace(cfg, env=replace(cfg.env, num_envs=1, backend="mujoco")), robot)
    alg = make_ppo(env, cfg.ppo)
    alg.load(data, {"actor": True}, True)
    alg.eval_mode()
    model = alg.get_policy()
    return LoadedPolicy(model, env, robot, env.task, cfg, data["infos"], ckpt)
