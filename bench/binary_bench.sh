#!/bin/sh
# binary_bench.sh - the .offb form of the generated million-polygon object against issue 4's
# aims, every figure measured in this run: its size beside the text's (lossless and
# --compact), the validated view load beside memcpy of the same bytes and beside compiling
# the text, and the full IR's materialisation on a line of its own.
# usage: binary_bench.sh OFFC BUILD_BENCH_DIR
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
verdict() { if [ "$(echo "$1" | bc -l)" = 1 ]; then echo PASS; else echo MISS; fi; }

# "VIEW_S MEMCPY_S VFILE_S IR_S BYTES POLYGONS", best of 9 each, interleaved.
lb=$("$dir/loadbench" "$bin")
lc=$("$dir/loadbench" "$compact")
field() { echo "$1" | cut -d' ' -f"$2"; }
# Compiling the text (parse, check, IR pass), best of three, in this run too.
compile_s=$("$dir/passes" "$big" | cut -d' ' -f2)

printf 'binary benchmark: %s polygons, %.1f MB of text\n' "$polys" "$(echo "$text / 1000000" | bc -l)"
printf '  offc convert             %8.3f s   (compile and write .offb)\n' "${conv_r%% *}"
printf '  offc convert --compact   %8.3f s\n' "${conc_r%% *}"
printf '  compile the text         %8.3f s   (best of 3: parse, check, IR)\n' "$compile_s"
printf '  .offb lossless           %8.1f MB   %5.1f%% of the text   aim <= 35%%: %s\n' \
    "$(echo "$lossless / 1000000" | bc -l)" "$(pct "$lossless")" "$(verdict "$lossless * 100 <= $text * 35")"
printf '  .offb --compact          %8.1f MB   %5.1f%% of the text\n' "$(echo "$small / 1000000" | bc -l)" "$(pct "$small")"
for form in lossless compact; do
    if [ "$form" = lossless ]; then r=$lb; else r=$lc; fi
    t_view=$(field "$r" 1); t_copy=$(field "$r" 2); t_vfile=$(field "$r" 3); t_ir=$(field "$r" 4)
    mb=$(echo "$(field "$r" 5) / 1000000" | bc -l)
    echo "  $form:"
    printf '    memcpy of the same bytes   %8.4f s  %6.0f MB/s\n' "$t_copy" "$(echo "$mb / $t_copy" | bc -l)"
    if [ "$form" = lossless ]; then
        printf '    view load (memory)         %8.4f s  %6.0f MB/s   %.2fx memcpy, aim <= 3x: %s\n' "$t_view" \
            "$(echo "$mb / $t_view" | bc -l)" "$(echo "$t_view / $t_copy" | bc -l)" \
            "$(verdict "$t_view <= 3 * $t_copy")"
        printf '    view load vs compile       %8.1fx faster than compiling the text, aim >= 50x: %s\n' \
            "$(echo "$compile_s / $t_view" | bc -l)" "$(verdict "$compile_s >= 50 * $t_view")"
    else
        printf '    view load (memory)         %8.4f s  %6.0f MB/s   %.2fx memcpy\n' "$t_view" \
            "$(echo "$mb / $t_view" | bc -l)" "$(echo "$t_view / $t_copy" | bc -l)"
    fi
    printf '    view load (file, mapped)   %8.4f s  %6.0f MB/s   %.2fx memcpy\n' "$t_vfile" \
        "$(echo "$mb / $t_vfile" | bc -l)" "$(echo "$t_vfile / $t_copy" | bc -l)"
    printf '    full IR (npsoff_load_file) %8.4f s              %.1fx faster than compiling (80 B a polygon, fresh memory)\n' \
        "$t_ir" "$(echo "$compile_s / $t_ir" | bc -l)"
done
