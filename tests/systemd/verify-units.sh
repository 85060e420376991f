#!/usr/bin/env bash
# Installs the build into a scratch DESTDIR and runs `systemd-analyze verify` on the installed
# units. ExecStart paths are pointed into the DESTDIR (verify checks that they exist); nothing
# else is changed. Usage: verify-units.sh BUILD_DIR UNIT...
set -euo pipefail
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
