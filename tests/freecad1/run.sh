#!/usr/bin/env bash
# Tier freecad1: the app and GUI tiers again, in Debian 13's FreeCAD 1.0.0 (a chroot).
#
#   tests/freecad1/run.sh          from any directory, as root (make test-freecad1)
#
# 1. scripts/freecad1-chroot.sh builds the Debian 13 chroot if it is missing (about 5 min and
#    2.6 GB the first time, outside the checkout; seconds once built). A missing chroot is
#    always built, never skipped (SKIP_FREECAD1=1 skips the tier, except with CI=true).
# 2. Inside it, with the checkout and shared/ bind-mounted at their own paths:
#    - addon: tests/freecad1/test_addon_manager.py (through tests/app/run.sh): FreeCAD 1.0's
#      own addonmanager_metadata.MetadataReader reads our package.xml, every Python
#      dependency it names is on the Addon Manager's allowed-packages list and importable,
#      and the Addon Manager's installer (copy method) installs a workbench that a new
#      freecadcmd loads;
#    - app, gui: tests/app/run.sh and tests/gui/run.sh with ORIGAMI_MOD_INSTALL=copy (the
#      workbench installed as the Addon Manager installs it: a copy of the repository in
#      the Mod folder, not a link).
#    Same strictness as on 0.20: any Traceback, a run where no test ran, a crash (non-zero
#    FreeCAD exit) fails.
# Output: test-output/freecad1/{addon,app,gui}/ (the parts' logs; gui/gui/*.png) and
# {addon,app,gui}.out (what they printed); the last line
# "freecad1: N passed, M failed" (N, M summed over the three parts).
set -u
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"
OUT="$ROOT/test-output/freecad1"
mkdir -p "$OUT"
T0=$(date +%s)

if [ "${SKIP_FREECAD1:-}" = "1" ] && [ "${CI:-}" != "true" ]; then
    echo "!!! freecad1 tier SKIPPED (SKIP_FREECAD1=1)" >&2
    echo "freecad1: 0 passed, 0 failed (skipped)"
    exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
    echo "!!! freecad1 tier: needs root (debootstrap, chroot, mount)" >&2
    echo "freecad1: 0 passed, 1 failed"
    exit 1
fi
if ! bash "$ROOT/scripts/freecad1-chroot.sh" build; then
    echo "!!! freecad1 tier: the Debian 13 chroot could not be built" >&2
    echo "freecad1: 0 passed, 1 failed"
    exit 1
fi
CHROOT=(bash "$ROOT/scripts/freecad1-chroot.sh" run)
echo "freecad1 tier: $("${CHROOT[@]}" sh -c 'dpkg-query -W -f="freecad \${Version}, " freecad; python3 -c "import sys, numpy, scipy; print(\"python\", sys.version.split()[0], \"numpy\", numpy.__version__, \"scipy\", scipy.__version__)"')"

PASSED=0
FAILED=0
STATUS=0
SUMMARY=()
part() {  # name prefix command...: run a part inside the chroot (its output in $OUT/name),
          # add up its last line "prefix: N passed, M failed"
    local name=$1 prefix=$2; shift 2
    local t; t=$(date +%s)
    echo "=== freecad1 / $name ==="
    mkdir -p "$OUT/$name"
    "${CHROOT[@]}" env ORIGAMI_TEST_OUTPUT="$OUT/$name" CI="${CI:-}" "$@" 2>&1 | tee "$OUT/$name.out"
    local rc=${PIPESTATUS[0]}
    local line; line="$(grep -E "^$prefix: [0-9]+ passed, [0-9]+ failed" "$OUT/$name.out" | tail -n 1)"
    local p f
    p="$(echo "$line" | grep -Eo '[0-9]+ passed' | grep -Eo '[0-9]+' || true)"
    f="$(echo "$line" | grep -Eo '[0-9]+ failed' | grep -Eo '[0-9]+' || true)"
    p=${p:-0}; f=${f:-0}
    if [ "$rc" -ne 0 ] || [ -z "$line" ] || [ "$p" -eq 0 ]; then
        [ "$f" -eq 0 ] && f=1
        STATUS=1; SUMMARY+=("$name: FAILED (exit $rc; ${line:-no summary line}) $(( $(date +%s) - t )) s")
    else
        SUMMARY+=("$name: ok ($line) $(( $(date +%s) - t )) s")
    fi
    PASSED=$(( PASSED + p )); FAILED=$(( FAILED + f ))
}

# the Addon Manager's reader, allow-list and installer (FreeCAD 1.0's own modules)
part addon app env ORIGAMI_APP_TESTS_DIR="$ROOT/tests/freecad1" bash tests/app/run.sh
# the app and GUI tiers with the workbench installed as a copy, as the Addon Manager does
part app app env ORIGAMI_MOD_INSTALL=copy bash tests/app/run.sh
part gui gui env ORIGAMI_MOD_INSTALL=copy bash tests/gui/run.sh

echo "=== freecad1 summary ($(( $(date +%s) - T0 )) s) ==="
printf '%s\n' "${SUMMARY[@]}"
echo "freecad1: $PASSED passed, $FAILED failed"
exit "$STATUS"
