#!/bin/sh
# lint_bench.sh - lint throughput on a generated million-polygon object, beside the I/O floor
# (cat and wc -l over the same bytes) measured in the same run, and peak memory at two sizes.
# usage: lint_bench.sh OFFC BUILD_BENCH_DIR
set -eu
offc=$1
dir=$2
gen=$dir/genobj
measure=$dir/measure
big=$dir/large.off
half=$dir/half.off
[ -f "$big" ] || "$gen" 1000000 > "$big"
[ -f "$half" ] || "$gen" 500000 > "$half"

best() {   # best of 3: prints "seconds kilobytes"
    b=""
    for _ in 1 2 3; do
        r=$("$measure" "$@")
        s=${r%% *}
        if [ -z "$b" ] || [ "$(echo "$s < ${b%% *}" | bc -l)" = 1 ]; then b=$r; fi
    done
    echo "$b"
}

bytes=$(wc -c < "$big")
mb=$(echo "$bytes / 1000000" | bc -l)
polys=$(grep -c '^defpoly' "$big")
cat_r=$(best cat "$big")
wc_r=$(best wc -l "$big")
lint_r=$(best "$offc" lint -q "$big")
half_r=$(best "$offc" lint -q "$half")
lint_status=${lint_r##* }
[ "$lint_status" = 0 ] || { echo "bench: offc lint failed on the generated object (exit $lint_status)"; exit 1; }

t_cat=${cat_r%% *}; t_wc=${wc_r%% *}; t_lint=${lint_r%% *}
rss_big=$(echo "$lint_r" | cut -d' ' -f2); rss_half=$(echo "$half_r" | cut -d' ' -f2)
printf 'lint benchmark: %s polygons, %.1f MB of text\n' "$polys" "$mb"
printf '  cat  > /dev/null  %8.3f s  %8.0f MB/s\n' "$t_cat" "$(echo "$mb / $t_cat" | bc -l)"
printf '  wc -l             %8.3f s  %8.0f MB/s\n' "$t_wc" "$(echo "$mb / $t_wc" | bc -l)"
printf '  offc lint         %8.3f s  %8.0f MB/s   (%.1fx cat, %.1fx wc -l)\n' "$t_lint" \
    "$(echo "$mb / $t_lint" | bc -l)" "$(echo "$t_lint / $t_cat" | bc -l)" "$(echo "$t_lint / $t_wc" | bc -l)"
passes_r=$("$dir/passes" "$big")
t_fe=$(echo "$passes_r" | cut -d' ' -f1); t_all=$(echo "$passes_r" | cut -d' ' -f2)
per_m=$(echo "$passes_r" | cut -d' ' -f4)
printf '  front end alone   %8.3f s  %8.0f MB/s   (scan, parse, shape checks; %.1fx cat)\n' "$t_fe" \
    "$(echo "$mb / $t_fe" | bc -l)" "$(echo "$t_fe / $t_cat" | bc -l)"
printf '  compile (IR)      %8.3f s  %8.0f MB/s   (IR pass: %.3f s per million polygons)\n' "$t_all" \
    "$(echo "$mb / $t_all" | bc -l)" "$per_m"
printf '  peak memory       %8.0f MB at %.0f MB of text, %.0f MB at half that (%.2f bytes of memory per byte of text)\n' \
    "$(echo "$rss_big / 1024" | bc -l)" "$mb" "$(echo "$rss_half / 1024" | bc -l)" \
    "$(echo "($rss_big - $rss_half) * 1024 / ($bytes / 2)" | bc -l)"
