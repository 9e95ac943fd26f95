#!/bin/sh
# run.sh - runs fuzz targets one after another and prints a table of what each did.
#
#   tests/fuzz/run.sh [--fresh] FUZZ_DIR SECONDS TARGET...
#
# TARGET is a stage: parse, compile, normalise, write (text inputs: seeded with every example
# and golden input, with the dictionary generated from the language tables), load (.offb
# inputs: seeded with the examples compiled), dis (DIS datagrams: seeded with well-formed PDUs a
# small program writes with the DIS library), geomview (the Geomview OFF reader, seeded from
# tests/interop) or mover (the Mover Tool's messages, seeded from
# tests/fuzz/mover-seeds).  Each runs SECONDS from FUZZ_DIR/corpus-TARGET,
# which keeps what it finds for the next run (with --fresh, from an empty FUZZ_DIR/smoke-TARGET
# instead, so that a short run's time goes to fuzzing, not to replaying a corpus grown by
# earlier runs); its log is FUZZ_DIR/TARGET.log and anything it
# catches is saved as FUZZ_DIR/artifacts/TARGET-crash-... (or -leak-, -timeout-, -oom-).
# Beside the executions a second of wall-clock time, the table gives them per second of CPU
# time the target used: on a shared machine that is what one idle core would do.
# Every target runs even when one fails; the exit status is 1 when any failed (a crash, a leak,
# a sanitizer report, a hang past 10 s or 2 GB of memory), 2 on misuse.  Used by `make fuzz`
# and `make fuzz-smoke` (docs/fuzzing.md).
set -u

fresh=""
if [ "${1:-}" = --fresh ]; then
    fresh=1
    shift
fi
if [ $# -lt 3 ]; then
    echo "usage: run.sh [--fresh] FUZZ_DIR SECONDS TARGET..." >&2
    exit 2
fi
dir=$1
seconds=$2
shift 2
case $seconds in
'' | *[!0-9]*)
    echo "run.sh: SECONDS must be a whole number, not '$seconds'" >&2
    exit 2
    ;;
esac

mkdir -p "$dir/artifacts"
# The CPU seconds (user + system) this shell's children have used so far.  `times` must run
# in this shell (in a subshell it would count the subshell's children), so it writes a file.
child_cpu() {
    times >"$dir/times.txt"
    awk 'NR == 2 {
        t = 0
        for (i = 1; i <= 2; i++) { split($i, p, "m"); sub("s", "", p[2]); t += p[1] * 60 + p[2] }
        printf "%.2f", t
    }' "$dir/times.txt"
}

failed=""
rows=""
for t in "$@"; do
    bin=$dir/fuzz_$t
    # -max_len: 64 kB, past the scanner's 16 kB read buffer and 4 kB sniffing prefix.
    max_len=65536
    case $t in
    load) seeds=$dir/seeds-load opts="" ;;
    # The DIS decoder: datagrams, at most MAX_PDU_SIZE_OCTETS (8 kB).
    dis) seeds=$dir/seeds-dis opts="" max_len=8192 ;;
    # The Mover Tool's message handler: requests of a few kB (docs of the Mover Tool).
    mover) seeds=tests/fuzz/mover-seeds opts="" max_len=8192 ;;
    # The text targets: the generated dictionary, and a schedule that mutates an input less the
    # longer it takes (the 25 kB examples cost twenty times a small input reaching the same code).
    # The Geomview OFF reader: seeded with the hand-written edge cases of the interop tests.
    geomview) seeds=tests/interop opts="" ;;
    parse | compile | normalise | write)
        seeds=$dir/seeds-text opts="-dict=$dir/npsoff.dict -entropic_scale_per_exec_time=1"
        ;;
    *)
        echo "run.sh: no fuzz target '$t'" >&2
        exit 2
        ;;
    esac
    if [ ! -x "$bin" ] || [ ! -d "$seeds" ]; then
        echo "run.sh: '$bin' or its seeds '$seeds' are missing; run make first" >&2
        exit 2
    fi
    corpus=$dir/corpus-$t
    if [ -n "$fresh" ]; then
        corpus=$dir/smoke-$t
        rm -rf "$corpus"
    fi
    log=$dir/$t.log
    mkdir -p "$corpus"
    rc=0
    child_cpu >"$dir/cpu0.txt"
    "$bin" -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$dir/artifacts/$t-" $opts "$corpus" "$seeds" >"$log" 2>&1 || rc=$?
    child_cpu >"$dir/cpu1.txt"
    cpu=$(awk 'NR == FNR { a = $1; next } { printf "%.1f", $1 - a }' "$dir/cpu0.txt" "$dir/cpu1.txt")
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    per_cpu=$(awk -v n="${runs:-0}" -v c="$cpu" 'BEGIN { if (c > 0 && n > 0) printf "%.0f", n / c; else print "?" }')
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
    new=$(sed -n 's/^stat::new_units_added: *//p' "$log")
    cov=$(sed -n 's/.* cov: \([0-9]*\) .*/\1/p' "$log" | tail -1)
    kept=$(find "$corpus" -type f | wc -l | tr -d ' ')
    status=ok
    if [ "$rc" -ne 0 ]; then
        status="FAILED (exit $rc)"
        failed="$failed $t"
        echo "== fuzz_$t failed (exit $rc); the end of $log:"
        tail -n 30 "$log"
    fi
    echo "fuzz_$t: ${runs:-?} executions in ${seconds} s, ${rate:-?} a second (${per_cpu} a CPU second); coverage ${cov:-?} edges, ${kept} inputs kept; $status"
    rows="$rows$(printf '%-15s %11s %8s %7s %8s %8s %6s %7s  %s' "fuzz_$t" "${runs:-?}" "${rate:-?}" "$cpu" "$per_cpu" \
        "${cov:-?}" "${new:-?}" "$kept" "$status")
"
done

echo
printf '%-15s %11s %8s %7s %8s %8s %6s %7s  %s\n' target executions "per s" "CPU s" "per CPU" coverage new corpus status
printf '%s' "$rows"
if [ -n "$failed" ]; then
    echo "fuzz: failed:$failed (logs in $dir, inputs in $dir/artifacts)"
    exit 1
fi
