#!/usr/bin/env python3
"""The operator console against hostile local clients (docs/console.md, "Security"), in a private
network namespace (test/netns_run.sh) beside a real-time run on the UDP bus.

An honest page (a WebSocket with the write token, reading everything) keeps getting its status
every 0.2 s and a `set` reply within 1.5 s while, in turn:
- a client that never reads (4 KiB receive buffer) sends 200 requests of 30 KB;
- 50 WebSockets stay open and silent (the caps refuse some), and 50 TCP connections send nothing
  or dribble a header a byte a second;
- 8 clients announce 2 GB frames (resident memory must stay within a few MB);
and: a rebinding Host/Origin pair and a duplicate Origin are refused and logged; a fragmented
message is reassembled; a ping is answered; a `get` without the token is refused on a --write
console; every page has Referrer-Policy: no-referrer; --bind takes one IPv4 or IPv6 address and
warns for a non-loopback one; SIGTERM ends the console within 2 s with the hostile clients still
connected.

usage: test_console_hostile.py HIL_BINARY SCENARIO WORK_DIR
"""
import base64
import json
import os
import shutil
import signal
import socket
import statistics
import struct
import subprocess
import sys
import threading
import time

from checklist import check, report

STATUS_PERIOD_S = 0.2


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def recv_until(s, enough):
    """What the socket gives until `enough(data)`, the end of the stream, a reset or the timeout."""
    data = b""
    try:
        while not enough(data):
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
    except (ConnectionResetError, socket.timeout):
        pass
    return data


def upgrade(port, origin=None, host=None, path="/ws", rcvbuf=None, extra="", timeout=5):
    """A raw WebSocket handshake; returns (socket, status line, rest of the bytes read)."""
    s = socket.socket()
    if rcvbuf:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
    s.settimeout(timeout)
    s.connect(("127.0.0.1", port))
    host = host or f"127.0.0.1:{port}"
    origin_line = f"Origin: {origin}\r\n" if origin else ""
    s.sendall((f"GET {path} HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Key: {base64.b64encode(os.urandom(16)).decode()}\r\nSec-WebSocket-Version: 13\r\n"
               f"{origin_line}{extra}\r\n").encode())
    data = recv_until(s, lambda d: b"\r\n\r\n" in d)
    head, _, rest = data.partition(b"\r\n\r\n")
    return s, head.split(b"\r\n", 1)[0].decode(errors="replace"), rest


def frame(opcode, payload, fin=True):
    """A masked client frame."""
    mask = os.urandom(4)
    n = len(payload)
    head = bytes([(0x80 if fin else 0) | opcode])
    if n < 126:
        head += bytes([0x80 | n])
    elif n < 65536:
        head += bytes([0x80 | 126]) + struct.pack(">H", n)
    else:
        head += bytes([0x80 | 127]) + struct.pack(">Q", n)
    return head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload))


class Reader:
    """Reads the server's frames from a socket."""

    def __init__(self, sock, rest=b""):
        self.s, self.buf = sock, rest

    def _need(self, n):
        while len(self.buf) < n:
            chunk = self.s.recv(65536)
            if not chunk:
                raise ConnectionError("closed")
            self.buf += chunk

    def next(self):
        self._need(2)
        b0, b1 = self.buf[0], self.buf[1]
        n, off = b1 & 0x7F, 2
        if n == 126:
            self._need(4)
            n, off = struct.unpack(">H", self.buf[2:4])[0], 4
        elif n == 127:
            self._need(10)
            n, off = struct.unpack(">Q", self.buf[2:10])[0], 10
        self._need(off + n)
        payload = self.buf[off:off + n]
        self.buf = self.buf[off + n:]
        return b0 & 0x0F, payload


class HonestPage:
    """The operator's page: holds the token, reads everything, times its status messages."""

    def __init__(self, port, token):
        self.sock, self.status, _ = None, None, None
        self.sock, line, rest = upgrade(port, origin=f"http://127.0.0.1:{port}", path=f"/ws?token={token}")
        if "101" not in line:
            raise RuntimeError(f"the honest page was refused: {line}")
        self.sock.settimeout(None)
        self.token, self.reader = token, Reader(self.sock, rest)
        self.lock = threading.Lock()
        self.status_times, self.replies, self.hello = [], {}, None
        self.closed = False
        self.lock_send = threading.Lock()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        try:
            while True:
                op, payload = self.reader.next()
                if op == 0x9:
                    with self.lock_send:
                        self.sock.sendall(frame(0xA, payload))
                    continue
                if op != 0x1:
                    continue
                m = json.loads(payload)
                now = time.monotonic()
                with self.lock:
                    if m.get("type") == "status":
                        self.status_times.append(now)
                    elif m.get("type") == "hello":
                        self.hello = m
                    elif m.get("type") == "reply" and "req" in m:
                        self.replies[m["req"]] = (now, m)
        except (ConnectionError, OSError, ValueError):
            self.closed = True

    def request(self, msg, timeout=5.0):
        req = int(time.monotonic() * 1e6)
        msg = dict(msg, req=req)
        t0 = time.monotonic()
        with self.lock_send:
            self.sock.sendall(frame(0x1, json.dumps(msg).encode()))
        while time.monotonic() - t0 < timeout:
            with self.lock:
                if req in self.replies:
                    t, m = self.replies.pop(req)
                    return t - t0, m
            time.sleep(0.005)
        return None, None

    def gaps_since(self, t0):
        with self.lock:
            t = [x for x in self.status_times if x >= t0]
        return [b - a for a, b in zip(t, t[1:])]


def status_ok(name, page, t0, t1):
    gaps = page.gaps_since(t0)
    span = t1 - t0
    n = len(gaps) + 1
    if not gaps:
        check(f"{name}: the honest page gets its status every 0.2 s (±50 %)", False, "no status at all")
        return
    mean = statistics.mean(gaps)
    late = sorted(gaps)[int(0.99 * (len(gaps) - 1))]
    worst = max(gaps)
    print(f"  measured, {name}: {n} status in {span:.1f} s, mean gap {mean * 1000:.0f} ms, 99th percentile "
          f"{late * 1000:.0f} ms, longest {worst * 1000:.0f} ms")
    check(f"{name}: the honest page gets its status every 0.2 s (±50 %)",
          0.1 <= mean <= 0.3 and late <= 0.3 and n >= 0.5 * span / STATUS_PERIOD_S,
          f"{n} status in {span:.1f} s, mean gap {mean * 1000:.0f} ms, 99th percentile {late * 1000:.0f} ms, "
          f"longest {worst * 1000:.0f} ms")


def set_ok(name, page, value):
    dt, m = page.request({"op": "set", "name": "smc.boundary_layer_psi", "value": value, "token": page.token})
    print(f"  measured, {name}: set answered in {'(none)' if dt is None else f'{dt * 1000:.0f} ms'}")
    check(f"{name}: a set from the honest page is answered within 1.5 s", dt is not None and dt <= 1.5 and m.get("ok"),
          f"{'no reply' if dt is None else f'{dt * 1000:.0f} ms'} {m.get('text') if m else ''}")


def http_get(port, path="/", host=None, timeout=5):
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.sendall(f"GET {path} HTTP/1.1\r\nHost: {host or f'127.0.0.1:{port}'}\r\nConnection: close\r\n\r\n".encode())
        data = recv_until(s, lambda d: False)  # to the end of the stream
    head = data.split(b"\r\n\r\n", 1)[0].decode(errors="replace")
    return head.split("\r\n", 1)[0], head


def close_all(socks):
    for s in socks:
        try:
            s.close()
        except OSError:
            pass


def main():
    hil, scenario, work = sys.argv[1], sys.argv[2], os.path.abspath(sys.argv[3])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)

    # --bind: one address, IPv4 or IPv6; a warning for a network address.
    r = subprocess.run([hil, "console", "--bind", "0.0.0.0:9999,127.0.0.1", "--port", "0"],
                       capture_output=True, text=True, timeout=30)
    check("--bind '0.0.0.0:9999,127.0.0.1' is refused, naming the option", r.returncode == 1 and "--bind" in r.stderr,
          f"exit {r.returncode}: {r.stderr.strip()[-200:]}")
    for bind, warned in (("::1", False), ("0.0.0.0", True)):
        p = subprocess.Popen([hil, "console", "--bind", bind, "--port", "0"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = p.stdout.readline().strip()
        time.sleep(0.3)
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=10)
        if bind == "::1":
            check("--bind ::1 serves on IPv6, its URL in brackets", line.startswith("console: http://[::1]:"), line)
        else:
            check("--bind 0.0.0.0 warns that the console is on the network, with its addresses",
                  "warning" in err and "SSH tunnel" in err and "http://" in err, err.strip()[-300:])

    # The bench: a real-time run on the UDP bus, and a console with write access.
    run = subprocess.Popen([hil, "run", "--can", "udp", "--scenario", scenario, "--controller", "smc",
                            "--duration", "150", "--out", os.path.join(work, "run")],
                           stdout=open(os.path.join(work, "run.log"), "w"), stderr=subprocess.STDOUT)
    port = free_port()
    log_path = os.path.join(work, "console.log")
    console = subprocess.Popen([hil, "console", "--write", "--port", str(port), "--can", "udp"],
                               stdout=subprocess.PIPE, stderr=open(log_path, "w"), text=True)
    line = console.stdout.readline()
    token = line.split("token=", 1)[1].strip() if "token=" in line else ""
    check("the console prints its URL with the token", bool(token), line)
    if not token:
        run.send_signal(signal.SIGINT)
        return report()
    hostile = []
    try:
        page = HonestPage(port, token)
        t_end = time.monotonic() + 20
        while time.monotonic() < t_end:  # the ECU answers once the run is up
            dt, m = page.request({"op": "get", "name": "smc.boundary_layer_psi", "token": token}, timeout=2)
            if m and m.get("ok"):
                break
            time.sleep(0.5)
        check("the honest page reads a parameter from the running ECU", bool(m and m.get("ok")), f"{m}")

        t0 = time.monotonic()
        time.sleep(3)
        status_ok("undisturbed", page, t0, time.monotonic())
        set_ok("undisturbed", page, 0.3)
        base_kib = rss_kib(console.pid)

        # Headers of the page.
        status, head = http_get(port, "/")
        check("the page is served with Referrer-Policy: no-referrer", "200" in status and
              "referrer-policy: no-referrer" in head.lower(), head)

        # 1. A client that never reads, with a small receive buffer, sending 200 requests of 30 KB.
        s, line, _ = upgrade(port, origin=f"http://127.0.0.1:{port}", rcvbuf=4096)
        check("slow reader: its WebSocket is accepted", "101" in line, line)
        s.setblocking(False)
        big = json.dumps({"op": "get", "name": "controller", "req": "x" * 30000}).encode()
        sent = 0
        t0 = time.monotonic()

        def flood():
            nonlocal sent
            for _ in range(200):
                data = frame(0x1, big)
                view = memoryview(data)
                while view and time.monotonic() - t0 < 8:
                    try:
                        n = s.send(view)
                        view = view[n:]
                    except BlockingIOError:
                        time.sleep(0.01)
                    except OSError:
                        return
                if view:
                    return
                sent += 1
        flooder = threading.Thread(target=flood)
        flooder.start()
        time.sleep(1)
        set_ok("slow reader", page, 0.31)
        new_page = HonestPage(port, token)
        time.sleep(1)
        check("slow reader: a new page gets its hello at once", new_page.hello is not None)
        new_page.sock.close()
        flooder.join()
        time.sleep(max(0.0, t0 + 6 - time.monotonic()))
        status_ok("slow reader", page, t0, time.monotonic())
        print(f"  (the slow reader got {sent} of its 200 requests of 30 KB into the console)")
        hostile.append(s)

        # 2. Eight clients announce 2 GB frames and send 8 MB of it.
        t0 = time.monotonic()
        closed_early = 0
        for _ in range(8):
            ws, line, _ = upgrade(port, origin=f"http://127.0.0.1:{port}", host=f"localhost:{port}")
            if "101" not in line:
                continue
            ws.sendall(bytes([0x81, 0x80 | 127]) + struct.pack(">Q", 2 ** 31) + os.urandom(4))
            try:
                for _ in range(128):
                    ws.sendall(b"\0" * 65536)
            except OSError:
                closed_early += 1
            hostile.append(ws)
        time.sleep(1)
        grown = rss_kib(console.pid) - base_kib
        print(f"  measured: resident memory {base_kib / 1024:.1f} MB before the 2 GB frames, {grown / 1024:+.1f} MB after")
        check("8 frames announcing 2 GB: resident memory stays within a few MB of its baseline", grown < 16 * 1024,
              f"{base_kib / 1024:.1f} MB before, {grown / 1024:+.1f} MB after")
        check("... and the console closed those connections before taking the payload", closed_early == 8,
              f"{closed_early} of 8 closed while sending")
        status_ok("2 GB frames", page, t0, time.monotonic())

        # 3. DNS rebinding, duplicate Origin; the console logs them.
        s, line, _ = upgrade(port, origin=f"http://evil.test:{port}", host=f"evil.test:{port}")
        s.close()
        check("Host: evil.test:PORT with Origin: http://evil.test:PORT is refused", "101" not in line, line)
        status, _ = http_get(port, "/", host=f"evil.test:{port}")
        check("... and the page itself is not served to Host evil.test", "421" in status, status)
        s, line, _ = upgrade(port, origin=f"http://127.0.0.1:{port}", extra="Origin: http://evil.test\r\n")
        s.close()
        check("two Origin headers are refused", "101" not in line, line)
        s, line, _ = upgrade(port, origin=f"http://localhost:{port}", host=f"localhost:{port}")
        check("localhost:PORT is this console's origin too", "101" in line, line)
        s.close()

        # 3b. Without the token a get is refused (no ParamSet), fragments are reassembled, pings answered.
        s, line, rest = upgrade(port, origin=f"http://127.0.0.1:{port}")
        rd = Reader(s, rest)
        msg = json.dumps({"op": "get", "name": "smc.boundary_layer_psi", "req": 7}).encode()
        s.sendall(frame(0x1, msg[:10], fin=False) + frame(0x0, msg[10:20], fin=False) + frame(0x0, msg[20:]))
        s.sendall(frame(0x9, b"are you there"))
        got_pong = reply = None
        t_wait = time.monotonic()
        while time.monotonic() - t_wait < 5 and (got_pong is None or reply is None):
            op, payload = rd.next()
            if op == 0xA:
                got_pong = payload
            elif op == 0x1:
                m = json.loads(payload)
                if m.get("type") == "reply" and m.get("req") == 7:
                    reply = m
        s.close()
        check("a message in three fragments is reassembled and answered", reply is not None, f"{reply}")
        check("a get without the token on a --write console is refused, saying why",
              reply is not None and not reply.get("ok") and "token" in reply.get("text", ""), f"{reply}")
        check("a ping is answered with its payload", got_pong == b"are you there", f"{got_pong}")

        # 4. 50 silent WebSockets; 50 silent TCP connections; 50 connections dribbling a header.
        t0 = time.monotonic()
        accepted = refused = 0
        for _ in range(50):
            ws, line, _ = upgrade(port, origin=f"http://127.0.0.1:{port}")
            if "101" in line:
                accepted += 1
                hostile.append(ws)
            else:
                refused += 1
                ws.close()
        print(f"  ({accepted} silent WebSockets accepted, {refused} refused: the console is full)")
        check("50 silent WebSockets: the caps take some and refuse the rest (503)", accepted > 0 and accepted < 50,
              f"{accepted} accepted, {refused} refused")
        silent = [socket.create_connection(("127.0.0.1", port)) for _ in range(50)]
        dribble = [socket.create_connection(("127.0.0.1", port)) for _ in range(50)]
        for d in dribble:
            d.sendall(b"G")
        t_http = time.monotonic()
        status, _ = http_get(port, "/console.js")
        check("with 100 more connections holding no whole request, the page still loads",
              "200" in status and time.monotonic() - t_http < 2, f"{status} in {time.monotonic() - t_http:.2f} s")
        for i in range(4):
            time.sleep(1)
            for d in dribble:
                try:
                    d.sendall(b"ET / HTTP/1.1\r\n"[i:i + 1])
                except OSError:
                    pass
        set_ok("idle connections", page, 0.32)
        time.sleep(max(0.0, t0 + 8 - time.monotonic()))
        status_ok("idle connections", page, t0, time.monotonic())
        alive = 0
        for d in silent + dribble:
            d.setblocking(False)
            try:
                alive += 0 if d.recv(1) == b"" else 1
            except BlockingIOError:
                alive += 1
            except OSError:
                pass
        check("the connections without a whole request are closed after the header timeout (5 s)", alive == 0,
              f"{alive} of 100 still open")
        close_all(silent + dribble)
        time.sleep(max(0.0, t0 + 21.5 - time.monotonic()))  # pinged at 10 s, closed at 20 s
        still = 0
        for ws in hostile:
            ws.setblocking(False)
            try:
                while ws.recv(1 << 20):  # what the console sent before it closed, then b""
                    pass
            except BlockingIOError:  # no end of stream: still open
                still += 1
            except OSError:
                pass
        check("the silent WebSockets and the slow reader are closed by the server (no pong within 20 s)", still == 0,
              f"{still} of {len(hostile)} still open")
        close_all(hostile)
        hostile.clear()

        set_ok("after it all", page, 0.3)
        check("the honest page was never closed", not page.closed)

        # 5. SIGTERM with a reader that reads nothing and silent WebSockets connected.
        for _ in range(10):
            ws, line, _ = upgrade(port, origin=f"http://127.0.0.1:{port}", rcvbuf=4096)
            hostile.append(ws)
        for ws in hostile[:2]:
            try:
                ws.sendall(frame(0x1, json.dumps({"op": "get", "name": "controller"}).encode()) * 50)
            except OSError:
                pass
        time.sleep(1)
        t_term = time.monotonic()
        console.send_signal(signal.SIGTERM)
        try:
            code = console.wait(timeout=10)
        except subprocess.TimeoutExpired:
            code = None
        took = time.monotonic() - t_term
        print(f"  measured: SIGTERM to exit {took:.2f} s with {len(hostile)} hostile clients connected")
        check("SIGTERM ends the console within 2 s, hostile clients connected", code == 0 and took <= 2.0,
              f"exit {code} after {took:.2f} s")
        log = open(log_path).read()
        check("the console logged the refused Host and Origin", "evil.test" in log and "Origin headers" in log,
              log[-600:])
        check("... and the 2 GB frames", "announced" in log, log[-600:])
    finally:
        close_all(hostile)
        if console.poll() is None:
            console.kill()
        run.send_signal(signal.SIGINT)
        try:
            run.wait(timeout=30)
        except subprocess.TimeoutExpired:
            run.kill()
    return report()


if __name__ == "__main__":
    sys.exit(main())
