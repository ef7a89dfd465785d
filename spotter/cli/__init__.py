"""The `spotter` command: one module per subcommand (parse, call the library, print). Every subcommand has --help;
a user error prints one line and exits with code 2."""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

from spotter.errors import SpotterError


class Parser(argparse.ArgumentParser):
    """argparse's parser with its usage errors on one line, as every other user error (its subcommands' parsers are
    of this class too): the usage block of `spotter train` runs to a dozen lines above the one that matters."""

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("spotter").strip()
        where = f"{command}: " if command else ""
        self.exit(2, f"spotter: error: {where}{message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    from spotter.cli import baseline, bench, calibrate, evaluate, experiment, export, play, plot, robots, train

    parser = Parser(
        prog="spotter",
        description="Reference-free bipedal motor skills with learned assistive force curricula (MuJoCo + rsl-rl).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (robots, bench, train, evaluate, play, export, plot, baseline, calibrate, experiment):
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except SpotterError as err:
        print(f"spotter: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into head and the like
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("spotter: interrupted", file=sys.stderr)
        return 130
