"""Evaluate a run's kept checkpoints again, unassisted, at the command of its periodic evaluations, one JSON
line per checkpoint: for runs whose periodic evaluations predate a fix of the evaluation, and to pick a
checkpoint on more episodes than the 16 of a periodic evaluation.

    .venv/bin/python scripts/reevaluate.py runs/RUN --every 150 --first 600 [--last 2850] [--episodes 16] [--seed 1]

With a --seed other than `spotter eval`'s, it picks a checkpoint on other episodes than the ones `spotter eval`
then reports on: where success swings between checkpoints (rotation jumps), a pick on the reported episodes
flatters the pick.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

from spotter.evaluate import evaluate
from spotter.train.checkpoint import load_policy


def kept_checkpoints(run: Path) -> list[tuple[int, Path]]:
    found = ((re.fullmatch(r"model_(\d+)", p.stem), p) for p in (run / "checkpoints").glob("model_*.pt"))
    return sorted((int(m.group(1)), p) for m, p in found if m)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path)
    ap.add_argument("--every", type=int, default=50, help="iterations between evaluated checkpoints")
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--last", type=int, default=None)
    ap.add_argument("--episodes", type=int, default=16)
    ap.add_argument("--seed", type=int, default=12345, help="evaluation seed (that of `spotter eval` by default)")
    args = ap.parse_args()
    for iteration, path in kept_checkpoints(args.run):
        if iteration < args.first or iteration % args.every or (args.last is not None and iteration > args.last):
            continue
        policy = load_policy(str(path))
        result = evaluate(
            policy, policy.robot, policy.task, policy.eval_command(), episodes=args.episodes, seed=args.seed
        )
        keys = (
            "success_rate",
            "fall_rate",
            "flights_mean",
            "apex_rise_mean_m",
            "landed_yaw_error_deg",
            "speed_mean",
            "speed_cmd",
            "leg_torque_saturated_share",
            "high_freq_share",
        )
        row = {"iteration": iteration, "env_steps": policy.infos.get("env_steps"), "wall_s": policy.infos.get("wall_s")}
        print(json.dumps(row | {k: result[k] for k in keys if k in result}), flush=True)


if __name__ == "__main__":
    main()
