#!/usr/bin/env bash
# Set up Spotter in ./.venv: CPU PyTorch (pinned: an open range pulls a CUDA build of several GB), the package
# and its test tools. `--gpu` also installs the MuJoCo Warp backend (`spotter[gpu]`: mujoco-warp, warp-lang;
# it runs on Warp's cpu device too). Offscreen rendering needs Debian's libosmesa6 (installed here when run as
# root). pip runs quietly: its errors still print.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
EXTRAS="test"
for arg in "$@"; do
  case "$arg" in
    --gpu) EXTRAS="test,gpu" ;;
    *) echo "usage: bash scripts/setup.sh [--gpu]" >&2; exit 2 ;;
  esac
done
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1 && ! ldconfig -p | grep -q libOSMesa; then
  (apt-get update -qq && apt-get install -y -qq libosmesa6 >/dev/null) || echo "note: libosmesa6 not installed; rendering is unavailable"
fi
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -qq --upgrade pip
.venv/bin/python -m pip install -qq "torch==2.13.0"
.venv/bin/python -m pip install -qq -e ".[$EXTRAS]"
echo "Spotter is set up in .venv ($EXTRAS; activate with: source .venv/bin/activate)"
