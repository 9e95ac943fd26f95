#!/bin/sh
# sim_bench.sh - the runtime's step against ODE on the same scenes, against the
# memory-bandwidth floor and against the arithmetic floor, all in this run: odebench steps the
# scenes with ODE first (its lines go to a file), then simbench steps them with our runtime,
# measures the floors and prints the tables and the aims.  The kernels' vector operations per
# object, for the arithmetic floor, are counted here from the build's runtime/step.o (the
# loop of each SIMD variant's gravity-only kernels: one iteration steps a vector's lanes, so
# its counts are per object); without objdump simbench uses the counts it was written with.
# Every variant the machine runs is measured; NPSOFF_SIMD picks the one of the main tables.  SIM_BENCH_MAX_N (default: every N, up to
# 1,000,000) caps the scenes.  The tables are double precision (NPSOFF_PRECISION=single would
# make them the single-precision option's, and simbench says so in its header); the last
# section, headed THE SINGLE-PRECISION OPTION, always measures that option at N = 1,000,000
# (every variant, beside ODE and beside its own bandwidth floor of 144 bytes a body-step).
# At N = 1,000,000 x 5 the floor's passes are taken in turn with the step's repetitions, and the
# aims against the floor take the best repetition, as the floor takes its best pass;
# `simbench --million` measures that step and its floors alone, in about a minute.
# usage: sim_bench.sh BUILD_BENCH_DIR [STEP_OBJECT]
set -eu
dir=$1
obj=${2:-$dir/../obj/runtime/step.o}
ode=$dir/ode.txt
max=${SIM_BENCH_MAX_N:-1000000}
start=$(date +%s)
# counts KERNEL: "MUL,ADD,DIV,SQRT" per slot (a vector's lanes) of one function's disassembly
# (VEX or legacy SSE), or nothing.  The function holds the slot's code several times over (the
# lane loop unrolled, two slots interleaved, a lone last one), and each copy has the one square
# root of the normalisation: the counts are divided by the number of roots.
counts() {
    objdump -d --no-show-raw-insn "$obj" 2>/dev/null | awk -v fn="<$1>:" '
        index($0, fn) { on = 1; next }
        on && /^$/ { exit }
        on { n = split($0, f, "\t"); split(f[n], w, " "); op = w[1]; sub(/^v/, "", op)
             if (op == "mulpd") m++; else if (op == "addpd" || op == "subpd") a++
             else if (op == "divpd") d++; else if (op == "sqrtpd") s++ }
        END { if (m + a > 0 && s > 0)
                  printf "%d,%d,%d,%d", int(m / s + 0.5), int(a / s + 0.5), int(d / s + 0.5), 1 }'
}
flops=""
for v in avx512 avx2 sse2 portable; do
    rk=$(counts kernel_rk4_free_$v || true)
    se=$(counts kernel_semi_free_$v || true)
    [ -n "$rk" ] && flops="$flops --flops rk4.$v=$rk"
    [ -n "$se" ] && flops="$flops --flops semi-implicit.$v=$se"
done
"$dir/odebench" "$max" > "$ode" || { echo "bench: odebench failed (exit $?); see $ode"; exit 1; }
# shellcheck disable=SC2086 # $flops is a list of options
"$dir/simbench" --ode "$ode" --max-n "$max" $flops || { echo "bench: simbench failed (exit $?)"; exit 1; }
echo "simulation benchmark: $(( $(date +%s) - start )) s in all (ODE's part included)"
