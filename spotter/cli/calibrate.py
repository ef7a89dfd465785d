"""`spotter calibrate`: fit simulation parameters to a recorded joint log (the seed's eq. 10)."""

from __future__ import annotations

import argparse
import csv
import io
import json
from pathlib import Path

from spotter.cli.args import seed
from spotter.errors import SpotterError


def _window(text: str) -> tuple[float | None, float | None]:
    start, sep, end = text.partition(":")
    try:
        if not sep:
            raise ValueError
        window = (float(start) if start else None, float(end) if end else None)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a window is START:END in seconds (either may be empty); got {text!r}")
    if None not in window and window[0] >= window[1]:
        raise argparse.ArgumentTypeError(f"window start must be before its end: {text!r}")
    return window


def cmd_calibrate(args: argparse.Namespace) -> int:
    from spotter.calibrate.joint_log import read_log
    from spotter.calibrate.parameters import parse_params, parse_range
    from spotter.calibrate.rollout import Problem
    from spotter.cli.robot_args import load_from_args
    from spotter.files import require_writable
    from spotter.robustness import identity_params

    # every input is checked before anything is written
    params = parse_params(args.params)
    for text in args.range:
        params = parse_range(text, params)
    robot = load_from_args(args)
    log = read_log(args.log, robot)
    if args.mode == "replay" and log.targets is None:
        raise SpotterError(f"{args.log}: replay needs target_<joint> columns (the joint targets sent)")
    problem = Problem(robot, log, args.mode, log.window(*args.window))
    out = Path(args.out or f"runs/calibrate-{robot.name}-{args.method}")
    require_writable(out, "--out", folder=True)
    nominal = identity_params(robot)
    from spotter.calibrate.search import calibrate

    result = calibrate(problem, params, nominal, args.method, args.budget, args.seed, args.workers, not args.json)
    write_outputs(out, problem, params, nominal, result, args)
    if args.json:
        print(json.dumps({k: result[k] for k in ("best_params", "best_loss", "evaluations", "wall_s", "sensitivity")}))
        return 0
    print(f"{robot.name}: {result['evaluations']} evaluations ({args.method}, {args.mode}) in {result['wall_s']:.1f} s")
    print(f"{'parameter':16} {'range':>14} {'nominal':>9} {'best':>9} {'sensitivity':>12}")
    for p in params:
        rng = f"{p.low:g}..{p.high:g}"
        print(
            f"{p.name:16} {rng:>14} {nominal[p.name]:9.4g} {result['best_params'][p.name]:9.4g} "
            f"{result['sensitivity'][p.name]:+12.1%}"
        )
    print(
        f"loss: nominal {result['nominal_loss']:.4g} -> best {result['best_loss']:.4g} (sum over "
        f"{int(problem.window.sum())} rows of |q_sim - q_real| [rad])"
    )
    print(f"wrote {out}/params.json (spotter train --params), evaluations.csv, summary.json, loss.png, joints.png")
    return 0


def write_outputs(out: Path, problem, params, nominal, result, args) -> None:
    from spotter.calibrate.parameters import write_param_file
    from spotter.calibrate.plots import main_leg_joints, plot_joints, plot_loss
    from spotter.calibrate.rollout import simulate
    from spotter.files import atomic_write_text

    out.mkdir(parents=True, exist_ok=True)
    robot, log, history = problem.robot, problem.log, result["history"]
    summary = {
        "robot": robot.name,
        "log": str(args.log),
        "mode": args.mode,
        "method": args.method,
        "window_s": list(args.window),
        "loss": "sum over the window's rows of the Euclidean norm of q_sim - q_real [rad]",
        "ranges": {p.name: [p.low, p.high] for p in params},
        "nominal_params": {p.name: nominal[p.name] for p in params},
        **{k: result[k] for k in ("best_params", "best_loss", "nominal_loss", "evaluations", "wall_s")},
        "sensitivity": result["sensitivity"],
        "sensitivity_means": "relative loss rise when a parameter moves 10 % of its range off the best",
    }
    write_param_file(
        str(out / "params.json"),
        robot.name,
        result["best_params"],
        {"loss": result["best_loss"], "method": args.method, "mode": args.mode, "log": str(args.log)},
    )
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    text = io.StringIO()
    writer = csv.writer(text)
    writer.writerow(["evaluation", *(p.name for p in params), "loss"])
    for i, (values, value) in enumerate(zip(history.params, history.losses)):
        writer.writerow([i, *(f"{values[p.name]:.6g}" for p in params), f"{value:.6g}"])
    atomic_write_text(out / "evaluations.csv", text.getvalue())
    plot_loss(history.losses, out / "loss.png", args.method, result["evaluations"])
    w = problem.window
    joints = main_leg_joints(log.q[w], robot.joint_names, robot.leg_mask)
    before = simulate(problem, {p.name: nominal[p.name] for p in params})
    after = simulate(problem, result["best_params"])
    plot_joints(log.time[w], log.q[w], before[w], after[w], joints, robot.joint_names, out / "joints.png")


def register(sub) -> None:
    from spotter.calibrate.parameters import DEFAULT_PARAMS, PARAMETERS
    from spotter.calibrate.rollout import MODES
    from spotter.calibrate.search import METHODS
    from spotter.cli.args import positive
    from spotter.cli.robot_args import add_robot_args

    p = sub.add_parser(
        "calibrate",
        help="fit simulation parameters to a recorded joint log (seed eq. 10); writes a parameter file",
        description="Runs the capture-point controller (or replays the logged joint targets) in simulation for "
        "each candidate parameter set and keeps the one with the smallest sum_t |q_sim(t) - q_real(t)|. Log "
        "format: the one `spotter baseline walk --log` writes (docs/cli.md, `spotter calibrate`).",
    )
    add_robot_args(p, default="jaxon")
    p.add_argument("--log", required=True, help="joint log, CSV or NPZ")
    p.add_argument(
        "--params",
        default=",".join(DEFAULT_PARAMS),
        help=f"comma-separated parameters to fit (default {','.join(DEFAULT_PARAMS)}); all: {', '.join(PARAMETERS)}",
    )
    p.add_argument("--range", action="append", default=[], metavar="NAME=LOW:HIGH", help="replace a search range")
    p.add_argument("--method", choices=METHODS, default="cma", help="search method (default cma, pycma)")
    p.add_argument("--budget", type=positive(int), default=64, help="simulations in the search (default 64)")
    p.add_argument("--mode", choices=MODES, default="controller", help="closed-loop controller or open-loop replay")
    p.add_argument("--window", type=_window, default=(None, None), metavar="START:END", help="loss window [s]")
    p.add_argument("--workers", type=int, default=0, help="parallel simulations (0: one per core)")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--out", help="output folder (default runs/calibrate-ROBOT-METHOD)")
    p.add_argument("--json", action="store_true", help="print best_params, best_loss, evaluations, wall_s as JSON")
    p.set_defaults(func=cmd_calibrate)
