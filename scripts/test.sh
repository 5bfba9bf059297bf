#!/usr/bin/env bash
# All test tiers; exits non-zero if any tier fails or runs no test.
#   core (venv: current numpy/scipy), core-system (Debian's Python: numpy 1.24 / scipy 1.10, the
#   versions FreeCAD embeds), fuzz (venv only: 10,000 seeded mutations of the real files through
#   the readers and writers, tests/fuzz), interop (the demo's and export's files opened by Origami
#   Simulator's importer, the FOLD library, Rabbit Ear, ezdxf and cadquery: tests/interop),
#   app (freecadcmd headless), gui (FreeCAD under Xvfb), freecad1 (app and GUI again in
#   FreeCAD 1.0.0: a Debian 13 chroot, built when missing).
# Usage: scripts/test.sh [TIER ...]   (default: every tier; e.g. `scripts/test.sh fuzz`)
set -uo pipefail
cd "$(dirname "$0")/.."
mkdir -p test-output
status=0
summary=()

run_pytest() {  # name python
  local name=$1 py=$2
  echo "=== tier $name: $($py -c 'import sys, numpy, scipy; from freecad_origami.core import sparse_spd as s; print("python", sys.version.split()[0], "numpy", numpy.__version__, "scipy", scipy.__version__, "sparse SPD back end", s.backend())') ==="
  $py -m pytest tests/core -q -p no:cacheprovider 2>&1 | tee "test-output/$name.log"
  local rc=${PIPESTATUS[0]}
  # pytest exit 5 = no tests collected: a failure here
  if [ "$rc" -ne 0 ]; then status=1; summary+=("$name: FAILED (pytest exit $rc)"); else summary+=("$name: ok"); fi
}

tiers=("$@")
[ ${#tiers[@]} -eq 0 ] && tiers=(core core-system fuzz interop app gui freecad1)
wants() { local t; for t in "${tiers[@]}"; do [ "$t" = "$1" ] && return 0; done; return 1; }

wants core && run_pytest core .venv/bin/python
# core-system runs the SuperLU back end of the sparse factor (core/sparse_spd.py), core the
# CHOLMOD one where cvxopt is installed: both stay covered end to end (the back-end tests
# themselves compare the two in either tier)
wants core-system && run_pytest core-system "env ORIGAMI_SPD_BACKEND=superlu /usr/bin/python3"

if wants fuzz; then
  echo "=== tier fuzz: ${ORIGAMI_FUZZ_CASES:-10000} mutated files ==="
  .venv/bin/python -m pytest tests/fuzz -q -s -p no:cacheprovider 2>&1 | tee test-output/fuzz.log
  rc=${PIPESTATUS[0]}
  if [ "$rc" -ne 0 ]; then status=1; summary+=("fuzz: FAILED (pytest exit $rc)"); else summary+=("fuzz: ok"); fi
fi

if wants interop; then
  echo "=== tier interop ==="
  .venv/bin/python -m pytest tests/interop -q -p no:cacheprovider 2>&1 | tee test-output/interop.log
  rc=${PIPESTATUS[0]}
  if [ "$rc" -ne 0 ]; then status=1; summary+=("interop: FAILED (pytest exit $rc)"); else summary+=("interop: ok"); fi
fi

for tier in app gui freecad1; do
  wants "$tier" || continue
  echo "=== tier $tier ==="
  if [ ! -f "tests/$tier/run.sh" ]; then
    echo "tier $tier: tests/$tier/run.sh is missing"; status=1; summary+=("$tier: MISSING"); continue
  fi
  bash "tests/$tier/run.sh"
  rc=$?
  if [ "$rc" -ne 0 ]; then status=1; summary+=("$tier: FAILED (exit $rc)"); else summary+=("$tier: ok"); fi
done


echo "=== summary ==="
printf '%s\n' "${summary[@]}"
exit $status
