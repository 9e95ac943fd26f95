#!/bin/sh
# sim_capture.sh - every example's `offc sim` trajectory under every integrator, one file per
# run, into OUT: what a change to the step (runtime/step.c) is checked against, bit for bit,
# with the build before it (`diff -r`).  Each example alone, then all of them in one
# environment (several objects share a block of the hot record), then with gravity replaced
# and removed; every sample (--every=1), every number as printed (17 significant digits).
# With SIMD set, each run has NPSOFF_SIMD=$SIMD.
# usage: sim_capture.sh OFFC OUT
set -eu
offc=$1
out=$2
mkdir -p "$out"
ex=$(dirname "$0")/../examples
for integ in rk4 semi-implicit paper; do
    for f in "$ex"/*.off; do
        b=$(basename "$f" .off)
        "$offc" sim --integrator=$integ --duration=20 --every=1 "$f" > "$out/$b.$integ.csv" 2>&1 || true
    done
    "$offc" sim --integrator=$integ --duration=20 --every=1 "$ex"/*.off > "$out/all.$integ.csv" 2>&1 || true
    "$offc" sim --integrator=$integ --duration=20 --every=1 --gravity=3.7 "$ex"/*.off > "$out/all-g3.7.$integ.csv" 2>&1 || true
    "$offc" sim --integrator=$integ --duration=20 --every=1 --gravity=0 "$ex"/*.off > "$out/all-g0.$integ.csv" 2>&1 || true
done
