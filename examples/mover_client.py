#!/usr/bin/env python3
"""mover_client.py - drive the jet over the Mover Tool's WebSocket protocol, from a program.

The protocol (docs/mover-protocol.md) is public: anything that speaks it can drive the tool, as
a hardware stick bridge or another simulator would.  This client uses only Python's standard
library: it does the HTTP and WebSocket (RFC 6455) framing itself, in a few lines.

    offc mover --no-open examples/jet.off          # prints http://127.0.0.1:PORT/?token=T
    python3 examples/mover_client.py URL [--offc build/offc --file examples/jet.off]

It flies the jet - full throttle, the stick back for half a second, released - reads the state
frames and the recorded history, exports the drive as a script and as CSV, and checks what it
gets back.  With --offc it also replays the script with `offc sim --script` and checks that the
CSV is the same, byte for byte.  Exit status 0 when every check holds, 1 otherwise.
"""
import base64
import hashlib
import json
import os
import socket
import struct
import subprocess
import sys
import tempfile
import urllib.parse

GUID = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11"


class Mover:
    """One WebSocket to a running `offc mover`."""

    def __init__(self, url):
        u = urllib.parse.urlparse(url)
        self.host, self.port = u.hostname, u.port
        token = urllib.parse.parse_qs(u.query)["token"][0]
        self.hostport = "%s:%d" % (self.host, self.port)
        # The cookie the first request would set (docs/mover-protocol.md: a script may send it).
        cookie = "offc_mover_%d=%s" % (self.port, token)
        self.sock = socket.create_connection((self.host, self.port), timeout=30)
        key = base64.b64encode(os.urandom(16)).decode()
        request = ("GET / HTTP/1.1\r\nHost: %s\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                   "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n"
                   "Sec-WebSocket-Protocol: offc-mover-1\r\nOrigin: http://%s\r\nCookie: %s\r\n\r\n"
                   % (self.hostport, key, self.hostport, cookie))
        self.sock.sendall(request.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(1)
            if not chunk:
                raise IOError("the server closed the connection during the upgrade")
            head += chunk
        lines = head.decode("latin-1").split("\r\n")
        if " 101 " not in lines[0]:
            raise IOError("the upgrade was refused: " + lines[0])
        accept = base64.b64encode(hashlib.sha1((key + GUID).encode()).digest()).decode()
        if not any(l.lower() == "sec-websocket-accept: " + accept.lower() for l in lines):
            raise IOError("the server's Sec-WebSocket-Accept is wrong")
        self.next_id = 1
        self.frames = []  # binary frames received, in order
        self.messages = []  # JSON messages received that were not replies

    def _read(self, n):
        buf = bytearray(n)
        view, got = memoryview(buf), 0
        while got < n:
            k = self.sock.recv_into(view[got:], n - got)
            if not k:
                raise IOError("the server closed the connection")
            got += k
        return bytes(buf)

    def send(self, msg):
        """A masked text frame, as a client must send."""
        data = json.dumps(msg).encode()
        head = bytes([0x81])
        n = len(data)
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def receive(self):
        """The next whole message: (True, bytes) for binary, (False, dict) for text."""
        payload, opcode = b"", None
        while True:
            b0, b1 = self._read(2)
            op, fin, n = b0 & 0x0F, b0 & 0x80, b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            data = self._read(n)  # the server's frames are not masked
            if op == 0x9:  # ping: pong it back
                self.sock.sendall(bytes([0x8A, 0x80 | len(data)]) + b"\0\0\0\0" + data)
                continue
            if op == 0x8:
                raise IOError("the server closed the WebSocket")
            if op != 0x0:
                opcode = op
            payload += data
            if fin:
                break
        return (True, payload) if opcode == 0x2 else (False, json.loads(payload))

    def request(self, msg):
        """Sends a request and returns its reply (an error raises), keeping what comes between."""
        msg = dict(msg, v=2, id=self.next_id)
        self.next_id += 1
        self.send(msg)
        while True:
            binary, m = self.receive()
            if binary:
                self.frames.append(m)
                continue
            if m.get("id") == msg["id"] and m["type"] in ("reply", "error", "welcome"):
                if m["type"] == "error":
                    raise RuntimeError("%s: %s (%s)" % (msg["type"], m["message"], m["code"]))
                return m
            self.messages.append(m)

    def wait(self, want):
        """Reads on until want(message or frame) is true; returns what made it so."""
        for x in self.messages + self.frames:
            if want(x):
                return x
        while True:
            binary, m = self.receive()
            (self.frames if binary else self.messages).append(m)
            if want(m):
                return m

    def state_frame(self, step=None):
        """The last state frame received (or, with step, the first of that step, waiting for it):
        its step and the driven object's pose and velocity."""
        if step is not None:
            self.wait(lambda x: isinstance(x, bytes) and struct.unpack_from("<I", x, 0)[0] == 0x5453464F
                      and struct.unpack_from("<I", x, 16)[0] == step)
        for f in reversed(self.frames):
            magic, version = struct.unpack_from("<II", f, 0)
            if magic != 0x5453464F or (step is not None and struct.unpack_from("<I", f, 16)[0] != step):
                continue
            h = struct.unpack_from("<16I", f, 0)
            nobjects, precision = h[8], h[9]
            step = h[4] | h[5] << 32
            fmt = "<7d" if precision == 64 else "<7f"
            pose = struct.unpack_from(fmt, f, 80)
            off = 80 + 7 * nobjects * (8 if precision == 64 else 4)
            off = (off + 7) & ~7
            detail = struct.unpack_from("<4I20d", f, off)
            return {"step": step, "position": pose[:3], "quaternion": pose[3:],
                    "euler": detail[4:7], "velocity": detail[7:10]}
        return None


def check(what, ok):
    print(("ok    " if ok else "FAIL  ") + what)
    return ok


def main(argv):
    if len(argv) < 2:
        print(__doc__)
        return 2
    url = argv[1]
    offc = argv[argv.index("--offc") + 1] if "--offc" in argv else None
    jet = argv[argv.index("--file") + 1] if "--file" in argv else None
    m = Mover(url)
    good = True
    welcome = m.request({"type": "hello"})
    good &= check("welcome: protocol %d" % welcome["protocol"], welcome["protocol"] == 2)
    drive = m.wait(lambda x: isinstance(x, dict) and x.get("type") == "drive")
    good &= check("the drive: the jet, with a stick and a throttle",
                  drive is not None and drive["objects"][0]["label"] == "jet"
                  and {"stick", "throttle"} <= {c["name"] for c in drive["objects"][0]["controls"]})
    m.request({"type": "subscribe", "rate": 30, "precision": 64})
    m.request({"type": "reset"})
    # Full throttle, and the stick back 0.2 rad (11.5 degrees) for half a second.
    r = m.request({"type": "set_control", "control": "throttle", "translation": [0.1, 0, 0]})
    good &= check("full throttle, not clamped", r["clamped"] is False)
    m.request({"type": "set_control", "control": "stick", "rotation": [0, 0, 0.2]})
    m.request({"type": "step", "n": 50})
    m.request({"type": "set_control", "control": "stick", "rotation": [0, 0, 0]})
    r = m.request({"type": "step", "n": 150})
    good &= check("200 steps taken", r["step"] == 200)
    f = m.state_frame(200)
    good &= check("a state frame of step 200 came", f is not None and f["step"] == 200)
    good &= check("full throttle sped the jet up (%.3f m/s)" % f["velocity"][0], f["velocity"][0] > 150)
    good &= check("the stick raised the nose (pitch %.4f rad)" % f["euler"][2], f["euler"][2] > 0.01)
    good &= check("straight on: no roll or yaw", f["euler"][0] == 0 and f["euler"][1] == 0)
    # The recorded history: 201 samples of the driven object.
    m.request({"type": "history", "from": 0, "every": 1})
    h = m.wait(lambda x: isinstance(x, bytes) and struct.unpack_from("<I", x, 0)[0] == 0x5348464F)
    count, stride = struct.unpack_from("<I", h, 20)[0], struct.unpack_from("<I", h, 32)[0]
    good &= check("the history has 201 samples of %d values" % stride, count == 201)
    # The drive as a script, and as offc sim's CSV.
    script = m.request({"type": "export", "format": "script"})
    good &= check("the script has the drive's 200 steps and 3 control moves",
                  "\nsteps 200\n" in script["text"] and script["text"].count("\n@") == 3)
    csv = m.request({"type": "export", "format": "csv", "every": 50})
    rows = csv["text"].strip().split("\n")
    good &= check("the CSV has offc sim's header and 5 rows", rows[0].startswith("t,object,x,y,z") and len(rows) == 6)
    if offc and jet:
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "drive.offdrive")
            with open(path, "w") as out:
                out.write(script["text"])
            p = subprocess.run([offc, "sim", "--script", path, "--every", "50", jet], capture_output=True, text=True)
            good &= check("offc sim --script replays it: the same CSV, byte for byte",
                          p.returncode == 0 and p.stdout == csv["text"])
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
