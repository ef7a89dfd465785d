"""`spotter train` and `spotter presets`: a run's configuration from a preset, files and --set, then the trainer."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from spotter.cli.args import add_params_arg, positive
from spotter.errors import SpotterError

EPILOG = """examples:
  spotter train walk/kxr                       kxr's measured walk preset (3000 iterations)
  spotter train walk --robot my.xml --robot-config my.json
  spotter train walk/kxr -c mine.toml --set ppo.learning_rate=3e-4 --set skill.rewards.alive.weight=-2
  spotter train walk/kxr-plain                 the plain-PPO ablation (the same budget)
  spotter train --resume runs/kxr-walk-learned-20261218-120000
settings: spotter train walk/kxr --print-config shows every key; spotter presets lists the presets"""


def add_backend_args(p: argparse.ArgumentParser) -> None:
    """--backend and --device (the config tree's env.backend and env.device)."""
    p.add_argument(
        "--backend",
        choices=("mujoco", "warp"),
        help="physics: mujoco (mujoco.batch on the CPU cores, the default) or warp (MuJoCo Warp; pip install "
        "'spotter[gpu]')",
    )
    p.add_argument(
        "--device", choices=("auto", "cpu", "cuda"), help="Warp's device (default auto: cuda when present, else cpu)"
    )


def budget_from_args(args: argparse.Namespace):
    """The command's budget (it replaces the files' whole budget), checked; None when no budget flag is given."""
    from spotter.config.run import BudgetConfig
    from spotter.config.tree import from_dict

    budget = {"iterations": args.iterations, "env_steps": args.steps, "minutes": args.minutes}
    given = {k: (int(v) if k == "env_steps" else v) for k, v in budget.items() if v is not None}
    return from_dict(BudgetConfig, given, "budget") if given else None


def run_config_from_args(args: argparse.Namespace):
    """The resolved tree of `spotter train PRESET ...`, every value checked."""
    from spotter.config.run import resolve_run
    from spotter.robots.check import require_standing

    sets = list(args.set)
    if args.seed is not None:
        sets.append(f"seed={args.seed}")
    if args.num_envs is not None:
        sets.append(f"env.num_envs={args.num_envs}")
    if args.threads is not None:
        sets.append(f"env.nthread={args.threads}")
    if args.backend is not None:
        sets.append(f"env.backend={args.backend}")
    if args.device is not None:
        sets.append(f"env.device={args.device}")
    robustness = None
    if args.robust or args.params:
        from spotter.cli.args import robustness_from_args

        robustness = robustness_from_args(args)  # under the files and --set values, which may refine it
    cfg = resolve_run(
        args.preset,
        robot=args.robot,
        robot_config=args.robot_config,
        lock_joints=tuple(args.lock_joint),
        files=tuple(args.config),
        sets=tuple(sets),
        robustness=robustness,
    )
    budget = budget_from_args(args)
    if budget is not None:
        cfg.budget = budget
    # a robot that cannot stand in its home pose would train on episodes that end at once: stop with the reason
    require_standing(cfg.load_robot(), cfg.robot.name)
    return cfg


TRAIN_DEFAULTS: dict = {}  # the train parser's defaults (filled by `register`)

# what a resumed run takes from the command line: a new budget (everything else is the run's own)
RESUME_KEEPS = ("resume", "iterations", "steps", "minutes", "print_config", "func", "command")


def _resume_conflicts(args: argparse.Namespace, parser_defaults: dict) -> list[str]:
    return [k for k, v in vars(args).items() if k not in RESUME_KEEPS and v != parser_defaults.get(k)]


def cmd_train(args: argparse.Namespace) -> int:
    from spotter.config.run import CONFIG_FILE, load_run_config
    from spotter.train.distributed import Processes
    from spotter.train.trainer import Trainer, run_trainer

    procs = Processes.from_env()  # under torchrun: process 0 names the run, prints and writes
    procs.start()
    if args.resume:
        run_dir = Path(args.resume)
        conflicts = _resume_conflicts(args, TRAIN_DEFAULTS)
        if conflicts:
            flag = "--" + conflicts[0].replace("_", "-") if conflicts[0] != "preset" else "PRESET"
            raise SpotterError(
                f"--resume continues a run as it was configured; only a new budget may be given, not {flag}"
            )
        cfg = load_run_config(run_dir)
        from spotter.config.legacy import require_resumable

        require_resumable(cfg)
        budget = budget_from_args(args)
        if budget is not None:  # a resumed run may get a new budget
            cfg.budget = budget
        if args.print_config:
            print(cfg.to_toml(), end="")
            return 0
        if procs.is_main and (budget is not None or not (run_dir / CONFIG_FILE).is_file()):
            from spotter.files import atomic_write_text

            atomic_write_text(run_dir / CONFIG_FILE, cfg.to_toml())  # a run from before the tree gets its tree
        trainer = Trainer(cfg, run_dir, resume=True)
        if procs.is_main:
            print(f"resuming {run_dir} at iteration {trainer.iteration}, stage {trainer.curriculum.stage}")
    else:
        cfg = run_config_from_args(args)
        if args.print_config:
            print(cfg.to_toml(), end="")
            return 0
        stem = cfg.robot.source().stem  # a robot file's stem, not its path: the folder goes under --runs
        name = procs.share(args.name or f"{stem}-{cfg.skill.name}-{cfg.assist.mode}-{time.strftime('%Y%m%d-%H%M%S')}")
        run_dir = Path(args.runs) / name
        if procs.agree(run_dir.exists() and any(run_dir.iterdir())):
            raise SpotterError(f"run folder {run_dir} exists; use --resume {run_dir} or another --name")
        if procs.is_main:
            print(f"run folder: {run_dir} (preset {cfg.preset}; every setting in {run_dir / CONFIG_FILE})")
        trainer = Trainer(cfg, run_dir)
    summary = run_trainer(trainer)
    if procs.is_main:
        print(finished_lines(summary, run_dir))
    return 130 if summary["stopped_early"] else 0


def finished_lines(summary: dict, run_dir: Path) -> str:
    """Two lines on what the run did, then the commands a user runs next."""
    from spotter.evaluate import summary_line

    first = summary.get("first_success")
    met = (
        f"target first met at iteration {first['iteration']} ({first['env_steps'] / 1e6:.2f} M samples)"
        if first
        else "target not met by a periodic evaluation"
    )
    status = "stopped" if summary["stopped_early"] else "finished"
    lines = [
        f"{status}: {summary['iterations']} iterations, {summary['env_steps'] / 1e6:.2f} M samples in "
        f"{summary['wall_s'] / 60:.1f} min, stage {summary['stage']}; {met}",
        "last evaluation: " + (summary_line(summary["final_eval"]) if summary.get("final_eval") else "none"),
    ]
    if summary["stopped_early"]:
        lines.append(f"continue with: spotter train --resume {run_dir}")
    else:
        video = f"{summary.get('skill', 'walk')}.mp4"
        lines.append(f"next: spotter eval {run_dir} --best   |   spotter play {run_dir} --video {video}")
    return "\n".join(lines)


def cmd_presets(args: argparse.Namespace) -> int:
    from spotter.config import presets

    names = presets.of_skill(args.skill) if args.skill else presets.available()
    if args.skill and not names:
        raise SpotterError(f"no presets of {args.skill!r}; skills: {', '.join(presets.skills())}")
    for name in names:
        print(f"{name:<28} {presets.describe(name)}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    from spotter.cli.robot_args import ROBOT_HELP

    p = sub.add_parser(
        "train",
        help="train a skill with PPO (rsl-rl) and the assistive force curriculum",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "preset", nargs="?", default="walk", help="SKILL or SKILL/NAME (spotter presets; default walk: the robot's own)"
    )
    p.add_argument("-c", "--config", action="append", default=[], metavar="TOML", help="settings file over the preset")
    p.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="one setting, e.g. ppo.entropy_coef=0"
    )
    p.add_argument("--robot", metavar="NAME_OR_FILE", help=ROBOT_HELP + " (default: the preset's, else kxr)")
    p.add_argument("--robot-config", metavar="JSON", help="names, gains and home angles for a robot file")
    p.add_argument("--lock-joint", action="append", default=[], metavar="NAME", help="weld a joint at home")
    p.add_argument(
        "--minutes",
        type=positive(float),
        help="budget: wall time (the preset's budget, else 30 minutes, when none is given)",
    )
    p.add_argument("--iterations", type=positive(int), help="budget: PPO iterations")
    p.add_argument("--steps", type=positive(float), help="budget: environment steps (e.g. 2e7)")
    p.add_argument("--seed", type=positive(int, allow_zero=True))
    p.add_argument("--num-envs", type=positive(int), help="parallel environments (default 128)")
    p.add_argument("--threads", type=positive(int, allow_zero=True), help="simulation threads (0: every core)")
    add_backend_args(p)
    p.add_argument("--robust", action="store_true", help="train with noise, pushes and domain randomisation")
    add_params_arg(p)
    p.add_argument("--runs", default="runs", help="parent folder of run folders (default runs/)")
    p.add_argument("--name", help="run folder name (default ROBOT-SKILL-ASSIST-TIMESTAMP)")
    p.add_argument("--resume", metavar="RUN", help="continue a run folder from its latest checkpoint and stage")
    p.add_argument("--print-config", action="store_true", help="print the resolved configuration and exit")
    p.set_defaults(func=cmd_train)
    TRAIN_DEFAULTS.update({a.dest: a.default for a in p._actions if a.dest != "help"})

    p = sub.add_parser("presets", help="list the presets of `spotter train` (SKILL or SKILL/NAME)")
    p.add_argument("skill", nargs="?", help="only this skill's presets")
    p.set_defaults(func=cmd_presets)
