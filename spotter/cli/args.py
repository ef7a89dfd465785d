"""Argument types and argument groups the commands share: each checks its value's meaning at parse time, so a bad
value is a one-line usage error (exit code 2) before anything runs."""

from __future__ import annotations

import argparse
import math
import sys

MAX_SEED = 2**32 - 1  # NumPy's legacy seeding (the trainer's np.random.seed) takes no more; RunConfig.seed's bound
MAX_ENVS = 2**31 - 1  # MuJoCo's batch and Warp count simulations in a C int


def positive(kind, allow_zero: bool = False, at_most: float | None = None):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        if not (value > 0 or (allow_zero and value == 0)) or (kind is float and not math.isfinite(value)):
            raise argparse.ArgumentTypeError(f"must be {'>= 0' if allow_zero else 'positive'}, got {text}")
        if at_most is not None and value > at_most:
            raise argparse.ArgumentTypeError(f"must be at most {at_most}, got {text}")
        return value

    return parse


def seed(text: str) -> int:
    """A seed: a whole number from 0 to MAX_SEED (a larger one overflows NumPy's and torch's seeding)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a whole number, got {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"a seed is from 0 to {MAX_SEED} (2**32 - 1), got {text}")
    return value


def run_name(text: str) -> str:
    """--name: one folder name, so that the run lands inside --runs (no path, no '..', nothing absolute)."""
    if not text or text in (".", "..") or "/" in text or "\\" in text or not text.isprintable():
        raise argparse.ArgumentTypeError(
            f"a run name is one folder name inside --runs, without / or '..'; got {text!r}"
        )
    return text


def warn(message: str) -> None:
    """A one-line warning on stderr: the command goes on (a value clamped or outside what was trained)."""
    print(f"spotter: warning: {message}", file=sys.stderr)


def non_negative_int(text: str) -> int:
    return positive(int, allow_zero=True)(text)


def finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return value


def command(text: str) -> tuple[float, ...]:
    """A skill command: comma-separated finite numbers (walk: VX,VY,WZ)."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a command is comma-separated numbers, e.g. 0.15,0,0; got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"a command's values must be finite numbers, got {text!r}")
    return values


def add_robustness_args(p: argparse.ArgumentParser) -> None:
    """The evaluation's robustness switches (`spotter eval`); training sets them in the config (--robust, --set)."""
    what = "evaluate under"
    p.add_argument(
        "--robust", action="store_true", help=f"{what} observation noise, pushes and domain randomisation (the seed's)"
    )
    p.add_argument(
        "--obs-noise",
        type=positive(float, allow_zero=True),
        metavar="LEVEL",
        help=f"{what} observation and initial-state noise, scaled by LEVEL (1: joints 3 deg, Euler angles 3 deg, "
        "gyro 5 deg/s, initial joints 4 deg)",
    )
    p.add_argument(
        "--pushes",
        action="store_true",
        help=f"{what} random pushes of 15 %% of the weight on the centre of gravity and both hands, 1.0 s apart on "
        "average",
    )
    p.add_argument(
        "--randomize",
        action="store_true",
        help=f"{what} domain randomisation (friction, masses, CoM, damping, friction loss, armature, gains, motor "
        "strength, latency)",
    )
    add_params_arg(p)


def add_params_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--params",
        metavar="JSON",
        help="parameter file (spotter calibrate): the simulator's values, or with --randomize/--robust the centres "
        "of the randomisation ranges",
    )


def robustness_from_args(args: argparse.Namespace):
    """--robust (everything, the seed's figures) or the single switches --obs-noise, --pushes, --randomize, with a
    --params file's values as the simulator's (or, randomised, as the ranges' centres)."""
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


def add_best_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--best",
        action="store_true",
        help="a run folder's best evaluated checkpoint (its periodic unassisted evaluations: target met, then "
        "success, then fewer falls, then the later iteration) instead of its latest",
    )


def add_heading_gain_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--heading-gain",
        type=positive(float, allow_zero=True),
        metavar="PER_S",
        help="walk: the heading hold's gain on the yaw-rate command (default: the policy's, 0.5 since the hold; 0: "
        "none; older policies have none)",
    )


def add_episode_args(p: argparse.ArgumentParser, episodes: int) -> None:
    p.add_argument("--episodes", type=positive(int), default=episodes)
    p.add_argument(
        "--duration", type=positive(float), help="seconds per episode (default: 20 s of walking, a jump's episode)"
    )
    p.add_argument(
        "--command",
        type=command,
        help="walk: VX,VY,WZ (default: the run's evaluation command); a value outside the trained range runs with a "
        "warning, one past it by more than the range's width is refused",
    )


def chosen_checkpoint(args: argparse.Namespace) -> str:
    """RUN as given (a run folder checked first, `check_run_folder`), or with --best the run folder's best evaluated
    checkpoint (`checkpoint.best_checkpoint`)."""
    from pathlib import Path

    from spotter.errors import SpotterError
    from spotter.train.checkpoint import best_checkpoint, check_run_folder

    run = Path(args.run)
    if not args.best:
        if run.is_dir():
            check_run_folder(run)
        return args.run
    from spotter.evaluate import summary_line

    if not (run / "checkpoints").is_dir():
        raise SpotterError(f"--best needs a run folder with checkpoints; {run} is not one")
    folder = check_run_folder(run)
    evals = run / "evals.jsonl"
    if not evals.is_file() or not evals.read_text().strip():  # nothing to pick from: its latest is not "best"
        raise SpotterError(
            f"--best: {run} has no periodic evaluations to pick from (eval.every = {folder.config.eval.every}); "
            "without --best its latest checkpoint is used"
        )
    ckpt, periodic = best_checkpoint(run)
    said = f" (its periodic evaluation: {summary_line(periodic)})" if periodic else " (none evaluated is kept)"
    print(f"best evaluated checkpoint: {ckpt}{said}", file=sys.stderr)
    return str(ckpt)


def check_command(
    command: tuple[float, ...], skill: str, names: list[str], low: list[float], high: list[float]
) -> tuple[float, ...]:
    """--command against the range the policy was trained on: a value past it by more than the range's width (at
    least 0.05) is a SpotterError, since the policy never saw anything near it and its figures would mean nothing;
    one outside the range within that margin runs, with a warning (e.g. 0 m/s to see a walk stand)."""
    from spotter.errors import SpotterError

    if len(command) != len(names):
        raise SpotterError(f"{skill} takes {len(names)} command values ({', '.join(names)}), got {len(command)}")
    rows = [(name, value, lo, hi, max(hi - lo, 0.05)) for name, value, lo, hi in zip(names, command, low, high)]
    for name, value, lo, hi, margin in rows:  # every value checked before any warning: an error is the one line
        if not lo - margin <= value <= hi + margin:
            raise SpotterError(
                f"--command: {name} {value:g} is far outside the range {lo:g} to {hi:g} the policy was trained on "
                f"(at most {margin:g} past it)"
            )
    for name, value, lo, hi, _ in rows:
        if not lo <= value <= hi:
            warn(f"--command: {name} {value:g} is outside the range {lo:g} to {hi:g} the policy was trained on")
    return command


def print_result(result: dict) -> None:
    """An evaluation's figures, one per line, and the walk criteria it did not meet."""
    for k, v in result.items():
        if not isinstance(v, (list, dict)):
            print(f"{k:<24} {v:.4f}" if isinstance(v, float) else f"{k:<24} {v}")
    if "criteria" in result:
        print(f"{'criteria failed':<24} {', '.join(result['failed']) or 'none'}")
