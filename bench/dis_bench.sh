#!/bin/sh
# dis_bench.sh - the DIS figures of `make bench`: disbench (the codec, dead reckoning, loopback
# rates, 10,000 entities at their heartbeat), then the traffic dead reckoning saves on the jet's
# test drive (examples/jet.off, the README's controls, 10 s): Entity State PDUs a second with
# each algorithm and the default thresholds, against one every step.  The runs go as fast as
# they can (no --realtime: timestamps from simulated time), to a loopback port nothing reads.
# usage: dis_bench.sh OFFC BUILD_BENCH_DIR
set -eu
offc=$1
dir=$2
"$dir/disbench"
duration=10
dt=0.01
steps=$(awk -v d=$duration -v t=$dt 'BEGIN { printf "%d", d / t + 0.5 }')
every=$(awk -v s=$steps -v d=$duration 'BEGIN { printf "%.0f", (s + 1) / d }')
echo "  the jet's test drive ($duration s, full throttle, stick 10 degrees back for 1 s): Entity State PDUs"
echo "    every step (no dead reckoning): $((steps + 1)) PDUs, $every a second, $(( (steps + 1) * 144 / duration )) bytes a second"
for dr in rvw fvw rpw fpw rvb static; do
    line=$("$offc" sim examples/jet.off --gravity 9.80665 --duration $duration --dt $dt --every 1000 \
        --control throttle.trans=0.1,0,0 --control stick.rot=0,0,10 --control stick.rot=0,0,0@1 \
        --dis 127.0.0.1:3919 --dis-dr $dr 2>&1 >/dev/null | grep 'offc: dis: sent')
    n=$(echo "$line" | sed -n 's/.*sent \([0-9]*\) Entity State PDUs.*/\1/p')
    awk -v dr=$dr -v n="$n" -v d=$duration -v all=$((steps + 1)) \
        'BEGIN { printf "    %-6s %4d PDUs, %6.2f a second, %5.0f bytes a second: %5.1f times fewer\n", dr, n, n / d, n * 144 / d, all / n }'
done
