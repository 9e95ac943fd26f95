#!/bin/sh
# contact_bench.sh - the contact benchmark of issue 15, peers in the same run: the pile of
# bench/pilescene.h (N spheres and boxes poured into an open box and settled for 4 s) stepped
# by Bullet (bulletpile), ODE with its collision (odepile) and our runtime on one thread and on
# two (contactbench), N = 1,000, 10,000, 100,000 (CONTACT_BENCH_MAX_N caps it; the 100,000
# pile takes several minutes an engine); then our broadphase alone on 1,000,000 moving boxes.
# Prints the table (ms a step, ns a body-step, the deepest and mean penetration, the drift in
# the last 0.5 s, sleepers, bodies that escaped) and the aims, PASS or MISS.  Figures taken
# on a shared machine are noisy: say "measured under load" when quoting them.
# usage: contact_bench.sh BUILD_BENCH_DIR
set -eu
dir=$1
max=${CONTACT_BENCH_MAX_N:-100000}
out=$dir/contact.txt
start=$(date +%s)
# the simd line below names the variants that ran (under a forced NPSOFF_SIMD too)
sh "$(dirname "$0")/contact_simd_check.sh" "$dir/contactbench" || { echo "bench: contactbench simd misnames a variant"; exit 1; }
: > "$out"
for n in 1000 10000 100000; do
    [ "$n" -le "$max" ] || continue
    "$dir/bulletpile" "$n" >> "$out" || { echo "bench: bulletpile $n failed"; exit 1; }
    "$dir/odepile" "$n" >> "$out" || { echo "bench: odepile $n failed"; exit 1; }
    "$dir/contactbench" pile "$n" 1 >> "$out" || { echo "bench: contactbench $n failed"; exit 1; }
    "$dir/contactbench" pile "$n" 2 >> "$out" || { echo "bench: contactbench $n failed"; exit 1; }
done
"$dir/contactbench" broad 1000000 2 >> "$out" || { echo "bench: contactbench broad failed"; exit 1; }
# the AVX2 sweep too, where the processor runs it (what most users' machines run)
if NPSOFF_SIMD=avx2 "$dir/contactbench" simd | grep -q ' avx2$'; then
    NPSOFF_SIMD=avx2 "$dir/contactbench" broad 1000000 2 | sed 's/^broad /broad2 /' >> "$out" ||
        { echo "bench: contactbench broad (avx2) failed"; exit 1; }
fi
"$dir/contactbench" simd >> "$out"
awk '
$1 == "pile" { key = $2 " " $3; ms[key] = $5; depth[key] = $6; mean[key] = $7; drift[key] = $8
               asleep[key] = $9; esc[key] = $10
               printf "%-8s %7d %10.2f %10.1f %10.2f %10.3f %10.2f %7d %5d\n", $2, $3, $5, 1e6 * $5 / $3, \
                      1e3 * $6, 1e3 * $7, 1e3 * $8, $9, $10 }
$1 == "broad" { bn = $2; bs = $3; bp = $4; bc = $5; b0 = $6; b1 = $7; b2 = $8; c0 = $9; c1 = $10; c2 = $11; bv = $12 }
$1 == "broad2" { a2 = 1; as = $3; ac = $5; a0 = $9; a1 = $10; aw = $11; av = $12 }
$1 == "floor" { fs = $3; fg = $4; fw = $5; gc = $7; wc = $8 }
$1 == "simd" { simd = $2; bsimd = $3 }
BEGIN { printf "contact: the pile (measured under load; wall clock)\n"
        printf "%-8s %7s %10s %10s %10s %10s %10s %7s %5s\n", "engine", "N", "ms/step", "ns/body", \
               "depth mm", "mean mm", "drift mm", "asleep", "out" }
END {
    printf "broadphase alone: %d moving boxes, 2 threads: %.2f ms a call (CPU %.2f ms in all threads), %d pairs\n", bn, 1e3 * bs, 1e3 * bc, bp
    printf "  phases (%s sweep): read and sort %.2f ms, merge %.2f ms, sweep %.2f ms (wall); CPU %.2f, %.2f, %.2f ms\n", bv, 1e3 * b0, 1e3 * b1, 1e3 * b2, 1e3 * c0, 1e3 * c1, 1e3 * c2
    if (a2) printf "  with the %s sweep: %.2f ms a call (CPU %.2f ms); CPU of the phases %.2f, %.2f, %.2f ms\n", av, 1e3 * as, 1e3 * ac, 1e3 * a0, 1e3 * a1, 1e3 * aw
    printf "  floor (one thread): read the boxes %.2f ms in memory order, %.2f ms in spatial order; write the pairs %.2f ms\n", 1e3 * fs, 1e3 * fg, 1e3 * fw
    printf "  floor in CPU time: read in spatial order and write the pairs %.2f ms (against the call'\''s %.2f ms of CPU)\n", 1e3 * (gc + wc), 1e3 * bc
    printf "simd: the step kernels ran their %s clone, the broadphase its %s sweep; the rest of the contact code is scalar\n", simd, bsimd
    k = "offc-2 10000"; b = "bullet 10000"
    if ((k in ms) && (b in ms)) {
        ok = ms[b] >= 3 * ms[k]
        printf "aim: 3x faster than Bullet a step at 10,000 bodies: %.2f ms against %.2f (%.2fx): %s\n", \
               ms[k], ms[b], ms[b] / ms[k], ok ? "PASS" : "MISS"
        st = depth[k] <= depth[b] && drift[k] <= drift[b] && esc[k] == 0
        printf "aim: a pile as stable as Bullet'\''s (depth %.2f mm against %.2f, drift %.2f mm against %.2f): %s\n", \
               1e3 * depth[k], 1e3 * depth[b], 1e3 * drift[k], 1e3 * drift[b], st ? "PASS" : "MISS"
    } else printf "aim: 3x faster than Bullet at 10,000 bodies: not run (CONTACT_BENCH_MAX_N)\n"
    printf "aim: broadphase alone at 1,000,000 moving objects under 10 ms a step on 2 cores: %.2f ms: %s\n", \
           1e3 * bs, bs < 0.010 ? "PASS" : "MISS"
}' "$out"
echo "contact benchmark: $(( $(date +%s) - start )) s in all (the peers included)"
