#!/usr/bin/env python
"""Calibration benchmark (the seed's eq. 10) on a synthetic "real" log: `random` and `cma` side by side.

The "real" robot is the simulator with hidden parameters, encoder noise and latency, walked by the
capture-point controller (`spotter baseline walk --params HIDDEN --sensor-noise DEG --log`); each method then
runs `spotter calibrate` on that log with the same budget, on all cores. Prints a Markdown table (the hidden
and found parameters, loss against the loss at the hidden parameters, evaluations, wall time) and writes JSON.

    .venv/bin/python scripts/calibration_benchmark.py --robot jaxon --budget 160
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

HIDDEN = {
    "friction": 1.0,
    "damping_scale": 1.4,
    "frictionloss": 0.01,
    "armature_scale": 0.8,
    "kp_scale": 0.9,
    "mass_scale": 1.05,
    "latency_steps": 1,
}


def spotter(*argv: str) -> str:
    done = subprocess.run([sys.executable, "-m", "spotter.cli", *argv], capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"spotter {' '.join(argv)} failed:\n{done.stderr}")
    return done.stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="jaxon")
    ap.add_argument("--speed", type=float, default=0.2)
    ap.add_argument("--duration", type=float, default=6.0, help="seconds of log")
    ap.add_argument("--noise-deg", type=float, default=0.2, help="encoder noise of the 'real' log")
    ap.add_argument("--budget", type=int, default=160)
    ap.add_argument("--methods", default="random,cma")
    ap.add_argument("--out", default="runs/calibration-benchmark")
    ap.add_argument(
        "--known",
        default="",
        help="comma-separated parameters known on the robot (say mass_scale, from a scale): the hidden robot has "
        "them at their nominal value and they are not calibrated",
    )
    args = ap.parse_args()
    from spotter.robots import load_robot
    from spotter.robustness import identity_params

    robot = load_robot(args.robot, lock=[])
    for name in filter(None, args.known.split(",")):
        HIDDEN[name] = identity_params(robot)[name]
    calibrated = [n for n in HIDDEN if n not in args.known.split(",")]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    hidden_file = out / "hidden.json"
    hidden_file.write_text(json.dumps({"robot": args.robot, "params": HIDDEN}, indent=2))
    log = out / "real.csv"
    spotter(
        "baseline", "walk", "--robot", args.robot, "--speed", str(args.speed), "--duration", str(args.duration),
        "--params", str(hidden_file), "--sensor-noise", str(args.noise_deg), "--log", str(log),
    )  # fmt: skip
    from spotter.calibrate.joint_log import read_log
    from spotter.calibrate.rollout import Problem, evaluate

    truth_loss = evaluate(Problem(robot, read_log(str(log), robot)), HIDDEN)
    results = {}
    for method in args.methods.split(","):
        printed = spotter(
            "calibrate", "--robot", args.robot, "--log", str(log), "--params", ",".join(calibrated), "--method", method,
            "--budget", str(args.budget), "--out", str(out / method), "--json",
        )  # fmt: skip
        results[method] = json.loads(printed)
    table = {"robot": args.robot, "hidden": HIDDEN, "calibrated": calibrated, "loss_at_hidden": truth_loss, "log_s": args.duration,
             "noise_deg": args.noise_deg, "budget": args.budget, "results": results}  # fmt: skip
    methods = list(results)
    print(f"| parameter | hidden | {' | '.join(f'{m} best | {m} sensitivity' for m in methods)} |")
    print("|---|---|" + "---|---|" * len(methods))
    for name in calibrated:
        value = HIDDEN[name]
        cells = [f"{results[m]['best_params'][name]:.3g} | {results[m]['sensitivity'][name]:+.1%}" for m in methods]
        print(f"| {name} | {value:g} | {' | '.join(cells)} |")

    def row(label: str, key: str, fmt: str) -> None:
        cells = " | ".join(format(results[m][key], fmt) + " |" for m in methods)
        print(f"| {label} | | {cells}")

    row(f"loss (at hidden: {truth_loss:.4g})", "best_loss", ".4g")
    for m in methods:
        results[m]["loss_ratio"] = results[m]["best_loss"] / truth_loss
    row("loss / loss at hidden", "loss_ratio", ".3f")
    row("evaluations", "evaluations", "d")
    row("wall [s]", "wall_s", ".1f")
    (out / "table.json").write_text(json.dumps(table, indent=2))
    print(f"wrote {out / 'table.json'}")


if __name__ == "__main__":
    main()
