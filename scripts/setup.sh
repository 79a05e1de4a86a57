#!/usr/bin/env bash
# Installs everything on a fresh Debian machine with Python 3.11 (system packages for headless
# rendering, a virtual environment with the project), then runs the main job on a built-in task.
set -euo pipefail
cd "$(dirname "$0")/.."

if command -v apt-get >/dev/null 2>&1; then
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends \
    libosmesa6 libegl1 libgl1 libglx-mesa0 libgles2 python3-venv >/dev/null
fi

python3 -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e '.[test]'

mkdir -p out
.venv/bin/assembly-cell tasks
.venv/bin/assembly-cell run stairs-1 --report out/stairs-1.json --video out/stairs-1.mp4 \
  --max-video-s 20
