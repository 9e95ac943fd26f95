#!/bin/sh
# mover_client.sh - make check's run of examples/mover_client.py against a real offc mover: the
# public protocol driven by a program of its own (docs/mover-protocol.md, "An example client").
# usage: tests/mover_client.sh OFFC
set -eu
OFFC=${1:-build/offc}
dir=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; rm -rf "$dir"' EXIT
cp examples/jet.off "$dir/jet.off"
"$OFFC" mover --no-open "$dir/jet.off" > "$dir/out" 2> "$dir/err" &
pid=$!
i=0
while [ ! -s "$dir/out" ]; do
  i=$((i + 1))
  if [ $i -gt 300 ] || ! kill -0 "$pid" 2>/dev/null; then echo "mover_client: offc mover did not start:"; cat "$dir/err"; exit 1; fi
  sleep 0.1
done
url=$(head -n 1 "$dir/out")
python3 examples/mover_client.py "$url" --offc "$OFFC" --file "$dir/jet.off"
kill "$pid"
wait "$pid"
