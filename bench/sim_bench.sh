#!/bin/sh
# sim_bench.sh - the runtime's step against ODE on the same scenes and against the
# memory-bandwidth floor, all in this run: odebench steps the scenes with ODE first (its lines
# go to a file), then simbench steps them with our runtime, measures the floor and prints the
# tables and the aims.  SIM_BENCH_MAX_N (default: every N, up to 1,000,000) caps the scenes.
# usage: sim_bench.sh BUILD_BENCH_DIR
set -eu
dir=$1
ode=$dir/ode.txt
max=${SIM_BENCH_MAX_N:-1000000}
start=$(date +%s)
"$dir/odebench" "$max" > "$ode" || { echo "bench: odebench failed (exit $?); see $ode"; exit 1; }
"$dir/simbench" --ode "$ode" --max-n "$max" || { echo "bench: simbench failed (exit $?)"; exit 1; }
echo "simulation benchmark: $(( $(date +%s) - start )) s in all (ODE's part included)"
