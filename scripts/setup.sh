#!/usr/bin/env bash
# One-time (and idempotent, quick when done) set-up for a fresh Debian 12 machine, run as root:
#   1. apt: FreeCAD, Xvfb, ImageMagick and the Python packages FreeCAD's own Python needs;
#   2. a virtual environment at .venv with the package (editable) and its test extras;
#   3. the checkout linked into FreeCAD's user Mod folder as "Origami";
#   4. the node packages of the interop tier, in a cache outside the checkout.
# Called by `make demo` and `make test`; safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

APT_PKGS=(freecad xvfb xauth imagemagick python3-numpy python3-scipy python3-ezdxf python3-threadpoolctl python3-pytest
          python3-cvxopt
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
   ! .venv/bin/python -c "import numpy, scipy, ezdxf, threadpoolctl, cvxopt.cholmod, pytest, matplotlib, PIL, freecad_origami" 2>/dev/null; then
  echo "setup: installing Python dependencies into .venv"
  mkdir -p test-output
  if ! { .venv/bin/python -m pip install -q --upgrade pip && \
         .venv/bin/python -m pip install -q -e ".[test,step,render,cholmod]"; } > test-output/pip.log 2>&1; then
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

# 4. Node packages for the interop tier (Origami Simulator's importer under jsdom, the FOLD library,
#    Rabbit Ear), pinned by ../shared/tools/origami-simulator/package-lock.json and installed with
#    `npm ci --ignore-scripts` into a cache outside the checkout, keyed by the lock file's hash:
#    $ORIGAMI_NPM_CACHE (default /var/cache/freecad-origami)/npm-<hash>/node_modules.
#    tests/interop/conftest.py finds it the same way. Without node or the shared tools this step
#    only says so: the interop tier then skips, or fails with CI=true.
OS_TOOLS="${ORIGAMI_SHARED:-$ROOT/../shared}/tools/origami-simulator"
if [ ! -f "$OS_TOOLS/package-lock.json" ]; then
  echo "setup: $OS_TOOLS/package-lock.json not found: interop tier consumers not installed"
elif ! command -v npm >/dev/null || ! command -v node >/dev/null; then
  echo "setup: node/npm not found: interop tier consumers not installed"
else
  lock_hash=$(sha256sum "$OS_TOOLS/package-lock.json" | cut -c1-16)
  npm_root=${ORIGAMI_NPM_CACHE:-/var/cache/freecad-origami}
  npm_dir="$npm_root/npm-$lock_hash"
  if [ ! -f "$npm_dir/.installed" ]; then
    echo "setup: installing node packages into $npm_dir"
    mkdir -p "$npm_root" test-output
    tmp=$(mktemp -d "$npm_root/.npm-$lock_hash.XXXXXX")
    chmod 755 "$tmp"
    cp "$OS_TOOLS/package.json" "$OS_TOOLS/package-lock.json" "$tmp/"
    if ! (cd "$tmp" && npm ci --ignore-scripts --no-audit --no-fund --loglevel=error) \
         > test-output/npm.log 2>&1; then
      cat test-output/npm.log; rm -rf "$tmp"; echo "setup: npm ci failed"; exit 1
    fi
    touch "$tmp/.installed"
    # atomic: a concurrent set-up that finished first wins, ours is dropped
    if [ -f "$npm_dir/.installed" ]; then rm -rf "$tmp"; else rm -rf "$npm_dir"; mv "$tmp" "$npm_dir"; fi
  fi
fi
