"""Largest relative difference of the training figures (metrics.jsonl) per iteration, and the first figure that
differs at all, between a run under NumPy's AVX-512 kernels (-nat) and the same under its AVX2 ones (-avx2)."""

import json
import sys
from pathlib import Path

HERE = Path(__file__).parent
for name in sys.argv[1:] or ("jump-kxr", "spin_jump-kxr", "jump-atlas"):
    runs = [[json.loads(line) for line in open(HERE / f"{name}-{kind}" / "metrics.jsonl")] for kind in ("nat", "avx2")]
    first, largest = None, 0.0
    for a, b in zip(*runs):
        for key, value in a.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or "Perf" in key or "time" in key or key == "wall_s":
                continue
            rel = abs(value - b[key]) / (abs(value) + abs(b[key]) + 1e-300)
            if rel and first is None:
                first = (a["iteration"], key, value, b[key])
            largest = max(largest, rel)
    print(f"{name}: {len(runs[0])} iterations, largest relative difference {largest:.1e}, first difference {first}")
