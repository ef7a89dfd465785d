"""`spotter experiment NAME` and `spotter report`."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
import typing
from pathlib import Path

from spotter.cli.args import finite, seed
from spotter.errors import SpotterError

if typing.TYPE_CHECKING:
    from spotter.experiments.common import ExperimentSetup


def cmd_experiment(args: argparse.Namespace) -> int:
    from spotter.experiments import EXPERIMENTS
    from spotter.experiments.common import write_result
    from spotter.files import require_writable
    from spotter.host import host_info

    exp = EXPERIMENTS[args.experiment]
    root = Path(args.out)
    out = require_writable(root / args.experiment, "--out", folder=True)
    settings = settings_from_args(exp.module.Settings, args, policies=str(root / "policies"))
    require_policy_of_robot(settings)
    if getattr(settings, "robot", None) is not None:  # a missing robot file: an error before the folder is made
        from spotter.robots.source import RobotSource

        RobotSource.of(settings.robot, getattr(settings, "robot_config", None))
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        result = exp.module.run(settings, out)
    except ValueError as err:
        raise SpotterError(str(err)) from None
    meta = host_info() | {
        "wall_s": round(time.perf_counter() - t0, 1),
        "policy_given": getattr(settings, "policy", None) or getattr(settings, "run", None),
        "train_budget": settings.budget(),
    }
    path = write_result(result, out, meta)
    if args.json:
        print(json.dumps(result.to_dict() | {"meta": meta}, indent=2, default=float))
        return 0
    print(f"\n{result.title}\n\n{result.markdown()}\n")
    for note in result.notes:
        print(f"- {note}")
    for fig in result.figures:
        print(f"wrote {out / fig}")
    print(f"wrote {path}")
    return 0


def require_policy_of_robot(settings: ExperimentSetup) -> None:
    """A given --policy (a run folder checked whole) must have been trained on the experiment's --robot: the
    experiments compare it with the capture-point controller on that robot, and would otherwise compare a policy on
    one robot with the controller on another."""
    from spotter.robots.source import is_builtin
    from spotter.train.checkpoint import policy_config

    policy, robot = getattr(settings, "policy", None), getattr(settings, "robot", None)
    if not policy or robot is None:
        return
    trained = policy_config(policy).robot
    wanted = robot if is_builtin(robot) else str(Path(robot).resolve())
    if trained.name != wanted:
        raise SpotterError(
            f"--policy {policy} was trained on {trained.source().stem}, not on --robot {robot}; give --robot "
            f"{trained.name} or a policy of {robot}"
        )


def cmd_report(args: argparse.Namespace) -> int:
    from spotter.files import require_writable
    from spotter.report import write_report

    require_writable(args.out, "--out", folder=True)
    path = write_report(Path(args.out), run_missing=args.run_missing)
    print(f"wrote {path}")
    return 0


def add_settings_args(p: argparse.ArgumentParser, cls: type, skip: tuple[str, ...] = ()) -> None:
    """One flag per field of a settings dataclass (`--pipe-scale` for pipe_scale), its help and default from the
    field; the values are checked when the settings are built (`settings_from_args`)."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip or f.metadata.get("help") == "":
            continue
        flag, tp, text = "--" + f.name.replace("_", "-"), hints[f.name], f.metadata.get("help")
        inner = [a for a in typing.get_args(tp) if a is not type(None)] if typing.get_origin(tp) is not tuple else []
        base = inner[0] if len(inner) == 1 else tp
        if base is bool:
            p.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=text)
        elif typing.get_origin(base) is tuple:
            p.add_argument(flag, action="append", default=None, metavar="NAME", help=text)
        else:
            kind = seed if f.name == "seed" else {int: int, float: finite}.get(base, str)
            p.add_argument(flag, type=kind, default=None, metavar=f.name.upper(), help=text)


def settings_from_args(cls: type, args: argparse.Namespace, **given):
    """The settings dataclass from the flags given (the others keep the field's default), every value checked."""
    from spotter.config.tree import from_dict

    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls) if getattr(args, f.name, None) is not None}
    return from_dict(cls, values | given)


def register(sub: argparse._SubParsersAction) -> None:
    from spotter.experiments import EXPERIMENTS

    p = sub.add_parser("experiment", help="the paper's experiments: tables, JSON and figures")
    esub = p.add_subparsers(dest="experiment", required=True, metavar="NAME")
    for name, exp in EXPERIMENTS.items():
        e = esub.add_parser(name, help=exp.help, description=(exp.module.__doc__ or "").strip())
        add_settings_args(e, exp.module.Settings, skip=("policy", "heading_gain") if name == "assist-trend" else ())
        e.add_argument("--out", default="experiments", help="results root; this one writes OUT/%s/" % name)
        e.add_argument("--json", action="store_true", help="print the result as JSON")
        e.set_defaults(func=cmd_experiment)
    p = sub.add_parser("report", help="one Markdown report of every experiment's table and figures")
    p.add_argument("--out", default="experiments", help="results root of the experiments (default experiments/)")
    p.add_argument(
        "--run-missing", action="store_true", help="run the experiments that have no results yet (with defaults)"
    )
    p.set_defaults(func=cmd_report)
