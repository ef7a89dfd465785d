"""Reading user files with one-line errors; writing files (text, figures) atomically."""

from __future__ import annotations

import json
import os
from pathlib import Path

from spotter.errors import SpotterError


def read_json(path: str | Path, what: str) -> object:
    """Parse a JSON file; a missing file or malformed JSON is a SpotterError naming `what` and the path."""
    p = Path(path)
    if not p.is_file():
        raise SpotterError(f"{what} not found: {p}")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as err:
        raise SpotterError(f"malformed JSON in {p}: {err}") from None


def require_writable(path: str | Path, what: str, folder: bool = False) -> Path:
    """Check, before any work and writing nothing, that a file (`folder`: a folder) can be made at `path`: it is not
    a folder (a file), and its nearest existing ancestor is a writable folder (missing folders between are made when
    it is written). A SpotterError naming `what` (the flag) otherwise: a long run must not fail at its last write."""
    p = Path(path)
    if p.is_dir() != folder and p.exists():
        raise SpotterError(f"{what} {p}: is a {'file' if folder else 'folder'}, not a {'folder' if folder else 'file'}")
    ancestor = p if folder and p.is_dir() else p.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():  # a path under a file (is_dir and exists are False for what lies below it)
        raise SpotterError(f"{what} {p}: {ancestor} is a file, not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise SpotterError(f"{what} {p}: cannot write into {ancestor} (no permission or a read-only file system)")
    return p


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write through a temporary file beside `path` and rename it: readers never see half a file."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(p)
    return p


def save_figure(fig, path: Path) -> Path:
    """Write a matplotlib figure as a PNG (110 dpi, tight) through a temporary file beside `path`; close it."""
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    tmp.replace(path)
    return path


def atomic_torch_save(obj: dict, path: Path) -> None:
    """`torch.save` through a temporary file and a rename: a checkpoint is whole or absent, never cut short."""
    import torch  # here, so that the package's light tools do not load torch

    tmp = path.with_name(path.name + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def drop_rows_after(path: Path, iteration: int) -> int:
    """Remove the JSON lines of iterations after `iteration` (a run that died after its last checkpoint redoes
    them on resume, so they would appear twice); returns how many went."""
    if not path.is_file():
        return 0
    lines = path.read_text().splitlines()

    def keep(line: str) -> bool:
        try:
            return json.loads(line).get("iteration", 0) <= iteration
        except json.JSONDecodeError:  # a line cut short when the run died
            return False

    kept = [line for line in lines if line.strip() and keep(line)]
    if len(kept) < len(lines):
        atomic_write_text(path, "".join(line + "\n" for line in kept))
    return len(lines) - len(kept)
