#!/bin/sh
# binary_bench.sh - the .offb form of the generated million-polygon object: its size beside the
# text's (lossless and --compact), and the runtime loader's time beside memcpy of the same
# bytes, measured in the same run.  usage: binary_bench.sh OFFC BUILD_BENCH_DIR
set -eu
offc=$1
dir=$2
big=$dir/large.off
bin=$dir/large.offb
compact=$dir/large-compact.offb
[ -f "$big" ] || "$dir/genobj" 1000000 > "$big"

# The conversions, timed once each (compile and write: the lint benchmark times the compiler).
conv_r=$("$dir/measure" "$offc" convert "$big" -o "$bin")
[ "${conv_r##* }" = 0 ] || { echo "bench: offc convert failed on the generated object (exit ${conv_r##* })"; exit 1; }
conc_r=$("$dir/measure" "$offc" convert --compact "$big" -o "$compact")
[ "${conc_r##* }" = 0 ] || { echo "bench: offc convert --compact failed (exit ${conc_r##* })"; exit 1; }

text=$(wc -c < "$big")
lossless=$(wc -c < "$bin")
small=$(wc -c < "$compact")
polys=$(grep -c '^defpoly' "$big")
pct() { echo "100 * $1 / $text" | bc -l; }

# "LOAD_FILE_S LOAD_MEMORY_S MEMCPY_S BYTES POLYGONS", best of 5 each.
lb=$("$dir/loadbench" "$bin")
lc=$("$dir/loadbench" "$compact")
field() { echo "$1" | cut -d' ' -f"$2"; }

printf 'binary benchmark: %s polygons, %.1f MB of text\n' "$polys" "$(echo "$text / 1000000" | bc -l)"
printf '  offc convert             %8.3f s   (compile and write .offb)\n' "${conv_r%% *}"
printf '  offc convert --compact   %8.3f s\n' "${conc_r%% *}"
aim=""
[ "$(echo "$lossless * 100 > $text * 35" | bc -l)" = 1 ] && aim="   (above the 35% aim)"
printf '  .offb lossless           %8.1f MB   %5.1f%% of the text%s\n' "$(echo "$lossless / 1000000" | bc -l)" \
    "$(pct "$lossless")" "$aim"
printf '  .offb --compact          %8.1f MB   %5.1f%% of the text\n' "$(echo "$small / 1000000" | bc -l)" "$(pct "$small")"
for form in lossless compact; do
    if [ "$form" = lossless ]; then r=$lb; else r=$lc; fi
    t_file=$(field "$r" 1); t_mem=$(field "$r" 2); t_copy=$(field "$r" 3); bytes=$(field "$r" 4)
    mb=$(echo "$bytes / 1000000" | bc -l)
    printf '  load %-8s (file)     %8.3f s  %6.0f MB/s   (%.1fx memcpy of the same bytes: %.3f s, %.0f MB/s)\n' \
        "$form" "$t_file" "$(echo "$mb / $t_file" | bc -l)" "$(echo "$t_file / $t_copy" | bc -l)" "$t_copy" \
        "$(echo "$mb / $t_copy" | bc -l)"
    printf '  load %-8s (memory)   %8.3f s  %6.0f MB/s   (%.1fx memcpy)\n' "$form" "$t_mem" \
        "$(echo "$mb / $t_mem" | bc -l)" "$(echo "$t_mem / $t_copy" | bc -l)"
done

# Loading against compiling the text (parse, check, IR pass), best of three, same run.
compile_s=$("$dir/passes" "$big" | cut -d' ' -f2)
t_load=$(field "$lb" 1)
printf '  load vs compile          %8.3f s to compile the text; loading is %.1fx faster (aim: 50x)\n' \
    "$compile_s" "$(echo "$compile_s / $t_load" | bc -l)"
