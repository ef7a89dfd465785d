#!/usr/bin/env bash
# Set up Spotter in ./.venv: CPU PyTorch (pinned: an open range pulls a CUDA build of several GB), the package
# and its test tools. Offscreen rendering needs Debian's libosmesa6 (installed here when run as root).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1 && ! ldconfig -p | grep -q libOSMesa; then
  (apt-get update -qq && apt-get install -y -qq libosmesa6 >/dev/null) || echo "note: libosmesa6 not installed; rendering is unavailable"
fi
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q "torch==2.13.0"
.venv/bin/python -m pip install -q -e ".[test]"
echo "Spotter is set up in .venv (activate with: source .venv/bin/activate)"
