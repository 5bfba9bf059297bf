#!/usr/bin/env bash
# Tier 2: the FreeCAD document-object layer, headless (freecadcmd).
#
#   tests/app/run.sh            from any directory
#
# HOME: a fresh temporary HOME per run (so the run never reads or changes the user's FreeCAD
# configuration, and the Mod link is made inside it); set ORIGAMI_TEST_HOME=/some/dir to
# use that directory instead (e.g. your real $HOME to test your own set-up).
# Requirements missing (freecadcmd): with CI=true always a failure; otherwise a failure
# too, unless SKIP_FREECAD=1 (then the tier is skipped with exit 0).
# ORIGAMI_APP_TESTS=test_app.TestSurfaceObject runs a subset (unittest names, space separated;
# default: test_app, then every other tests/app/test_*.py module; one freecadcmd run per name,
# `freecadcmd tests/app/runner.py`). ORIGAMI_MOD_INSTALL=copy installs a copy of the checkout
# in the Mod folder (as the Addon Manager does) instead of the link; ORIGAMI_APP_TESTS_DIR=dir
# takes the test modules from another folder (tests/freecad1).
# Output (ORIGAMI_TEST_OUTPUT, default test-output): app.log; last line "app: N passed, M failed".
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
OUT="${ORIGAMI_TEST_OUTPUT:-$ROOT/test-output}"  # another folder for parallel runs
LOG="$OUT/app.log"
mkdir -p "$OUT"

FREECADCMD="${FREECADCMD:-$(command -v freecadcmd || command -v FreeCADCmd || true)}"
if [ -z "$FREECADCMD" ]; then
    echo "!!! app tier: freecadcmd not found (apt-get install -y freecad)" >&2
    if [ "${CI:-}" = "true" ] || [ "${SKIP_FREECAD:-}" != "1" ]; then
        echo "app: 0 passed, 1 failed"
        exit 1
    fi
    echo "!!! app tier SKIPPED (SKIP_FREECAD=1)" >&2
    echo "app: 0 passed, 0 failed (skipped)"
    exit 0
fi

if [ -n "${ORIGAMI_TEST_HOME:-}" ]; then
    export HOME="$ORIGAMI_TEST_HOME"
    CLEAN_HOME=""
else
    export HOME="$(mktemp -d -t origami-home-XXXXXX)"
    CLEAN_HOME="$HOME"
fi
MODFILE="$(mktemp -t origami-modpath-XXXXXX)"
trap 'rm -f "$MODFILE"; [ -n "$CLEAN_HOME" ] && rm -rf "$CLEAN_HOME"' EXIT

# the checkout goes into the Mod folder of *this* HOME (FreeCAD resolves the folder): a link,
# or with ORIGAMI_MOD_INSTALL=copy a copy as the Addon Manager makes it. The path comes back
# in a file (FreeCAD 1.0 prints its banner after the script's output: no `tail -n 1`).
{
    echo "== app tier: $(date -u +%FT%TZ), HOME=$HOME, $FREECADCMD, install ${ORIGAMI_MOD_INSTALL:-link}"
    ORIGAMI_MOD_PATH_FILE="$MODFILE" "$FREECADCMD" "$ROOT/tools/link_mod.py" 2>&1
} > "$LOG"
MODLINK="$(cat "$MODFILE" 2>/dev/null || true)"
if [ "${ORIGAMI_MOD_INSTALL:-link}" = "copy" ]; then
    [ -n "$MODLINK" ] && [ -d "$MODLINK" ] && [ ! -L "$MODLINK" ] || MODLINK_BAD=1
else
    [ -n "$MODLINK" ] && [ -L "$MODLINK" ] || MODLINK_BAD=1
fi
if [ -n "${MODLINK_BAD:-}" ]; then
    echo "!!! app tier: tools/link_mod.py did not install the workbench in the Mod folder (got: '$MODLINK')" >&2
    cat "$LOG" >&2
    echo "app: 0 passed, 1 failed"
    exit 1
fi
export ORIGAMI_MOD_PATH="$MODLINK"
# the shared/ folder beside the checkout, for tests that read its data (a copied install
# does not sit beside it)
if [ -z "${ORIGAMI_SHARED:-}" ] && [ -d "$ROOT/../shared" ]; then
    export ORIGAMI_SHARED="$(cd "$ROOT/../shared" && pwd)"
fi

# one freecadcmd run per name, through tests/app/runner.py (it puts tests/app on sys.path:
# no PYTHONPATH, no -t, the same on FreeCAD 0.20 and 1.x)
set +e
RC=0
NRUNS=0
TESTS_DIR="${ORIGAMI_APP_TESTS_DIR:-$ROOT/tests/app}"  # tests/freecad1 for the Addon Manager check
DEFAULT_TESTS="$(cd "$TESTS_DIR" && ls test_*.py | sed 's/\.py$//' | sort | awk '$0 == "test_app" {print; next} {r = r " " $0} END {print r}' | tr '\n' ' ')"
for T in ${ORIGAMI_APP_TESTS:-$DEFAULT_TESTS}; do
    NRUNS=$(( NRUNS + 1 ))
    echo "== freecadcmd: $T" >> "$LOG"
    ORIGAMI_APP_TESTS="$T" ORIGAMI_APP_TESTS_DIR="$TESTS_DIR" \
        "$FREECADCMD" "$ROOT/tests/app/runner.py" >> "$LOG" 2>&1 || RC=$?
done
set -e

# totals over all runs
total() { grep -Eo "$1" | grep -Eo '[0-9]+' | awk '{s += $1} END {print s + 0}'; }
RAN="$(grep -Eo '^Ran [0-9]+ tests?' "$LOG" | total '[0-9]+')"
FAILURES="$(grep -E '^FAILED \(.*\)' "$LOG" | total 'failures=[0-9]+')"
ERRORS="$(grep -E '^FAILED \(.*\)' "$LOG" | total 'errors=[0-9]+')"
FAILED=$(( ${FAILURES:-0} + ${ERRORS:-0} ))
PASSED=$(( RAN - FAILED ))
STATUS=0
REASONS=()
if [ "$RC" -ne 0 ]; then STATUS=1; REASONS+=("freecadcmd exit code $RC"); fi
if grep -q "Traceback" "$LOG"; then STATUS=1; REASONS+=("a Traceback in the output"); fi
if [ "$RAN" -le 0 ]; then STATUS=1; REASONS+=("no test ran"); fi
if [ "$FAILED" -gt 0 ]; then STATUS=1; fi
if [ "$(grep -Ec '^OK( \(.*\))?$' "$LOG")" -lt "$NRUNS" ]; then STATUS=1; REASONS+=("a run without a unittest OK line"); fi

# show the unittest report (the part after the banner)
sed -n '/^test_/,$p' "$LOG" | grep -Ev '^\s*$' | tail -n 60
if [ "$STATUS" -ne 0 ]; then
    echo "!!! app tier FAILED: $(IFS=";"; echo "${REASONS[*]:-test failures}") (log: $LOG)" >&2
    [ "$FAILED" -eq 0 ] && FAILED=1 && PASSED=$(( RAN > 0 ? RAN - 1 : 0 ))
fi
echo "app: $PASSED passed, $FAILED failed"
exit "$STATUS"
