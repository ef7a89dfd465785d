#!/usr/bin/env bash
# One command on a fresh machine: set up ./.venv and train the built-in default (kxr learns to walk with the
# assistive force curriculum). Extra arguments go to `spotter train` (e.g. --minutes 10; a --seed of yours wins).
# Seed 1: of the preset's seeds 0-2 the one that meets the gait with NumPy's AVX-512 kernels and with its AVX2 ones
# alike (a run's outcome follows them; 5 of those 6 runs met it; results/gait/README.md, "NumPy's kernels decide").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/spotter train walk/kxr --seed 1 "$@"
