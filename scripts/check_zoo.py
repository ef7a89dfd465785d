"""Evaluate each model-zoo policy again as its `eval.json` was made (`spotter eval CHECKPOINT --episodes N --json`,
N and the command as that file records them) and say whether its headline figures are the same: the claim
"every committed policy still evaluates to its recorded numbers". Exit 1 if one differs.

    python scripts/check_zoo.py                 # every zoo/*/ folder with a checkpoint
    python scripts/check_zoo.py jump-kxr        # one
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURES = (
    "fall_rate",
    "success_rate",
    "speed_mean",
    "steps_per_s",
    "foot_slip_m_per_s",
    "swing_clearance_m",
    "apex_rise_mean_m",
    "flights_mean",
    "landed_yaw_error_deg",
)


def differences(folder: Path) -> dict[str, tuple]:
    """{figure: (recorded, now)} for the figures of `folder/eval.json` that a new evaluation does not reproduce."""
    recorded = json.loads((folder / "eval.json").read_text())
    command = ",".join(str(c) for c in recorded["command"])
    args = ["eval", str(folder / "checkpoint.pt"), "--episodes", str(recorded["episodes"]), "--json"]
    out = subprocess.run(
        [sys.executable, "-m", "spotter.cli", *args, "--command", command], capture_output=True, text=True, cwd=ROOT
    )
    if out.returncode:
        raise SystemExit(f"{folder.name}: {out.stderr.strip().splitlines()[-1]}")
    now = json.loads(out.stdout)
    return {
        k: (recorded[k], now.get(k))
        for k in FIGURES
        if recorded.get(k) is not None and not math.isclose(now.get(k) or 0.0, recorded[k], rel_tol=1e-6, abs_tol=1e-9)
    }


def main(names: list[str]) -> int:
    folders = [ROOT / "zoo" / n for n in names] or sorted(p.parent for p in (ROOT / "zoo").glob("*/checkpoint.pt"))
    failed = 0
    for folder in folders:
        diff = differences(folder)
        failed += bool(diff)
        print(f"{folder.name}: {'the same' if not diff else diff}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
