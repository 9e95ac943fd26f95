#!/bin/sh
# contact_simd_check.sh - `contactbench simd` names the variants that ran: for every SIMD
# variant NPSOFF_SIMD can force (docs/runtime.md), the line names that variant as the step
# kernels' clone (what the runtime chose, not the processor's widest) and the broadphase sweep
# the runtime gives it (avx512 and avx2 their own sweeps where this processor runs them, every
# other variant the scalar one); a variant this build or processor cannot run is refused (exit
# 2, as the runtime refuses it); unforced, the clone is the widest of those that ran.  Run by
# contact_bench.sh before its table, and by make check (bench-simd-check).
# usage: contact_simd_check.sh CONTACTBENCH
set -u
bench=$1
fail=0
widest=
for v in portable sse2 avx2 avx512; do
    line=$(NPSOFF_SIMD=$v "$bench" simd 2>/dev/null)
    rc=$?
    if [ "$rc" -eq 2 ] && [ -z "$line" ]; then
        echo "contact-simd-check: NPSOFF_SIMD=$v: refused (this build or processor cannot run it)"
        continue
    fi
    set -- $line
    if [ "$rc" -ne 0 ] || [ "$#" -ne 3 ] || [ "$1" != simd ]; then
        echo "contact-simd-check: NPSOFF_SIMD=$v: exit $rc, printed '$line'"
        fail=1
        continue
    fi
    widest=$v
    if [ "$2" != "$v" ]; then
        echo "contact-simd-check: NPSOFF_SIMD=$v: the step kernels' clone is named '$2', not $v"
        fail=1
    fi
    case $v in
        avx512 | avx2) ok="$v scalar" ;; # its own sweep, or scalar where the processor lacks it
        *) ok=scalar ;;
    esac
    case " $ok " in
        *" $3 "*) ;;
        *) echo "contact-simd-check: NPSOFF_SIMD=$v: the broadphase's sweep is named '$3'"; fail=1 ;;
    esac
done
set -- $(env -u NPSOFF_SIMD "$bench" simd)
if [ "${2:-}" != "$widest" ]; then
    echo "contact-simd-check: unforced, the clone is named '${2:-}', not the widest that ran ($widest)"
    fail=1
fi
[ "$fail" -eq 0 ] && echo "contact-simd-check: contactbench simd names the variant each NPSOFF_SIMD ran"
exit "$fail"
