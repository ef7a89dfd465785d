"""`spotter robots`: list, inspect, check, render or export the robots."""

from __future__ import annotations

import argparse
import json
import sys

from spotter.errors import SpotterError
from spotter.cli.robot_args import add_robot_args
from spotter.cli.robot_args import load_from_args as _load


def cmd_robots_list(args: argparse.Namespace) -> int:
    from spotter.robots import BUILTIN, load_builtin

    print(f"{'name':<8} {'mass kg':>8} {'height m':>9} {'dof':>4}")
    for name in BUILTIN:
        r = load_builtin(name)
        print(f"{name:<8} {r.mass:>8.2f} {r.height:>9.3f} {r.nu:>4}")
    return 0


def cmd_robots_show(args: argparse.Namespace) -> int:
    robot = _load(args)
    info = robot.summary()
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(
        f"{info['name']}: {info['mass_kg']:.2f} kg, standing height {info['height_m']:.3f} m, {info['dof']} DoF, "
        f"physics dt {info['timestep_s']} s x {info['substeps']} = control dt {info['control_dt_s']:.3f} s"
    )
    print(
        f"torso {info['torso']}, pelvis {info['pelvis']}, feet {', '.join(info['feet'])}, "
        f"hands {', '.join(info['hands'])}"
    )
    if info["locked_joints"]:
        print(f"locked joints: {', '.join(info['locked_joints'])}")
    print(
        f"{'joint':<20} {'min rad':>8} {'max rad':>8} {'torque Nm':>10} {'vel rad/s':>10} {'kp':>8} {'kd':>7} "
        f"{'home rad':>9}"
    )
    for j in info["joints"]:
        print(
            f"{j['name']:<20} {j['range_rad'][0]:>8.3f} {j['range_rad'][1]:>8.3f} {j['torque_nm']:>10.3f} "
            f"{j['velocity_rad_s']:>10.2f} {j['kp']:>8.1f} {j['kd']:>7.2f} {j['home_rad']:>9.3f}"
        )
    for note in info["notes"]:
        print(f"note: {note}")
    return 0


def cmd_robots_render(args: argparse.Namespace) -> int:
    from spotter.files import require_writable
    from spotter.render import render_frame, save_png
    from spotter.robots.robot import home_data

    robot = _load(args)
    out = require_writable(args.out or f"{robot.name}.png", "--out")
    data = home_data(robot.model)
    image = render_frame(robot.model, data, robot.height, args.width, args.height)
    save_png(image, out)
    print(f"wrote {out} ({args.width}x{args.height})")
    return 0


def cmd_robots_xml(args: argparse.Namespace) -> int:
    from spotter.files import atomic_write_text, require_writable

    if args.out:
        require_writable(args.out, "--out")
    robot = _load(args)
    xml = robot.to_xml()
    if args.out:
        atomic_write_text(args.out, xml)
        print(f"wrote {args.out}")
    else:
        sys.stdout.write(xml)
    return 0


def cmd_robots_check(args: argparse.Namespace) -> int:
    from spotter.files import atomic_write_text, require_writable
    from spotter.robots.check import check_robot, config_for

    if args.write_config:
        require_writable(args.write_config, "--write-config")
    report, robot = check_robot(args.robot, args.robot_config, args.lock_joint)
    if args.write_config:
        if robot is None:
            raise SpotterError(f"no config written: {report['notes'][-1]}")
        sole = None
        if args.robot_config:
            from spotter.robots.importer import load_user_config

            sole = load_user_config(args.robot_config).get("sole")
        atomic_write_text(args.write_config, json.dumps(config_for(robot, sole), indent=2) + "\n")
        report["wrote_config"] = args.write_config
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print_check(report)
    return 0 if report["stands"] and not report["missing"] else 1


def print_check(report: dict) -> None:
    """The check as a person reads it: what was found and how, what was not, the stand test, the notes."""
    inferred, how = report["inferred"], report["how"]
    mass = f"{report['mass_kg']:.3f} kg, {report['dof']} DoF" if report["mass_kg"] is not None else "not built"
    print(f"{report['robot']}: {mass}")
    rows = [
        ("left foot", inferred["feet"][0], how.get("left_foot")),
        ("right foot", inferred["feet"][1], how.get("right_foot")),
        ("left hand", inferred["hands"][0], how.get("left_hand")),
        ("right hand", inferred["hands"][1], how.get("right_hand")),
        ("torso", inferred["torso"], how.get("torso")),
        ("pelvis", inferred["pelvis"], how.get("pelvis")),
        ("leg joints", ", ".join(inferred["leg_joints"]) or None, how.get("leg_joints")),
    ]
    for role, value, said in rows:
        print(f"  {role:<11} {value or '-':<24} {'(' + said + ')' if said and value else ''}")
    if report["missing"]:
        print(f"missing: {', '.join(report['missing'])} (name them in --robot-config)")
    print(report["stand_summary"])
    for note in report["notes"]:
        if not note.startswith("inferred "):  # the table above shows those
            print(f"note: {note}")
    if "wrote_config" in report:
        print(f"wrote {report['wrote_config']}: edit it, then --robot-config {report['wrote_config']}")


def register(sub: argparse._SubParsersAction) -> None:
    robots = sub.add_parser("robots", help="list, inspect, render or export the robots")
    rsub = robots.add_subparsers(dest="robots_command", required=True, metavar="ACTION")
    p = rsub.add_parser("list", help="the built-in robots with mass, height and DoF")
    p.set_defaults(func=cmd_robots_list)
    p = rsub.add_parser("show", help="mass, standing height, DoF, joint table with limits, home pose")
    add_robot_args(p, positional=True)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_robots_show)
    p = rsub.add_parser("render", help="write a PNG of the robot standing in its home pose (offscreen)")
    add_robot_args(p, positional=True)
    p.add_argument("--out", help="PNG path (default NAME.png)")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=480)
    p.set_defaults(func=cmd_robots_render)
    p = rsub.add_parser("xml", help="print (or --out) the generated MJCF of a robot")
    add_robot_args(p, positional=True)
    p.add_argument("--out", help="file to write instead of printing")
    p.set_defaults(func=cmd_robots_xml)
    p = rsub.add_parser(
        "check",
        help="what an import inferred and missed, and whether the robot stands 5 s in its home pose under PD "
        "(exit 0: it stands and nothing is missing, 1: not)",
    )
    add_robot_args(p, positional=True)
    p.add_argument("--write-config", metavar="JSON", help="write the resolved config (names, per-joint gains, home)")
    p.add_argument(
        "--json", action="store_true", help="one object: inferred, missing, stands, mass_kg, dof, notes (and more)"
    )
    p.set_defaults(func=cmd_robots_check)
