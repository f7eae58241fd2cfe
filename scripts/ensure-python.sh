#!/usr/bin/env bash
# The Python package's build and test tools in .venv/ (maturin, numpy, pytest), made once:
# installs python3 and its venv module (Debian: python3-venv) when they are absent. Needs
# root (or sudo) only when it installs.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -x .venv/bin/maturin ] && [ -x .venv/bin/pytest ]; then
  exit 0
fi
if ! python3 -c 'import venv, ensurepip' 2>/dev/null; then
  echo "no python3 with venv: installing python3-venv" >&2
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3 python3-venv >/dev/null
fi
python3 -m venv .venv
.venv/bin/pip install -q --upgrade pip
.venv/bin/pip install -q "maturin>=1.16,<2" "numpy>=1.21" "pytest>=7"
