"""What every experiment shares: its results folder, its table as JSON and Markdown, and the trained policy it
compares (given with --policy, reused from an earlier run of the experiment, or trained here within a budget)."""

from __future__ import annotations

import contextlib
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

from spotter.config.tree import checked
from spotter.errors import SpotterError
from spotter.files import atomic_write_text
from spotter.robots import BUILTIN
from spotter.robots.source import robot_name
from spotter.train.checkpoint import best_checkpoint, checkpoint_path


@dataclass
class ExperimentResult:
    name: str
    title: str
    columns: list[str]
    rows: list[list]  # cells: numbers or text
    notes: list[str] = field(default_factory=list)  # one line each: setup, definitions, caveats
    figures: list[str] = field(default_factory=list)  # file names inside the results folder
    data: dict = field(default_factory=dict)  # everything else worth keeping (per-trial results, settings)

    def markdown(self) -> str:
        def cell(v) -> str:
            if isinstance(v, float):
                return f"{v:.3g}" if abs(v) < 1000 else f"{v:,.0f}"
            return "-" if v is None else str(v)

        lines = [f"| {' | '.join(self.columns)} |", "|" + "---|" * len(self.columns)]
        lines += [f"| {' | '.join(cell(v) for v in row)} |" for row in self.rows]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {
            "experiment": self.name,
            "title": self.title,
            "columns": self.columns,
            "rows": self.rows,
            "notes": self.notes,
            "figures": self.figures,
            "data": self.data,
        }


def write_result(result: ExperimentResult, out: Path, meta: dict) -> Path:
    """results.json and table.md in the experiment's folder (atomically)."""
    out.mkdir(parents=True, exist_ok=True)
    payload = result.to_dict() | {"meta": meta}
    atomic_write_text(out / "results.json", json.dumps(payload, indent=2, default=float))
    text = f"# {result.title}\n\n{result.markdown()}\n\n" + "".join(f"- {n}\n" for n in result.notes)
    atomic_write_text(out / "table.md", text)
    return out / "results.json"


def learned_policy(
    policies: Path,
    robot: str,
    skill: str,
    policy: str | None,
    budget: dict[str, float] | None = None,
    lock_joints: tuple[str, ...] = (),
    robust: bool = False,
    tag: str = "",
    robot_config: str | None = None,
) -> Path:
    """A checkpoint of `skill` on `robot`: `policy` when given; else the training run `policies/ROBOT-SKILL[-lock-
    JOINTS][-TAG]/` that experiments share (torque and push use one jaxon walk), trained here (the skill's preset
    for the robot and its budget, or `budget` where given, e.g. {"minutes": 40}; `robust`: with the seed's noise,
    pushes and randomisation) unless it already holds a finished run; a run stopped half-way is resumed. From a run
    folder the checkpoint of its best periodic unassisted evaluation (`best_checkpoint`)."""
    from dataclasses import replace

    from spotter.config.run import BudgetConfig, load_run_config, resolve_run
    from spotter.train.trainer import Trainer, run_trainer

    if policy:
        path = Path(policy)
        return _chosen(path) if path.is_dir() else checkpoint_path(policy)
    stem = robot if robot in BUILTIN else robot_name(Path(robot))  # a robot file's runs: its robot's name
    name = f"{stem}-{skill}" + (f"-lock-{'-'.join(lock_joints)}" if lock_joints else "") + (f"-{tag}" if tag else "")
    run = policies / name
    if (run / "summary.json").is_file() and (run / "checkpoints" / "latest.pt").is_file():
        print(f"using the trained policy in {run} (delete it to train again)", file=sys.stderr, flush=True)
        return _chosen(run)
    resume = run.exists() and any(run.iterdir())
    if resume:
        from spotter.config.legacy import require_resumable

        cfg = load_run_config(run)
        if budget:
            cfg = replace(cfg, budget=BudgetConfig(**budget))
        require_resumable(cfg)
    else:
        from spotter.robustness import RobustnessConfig

        cfg = resolve_run(
            skill,
            robot=robot,
            robot_config=robot_config,
            lock_joints=lock_joints,
            robustness=RobustnessConfig.seed_defaults() if robust else None,
            # a joint locked on one side leaves the robot without a mirror
            sets=("ppo.symmetry=false",) if lock_joints else (),
            budget=budget or None,
        )
    print(
        f"no --policy given: training {robot} {skill} for {describe_budget(cfg.budget)} (preset {cfg.preset}) in {run}",
        file=sys.stderr,
        flush=True,
    )
    with contextlib.redirect_stdout(sys.stderr):  # the training's progress: stdout is the experiment's table or JSON
        summary = run_trainer(Trainer(cfg, run, resume=resume))
    if summary["stopped_early"]:
        raise SpotterError(f"training for the experiment was stopped; continue with: spotter train --resume {run}")
    return _chosen(run)


@dataclass
class ExperimentSetup:
    """What every experiment's settings share: the robot, and the trained policy it compares (given, or trained here
    into `policies` within `minutes`, or reused from an earlier run of the experiment)."""

    robot: str = checked("jaxon", help="built-in robot (kxr, jaxon, atlas) or an MJCF/URDF file")
    robot_config: str | None = checked(None, help="names, gains and home angles for a robot file (JSON)")
    lock_joint: tuple[str, ...] = checked((), help="weld this joint at its home angle (repeatable)")
    policy: str | None = checked(
        None, help="a checkpoint, or a run folder (its best evaluated checkpoint); default: train one, or reuse"
    )
    # the presets budget PPO iterations (what the measured seeds ran); wall time would make a run's outcome depend
    # on the machine's speed
    iterations: int | None = checked(
        None, gt=0, help="training budget in PPO iterations when no policy is given (default: the preset's)"
    )
    minutes: float | None = checked(None, gt=0, help="training budget in minutes when no policy is given")
    heading_gain: float | None = checked(
        None, ge=0, help="the heading hold's gain on the learned walk's yaw-rate command [1/s] (default: the policy's)"
    )
    policies: str = checked("experiments/policies", help="")  # set from --out by the command

    def budget(self) -> dict[str, float]:
        """The training budget given by the flags ({}: the preset's)."""
        given = {"iterations": self.iterations, "minutes": self.minutes}
        return {k: v for k, v in given.items() if v is not None}

    def policy_task(self, policy):
        """The learned policy's task, steered with the heading hold of `heading_gain` where given (as `spotter eval
        --heading-gain`)."""
        return policy.task.with_heading_gain(self.heading_gain)

    def load_robot(self):
        from spotter.robots import load_robot

        return load_robot(self.robot, lock=list(self.lock_joint), config_path=self.robot_config)


def policy_for(setup: ExperimentSetup, skill: str = "walk", **overrides) -> Path:
    """`learned_policy` for an experiment's settings: its robot (file, config, locked joints), policy, policies
    folder and budget; `overrides` replace any of learned_policy's keyword arguments."""
    kwargs = {"policy": setup.policy, "lock_joints": tuple(setup.lock_joint), "robot_config": setup.robot_config}
    kwargs |= overrides
    policy = kwargs.pop("policy")
    return learned_policy(Path(setup.policies), setup.robot, skill, policy, setup.budget(), **kwargs)


def policy_note(ckpt: Path, task) -> str:
    """The notes' line naming the learned policy and its heading hold."""
    hold = f"heading hold {task.heading_gain:g}/s" if task.heading_hold() is not None else "no heading hold"
    return f"learned policy: {ckpt} ({hold})"


def describe_budget(budget) -> str:
    """'2000 iterations', '40 min', or both joined by 'or' (training stops at the first reached)."""
    parts = []
    if budget.iterations is not None:
        parts.append(f"{budget.iterations} iterations")
    if budget.env_steps is not None:
        parts.append(f"{budget.env_steps:,} samples")
    if budget.minutes is not None:
        parts.append(f"{budget.minutes:g} min")
    return " or ".join(parts)


def _chosen(run: Path) -> Path:
    """A run folder's best evaluated checkpoint (`best_checkpoint`), said on the terminal."""
    ckpt, result = best_checkpoint(run)
    if result is not None:
        print(
            f"policy: {ckpt} (best periodic evaluation: iteration {result['iteration']}, "
            f"success {result['success_rate']:.0%}, falls {result['fall_rate']:.0%})",
            file=sys.stderr,
            flush=True,
        )
    return ckpt
