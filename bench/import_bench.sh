#!/bin/sh
# import_bench.sh - `offc import` of the bench's million-polygon sphere (genobj) written as OBJ
# and PLY, beside Assimp's own command-line tool reading the same file and writing it again in
# its own format (`assimp export IN OUT`, the nearest thing it does to an import) and `offc
# lint` of the equivalent .off, all in the same run.  Times are the best of two; on a shared
# machine report them as measured under load.  Peak memory (getrusage's maxrss of the child,
# from bench/measure) is held against the bound docs/interop.md promises: at most BOUND
# (4) times the input's size, printed PASS or MISS.
# usage: import_bench.sh OFFC BUILD_BENCH_DIR
set -eu
offc=$1
dir=$2
measure=$dir/measure
big=$dir/large.off
[ -f "$big" ] || "$dir/genobj" 1000000 > "$big"
"$offc" export -q "$big" -o "$dir/sphere.obj"
"$offc" export -q "$big" --ascii -o "$dir/sphere.ply"

best() {   # best of 2: prints "seconds kilobytes status"
    b=""
    for _ in 1 2; do
        r=$("$measure" "$@")
        s=${r%% *}
        if [ -z "$b" ] || [ "$(echo "$s < ${b%% *}" | bc -l)" = 1 ]; then b=$r; fi
    done
    echo "$b"
}

bound=4
polys=$(grep -c '^defpoly' "$big")
printf 'import benchmark: %s polygons (measured under load when the machine is shared)\n' "$polys"
lint_r=$(best "$offc" lint -q "$big")
printf '  %-34s %8.3f s  %6.0f MB peak\n' "offc lint large.off" "${lint_r%% *}" \
    "$(echo "$(echo "$lint_r" | cut -d' ' -f2) / 1024" | bc -l)"
for ext in obj ply; do
    in=$dir/sphere.$ext
    mb=$(echo "$(wc -c < "$in") / 1000000" | bc -l)
    imp=$(best "$offc" import -q "$in" -o "$dir/imported-$ext.off")
    [ "${imp##* }" = 0 ] || { echo "bench: offc import $in failed"; exit 1; }
    ass=$(best assimp export "$in" "$dir/assimp-again.$ext")
    t_imp=${imp%% *}; t_ass=${ass%% *}
    kb=$(echo "$imp" | cut -d' ' -f2)
    ratio=$(echo "$kb * 1024 / $(wc -c < "$in")" | bc -l)
    verdict=MISS
    [ "$(echo "$ratio <= $bound" | bc -l)" = 1 ] && verdict=PASS
    printf '  %-34s %8.3f s  %6.0f MB peak  (%.1f MB in, %.2fx assimp export)\n' "offc import sphere.$ext" "$t_imp" \
        "$(echo "$kb / 1024" | bc -l)" "$mb" "$(echo "$t_imp / $t_ass" | bc -l)"
    printf '    memory: peak %.2fx the input (bound %sx): %s\n' "$ratio" "$bound" "$verdict"
    printf '  %-34s %8.3f s  %6.0f MB peak\n' "assimp export sphere.$ext -> .$ext" "$t_ass" \
        "$(echo "$(echo "$ass" | cut -d' ' -f2) / 1024" | bc -l)"
done
