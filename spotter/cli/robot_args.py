"""The robot arguments every command that takes a robot shares: --robot (or a positional ROBOT), --robot-config
and --lock-joint."""

from __future__ import annotations

import argparse

ROBOT_HELP = "built-in robot (kxr, jaxon, atlas) or an MJCF/URDF file"


def add_robot_args(
    p: argparse.ArgumentParser, default: str | None = None, positional: bool = False, lock: bool = True
) -> None:
    """`lock` False: the command locks joints its own way (the asymmetric experiment's --lock)."""
    if positional:
        p.add_argument("robot", help=ROBOT_HELP)
    else:
        said = f" (default {default})" if default else ""
        p.add_argument("--robot", default=default, metavar="NAME_OR_FILE", help=ROBOT_HELP + said)
    p.add_argument(
        "--robot-config",
        metavar="JSON",
        help="names, gains and home angles for a robot file (README, Your robot; `spotter robots check "
        "--write-config` writes one)",
    )
    if not lock:
        return
    p.add_argument(
        "--lock-joint",
        action="append",
        default=[],
        metavar="NAME",
        help="weld this joint at its home angle (repeatable); the seed's asymmetric robot: l_knee",
    )


def load_from_args(args: argparse.Namespace, name: str | None = None):
    from spotter.robots import load_robot

    return load_robot(name or args.robot, lock=getattr(args, "lock_joint", []), config_path=args.robot_config)
