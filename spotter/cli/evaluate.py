"""`spotter eval`: a trained policy, always unassisted, with the skill's success criteria; a table and JSON."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from spotter.cli.args import (
    add_best_arg,
    add_episode_args,
    add_heading_gain_arg,
    add_robustness_args,
    check_command,
    chosen_checkpoint,
    finite,
    print_result,
    robustness_from_args,
    seed,
)
from spotter.errors import SpotterError


def cmd_eval(args: argparse.Namespace) -> int:
    from spotter.evaluate import evaluate
    from spotter.files import atomic_write_text, require_writable
    from spotter.robustness import summarize
    from spotter.skills import meets_target
    from spotter.train.checkpoint import load_policy

    # where it writes is checked before the policy runs: a long evaluation must not fail at its last line
    default_out = Path(args.run) / ("eval_best.json" if args.best else "eval.json")
    out = Path(args.out) if args.out else (default_out if Path(args.run).is_dir() else None)
    if out is not None:
        require_writable(out, "--out")
    robustness = robustness_from_args(args)
    policy = load_policy(chosen_checkpoint(args))
    if args.command:
        t = policy.task
        check_command(args.command, t.name, t.command_names, t.command_low, t.command_high)
    command = args.command or policy.eval_command()
    try:
        task = policy.task.with_heading_gain(args.heading_gain)
        result = evaluate(
            policy,
            policy.robot,
            task,
            command,
            episodes=args.episodes,
            duration_s=args.duration,
            seed=args.seed,
            env_overrides={"robustness": robustness},
            initial_noise_deg=args.init_noise,
        )
    except ValueError as err:
        raise SpotterError(str(err)) from None
    result["meets_target"] = meets_target(result)
    result["robustness"] = summarize(robustness)
    result["checkpoint_iteration"] = policy.infos.get("curriculum", {}).get("state", {}).get("iteration")
    if out is not None:
        atomic_write_text(out, json.dumps(result, indent=2))
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print_result(result)
        if out is not None:
            print(f"wrote {out}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("eval", help="evaluate a trained policy, always unassisted; table and JSON")
    p.add_argument("run", help="run folder or checkpoint file")
    add_episode_args(p, episodes=32)
    p.add_argument("--seed", type=seed, default=12345)
    p.add_argument(
        "--init-noise",
        type=finite,
        default=1.0,
        metavar="DEG",
        help="N(0, DEG) on every joint at the start of each episode when no --obs-noise is given, so that episodes "
        "differ (default 1; 0: every episode the same)",
    )
    add_robustness_args(p)
    add_heading_gain_arg(p)
    p.add_argument("--out", help="JSON path (default RUN/eval.json for a run folder, RUN/eval_best.json with --best)")
    p.add_argument("--json", action="store_true", help="print the JSON instead of the table")
    add_best_arg(p)
    p.set_defaults(func=cmd_eval)
