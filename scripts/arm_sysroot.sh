#!/bin/sh
# arm_sysroot.sh - the Debian arm64 libraries `make arm-check` links and runs with, unpacked
# into a folder of their own (a sysroot), never installed on the machine.
#
# Why not Debian multiarch (dpkg --add-architecture arm64, apt-get install libcmocka-dev:arm64):
# a Multi-Arch: same package must be the same version in every architecture, so installing
# libc6:arm64 (which everything arm64 needs) upgrades the machine's own libc6, util-linux and a
# few dozen more whenever the machine is behind the archive; and UDUNITS-2 (libudunits2-0,
# libudunits2-dev) is not Multi-Arch at all, so its arm64 package would replace the amd64 one
# the x86-64 build needs.  So apt resolves and downloads the packages (apt-get install
# --download-only, apt-get download), and dpkg-deb unpacks the arm64 ones here; symbolic links
# that point to absolute paths are made relative, so they stay inside the sysroot.
#
# The machine needs arm64 among dpkg's foreign architectures (scripts/deps.sh arm adds it) so
# that apt has the arm64 package lists.  Re-running is cheap: nothing is done while the
# stamp is newer than this script.
# usage: arm_sysroot.sh SYSROOT
set -eu
sysroot=$1
stamp=$sysroot/.offc-sysroot-stamp
if [ -f "$stamp" ] && [ "$stamp" -nt "$0" ]; then exit 0; fi

# What the library, the tests and offc link, for arm64: libc, cmocka, zlib, UDUNITS-2 (and its
# expat), PROJ, libwebsockets, jansson, Assimp, and what apt says they need.
PACKAGES="libc6-dev:arm64 libcmocka-dev:arm64 zlib1g-dev:arm64 libexpat1-dev:arm64 libproj-dev:arm64
libwebsockets-dev:arm64 libjansson-dev:arm64 libassimp-dev:arm64 libstdc++6:arm64"
# Not Multi-Arch (see above): downloaded by name, apt cannot plan them beside the amd64 ones.
ALONE="libudunits2-0:arm64 libudunits2-dev:arm64"

if [ "$(id -u)" -ne 0 ]; then
    echo "arm_sysroot: apt-get must run as root to download the arm64 packages" >&2
    exit 1
fi
debs=$sysroot.debs
rm -rf "$sysroot" "$debs"
mkdir -p "$debs/partial" "$sysroot"
echo "arm_sysroot: downloading the arm64 packages into $debs"
# shellcheck disable=SC2086
apt-get install -y -q --download-only --no-install-recommends -o Dir::Cache::Archives="$(cd "$debs" && pwd)" \
    $PACKAGES > "$debs/apt.log" 2>&1 || { cat "$debs/apt.log" >&2; exit 1; }
# shellcheck disable=SC2086
(cd "$debs" && apt-get download -q $ALONE > download.log 2>&1) || { cat "$debs/download.log" >&2; exit 1; }
n=0
for d in "$debs"/*_arm64.deb; do
    dpkg-deb -x "$d" "$sysroot"
    n=$((n + 1))
done
# Absolute links (libz.so -> /lib/aarch64-linux-gnu/libz.so.1...) would leave the sysroot.
find "$sysroot" -type l -lname '/*' | while IFS= read -r l; do
    t=$(readlink "$l")
    ln -sfn "$(realpath -m --relative-to="$(dirname "$l")" "$sysroot$t")" "$l"
done
rm -rf "$debs"
echo "arm_sysroot: $n arm64 packages unpacked in $sysroot"
touch "$stamp"
