"""`spotter baseline walk` and `spotter baseline bench`: the capture-point walking controller."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from spotter.errors import SpotterError

if TYPE_CHECKING:
    from spotter.robots import Robot

DIRECTIONS = {"backward": (-1.0, 0.0), "forward": (1.0, 0.0), "left": (0.0, 1.0), "right": (0.0, -1.0)}
# [rad] of yaw per footstep: the footstep planner turns each step by the yaw rate times the step time and has no
# limit of its own (a humanoid's planner typically allows 0.4 to 0.5 rad)
MAX_TURN_PER_STEP = 0.5


def _push(text: str) -> tuple[float, float]:
    force, sep, start = text.partition("@")
    try:
        if not sep:
            raise ValueError
        value = (float(force), float(start))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a push is FORCE@SECONDS, e.g. 500@5.0; got {text!r}") from None
    if value[0] <= 0 or value[1] < 0:
        raise argparse.ArgumentTypeError(f"push force must be positive and its time not negative: {text!r}")
    return value


def _direction(text: str) -> tuple[float, float] | str:
    if text in ("swing", "support"):
        return text
    if text in DIRECTIONS:
        return DIRECTIONS[text]
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"direction: one of {', '.join(DIRECTIONS)}, swing, support or X,Y in the world frame; got {text!r}"
        ) from None
    if x == 0 and y == 0:
        raise argparse.ArgumentTypeError("direction X,Y must not be zero")
    return x, y


def gait_line(g: dict) -> str:
    """The gait figures and the unmet criteria in one line (`spotter eval`, `spotter play`, the baseline)."""

    def f(key: str, fmt: str) -> str:
        return "-" if g.get(key) is None else format(g[key], fmt)

    failed = ", ".join(g["failed"]) if g.get("failed") else "none"
    return (
        f"gait: {f('steps_per_s', '.2f')} steps/s (band {g['step_frequency_band'][0]:.2f}-"
        f"{g['step_frequency_band'][1]:.2f}), single support {f('single_support_s', '.3f')} s, slip "
        f"{f('foot_slip_m_per_s', '.3f')} m/s, clearance {f('swing_clearance_m', '.3f')} m, CoT "
        f"{f('cost_of_transport', '.2f')}, >5 Hz {f('high_freq_share', '.1%')}, leg torque "
        f"{f('leg_torque_norm_nm', '.2f')} N m ({f('leg_torque_saturated_share', '.0%')} at the limit); criteria "
        f"failed: {failed}"
    )


def require_turn_rate(robot: Robot, turn: float) -> None:
    """--turn within MAX_TURN_PER_STEP per footstep of the robot's step time (its speed limits are the walker's)."""
    from spotter.baseline.walker import CapturePointWalker

    step_time = CapturePointWalker(robot).config.step_time
    top = MAX_TURN_PER_STEP / step_time
    if abs(turn) > top:
        raise SpotterError(
            f"--turn {turn:g} rad/s is past {MAX_TURN_PER_STEP:g} rad per {step_time:.2f} s step: at most "
            f"{top:.3f} rad/s for {robot.name}"
        )


def cmd_baseline_walk(args: argparse.Namespace) -> int:
    from spotter.baseline.simulate import Push, walk
    from spotter.cli.robot_args import load_from_args
    from spotter.files import require_writable
    from spotter.robustness import load_physical_params

    for flag, path, suffixes in (("--log", args.log, (".csv", ".npz")), ("--video", args.video, (".mp4",))):
        if path and not path.lower().endswith(suffixes):
            raise SpotterError(f"{path}: expected a file ending in {' or '.join(suffixes)}")
        if path:
            require_writable(path, flag)
    late = [start for _, start in args.push if start >= args.duration]
    if late:
        raise SpotterError(f"--push at {late[0]:g} s starts after the walk's end (--duration {args.duration:g} s)")
    robot = load_from_args(args)
    require_turn_rate(robot, args.turn)
    sim_params = load_physical_params(args.params) if args.params else {}
    file_latency = sim_params.pop("latency_steps", 0.0)
    latency = args.latency if args.latency is not None else int(round(file_latency))
    if latency < 0 or args.sensor_noise < 0:
        raise SpotterError("--latency and --sensor-noise must not be negative")
    towards = args.push_dir if isinstance(args.push_dir, str) else ""
    direction = DIRECTIONS["backward"] if towards else args.push_dir
    pushes = tuple(
        Push(force, start, args.push_duration, direction, args.push_body, towards) for force, start in args.push
    )
    try:
        result = walk(
            robot,
            args.speed,
            args.duration,
            pushes,
            args.lateral,
            args.turn,
            log=args.log,
            video=args.video,
            sim_params=sim_params or None,
            latency_steps=latency,
            log_noise_deg=args.sensor_noise,
            seed=args.seed,
        )
    except ValueError as err:
        raise SpotterError(str(err)) from None
    d = result.to_dict()
    if args.json:
        print(json.dumps(d, indent=2))
        return 0
    fell = f"fell at {d['fall_time_s']:.2f} s" if d["falls"] else "no fall"
    print(
        f"{robot.name}: {d['duration_s']:.1f} s at {args.speed:.2f} m/s: {fell}; distance {d['distance_m']:.2f} m, "
        f"mean speed {d['speed_mean']:.3f} m/s, {d['steps']} steps, {d['footstep_adjustments']} footstep "
        f"adjustments, {d['shortened_steps']} shortened steps; real-time factor {d['real_time_factor']:.0f}"
    )
    print(gait_line(d["gait"]))
    for event in d["falling_detected"]:
        print(f"  falling detected at {event['time_s']:.2f} s towards {event['direction']}")
    if args.log:
        print(f"wrote {args.log}")
    if args.video:
        print(f"wrote {args.video}")
    return 0


def cmd_baseline_bench(args: argparse.Namespace) -> int:
    """Real-time factor on one core (simulated seconds per wall second), per robot."""
    from spotter.baseline.simulate import walk
    from spotter.cli.robot_args import load_from_args
    from spotter.robots import BUILTIN
    from spotter.skills.walk import baseline_speed

    robots = [args.robot] if args.robot else list(BUILTIN)
    rows = []
    for name in robots:
        robot = load_from_args(args, name)
        rows.append(walk(robot, baseline_speed(robot), args.duration).to_dict())
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(
        f"{'robot':8} {'speed':>6} {'sim s':>6} {'wall s':>7} {'real-time factor':>17} {'physics share':>14} {'falls':>6}"
    )
    for r in rows:
        print(
            f"{r['robot']:8} {r['speed_cmd']:6.2f} {r['duration_s']:6.1f} {r['wall_s']:7.2f} "
            f"{r['real_time_factor']:17.1f} {r['physics_s'] / max(r['wall_s'], 1e-9):14.2f} {r['falls']:6d}"
        )
    return 0


def register(sub) -> None:
    from spotter.cli.args import finite, non_negative_int, positive, seed
    from spotter.cli.robot_args import add_robot_args

    base = sub.add_parser("baseline", help="the model-based baseline: capture-point walking with footstep changes")
    bsub = base.add_subparsers(dest="baseline_command", required=True)
    p = bsub.add_parser("walk", help="walk a robot with the capture-point controller; report distance and falls")
    add_robot_args(p, default="jaxon")
    p.add_argument("--speed", type=finite, default=0.2, help="forward speed command [m/s] (default 0.2)")
    p.add_argument("--lateral", type=finite, default=0.0, help="sideways speed command [m/s]")
    p.add_argument(
        "--turn", type=finite, default=0.0, help="yaw rate command [rad/s], at most 0.5 rad per step of the robot"
    )
    p.add_argument("--duration", type=positive(float), default=20.0, help="simulated seconds (default 20)")
    p.add_argument("--push", type=_push, action="append", default=[], metavar="N@S", help="push of N newtons at S s")
    p.add_argument(
        "--push-dir",
        type=_direction,
        default=DIRECTIONS["backward"],
        help="backward (default), forward, left, right, X,Y (world), or swing / support: sideways towards the "
        "swing or the support foot's side at the push's onset",
    )
    p.add_argument("--push-duration", type=positive(float), default=0.1, help="seconds each push lasts (0.1)")
    p.add_argument("--push-body", choices=("torso", "pelvis"), default="torso")
    p.add_argument("--log", metavar="PATH", help="joint log, CSV or NPZ by the extension (columns: see the docs)")
    p.add_argument("--video", metavar="MP4", help="render the walk offscreen to this MP4")
    p.add_argument("--params", metavar="JSON", help="simulate with these physical parameters (spotter calibrate)")
    p.add_argument(
        "--latency", type=non_negative_int, metavar="STEPS", help="control steps between a target and the servo"
    )
    p.add_argument(
        "--sensor-noise",
        type=positive(float, allow_zero=True),
        default=0.0,
        metavar="DEG",
        help="N(0, DEG) noise on the logged joint positions",
    )
    p.add_argument("--seed", type=seed, default=0, help="seed of the sensor noise")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_baseline_walk)
    p = bsub.add_parser("bench", help="real-time factor of the controller and simulation on one core")
    add_robot_args(p)  # no --robot: every built-in
    p.add_argument("--duration", type=positive(float), default=10.0, help="simulated seconds per robot")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_baseline_bench)
