"""`spotter export`: an ONNX policy (joint outputs only) with the metadata a robot needs to run it."""

from __future__ import annotations

import argparse

from spotter.cli.args import add_best_arg, chosen_checkpoint


def cmd_export(args: argparse.Namespace) -> int:
    from spotter.export import export_onnx
    from spotter.files import require_writable

    if args.out:  # the default lands beside the checkpoint
        require_writable(args.out, "--out")
    print(f"wrote {export_onnx(chosen_checkpoint(args), args.out)}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="write an ONNX policy (joint outputs only) with its metadata")
    p.add_argument("run", help="run folder or checkpoint file")
    p.add_argument("--out", help="ONNX path (default RUN/policy.onnx)")
    add_best_arg(p)
    p.set_defaults(func=cmd_export)
