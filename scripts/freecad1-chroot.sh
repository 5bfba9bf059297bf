#!/usr/bin/env bash
# FreeCAD 1.0.0 as a tested target: a Debian 13 "trixie" chroot with Debian's FreeCAD 1.0.0.
#
#   scripts/freecad1-chroot.sh                  build (or check) the chroot; idempotent,
#                                               a few seconds once built
#   scripts/freecad1-chroot.sh run CMD [ARG..]  run CMD inside it, as root, in the checkout
#
# Where: $ORIGAMI_TRIXIE_ROOT, default /var/cache/freecad-origami/trixie (OUTSIDE the checkout;
# about 2.3 GB). Built with `debootstrap --variant=minbase trixie DIR MIRROR`, MIRROR being the
# Debian mirror this machine's own apt sources use (/etc/apt/sources.list or
# /etc/apt/sources.list.d/*.sources; override with ORIGAMI_DEBIAN_MIRROR=URL).
# `run` works in a private mount namespace (unshare -m): /proc, /sys, /dev (+ /dev/pts,
# /dev/shm), the checkout and the shared/ folder beside it are mounted at the same paths inside,
# and every mount goes away with the namespace when CMD ends, whatever way it ends.
# A stamp (DIR/.origami-stamp, the package list) makes a second build a no-op; a changed
# package list installs what is missing. Needs root (debootstrap, chroot, mount).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
DIR="${ORIGAMI_TRIXIE_ROOT:-/var/cache/freecad-origami/trixie}"
SUITE=trixie
# what the app and GUI tiers need inside (the GUI tier: Xvfb, xdotool and a window manager)
PKGS=(freecad python3-numpy python3-scipy python3-ezdxf python3-threadpoolctl python3-pytest python3-cvxopt xvfb xauth imagemagick
      xdotool openbox x11-utils procps)
STAMP_TEXT="origami-trixie v1: ${PKGS[*]}"

die() { echo "error: freecad1-chroot: $*" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || die "must run as root (debootstrap, chroot and mount need it)"

mirror() {
    if [ -n "${ORIGAMI_DEBIAN_MIRROR:-}" ]; then echo "$ORIGAMI_DEBIAN_MIRROR"; return; fi
    local f url
    # one-line style: "deb [opts] URL SUITE COMPONENTS"; skip security archives
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
        [ -f "$f" ] || continue
        url=$(awk '$1 == "deb" { for (i = 2; i <= NF; i++) if ($i ~ /^[a-z]+:\/\//) { print $i; break } }' "$f" \
              | grep -v -- '-security' | grep -v security | head -n 1 || true)
        [ -n "$url" ] && { echo "$url"; return; }
    done
    # deb822 style: the URIs field of a stanza whose Suites are not a security suite
    for f in /etc/apt/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        url=$(awk 'BEGIN { RS = ""; FS = "\n" }
                   { u = ""; s = ""
                     for (i = 1; i <= NF; i++) {
                       if ($i ~ /^URIs:/)   { sub(/^URIs:[ \t]*/, "", $i); split($i, a, " "); u = a[1] }
                       if ($i ~ /^Suites:/) { s = $i } }
                     if (u != "" && s !~ /security/ && u !~ /security/) { print u; exit } }' "$f")
        [ -n "$url" ] && { echo "$url"; return; }
    done
    die "no Debian mirror found in /etc/apt/sources.list or /etc/apt/sources.list.d/ (set ORIGAMI_DEBIAN_MIRROR)"
}

# mount the pseudo file systems (in the caller's mount namespace: call inside unshare -m)
mount_basics() {
    mount -t proc proc "$DIR/proc"
    mount --rbind /sys "$DIR/sys"
    mount --rbind /dev "$DIR/dev"
    mkdir -p "$DIR/dev/shm" "$DIR/dev/pts"
    mountpoint -q "$DIR/dev/shm" || mount -t tmpfs -o mode=1777 shm "$DIR/dev/shm"
}

in_ns() {  # run "$@" (a bash snippet and its args) in a private mount namespace
    unshare --mount --propagation private bash -c "$@"
}

build() {
    if [ -f "$DIR/.origami-stamp" ] && [ "$(cat "$DIR/.origami-stamp")" = "$STAMP_TEXT" ]; then
        echo "freecad1-chroot: $DIR is ready ($(chroot "$DIR" dpkg-query -W -f='${Version}' freecad 2>/dev/null || echo '?'))"
        return 0
    fi
    command -v debootstrap >/dev/null || {
        echo "freecad1-chroot: installing debootstrap"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap >/dev/null ||
            { apt-get update -q >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap >/dev/null; }
    }
    local url; url=$(mirror)
    if [ ! -f "$DIR/.origami-debootstrap-done" ]; then
        # a half-made tree from an interrupted run is started afresh
        if [ -e "$DIR" ]; then
            grep -q " $DIR/" /proc/mounts && die "$DIR has mounts in use; unmount them first"
            rm -rf "$DIR"
        fi
        mkdir -p "$(dirname "$DIR")"
        echo "freecad1-chroot: debootstrap $SUITE into $DIR (a few minutes)"
        local log; log="$(dirname "$DIR")/debootstrap.log"
        if ! debootstrap --variant=minbase "$SUITE" "$DIR" "$url" > "$log" 2>&1; then
            tail -n 20 "$log" >&2
            die "debootstrap failed (log: $log)"
        fi
        touch "$DIR/.origami-debootstrap-done"
    fi
    printf 'deb %s %s main\ndeb %s %s-updates main\n' "$url" "$SUITE" "$url" "$SUITE" \
        > "$DIR/etc/apt/sources.list"
    rm -f "$DIR/etc/apt/sources.list.d/debian.sources"
    # no daemons started by package scripts inside the chroot
    printf '#!/bin/sh\nexit 101\n' > "$DIR/usr/sbin/policy-rc.d"; chmod +x "$DIR/usr/sbin/policy-rc.d"
    echo "freecad1-chroot: apt-get install ${PKGS[*]} (a few minutes)"
    local log; log="$(dirname "$DIR")/apt.log"
    if ! in_ns "$(declare -f mount_basics); DIR='$DIR'; mount_basics
        chroot '$DIR' /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin DEBIAN_FRONTEND=noninteractive \
            sh -c 'apt-get update -q && apt-get install -y -q --no-install-recommends ${PKGS[*]} && apt-get clean'" \
        > "$log" 2>&1; then
        tail -n 30 "$log" >&2
        die "apt-get install inside the chroot failed (log: $log)"
    fi
    echo "$STAMP_TEXT" > "$DIR/.origami-stamp"
    echo "freecad1-chroot: $DIR is ready ($(chroot "$DIR" dpkg-query -W -f='${Version}' freecad))"
}

run() {
    [ -f "$DIR/.origami-stamp" ] || die "$DIR is not built (run scripts/freecad1-chroot.sh first)"
    [ $# -gt 0 ] || die "run: no command given"
    local shared=""
    [ -d "$HERE/../shared" ] && shared="$(cd "$HERE/../shared" && pwd -P)"
    local here_real; here_real="$(cd "$HERE" && pwd -P)"
    # where the checkout inside looks for it (../shared of its physical path: shared/ may be a
    # symbolic link to a folder elsewhere)
    local shared_at; shared_at="$(dirname "$here_real")/shared"
    # the checkout (and the shared/ beside it) at the same absolute paths inside
    in_ns "$(declare -f mount_basics); DIR='$DIR'; set -e; mount_basics
        for d in '$here_real' '$shared'; do
            [ -n \"\$d\" ] || continue
            mkdir -p \"$DIR\$d\"; mount --bind \"\$d\" \"$DIR\$d\"
        done
        if [ -n '$shared' ] && [ '$shared_at' != '$shared' ]; then
            mkdir -p \"$DIR$shared_at\"; mount --bind '$shared' \"$DIR$shared_at\"
        fi
        cd /
        exec chroot '$DIR' /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root \
            LANG=C.UTF-8 CI=\"\${CI:-}\" \
            sh -c 'cd \"\$0\" && exec \"\$@\"' '$here_real' \"\$@\"" bash "$@"
}

case "${1:-build}" in
    build) build ;;
    run) shift; run "$@" ;;
    -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//' ;;
    *) die "unknown command '$1' (build | run CMD...)" ;;
esac
