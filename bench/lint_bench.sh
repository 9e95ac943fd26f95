#!/bin/sh
# lint_bench.sh - the compiler's throughput on a generated million-polygon object (issue 16):
# offc lint on one thread and on two, the front end and the whole compile alone, beside the
# I/O floor (cat and wc -l over the same bytes) and the peers (Debian's tinyobjloader and
# Assimp reading the same triangles as OBJ), all in this run; peak memory; the aims as PASS
# or MISS.  Every figure is the median of five runs, in wall time and in CPU time (user and
# system): on a shared machine the wall time includes waiting for a core, the CPU time is
# what the work took on one.
# usage: lint_bench.sh OFFC BUILD_BENCH_DIR
set -eu
offc=$1
dir=$2
gen=$dir/genobj
measure=$dir/measure
big=$dir/large.off
obj=$dir/large.obj
half=$dir/half.off
[ -f "$big" ] || "$gen" 1000000 > "$big"
[ -f "$obj" ] || "$gen" 1000000 --obj > "$obj"
[ -f "$half" ] || "$gen" 500000 > "$half"

# median of 5: prints "WALL KILOBYTES CPU" (each the median of its own column)
med() {
    runs=$(for _ in 1 2 3 4 5; do "$measure" --cpu "$@"; done)
    if echo "$runs" | awk '$4 != 0 { bad = 1 } END { exit !bad }'; then echo FAILED; return; fi
    col() { echo "$runs" | awk -v c="$1" '{ print $c }' | sort -g | sed -n 3p; }
    echo "$(col 1) $(col 2) $(col 3)"
}
f() { echo "$1" | cut -d' ' -f"$2"; }
div() { echo "$1 / $2" | bc -l; }
verdict() { if [ "$(echo "$1" | bc -l)" = 1 ]; then echo PASS; else echo MISS; fi; }

la0=$(cut -d' ' -f1-3 /proc/loadavg)
bytes=$(wc -c < "$big")
mb=$(div "$bytes" 1000000)
polys=$(grep -c '^defpoly' "$big")
mpoly=$(div "$polys" 1000000)
objmb=$(div "$(wc -c < "$obj")" 1000000)
cat_r=$(med cat "$big")
wc_r=$(med wc -l "$big")
j1=$(med "$offc" lint -q -j1 "$big")
j2=$(med "$offc" lint -q -j2 "$big")
jh=$(med "$offc" lint -q -j1 "$half")
case "$j1 $j2" in *FAILED*) echo "bench: offc lint failed on the generated object"; exit 1;; esac
passes=$("$dir/passes" "$big" 2)
tiny=$("$dir/tinyobjbench" "$obj" 5)
assimp=$("$dir/assimpbench" "$obj" 5)

row() { # name wall cpu megabytes
    printf '  %-26s %7.3f s %7.3f s CPU  %6.0f MB/s  %6.0f MB/s CPU  %6.3f s per million polygons (CPU)\n' \
        "$1" "$2" "$3" "$(div "$4" "$2")" "$(div "$4" "$3")" "$(div "$3" "$mpoly")"
}
echo "lint benchmark (load average at the start: $la0): $polys polygons, $(printf '%.1f' "$mb") MB of text ($(printf '%.1f' "$objmb") MB as OBJ); medians of 5, measured under load"
echo "                               wall       CPU          wall         CPU"
row "cat > /dev/null" "$(f "$cat_r" 1)" "$(f "$cat_r" 3)" "$mb"
row "wc -l" "$(f "$wc_r" 1)" "$(f "$wc_r" 3)" "$mb"
row "offc lint -j1" "$(f "$j1" 1)" "$(f "$j1" 3)" "$mb"
row "offc lint -j2" "$(f "$j2" 1)" "$(f "$j2" 3)" "$mb"
row "front end alone" "$(f "$passes" 1)" "$(f "$passes" 2)" "$mb"
row "compile (IR), 1 thread" "$(f "$passes" 3)" "$(f "$passes" 4)" "$mb"
row "compile (IR), 2 threads" "$(f "$passes" 5)" "$(f "$passes" 6)" "$mb"
# The CPU split of the two-thread compile: what the calling thread did (its parts, the joining,
# the serial passes, its share of the parallel ones) and what the other thread did.  Waiting
# for a core is in neither, so on an idle machine the wall time is at least the calling
# thread's CPU time: that is the estimate printed (an estimate, not a measurement).
par_main=$(f "$passes" 9); par_other=$(echo "$(f "$passes" 6) - $par_main" | bc -l)
printf '  %-26s calling thread %.3f s CPU, other thread %.3f s CPU: on an idle machine about %.3f s wall, %.0f MB/s (estimate)\n' \
    "  split of 2 threads" "$par_main" "$par_other" "$par_main" "$(div "$mb" "$par_main")"
row "tinyobjloader (OBJ)" "$(f "$tiny" 1)" "$(f "$tiny" 2)" "$objmb"
row "Assimp (OBJ)" "$(f "$assimp" 1)" "$(f "$assimp" 2)" "$objmb"
[ "$(f "$tiny" 3)" = "$polys" ] && [ "$(f "$assimp" 3)" = "$polys" ] ||
    echo "  (the peers read $(f "$tiny" 3) and $(f "$assimp" 3) faces: not the same triangles?)"
rss=$(f "$j1" 2); rss2=$(f "$j2" 2); rssh=$(f "$jh" 2)
printf '  peak memory: %.0f MB on one thread, %.0f MB on two, at %.0f MB of text (%.2f and %.2f bytes per byte); %.0f MB at half the text (%.2f bytes per added byte)\n' \
    "$(div "$rss" 1024)" "$(div "$rss2" 1024)" "$mb" "$(div "$rss * 1024" "$bytes")" "$(div "$rss2 * 1024" "$bytes")" \
    "$(div "$rssh" 1024)" "$(div "($rss - $rssh) * 1024" "($bytes / 2)")"
fe_cpu=$(div "$mb" "$(f "$passes" 2)"); fe_wall=$(div "$mb" "$(f "$passes" 1)")
l1_cpu=$(div "$mb" "$(f "$j1" 3)"); l1_wall=$(div "$mb" "$(f "$j1" 1)")
l2_wall=$(div "$mb" "$(f "$j2" 1)")
printf '  aim: front end >= 300 MB/s on one core: %s (%.0f MB/s of CPU time; %.0f MB/s wall under load)\n' \
    "$(verdict "$fe_cpu >= 300")" "$fe_cpu" "$fe_wall"
printf '  aim: offc lint >= 150 MB/s on one core: %s (%.0f MB/s of CPU time; %.0f MB/s wall under load)\n' \
    "$(verdict "$l1_cpu >= 150")" "$l1_cpu" "$l1_wall"
printf '  aim: offc lint >= 250 MB/s on two cores: %s (%.0f MB/s wall, -j2, under load: the cores are shared; the idle-machine estimate from the CPU split is %.0f MB/s)\n' \
    "$(verdict "$l2_wall >= 250")" "$l2_wall" "$(div "$mb" "$par_main")"
printf '  aim: peak memory about 1 byte per byte of text: %.2f bytes per byte (-j1), %.2f (-j2)\n' \
    "$(div "$rss * 1024" "$bytes")" "$(div "$rss2 * 1024" "$bytes")"
echo "  load average at the end: $(cut -d' ' -f1-3 /proc/loadavg) (the machine's 2 cores are shared)"
