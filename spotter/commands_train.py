"""`spotter train`, `spotter eval`, `spotter plot`."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import signal
import sys
import time
from dataclasses import replace
from pathlib import Path

from spotter.errors import SpotterError


def _positive(kind, allow_zero: bool = False):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not (value > 0 or (allow_zero and value == 0)):  # NaN fails both
            raise argparse.ArgumentTypeError(f"must be {'>= 0' if allow_zero else 'positive'}, got {text}")
        return value

    return parse


def _fraction(text: str) -> float:
    value = float(text)
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1, got {text}")
    return value


def _share(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be between 0 and 1, got {text}")
    return value


def _tilt(text: str) -> float:
    value = float(text)
    if not 0.0 < value <= 90.0:
        raise argparse.ArgumentTypeError(f"an angle in degrees in (0, 90], got {text}")
    return value


def _tilt_range(text: str) -> tuple[float, float]:
    try:
        start, full = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"two comma-separated angles in degrees, e.g. 15,35; got {text!r}") from None
    if not 0.0 <= start < full <= 90.0:
        raise argparse.ArgumentTypeError(f"needs 0 <= START < FULL <= 90 degrees, got {text}")
    return (start, full)


def _command(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a command is comma-separated numbers, e.g. 0.15,0,0; got {text!r}") from None


def _name_number(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        if not sep or not name:
            raise ValueError
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected NAME=NUMBER, e.g. step_air_time=0; got {text!r}") from None


# the spotter's flags: flag -> (AssistConfig field, the spotter it shapes: "learned", "pd" or None for both).
# Unset (None) flags take the skill's value (TaskConfig.assist), else AssistConfig's default
ASSIST_FLAGS = {
    "--assist-points": ("points", None),
    "--beta": ("beta", None),
    "--assist-cap": ("cap", None),
    "--assist-horizontal": ("horizontal_share", None),
    "--assist-vertical": ("vertical_share", "learned"),
    "--assist-catch": ("catch_tilt_deg", "learned"),
    "--assist-roll-only": ("roll_only", "learned"),
    "--assist-release": ("release_tilt_deg", None),
    "--assist-prior": ("prior", "learned"),
    "--pd-lead": ("pd_lead_gain", "pd"),
    "--pd-hold": ("pd_hold", "pd"),
    "--pd-tilt": ("pd_tilt_gain", "pd"),
    "--pd-tilt-roll": ("pd_tilt_roll_only", "pd"),
}


def _assist_config(args: argparse.Namespace, skill_assist: dict):
    """The spotter's settings: AssistConfig's defaults, then the skill's for the spotters in use, then the flags
    given; a flag that shapes a spotter not in use is a one-line error."""
    from spotter.assist import AssistConfig

    given = {flag: v for flag in ASSIST_FLAGS if (v := getattr(args, flag[2:].replace("-", "_"))) is not None}
    prior = given.get("--assist-prior", skill_assist.get("prior", "none")) if args.assist == "learned" else "none"
    # the PD hold is in use alone (--assist pd) or under a learned correction (prior pd)
    in_use = {"learned": args.assist == "learned", "pd": args.assist == "pd" or prior == "pd", None: True}
    shapes = {field: spotter for field, spotter in ASSIST_FLAGS.values()}
    skill = {k: v for k, v in skill_assist.items() if in_use[shapes.get(k)]}
    cfg = replace(AssistConfig(mode=args.assist), **skill)
    cfg = replace(cfg, **{ASSIST_FLAGS[flag][0]: v for flag, v in given.items()})
    names = {"learned": "the learned spotter", "pd": "the scheduled hold"}
    for flag in given:
        spotter = ASSIST_FLAGS[flag][1]
        if not in_use[spotter]:
            alt = " (or --assist-prior pd)" if spotter == "pd" else ""
            raise SpotterError(f"{flag} shapes {names[spotter]}; it needs --assist {spotter}{alt}, not {args.assist}")
    if in_use["pd"] and cfg.pd_hold == 0.0 and cfg.pd_lead_gain == 0.0:
        raise SpotterError("--pd-hold 0 without --pd-lead leaves the scheduled spotter nothing to do")
    return cfg


def _with_settings(config, settings: list[tuple[str, float]], what: str, fixed: tuple[str, ...]):
    """`config` with NAME=VALUE settings replaced (numeric fields only, >= 0; whole numbers for int fields)."""
    fields = {f.name: f for f in dataclasses.fields(config) if f.name not in fixed}
    for name, value in settings:
        if name not in fields:
            raise SpotterError(f"no {what} setting {name!r}; settings: {', '.join(fields)}")
        kind = int if fields[name].type in (int, "int") else float
        if value < 0 or (kind is int and value != int(value)):
            raise SpotterError(f"{what} setting {name} needs a {'whole ' if kind is int else ''}number >= 0")
        config = replace(config, **{name: kind(value)})
    return config


def _train_config(args: argparse.Namespace):
    from spotter.robots.check import require_standing
    from spotter.robots.source import RobotSource
    from spotter.skills import make_task
    from spotter.train.trainer import TrainConfig

    source = RobotSource.of(args.robot, args.robot_config)  # paths made absolute, files hashed
    robot = source.load(lock=args.lock_joint)  # fail early, one line, on a bad robot or joint
    task = make_task(args.skill, robot)
    try:  # every weight recorded, so a run rebuilds its rewards whatever later defaults are
        weights = {name: term.weight for name, term in task.with_weights(dict(args.reward)).rewards.items()}
    except ValueError as e:
        raise SpotterError(str(e)) from None
    held = [] if args.keep_held_joints else task.held_joint_names(robot.joint_names)
    cfg = TrainConfig(
        robot=source.robot,
        robot_config=source.config,
        robot_sha256=source.robot_sha256,
        robot_config_sha256=source.config_sha256,
        skill=args.skill,
        lock_joints=list(args.lock_joint) + held,
        seed=args.seed,
    )
    cfg.env = replace(
        cfg.env,
        num_envs=args.num_envs,
        nthread=args.threads,
        robustness=robustness_from_args(args),
        observe_heading=task.observe_heading,
        target_filter_s=task.target_filter_s,
    )
    cfg.curriculum = replace(cfg.curriculum, mode=args.assist, threshold=args.threshold, **task.curriculum)
    cfg.curriculum = _with_settings(cfg.curriculum, args.curriculum, "curriculum", ("mode", "statistic"))
    cfg.assist = _assist_config(args, task.assist)
    if args.iterations is None and args.steps is None and args.minutes is None:
        args.minutes = 30.0
    cfg.max_iterations = args.iterations
    cfg.max_env_steps = int(args.steps) if args.steps else None
    cfg.max_wall_s = args.minutes * 60.0 if args.minutes else None
    cfg.reward_weights = weights
    beta = cfg.assist.beta
    if args.assist_init_support is not None and not 0.0 <= args.assist_init_support < beta:
        raise SpotterError(f"--assist-init-support must be in [0, beta={beta:g}), got {args.assist_init_support:g}")
    cfg.ppo = replace(cfg.ppo, init_std=args.init_std, assist_init_support=args.assist_init_support)
    cfg.ppo = _with_settings(
        cfg.ppo, args.ppo, "PPO", ("actor_hidden", "critic_hidden", "init_std", "assist_init_support")
    )
    cfg.eval_every = args.eval_every
    cfg.eval_episodes = args.eval_episodes
    cfg.eval_command = args.eval_command
    # a robot that cannot stand in its home pose would train on episodes that end at once: stop with the reason
    require_standing(cfg.load_robot(), args.robot)
    return cfg


def robustness_from_args(args: argparse.Namespace):
    """--robust (everything, the seed's figures) or the single switches --obs-noise, --pushes, --randomize."""
    from spotter.robustness import NoiseConfig, PushConfig, RandomizationConfig, RobustnessConfig

    robust = getattr(args, "robust", False)
    noise_level = getattr(args, "obs_noise", None)
    noise = NoiseConfig(
        enabled=robust or noise_level is not None, level=noise_level if noise_level is not None else 1.0
    )
    pushes = PushConfig(enabled=robust or getattr(args, "pushes", False))
    params = getattr(args, "params", None)
    randomize = robust or getattr(args, "randomize", False)
    if params:
        from spotter.robustness import load_physical_params

        load_physical_params(params)  # one-line error now rather than mid-run
    if params and not randomize:  # the simulator at the parameter file's values (a calibration), not randomised
        randomization = RandomizationConfig.fixed(params)
    else:
        randomization = RandomizationConfig(enabled=randomize, nominal_file=params)
    return RobustnessConfig(noise, pushes, randomization)


def _add_robustness_args(p: argparse.ArgumentParser, train: bool) -> None:
    what = "train with" if train else "evaluate under"
    p.add_argument(
        "--robust",
        action="store_true",
        help=f"{what} observation noise, pushes and domain randomisation (the seed's figures)",
    )
    p.add_argument(
        "--obs-noise",
        type=float,
        metavar="LEVEL",
        help=f"{what} observation and initial-state noise, "
        "scaled by LEVEL (1: joints 3 deg, Euler angles 3 deg, gyro 5 deg/s, initial joints 4 deg)",
    )
    p.add_argument(
        "--pushes",
        action="store_true",
        help=f"{what} random pushes of 15 %% of the weight on the "
        "centre of gravity and both hands, 1.0 s apart on average",
    )
    p.add_argument(
        "--randomize",
        action="store_true",
        help=f"{what} domain randomisation (friction, masses, "
        "CoM, damping, friction loss, armature, gains, motor strength, latency)",
    )
    p.add_argument(
        "--params",
        metavar="JSON",
        help="parameter file (spotter calibrate): the simulator's values, or with --randomize/--robust the centres "
        "of the randomisation ranges",
    )


def cmd_train(args: argparse.Namespace) -> int:
    from spotter.train.trainer import TrainConfig, Trainer

    if args.resume:
        run_dir = Path(args.resume)
        config = run_dir / "config.json"
        if not config.is_file():
            raise SpotterError(f"not a run folder (no config.json): {run_dir}")
        cfg = TrainConfig.from_dict(json.loads(config.read_text()))
        # a resumed run may get a new budget
        if args.iterations is not None or args.steps is not None or args.minutes is not None:
            cfg.max_iterations = args.iterations
            cfg.max_env_steps = int(args.steps) if args.steps else None
            cfg.max_wall_s = args.minutes * 60.0 if args.minutes else None
        trainer = Trainer(cfg, run_dir, resume=True)
        print(f"resuming {run_dir} at iteration {trainer.iteration}, stage {trainer.curriculum.stage}")
    else:
        cfg = _train_config(args)
        stem = cfg.robot_source().stem  # a robot file's stem, not its path: the folder goes under --runs
        name = args.name or f"{stem}-{cfg.skill}-{cfg.curriculum.mode}-{time.strftime('%Y%m%d-%H%M%S')}"
        run_dir = Path(args.runs) / name
        if run_dir.exists() and any(run_dir.iterdir()):
            raise SpotterError(f"run folder {run_dir} exists; use --resume {run_dir} or another --name")
        trainer = Trainer(cfg, run_dir)
        print(f"run folder: {run_dir}")
    with _stop_on_signals(trainer):
        summary = trainer.train()
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2, default=str))
    print(json.dumps({k: v for k, v in summary.items() if k != "final_eval"}, default=str))
    if summary["stopped_early"]:
        print(f"stopped at iteration {summary['iterations']}; continue with: spotter train --resume {run_dir}")
        return 130
    return 0


@contextlib.contextmanager
def _stop_on_signals(trainer):
    """Ctrl-C or SIGTERM: the trainer finishes its iteration and checkpoints; a second Ctrl-C aborts at once."""

    def stop(signum, frame):
        trainer.request_stop()
        print("stopping after this iteration (Ctrl-C again to abort at once)", flush=True)
        signal.signal(signal.SIGINT, signal.default_int_handler)

    import threading

    if threading.current_thread() is not threading.main_thread():  # handlers can only be set from the main thread
        yield
        return
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _chosen_checkpoint(args: argparse.Namespace) -> str:
    """RUN as given, or with --best the run folder's best evaluated checkpoint (`checkpoint.best_checkpoint`)."""
    if not args.best:
        return args.run
    from spotter.evaluate import summary_line
    from spotter.train.checkpoint import best_checkpoint

    run = Path(args.run)
    if not (run / "checkpoints").is_dir():
        raise SpotterError(f"--best needs a run folder with checkpoints; {run} is not one")
    ckpt, periodic = best_checkpoint(run)
    said = f" (its periodic evaluation: {summary_line(periodic)})" if periodic else " (none evaluated is kept)"
    print(f"best evaluated checkpoint: {ckpt}{said}", file=sys.stderr)
    return str(ckpt)


def cmd_eval(args: argparse.Namespace) -> int:
    from spotter.evaluate import evaluate
    from spotter.train.trainer import meets_target

    from spotter.train.checkpoint import load_policy

    policy = load_policy(_chosen_checkpoint(args))
    robot, task, infos = policy.robot, policy.task, policy.infos
    command = args.command or policy.eval_command()
    try:
        result = evaluate(
            policy,
            robot,
            task,
            command,
            episodes=args.episodes,
            duration_s=args.duration,
            seed=args.seed,
            env_overrides={"robustness": robustness_from_args(args)},
            initial_noise_deg=args.init_noise,
        )
    except ValueError as err:
        raise SpotterError(str(err)) from None
    result["meets_target"] = meets_target(result)
    from spotter.robustness import summarize

    result["robustness"] = summarize(robustness_from_args(args))
    result["checkpoint_iteration"] = infos.get("curriculum", {}).get("state", {}).get("iteration")
    default_out = Path(args.run) / ("eval_best.json" if args.best else "eval.json")
    out = Path(args.out) if args.out else (default_out if Path(args.run).is_dir() else None)
    if out is not None:
        from spotter.files import atomic_write_text

        atomic_write_text(out, json.dumps(result, indent=2))
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print_result(result)
        if out is not None:
            print(f"wrote {out}")
    return 0


def print_result(result: dict) -> None:
    """An evaluation's figures, one per line, and the walk criteria it did not meet."""
    for k, v in result.items():
        if not isinstance(v, (list, dict)):
            print(f"{k:<24} {v:.4f}" if isinstance(v, float) else f"{k:<24} {v}")
    if "criteria" in result:
        print(f"{'criteria failed':<24} {', '.join(result['failed']) or 'none'}")


def cmd_plot(args: argparse.Namespace) -> int:
    from spotter.plot import plot_run

    paths = plot_run(Path(args.run))
    if args.torques:
        from spotter.plot import plot_run_torques

        paths += plot_run_torques(Path(args.run), args.command, args.duration, args.checkpoint)
    for path in paths:
        print(f"wrote {path}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from spotter.export import export_onnx

    path = export_onnx(_chosen_checkpoint(args), args.out)
    print(f"wrote {path}")
    return 0


def cmd_play(args: argparse.Namespace) -> int:
    from spotter.play import play

    result = play(
        args.policy,
        episodes=args.episodes,
        duration_s=args.duration,
        command=args.command,
        sim_dt=args.sim_dt,
        latency=args.latency,
        video=args.video,
        viewer=args.viewer,
        seed=args.seed,
    )
    if args.json:
        print(json.dumps(result, indent=2, default=float))
    else:
        print_result(result)
        if args.video:
            print(f"wrote {args.video}")
    return 0


def _add_best_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--best",
        action="store_true",
        help="a run folder's best evaluated checkpoint (its periodic unassisted evaluations: target met, then "
        "success, then fewer falls, then the later iteration) instead of its latest",
    )


def _add_episode_args(p: argparse.ArgumentParser, episodes: int) -> None:
    p.add_argument("--episodes", type=_positive(int), default=episodes)
    p.add_argument(
        "--duration", type=_positive(float), help="seconds per episode (default: 20 s of walking, a jump's episode)"
    )
    p.add_argument("--command", type=_command, help="walk: VX,VY,WZ (default: the run's evaluation command)")


def register(sub: argparse._SubParsersAction) -> None:
    from spotter.robot_args import add_robot_args

    p = sub.add_parser("train", help="train a skill with PPO (rsl-rl) and the assistive force curriculum")
    add_robot_args(p, default="kxr")
    p.add_argument("--skill", default="walk", help="skill to learn (default walk)")
    p.add_argument(
        "--keep-held-joints",
        action="store_true",
        help="simulate the joints the skill holds still instead of welding them (slower)",
    )
    p.add_argument(
        "--assist",
        choices=["learned", "pd", "none"],
        default="learned",
        help="learned assistive force (default), a scheduled PD hold, or none (plain PPO)",
    )
    p.add_argument(
        "--assist-points",
        choices=["shoulders", "hands", "pelvis_torso", "com"],
        help="where the two forces act (default shoulders; com: on the pelvis at the home centre of mass's height)",
    )
    p.add_argument(
        "--threshold",
        type=_fraction,
        default=0.10,
        help="Stage-3 switch: each force's batch mean under this share of m g (default 0.10)",
    )
    p.add_argument(
        "--assist-cap",
        choices=["scale", "clamp"],
        help="how the curriculum's cap limits the learned force: scale every force by it (default), or clamp each axis "
        "to it",
    )
    p.add_argument("--beta", type=_positive(float), help="each force bounded by beta m g (default 0.5)")
    p.add_argument(
        "--assist-horizontal",
        type=_share,
        help="bound of each force's horizontal components as a share of beta m g (default 0.3; 0: the spotter only "
        "lifts and cannot push the robot along)",
    )
    p.add_argument(
        "--assist-vertical",
        type=_share,
        help="bound of each force's vertical component as a share of beta m g (default 1; 0 with "
        "--assist-horizontal 1: the spotter only pushes the robot along, never holds it up)",
    )
    p.add_argument(
        "--assist-catch",
        type=_tilt_range,
        metavar="START,FULL",
        help="the spotter only catches: no help while the torso tilts under START degrees, full help from FULL "
        "(the fall is at 60), e.g. 15,35; default: help at any tilt",
    )
    p.add_argument(
        "--assist-release",
        type=_tilt,
        metavar="DEG",
        help="the spotter lets go of a lunge: an assisted episode ends as a fall once the torso tilts past DEG "
        "degrees (unassisted ones at 60); default: at 60 like the rest",
    )
    pd_gains = (  # the PD hold's settings, for --assist pd and for the learned spotter's --assist-prior pd
        (
            "--pd-lead",
            _positive(float, allow_zero=True),
            "GAIN",
            "also lead the robot at the commanded velocity, a pull of m x GAIN x the velocity error [1/s] (default: "
            "the skill's; walk 8, others 0: the hold only)",
        ),
        (
            "--pd-hold",
            _share,
            "SHARE",
            "the share of the height and tilt hold applied (default 1; 0 with --pd-lead: the spotter only drags the "
            "robot along at the command)",
        ),
        (
            "--pd-tilt",
            _positive(float, allow_zero=True),
            "GAIN",
            "the tilt push's gain (default 1; 0: the hold carries weight but leaves balance to the robot, best with "
            "--assist-points com)",
        ),
    )
    for flag, kind, metavar, text in pd_gains:
        p.add_argument(flag, type=kind, metavar=metavar, help="--assist pd or --assist-prior pd: " + text)
    p.add_argument(
        "--pd-tilt-roll",
        action=argparse.BooleanOptionalAction,
        help="--assist pd or --assist-prior pd: the tilt push rights the sideways lean only, leaving pitch (a forward "
        "lunge) to the robot (default: the skill's; walk yes, others no)",
    )
    p.add_argument(
        "--assist-prior",
        choices=["none", "pd"],
        help="the learned spotter's starting point: none (the outputs are the force) or pd (the outputs correct the "
        "scheduled PD hold, so zero outputs hold the robot and letting go is learned); default: the skill's, walk "
        "pd, others none",
    )
    p.add_argument(
        "--assist-roll-only",
        action="store_true",
        default=None,
        help="the spotter only rights roll: a vertical couple at the two points, no lift, no pitch moment",
    )
    p.add_argument(
        "--assist-init-support",
        type=float,
        help="each assist point's initial upward force over m g (default: the skill's; walk 0.25, jump 0.1, "
        "rotation jumps 0.17; 0: the spotter starts idle)",
    )
    _add_robustness_args(p, train=True)
    p.add_argument("--num-envs", type=_positive(int), default=128)
    p.add_argument(
        "--init-std",
        type=_positive(float),
        help="initial exploration noise of the joint actions (default: the skill's; walk 0.3, jumps 0.15)",
    )
    p.add_argument("--threads", type=int, default=0, help="simulation threads (0: every core this process may use)")
    p.add_argument("--iterations", type=_positive(int), help="budget: PPO iterations")
    p.add_argument("--steps", type=_positive(float), help="budget: environment steps (e.g. 2e7)")
    p.add_argument("--minutes", type=_positive(float), help="budget: wall time (default 30 when no budget given)")
    p.add_argument("--eval-every", type=int, default=50, help="iterations between unassisted evaluations (0: off)")
    p.add_argument("--eval-episodes", type=_positive(int), default=16)
    p.add_argument("--eval-command", type=_command, help="command for the periodic evaluations, e.g. 0.15,0,0")
    p.add_argument(
        "--reward",
        type=_name_number,
        action="append",
        default=[],
        metavar="TERM=WEIGHT",
        help="replace a reward term's weight (repeatable), e.g. step_air_time=0",
    )
    p.add_argument(
        "--curriculum",
        type=_name_number,
        action="append",
        default=[],
        metavar="SETTING=VALUE",
        help="replace a curriculum setting (repeatable), e.g. stage1_penalty=2 stage1_max_iterations=100",
    )
    p.add_argument(
        "--ppo",
        type=_name_number,
        action="append",
        default=[],
        metavar="SETTING=VALUE",
        help="replace a PPO setting (repeatable), e.g. entropy_coef=0 learning_rate=3e-4 (PPOConfig's fields)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--runs", default="runs", help="parent folder of run folders (default runs/)")
    p.add_argument("--name", help="run folder name (default ROBOT-SKILL-ASSIST-TIMESTAMP)")
    p.add_argument("--resume", metavar="RUN", help="continue a run folder from its latest checkpoint and stage")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("eval", help="evaluate a trained policy, always unassisted; table and JSON")
    p.add_argument("run", help="run folder or checkpoint file")
    _add_episode_args(p, episodes=32)
    p.add_argument("--seed", type=int, default=12345)
    p.add_argument(
        "--init-noise",
        type=float,
        default=1.0,
        metavar="DEG",
        help="N(0, DEG) on every joint at the start of each episode when no --obs-noise is given, so that episodes "
        "differ (default 1; 0: every episode the same)",
    )
    _add_robustness_args(p, train=False)
    p.add_argument("--out", help="JSON path (default RUN/eval.json for a run folder, RUN/eval_best.json with --best)")
    p.add_argument("--json", action="store_true", help="print the JSON instead of the table")
    _add_best_arg(p)
    p.set_defaults(func=cmd_eval)

    p = sub.add_parser("export", help="write an ONNX policy (joint outputs only) with its metadata")
    p.add_argument("run", help="run folder or checkpoint file")
    p.add_argument("--out", help="ONNX path (default RUN/policy.onnx)")
    _add_best_arg(p)
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("play", help="replay a policy in a fresh MuJoCo simulation through the ONNX runner")
    p.add_argument("policy", help="ONNX file, run folder or checkpoint")
    _add_episode_args(p, episodes=1)
    p.add_argument("--sim-dt", type=_positive(float), help="physics timestep [s] (sim-to-sim check)")
    p.add_argument("--latency", type=int, default=0, help="delay the targets by this many control steps")
    p.add_argument("--video", metavar="MP4", help="render the first episode offscreen to this MP4")
    p.add_argument("--viewer", action="store_true", help="open MuJoCo's interactive viewer (needs a display)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=cmd_play)

    p = sub.add_parser("plot", help="PNGs of the assistive-force trend and learning curves of a run")
    p.add_argument("run", help="run folder")
    p.add_argument(
        "--torques",
        action="store_true",
        help="also roll the latest policy out once, unassisted, and plot its joint torques per joint group",
    )
    p.add_argument("--command", type=_command, help="command of that episode (default: the run's evaluation one)")
    p.add_argument("--duration", type=_positive(float), help="seconds of that episode (default: the skill's)")
    p.add_argument("--checkpoint", help="the checkpoint to roll out (default: the run's latest)")
    p.set_defaults(func=cmd_plot)
