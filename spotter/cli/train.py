"""`spotter train` and `spotter presets`: a run's configuration from a preset, files and --set, then the trainer."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import TYPE_CHECKING

from spotter.cli.args import MAX_ENVS, add_params_arg, positive, run_name, seed
from spotter.errors import SpotterError

if TYPE_CHECKING:
    from spotter.config.run import BudgetConfig, RunConfig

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
    from spotter.config.run import CONFIG_FILE
    from spotter.files import require_writable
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
        from spotter.config.legacy import require_resumable
        from spotter.train.checkpoint import check_run_folder

        folder = check_run_folder(run_dir)  # config, robot and latest checkpoint, before anything is written
        cfg = folder.config
        require_resumable(cfg)
        budget = budget_from_args(args)
        if budget is not None:  # a resumed run may get a new budget
            cfg.budget = budget
        if args.print_config:
            print(cfg.to_toml(), end="")
            return 0
        require_budget_left(cfg.budget, folder.done(), given=budget is not None)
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
        stem = cfg.robot.source().stem  # a robot file's name, not its path: the folder goes under --runs
        name = procs.share(args.name or f"{stem}-{cfg.skill.name}-{cfg.assist.mode}-{time.strftime('%Y%m%d-%H%M%S')}")
        run_dir = require_writable(Path(args.runs) / name, "--runs", folder=True)
        require_memory(cfg)
        if procs.agree(run_dir.exists() and any(run_dir.iterdir())):
            raise SpotterError(f"run folder {run_dir} exists; use --resume {run_dir} or another --name")
        if procs.is_main:
            print(f"run folder: {run_dir} (preset {cfg.preset}; every setting in {run_dir / CONFIG_FILE})")
        trainer = Trainer(cfg, run_dir)
    summary = run_trainer(trainer)
    if procs.is_main:
        print(finished_lines(summary, run_dir))
    return 130 if summary["stopped_early"] else 0


BUDGET_FLAGS = {"iterations": "--iterations", "env_steps": "--steps", "minutes": "--minutes"}


def require_budget_left(budget: BudgetConfig, done: dict[str, float], given: bool) -> None:
    """A resumed run's budget must be above what it has done: one already reached stops it at once (a budget is
    the first of its limits reached), so it would only evaluate again and call that a resumed run."""
    budget = budget.resolved()
    for key, flag in BUDGET_FLAGS.items():
        limit = getattr(budget, key)
        if limit is not None and done[key] >= limit:
            said = f"{flag} {limit:g}" if given else f"its budget of {limit:g} {key.replace('_', ' ')}"
            raise SpotterError(
                f"--resume: the run has done {done[key]:.4g} {key.replace('_', ' ')}, so {said} is already reached; "
                f"give a larger budget, e.g. {flag} {2 * done[key]:.4g}"
            )


def require_memory(cfg: RunConfig) -> None:
    """Refuse an env.num_envs whose rollout cannot fit in the memory available now, before the run folder is made
    (otherwise MuJoCo's or torch's allocation fails, or the kernel kills the run part-way). The estimate is the
    rollout storage of rsl-rl's PPO (per step and environment: both observations, actions, mean and std, six
    scalars, in float32), doubled for the simulations and the update's copies, times the processes torchrun started
    on this machine; the warp backend's are on its device."""
    import os
    from dataclasses import replace

    from spotter.train.trainer import build_env

    available = available_memory()
    if cfg.env.backend != "mujoco" or available is None:
        return
    one = build_env(replace(cfg, env=replace(cfg.env, num_envs=1)), training=True)  # the layouts (a few ms)
    obs = one.get_observations()
    floats = obs["policy"].shape[1] + obs["critic"].shape[1] + 3 * one.num_actions + 6
    processes = int(os.getenv("LOCAL_WORLD_SIZE", "1"))
    need = 2 * 4 * floats * cfg.ppo.num_steps_per_env * cfg.env.num_envs * processes
    if need > available:
        raise SpotterError(
            f"env.num_envs {cfg.env.num_envs} needs about {need / 2**30:,.1f} GiB of memory and "
            f"{available / 2**30:,.1f} GiB is available; at most about {int(cfg.env.num_envs * available / need)} "
            "environments fit"
        )


def available_memory() -> int | None:
    """Bytes the kernel can still give (MemAvailable and free swap, Linux), None where it does not say."""
    try:
        fields = dict(line.split(":", 1) for line in Path("/proc/meminfo").read_text().splitlines() if ":" in line)
        return 1024 * (int(fields["MemAvailable"].split()[0]) + int(fields.get("SwapFree", "0 kB").split()[0]))
    except (OSError, KeyError, ValueError):
        return None


def _eval_line(result: dict) -> str:
    from spotter.evaluate import summary_line

    return f"iteration {result['iteration']}: {summary_line(result)}" if "iteration" in result else summary_line(result)


def finished_lines(summary: dict, run_dir: Path) -> str:
    """Two lines on what the run did, then the commands a user runs next."""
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
        "last evaluation: " + (_eval_line(summary["last_eval"]) if summary.get("last_eval") else "none"),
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
    p.add_argument("--seed", type=seed, help="0 to 2**32 - 1")
    p.add_argument("--num-envs", type=positive(int, at_most=MAX_ENVS), help="parallel environments (default 128)")
    p.add_argument("--threads", type=positive(int, allow_zero=True), help="simulation threads (0: every core)")
    add_backend_args(p)
    p.add_argument("--robust", action="store_true", help="train with noise, pushes and domain randomisation")
    add_params_arg(p)
    p.add_argument("--runs", default="runs", help="parent folder of run folders (default runs/)")
    p.add_argument("--name", type=run_name, help="run folder name inside --runs (default ROBOT-SKILL-ASSIST-TIMESTAMP)")
    p.add_argument("--resume", metavar="RUN", help="continue a run folder from its latest checkpoint and stage")
    p.add_argument("--print-config", action="store_true", help="print the resolved configuration and exit")
    p.set_defaults(func=cmd_train)
    TRAIN_DEFAULTS.update({a.dest: a.default for a in p._actions if a.dest != "help"})

    p = sub.add_parser("presets", help="list the presets of `spotter train` (SKILL or SKILL/NAME)")
    p.add_argument("skill", nargs="?", help="only this skill's presets")
    p.set_defaults(func=cmd_presets)
