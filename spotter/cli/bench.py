"""`spotter bench`: the physics ceiling against the full environment's throughput, per robot."""

from __future__ import annotations

import argparse
import json

from spotter.cli.args import MAX_ENVS, non_negative_int, positive
from spotter.errors import SpotterError


def cmd_bench(args: argparse.Namespace) -> int:
    from spotter.bench import bench_robot, format_table
    from spotter.host import host_summary
    from spotter.robots import BUILTIN, load_robot
    from spotter.robots.check import require_standing

    robots = [r for r in args.robots.split(",") if r]
    if not 1 <= args.num_envs <= MAX_ENVS:
        raise SpotterError(f"--num-envs must be from 1 to {MAX_ENVS}, got {args.num_envs}")
    if args.backend == "mujoco" and args.device == "cuda":  # it would be ignored: the physics is on the CPU
        raise SpotterError("--device cuda is Warp's device; the mujoco backend simulates on the CPU (--backend warp)")
    files = [r for r in robots if r not in BUILTIN]
    if args.robot_config and len(files) != 1:
        raise SpotterError(f"--robot-config needs exactly one robot file in --robots, got {len(files)}")
    overrides = {}
    if args.robust:
        from spotter.robustness import RobustnessConfig

        overrides["robustness"] = RobustnessConfig.seed_defaults()
    loaded = []
    for name in robots:  # every robot built and its stand test passed before any is timed
        robot = load_robot(name, lock=args.lock_joint, config_path=args.robot_config if name in files else None)
        require_standing(robot, name)
        loaded.append(robot)
    results = [
        bench_robot(
            r,
            args.num_envs,
            args.seconds,
            args.threads,
            env_cfg_overrides=overrides,
            backend=args.backend,
            device=args.device,
        )
        for r in loaded
    ]
    if args.json:
        print(json.dumps([r.as_dict() for r in results], indent=2))
    else:
        print(host_summary())
        print(format_table(results))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="physics ceiling vs full environment throughput, per robot")
    p.add_argument(
        "--robots",
        "--robot",
        dest="robots",
        default="kxr,jaxon,atlas",
        metavar="NAMES_OR_FILES",
        help="comma-separated built-in robots or MJCF/URDF files",
    )
    p.add_argument("--robot-config", metavar="JSON", help="names, gains and home angles for the robot file")
    p.add_argument("--lock-joint", action="append", default=[], metavar="NAME", help="weld a joint (repeatable)")
    p.add_argument("--num-envs", type=int, default=64)
    p.add_argument("--seconds", type=positive(float), default=3.0, help="wall time per measurement")
    p.add_argument(
        "--threads", type=non_negative_int, default=0, help="simulation threads (0: every core this process may use)"
    )
    p.add_argument(
        "--robust", action="store_true", help="with every robustness feature on (noise, pushes, domain randomisation)"
    )
    p.add_argument(
        "--backend", choices=("mujoco", "warp"), default="mujoco", help="physics (warp: MuJoCo Warp, spotter[gpu])"
    )
    p.add_argument(
        "--device", choices=("auto", "cpu", "cuda"), default="auto", help="Warp's device (auto: cuda when present)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object per robot")
    p.set_defaults(func=cmd_bench)
