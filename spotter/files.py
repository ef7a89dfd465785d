"""Reading user files with one-line errors; writing files (text, figures) atomically."""

from __future__ import annotations

import json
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
