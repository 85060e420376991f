#!/usr/bin/env bash
# Installs the build into a scratch DESTDIR and runs `systemd-analyze verify` on the installed
# units. ExecStart paths are pointed into the DESTDIR (verify checks that they exist); nothing
# else is changed. With --security-below N, also prints each service's
# `systemd-analyze security --offline=true` exposure score and fails unless it is below N, and
# checks that the sysusers file puts the user into every SupplementaryGroups= group.
# Usage: verify-units.sh [--security-below N] BUILD_DIR UNIT...
set -euo pipefail
limit=
if [ "${1:-}" = --security-below ]; then limit=$2; shift 2; fi
build=$1; shift
command -v systemd-analyze >/dev/null || { echo "systemd-analyze not installed"; exit 77; }
dest=$(mktemp -d)
trap 'rm -rf "$dest"' EXIT
DESTDIR="$dest" cmake --install "$build" >/dev/null
prefix=$(sed -n 's/^CMAKE_INSTALL_PREFIX:PATH=//p' "$build/CMakeCache.txt")
unitdir=$(dirname "$(find "$dest" -name headbooth.service -print -quit)")
mkdir -p "$dest/verify"
for unit in "$@"; do
    [ -f "$unitdir/$unit" ] || { echo "unit $unit was not installed"; exit 1; }
    sed "s|$prefix/|$dest$prefix/|g" "$unitdir/$unit" > "$dest/verify/$unit"
done
cd "$dest/verify"
out=$(systemd-analyze verify --man=no "$@" 2>&1) || { echo "$out"; exit 1; }
# verify exits 0 on some warnings; treat any output about our units as a failure.
if echo "$out" | grep -q "headbooth"; then echo "$out"; exit 1; fi
echo "systemd-analyze verify: $* OK"
[ -n "$limit" ] || exit 0
status=0
# The groups the daemon unit asks for exist once the installed sysusers file has run.
sysusers=$(find "$dest" -path '*sysusers.d/headbooth.conf' -print -quit)
if command -v systemd-sysusers >/dev/null && [ -n "$sysusers" ]; then
    mkdir -p "$dest/sysroot/etc"
    systemd-sysusers --root="$dest/sysroot" "$sysusers" >/dev/null 2>&1
    for g in $(sed -n 's/^SupplementaryGroups=//p' "$unitdir/headbooth.service"); do
        grep -q "^$g:.*headbooth" "$dest/sysroot/etc/group" ||
            { echo "sysusers: group $g (SupplementaryGroups) has no member headbooth"; status=1; }
    done
    echo "systemd-sysusers: headbooth is in $(grep -c 'headbooth' "$dest/sysroot/etc/group") groups"
fi
for unit in "$@"; do
    case "$unit" in *.service) ;; *) continue ;; esac
    line=$(systemd-analyze security --offline=true --no-pager "./$unit" 2>&1 | grep 'Overall exposure level') ||
        { echo "systemd-analyze security $unit: no score"; exit 1; }
    score=$(echo "$line" | sed -n 's/.*: \([0-9.]*\) .*/\1/p')
    echo "systemd-analyze security --offline=true $unit: $score (must be below $limit)"
    awk -v s="$score" -v l="$limit" 'BEGIN { exit !(s != "" && s + 0 < l + 0) }' || status=1
done
exit $status
