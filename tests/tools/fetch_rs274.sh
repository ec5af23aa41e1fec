#!/bin/sh
# Fetch LinuxCNC's G-code interpreter (rs274) from Debian without installing LinuxCNC:
# download linuxcnc-uspace and libboost-python1.74.0 and unpack both into one folder.
# Usage: fetch_rs274.sh [DIR]   (default: $GEOMSPLINE_RS274_DIR or ~/.cache/geomspline/rs274)
# Prints DIR; DIR/usr/bin/rs274 then runs with
#   LD_LIBRARY_PATH=DIR/usr/lib:DIR/usr/lib/x86_64-linux-gnu DIR/usr/bin/rs274 -g in.ngc out.canon
set -eu
dir=${1:-${GEOMSPLINE_RS274_DIR:-$HOME/.cache/geomspline/rs274}}
if [ -x "$dir/usr/bin/rs274" ]; then echo "$dir"; exit 0; fi
mkdir -p "$dir/debs"
cd "$dir/debs"
if ! apt-get download linuxcnc-uspace libboost-python1.74.0 >/dev/null 2>&1; then
    apt-get update -q >/dev/null 2>&1 || true
    apt-get download linuxcnc-uspace libboost-python1.74.0 >/dev/null
fi
for deb in ./*.deb; do dpkg-deb -x "$deb" "$dir"; done
test -x "$dir/usr/bin/rs274"
echo "$dir"
