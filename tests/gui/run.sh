#!/usr/bin/env bash
# Tier 3: the workbench in a real FreeCAD GUI under Xvfb.
#
#   tests/gui/run.sh            from any directory
#
# Starts   HOME=<temp> QTWEBENGINE_DISABLE_SANDBOX=1 xvfb-run -a -s "-screen 0 1280x1024x24" \
#              freecad tests/gui/gui_driver.py
# The driver runs tests/gui/test_gui.py with unittest and leaves with os._exit(0|1); FreeCAD's
# own exit status is captured inside the xvfb-run command (xvfb-run's may differ).
# HOME: a fresh temporary HOME per run (the Mod link is made inside it; the user's FreeCAD
# configuration is never touched); ORIGAMI_TEST_HOME=/dir uses that directory instead.
# ORIGAMI_GUI_TESTS="test_gui.TestWorkbench.test_3_example_miura_screenshot" runs a subset.
# ORIGAMI_GUI_TIMEOUT=seconds: the time limit of the run (default 900 s times the load per core
# at the start, between 1 and 4 times).
# ORIGAMI_MOD_INSTALL=copy installs a copy of the checkout in the Mod folder (as the Addon
# Manager does) instead of the link. FreeCAD's report view goes to freecad-gui.log
# (--log-file; FreeCAD 1.0 shows Python's stdout only there): a Traceback in it fails too.
# Requirements missing (freecad, xvfb-run): with CI=true always a failure; otherwise a
# failure too, unless SKIP_FREECAD=1 (then the tier is skipped with exit 0).
# Output (ORIGAMI_TEST_OUTPUT, default test-output): gui.log, screenshots in test-output/gui/ (miura.png, miura_folded.png,
# window.png, shaky_snub.png, drag_window.png, pattern_properties.png, ...); last line "gui: N passed, M failed".
# The driver runs test_gui (surfaces) and test_design_gui (design, solve, drag panel).
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
OUT="${ORIGAMI_TEST_OUTPUT:-$ROOT/test-output}"  # another folder for parallel runs
SHOTS="$OUT/gui"
LOG="$OUT/gui.log"
mkdir -p "$SHOTS"

FREECAD="${FREECAD:-$(command -v freecad || command -v FreeCAD || true)}"
FREECADCMD="${FREECADCMD:-$(command -v freecadcmd || command -v FreeCADCmd || true)}"
XVFB_RUN="$(command -v xvfb-run || true)"
MISSING=()
[ -z "$FREECAD" ] && MISSING+=("freecad (apt-get install -y freecad)")
[ -z "$XVFB_RUN" ] && MISSING+=("xvfb-run (apt-get install -y xvfb xauth)")
if [ "${#MISSING[@]}" -gt 0 ]; then
    echo "!!! gui tier: missing $(IFS=";"; echo "${MISSING[*]}")" >&2
    if [ "${CI:-}" = "true" ] || [ "${SKIP_FREECAD:-}" != "1" ]; then
        echo "gui: 0 passed, 1 failed"
        exit 1
    fi
    echo "!!! gui tier SKIPPED (SKIP_FREECAD=1)" >&2
    echo "gui: 0 passed, 0 failed (skipped)"
    exit 0
fi
command -v import >/dev/null || echo "note: ImageMagick 'import' not found; window.png is grabbed with Qt" >&2

if [ -n "${ORIGAMI_TEST_HOME:-}" ]; then
    export HOME="$ORIGAMI_TEST_HOME"
    CLEAN_HOME=""
else
    export HOME="$(mktemp -d -t origami-home-XXXXXX)"
    CLEAN_HOME="$HOME"
fi
trap '[ -n "$CLEAN_HOME" ] && rm -rf "$CLEAN_HOME"' EXIT

# the workbench into the Mod folder of *this* HOME: a link, or with ORIGAMI_MOD_INSTALL=copy a
# copy as the Addon Manager makes it. The path comes back in a file (FreeCAD 1.0 prints its
# banner after the script's output: no `tail -n 1`).
MODFILE="$(mktemp -t origami-modpath-XXXXXX)"
trap 'rm -f "$MODFILE"; [ -n "$CLEAN_HOME" ] && rm -rf "$CLEAN_HOME"' EXIT
{
    echo "== gui tier: $(date -u +%FT%TZ), HOME=$HOME, $FREECAD, install ${ORIGAMI_MOD_INSTALL:-link}"
    if [ -n "$FREECADCMD" ]; then
        ORIGAMI_MOD_PATH_FILE="$MODFILE" "$FREECADCMD" "$ROOT/tools/link_mod.py" 2>&1
    else
        ORIGAMI_MOD_PATH_FILE="$MODFILE" /usr/bin/python3 "$ROOT/tools/link_mod.py" 2>&1
    fi
} > "$LOG"
MODLINK="$(cat "$MODFILE" 2>/dev/null || true)"
if [ "${ORIGAMI_MOD_INSTALL:-link}" = "copy" ]; then
    [ -n "$MODLINK" ] && [ -d "$MODLINK" ] && [ ! -L "$MODLINK" ] || MODLINK_BAD=1
else
    [ -n "$MODLINK" ] && [ -L "$MODLINK" ] || MODLINK_BAD=1
fi
if [ -n "${MODLINK_BAD:-}" ]; then
    echo "!!! gui tier: tools/link_mod.py did not install the workbench in the Mod folder (got: '$MODLINK')" >&2
    cat "$LOG" >&2
    echo "gui: 0 passed, 1 failed"
    exit 1
fi
export ORIGAMI_MOD_PATH="$MODLINK"
# the shared/ folder beside the checkout, for tests that read its data (a copied install
# does not sit beside it)
if [ -z "${ORIGAMI_SHARED:-}" ] && [ -d "$ROOT/../shared" ]; then
    export ORIGAMI_SHARED="$(cd "$ROOT/../shared" && pwd)"
fi

rm -f "$SHOTS"/*.png
export ORIGAMI_GUI_TESTS_DIR="${ORIGAMI_GUI_TESTS_DIR:-$ROOT/tests/gui}" ORIGAMI_GUI_OUT="$SHOTS" ORIGAMI_NO_DIALOGS=1
export QTWEBENGINE_DISABLE_SANDBOX=1
set +e
# --log-file: what FreeCAD's report view shows (FreeCAD 1.0 sends Python's stdout there, not
# to the terminal: tracebacks of commands are only seen in this file), on 0.20 and 1.x
FCLOG="$OUT/freecad-gui.log"
rm -f "$FCLOG"
# the time limit of the whole run: ORIGAMI_GUI_TIMEOUT seconds, else 900 s scaled by the load
# at the start (the larger of the 1- and 5-minute load averages per core, at least 1), at
# most 4 x 900 s: on a machine loaded 8-fold (load 16 on 2 cores) the tests take several
# times their usual wall time, and a hung FreeCAD must still end
gui_timeout() {
    local cores load
    cores="$(nproc 2>/dev/null || echo 1)"
    load="$(cut -d' ' -f1,2 /proc/loadavg 2>/dev/null || echo "0 0")"
    awk -v c="$cores" -v l="$load" -v base=900 -v most=4 'BEGIN {
        split(l, a, " "); x = (a[1] > a[2] ? a[1] : a[2]) / (c > 0 ? c : 1)
        if (x < 1) x = 1; if (x > most) x = most; printf "%d\n", base * x }'
}
GUI_TIMEOUT="${ORIGAMI_GUI_TIMEOUT:-$(gui_timeout)}"
echo "== gui tier: time limit ${GUI_TIMEOUT} s (load $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null), $(nproc 2>/dev/null) cores)" >> "$LOG"
timeout "$GUI_TIMEOUT" "$XVFB_RUN" -a -s "-screen 0 1280x1024x24" \
    sh -c '"$0" "$1" --log-file "$2"; echo "FREECAD_EXIT=$?"' "$FREECAD" "$ROOT/tests/gui/gui_driver.py" \
    "$FCLOG" >> "$LOG" 2>&1
XRC=$?
set -e

RC="$(grep -Eo '^FREECAD_EXIT=[0-9]+' "$LOG" | tail -n 1 | cut -d= -f2)"
RAN="$(grep -Eo '^Ran [0-9]+ tests?' "$LOG" | tail -n 1 | grep -Eo '[0-9]+' || true)"
RAN="${RAN:-0}"
LASTFAIL="$(grep -Eo '^FAILED \(.*\)' "$LOG" | tail -n 1)"
FAILURES="$(echo "$LASTFAIL" | grep -Eo 'failures=[0-9]+' | grep -Eo '[0-9]+' || true)"
ERRORS="$(echo "$LASTFAIL" | grep -Eo 'errors=[0-9]+' | grep -Eo '[0-9]+' || true)"
FAILED=$(( ${FAILURES:-0} + ${ERRORS:-0} ))
PASSED=$(( RAN - FAILED ))
STATUS=0
REASONS=()
if [ -z "$RC" ]; then STATUS=1; REASONS+=("FreeCAD did not finish within $GUI_TIMEOUT s (xvfb-run/timeout exit $XRC; ORIGAMI_GUI_TIMEOUT sets the limit)")
elif [ "$RC" -ne 0 ]; then STATUS=1; REASONS+=("freecad exit code $RC"); fi
if grep -q "Traceback" "$LOG"; then STATUS=1; REASONS+=("a Traceback in the output"); fi
if [ -f "$FCLOG" ] && grep -q "Traceback" "$FCLOG"; then
    STATUS=1; REASONS+=("a Traceback in FreeCAD's report log ($FCLOG)")
    grep -B2 -A12 "Traceback" "$FCLOG" | head -n 60 >&2
fi
if [ "$RAN" -le 0 ]; then STATUS=1; REASONS+=("no test ran"); fi
if [ "$FAILED" -gt 0 ]; then STATUS=1; fi
if ! grep -Eq '^OK( \(.*\))?$' "$LOG"; then STATUS=1; REASONS+=("no unittest OK line"); fi
for png in miura.png window.png shaky_snub.png drag_window.png pattern_properties.png fit_design.png; do
    if [ ! -s "$SHOTS/$png" ] && [ -z "${ORIGAMI_GUI_TESTS:-}" ]; then
        STATUS=1; REASONS+=("$png missing")
    fi
done

sed -n '/^test_/,$p' "$LOG" | grep -Ev '^\s*$' | tail -n 60
if [ "$STATUS" -ne 0 ]; then
    echo "!!! gui tier FAILED: $(IFS=";"; echo "${REASONS[*]:-test failures}") (log: $LOG)" >&2
    [ "$FAILED" -eq 0 ] && FAILED=1 && PASSED=$(( RAN > 0 ? RAN - 1 : 0 ))
fi
echo "gui: $PASSED passed, $FAILED failed"
exit "$STATUS"
