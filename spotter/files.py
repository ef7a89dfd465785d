"""Reading user files with one-line errors."""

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
