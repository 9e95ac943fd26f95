#!/usr/bin/env python3
"""mover_drive_bench.py - `make bench`: how many objects the Mover Tool's server steps in real time
while it streams all of them at 60 Hz, and the bytes per second it streams.

A real `offc mover` on examples/cube.off, a client over loopback (examples/mover_client.py's, the
protocol's example) that subscribes to every object's pose at 60 Hz (float32 poses: 28 bytes an
object a frame) and fills the drive's testbed with N - 1 copies of the cube (spinning, falling
under standard gravity, dt 0.01 s, the per-step recording off), then plays 1x for a few seconds
and reads what comes.  A drive keeps real time when the steps it took are the steps real time
asked for (within 3%), it never says it fell behind, and at least 54 frames a second (90% of 60)
reach the client.  N doubles until it does not (or 80,000).  The
machine is shared: the figures are measured under load, and printed as such.

    python3 bench/mover_drive_bench.py OFFC [SECONDS]
"""
import os
import struct
import subprocess
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ beside the example
sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "examples"))
from mover_client import Mover  # noqa: E402


def cpu_seconds(pid):
    """The server's user + system CPU time so far (Linux /proc; 0 elsewhere): the figure the
    machine's load disturbs least."""
    try:
        with open("/proc/%d/stat" % pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


def run(offc, n, seconds):
    p = subprocess.Popen([offc, "mover", "--no-open", "examples/cube.off"], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    try:
        url = p.stdout.readline().strip()
        m = Mover(url)
        m.request({"type": "hello"})
        m.request({"type": "drive", "gravity": 9.80665, "record": False})
        t_add = time.monotonic()
        if n > 1:
            # The add builds the drive again with every copy: on a loaded machine that takes
            # longer than the client's usual 30 s for a reply (about 40 us a copy when quiet),
            # so its wait is sized to the copies; the table prints how long it took.
            m.sock.settimeout(60 + 0.005 * n)
            m.request({"type": "add_object", "doc": 0, "copies": n - 1, "location": [3, 0, 0],
                       "spacing": [3, 0, 3], "angular": [0.3, 0.2, 0.1]})
            m.sock.settimeout(30)
        t_add = time.monotonic() - t_add
        m.request({"type": "subscribe", "rate": 60, "precision": 32, "detail": [0]})
        m.frames.clear()
        m.request({"type": "play"})
        t0 = time.monotonic()
        cpu0 = cpu_seconds(p.pid)
        first = None
        frames, nbytes, behind, last_step = 0, 0, False, 0
        while time.monotonic() - t0 < seconds:
            binary, data = m.receive()
            if not binary or struct.unpack_from("<I", data, 0)[0] != 0x5453464F:
                continue
            h = struct.unpack_from("<16I", data, 0)
            if h[8] != n:
                continue
            now = time.monotonic()
            step = h[4] | h[5] << 32
            if first is None:
                first = (now, step)
                continue
            frames += 1
            nbytes += len(data)
            behind |= bool(h[3] & 4)
            last_step = step
        cpu = cpu_seconds(p.pid) - cpu0
        wall = time.monotonic() - t0
        m.request({"type": "pause"})
        if first is None or frames == 0:  # no frame of N objects came: nothing kept time
            return {"n": n, "fps": 0.0, "bytes": 0.0, "ratio": 0.0, "behind": True, "frame": 0.0,
                    "add": t_add, "cpu": cpu / wall}
        elapsed = now - first[0]
        steps = last_step - first[1]
        return {"n": n, "fps": frames / elapsed, "bytes": nbytes / elapsed, "ratio": steps / (elapsed / 0.01),
                "behind": behind, "frame": nbytes / max(frames, 1), "add": t_add, "cpu": cpu / wall}
    finally:
        p.terminate()
        p.wait()


def server_latency(offc, presses=300):
    """The server's part of the input latency: a control move sent over loopback to the first
    state frame that carries its request's id (the jet playing at 1x, 60 frames a second)."""
    p = subprocess.Popen([offc, "mover", "--no-open", "examples/jet.off"], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    try:
        m = Mover(p.stdout.readline().strip())
        m.request({"type": "hello"})
        m.request({"type": "subscribe"})
        m.request({"type": "play"})
        lat = []
        for i in range(presses):
            mid = m.next_id
            m.next_id += 1
            t = time.monotonic()
            m.send({"type": "set_control", "v": 2, "id": mid, "control": "throttle",
                    "translation": [0.06 + 0.001 * (i % 2), 0, 0]})
            while True:
                binary, data = m.receive()
                if binary and struct.unpack_from("<I", data, 0)[0] == 0x5453464F and \
                        struct.unpack_from("<I", data, 56)[0] >= mid:
                    break
            lat.append((time.monotonic() - t) * 1000)
            time.sleep(0.02)
        lat.sort()
        return lat[len(lat) // 2], lat[int(0.99 * len(lat))]
    finally:
        p.terminate()
        p.wait()


def main(argv):
    offc = argv[1] if len(argv) > 1 else "build/offc"
    seconds = float(argv[2]) if len(argv) > 2 else 4.0
    print("Mover Tool drive benchmark (measured under load on a shared 2-core machine)")
    med, p99 = server_latency(offc)
    print("  the server's part of the input latency (a client over loopback): median %.2f ms, p99 %.2f ms" % (med, p99))
    best, best_bytes = 0, 0.0
    n = 1250
    while n <= 80000:
        r = run(offc, n, seconds)
        real = r["ratio"] >= 0.97 and not r["behind"] and r["fps"] >= 54
        print("  %6d objects: %4.1f frames/s of %7.0f bytes, %6.2f MB/s streamed; simulated/real time %.3f; "
              "server CPU %.2f s a second; added in %.2f s%s"
              % (r["n"], r["fps"], r["frame"], r["bytes"] / 1e6, r["ratio"], r["cpu"], r["add"],
                 "" if real else "  (not real time)"))
        if real:
            best, best_bytes = n, r["bytes"]
        else:
            break
        n *= 2
    print("  objects stepped in real time while streaming all of them at 60 Hz: %d, %.2f MB/s streamed (aim >= 10000): %s"
          % (best, best_bytes / 1e6, "PASS" if best >= 10000 else "MISS"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
