#!/usr/bin/env bash
# One-time (and idempotent, quick when done) set-up for a fresh Debian 12 machine, run as root:
#   1. apt: FreeCAD, Xvfb, ImageMagick and the Python packages FreeCAD's own Python needs;
#   2. a virtual environment at .venv with the package (editable) and its test extras;
#   3. the checkout linked into FreeCAD's user Mod folder as "Origami".
# Called by `make demo` and `make test`; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

APT_PKGS=(freecad xvfb xauth imagemagick python3-numpy python3-scipy python3-ezdxf python3-pytest
          python3-venv python3-pip openbox xdotool wmctrl x11-utils)
missing=()
for p in "${APT_PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing apt packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q >/dev/null
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi

# The venv: any python3 >= 3.9 with venv; prefer the default python3 on PATH.
PY=${PYTHON:-python3}
STAMP=.venv/.installed
if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import sys" 2>/dev/null; then
  echo "setup: creating .venv"
  rm -rf .venv
  "$PY" -m venv .venv
fi
if [ ! -f "$STAMP" ] || [ pyproject.toml -nt "$STAMP" ] || \
   ! .venv/bin/python -c "import numpy, scipy, ezdxf, pytest, freecad_origami" 2>/dev/null; then
  echo "setup: installing Python dependencies into .venv"
  mkdir -p test-output
  if ! { .venv/bin/python -m pip install -q --upgrade pip && \
         .venv/bin/python -m pip install -q -e ".[test,step]"; } > test-output/pip.log 2>&1; then
    cat test-output/pip.log; echo "setup: pip install failed"; exit 1
  fi
  touch "$STAMP"
fi

# Link the workbench into FreeCAD's user Mod folder (resolved by FreeCAD itself).
if [ -f tools/link_mod.py ] && command -v freecadcmd >/dev/null; then
  link=$(freecadcmd tools/link_mod.py 2>&1 | sed -n 's/^ORIGAMI_MOD_PATH=//p' | tail -n 1)
  case "$link" in
    */Mod/*) echo "setup: workbench linked at $link" ;;
    *) echo "setup: linking the workbench into FreeCAD's Mod folder failed: '$link'"; exit 1 ;;
  esac
fi
