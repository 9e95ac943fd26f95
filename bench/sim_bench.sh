#!/bin/sh
# sim_bench.sh - the runtime's step against ODE on the same scenes, against the
# memory-bandwidth floor and against the arithmetic floor, all in this run: odebench steps the
# scenes with ODE first (its lines go to a file), then simbench steps them with our runtime,
# measures the floors and prints the tables and the aims.  The kernels' vector operations per
# object, for the arithmetic floor, are counted here from the build's runtime/step.o (the
# loops of the AVX-512 clones of the gravity-only kernels); without objdump or those clones
# simbench uses the counts it was written with.  SIM_BENCH_MAX_N (default: every N, up to
# 1,000,000) caps the scenes.
# usage: sim_bench.sh BUILD_BENCH_DIR [STEP_OBJECT]
set -eu
dir=$1
obj=${2:-$dir/../obj/runtime/step.o}
ode=$dir/ode.txt
max=${SIM_BENCH_MAX_N:-1000000}
start=$(date +%s)
# counts KERNEL: "MUL,ADD,DIV,SQRT" of one function's disassembly, or nothing
counts() {
    objdump -d --no-show-raw-insn "$obj" 2>/dev/null | awk -v fn="<$1.avx512f>:" '
        index($0, fn) { on = 1; next }
        on && /^$/ { exit }
        on { n = split($0, f, "\t"); split(f[n], w, " "); op = w[1]
             if (op == "vmulpd") m++; else if (op == "vaddpd" || op == "vsubpd") a++
             else if (op == "vdivpd") d++; else if (op == "vsqrtpd") s++ }
        END { if (m + a > 0) printf "%d,%d,%d,%d", m, a, d, s }'
}
flops=""
rk=$(counts kernel_rk4_free || true)
se=$(counts kernel_semi_free || true)
[ -n "$rk" ] && flops="$flops --flops rk4=$rk"
[ -n "$se" ] && flops="$flops --flops semi-implicit=$se"
"$dir/odebench" "$max" > "$ode" || { echo "bench: odebench failed (exit $?); see $ode"; exit 1; }
# shellcheck disable=SC2086 # $flops is a list of options
"$dir/simbench" --ode "$ode" --max-n "$max" $flops || { echo "bench: simbench failed (exit $?)"; exit 1; }
echo "simulation benchmark: $(( $(date +%s) - start )) s in all (ODE's part included)"
