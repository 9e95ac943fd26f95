#!/bin/sh
# deps.sh - make sure the Debian packages offc builds and tests with are installed.
# As root it installs what is missing (apt-get update, then apt-get install -y); otherwise it
# prints the exact command to run and fails.  Called by the Makefile before every build.
set -eu

# Build: flex, bison, a C compiler, UDUNITS-2 (unit words; its data package comes with it),
# zlib (the CRC-32 of the binary format, in the writer and the runtime's loader).
# PROJ (geodesy of the DIS library, libproj-dev; its data package comes with it).
# Tests: cmocka, valgrind, clang with libFuzzer, clang-format 14 (make format-check), tshark
# (Wireshark's DIS dissector, an oracle of the DIS tests).  Benchmarks: ODE, the simulation and
# contact peer (libode-dev); Bullet, the contact peer (libbullet-dev, with g++ for its C++);
# tinyobjloader (libtinyobjloader-dev, C++) and Assimp, the compiler's peers reading OBJ.
# The Mover Tool: libwebsockets (its server), jansson (its JSON); chromium for its browser
# test; node (and npm) to install the locked npm packages (three, lil-gui, uPlot,
# playwright-core, and open-dis, the DIS tests' other oracle); python3 for its example client.
# Import and export (interop/): Assimp (libassimp-dev), and its command-line tool (assimp-utils)
# for the interop tests and the import benchmark; jansson (above) for glTF's JSON; the npm
# gltf-validator checks every glTF offc exports.
#
# `deps.sh arm` (make arm-check, not make check): Debian's cross compiler for aarch64
# (gcc-aarch64-linux-gnu, with libc6-dev-arm64-cross) and qemu-user (qemu-aarch64, which runs
# the aarch64 programs here), and arm64 among dpkg's foreign architectures, so that apt has the
# arm64 package lists scripts/arm_sysroot.sh downloads the libraries from (it installs none).
if [ "${1:-}" = arm ]; then
    if ! dpkg --print-foreign-architectures | grep -qx arm64; then
        if [ "$(id -u)" -ne 0 ]; then
            echo "deps: run: sudo dpkg --add-architecture arm64 && sudo apt-get update" >&2
            exit 1
        fi
        echo "deps: adding arm64 to dpkg's foreign architectures"
        dpkg --add-architecture arm64
        apt-get update
    fi
    PACKAGES="gcc-aarch64-linux-gnu qemu-user"
    missing=""
    for p in $PACKAGES; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
    done
    [ -z "$missing" ] && exit 0
    if [ "$(id -u)" -ne 0 ]; then
        echo "deps: missing Debian packages:$missing" >&2
        echo "deps: run: sudo apt-get update && sudo apt-get install -y$missing" >&2
        exit 1
    fi
    echo "deps: installing:$missing"
    apt-get update
    # shellcheck disable=SC2086
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $missing
    exit 0
fi
PACKAGES="make gcc flex bison libudunits2-dev zlib1g-dev libcmocka-dev pkg-config clang libclang-rt-14-dev clang-format-14 valgrind libode-dev
libbullet-dev g++ libwebsockets-dev libjansson-dev chromium nodejs libproj-dev tshark libassimp-dev assimp-utils python3 libtinyobjloader-dev"
# Debian's nodejs comes without npm (a package of its own); NodeSource's nodejs bundles it.
command -v npm > /dev/null 2>&1 || PACKAGES="$PACKAGES npm"

missing=""
for p in $PACKAGES; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
# The npm packages, exactly as package-lock.json pins them, when node_modules is missing or
# older than the lockfile (the Makefile's node_modules/.offc-npm-stamp rule does the same).
npm_packages() {
    root=$(cd "$(dirname "$0")/.." && pwd)
    stamp=$root/node_modules/.offc-npm-stamp
    if [ ! -f "$stamp" ] || [ "$root/package-lock.json" -nt "$stamp" ] || [ "$root/package.json" -nt "$stamp" ]; then
        echo "deps: npm ci (three, lil-gui, playwright-core, gltf-validator, as package-lock.json pins them)"
        (cd "$root" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error) && touch "$stamp"
    fi
}

if [ -z "$missing" ]; then
    npm_packages
    exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
    echo "deps: installing:$missing"
    export DEBIAN_FRONTEND=noninteractive
    # wireshark-common (tshark's) asks whether non-root users may capture: no, and never ask.
    echo "wireshark-common wireshark-common/install-setuid boolean false" | debconf-set-selections
    apt-get update
    # shellcheck disable=SC2086
    apt-get install -y --no-install-recommends $missing
    npm_packages
else
    echo "deps: missing Debian packages:$missing" >&2
    echo "deps: run: sudo apt-get update && sudo apt-get install -y$missing" >&2
    exit 1
fi
