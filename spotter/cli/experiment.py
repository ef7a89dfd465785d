"""`spotter experiment NAME` and `spotter report`."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from spotter.errors import SpotterError


def cmd_experiment(args: argparse.Namespace) -> int:
    from spotter.experiments import EXPERIMENTS
    from spotter.experiments.common import machine_meta, write_result

    exp = EXPERIMENTS[args.experiment]
    root = Path(args.out)
    out = root / args.experiment
    out.mkdir(parents=True, exist_ok=True)
    args.policies = root / "policies"
    args.minutes = args.minutes if args.minutes is not None else exp.train_minutes
    t0 = time.perf_counter()
    try:
        result = exp.module.run(args, out)
    except ValueError as err:
        raise SpotterError(str(err)) from None
    meta = machine_meta() | {
        "wall_s": round(time.perf_counter() - t0, 1),
        "policy_given": getattr(args, "policy", None) or getattr(args, "run", None),
        "train_minutes_budget": args.minutes,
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


def cmd_report(args: argparse.Namespace) -> int:
    from spotter.report import write_report

    path = write_report(Path(args.out), run_missing=args.run_missing)
    print(f"wrote {path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    from spotter.experiments import EXPERIMENTS

    p = sub.add_parser("experiment", help="the paper's experiments: tables, JSON and figures")
    esub = p.add_subparsers(dest="experiment", required=True, metavar="NAME")
    for name, exp in EXPERIMENTS.items():
        e = esub.add_parser(name, help=exp.help, description=(exp.module.__doc__ or "").strip())
        exp.module.add_args(e)
        e.add_argument("--out", default="experiments", help="results root; this one writes OUT/%s/" % name)
        if name != "assist-trend":
            e.add_argument(
                "--policy",
                help="a checkpoint, or a run folder (its best evaluated checkpoint); default: train one, or reuse",
            )
        else:
            e.set_defaults(policy=None)
        e.add_argument(
            "--minutes",
            type=float,
            help=f"training budget when no policy is given (default {exp.train_minutes:g}; reused once trained)",
        )
        e.add_argument("--json", action="store_true", help="print the result as JSON")
        e.set_defaults(func=cmd_experiment)
    p = sub.add_parser("report", help="one Markdown report of every experiment's table and figures")
    p.add_argument("--out", default="experiments", help="results root of the experiments (default experiments/)")
    p.add_argument(
        "--run-missing", action="store_true", help="run the experiments that have no results yet (with defaults)"
    )
    p.set_defaults(func=cmd_report)
