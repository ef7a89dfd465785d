#!/usr/bin/env bash
# One command on a fresh machine: set up ./.venv and train the built-in default (kxr learns to walk with the
# assistive force curriculum, seed 0: the committed zoo/walk-kxr/). Extra arguments go to `spotter train`
# (e.g. --minutes 10 or --seed 1).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/spotter train walk/kxr "$@"
