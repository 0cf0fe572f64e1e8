#!/usr/bin/env python3
"""web_client.py - independent clients of mocap-web for the tests: a small
WebSocket client of our own (stdlib only, RFC 6455 framing written out, so
that it can also send what a browser never would) and a Chrome DevTools
Protocol client that drives Debian's headless chromium.

  web_client.py browser CDP_PORT SECONDS SHOT.png   the page in chromium:
        frames arriving per second counted inside the page over SECONDS,
        a screenshot checked by pixels (cameras, skeleton)
  web_client.py clients HOST:PORT N SECONDS          N WebSocket clients at
        once, skeleton texts each received
  web_client.py sample CDP_PORT                      one look at the page:
        "ms skeletons connects badge stale"
  web_client.py bad HOST:PORT TOKEN                  malformed, binary,
        oversized and unauthorised messages, an oversized HTTP request
Prints "result key=value" lines; exit 0 when it could run at all (the
shell test judges the values), 1 when it could not connect.
"""
import base64
import json
import os
import select
import socket
import struct
import sys
import time
import urllib.request


class WS:
    """A WebSocket client over one TCP socket."""

    def __init__(self, host, port, path="/ws", protocol="mocap",
                 origin=None, timeout=5.0):
        self.s = socket.create_connection((host, port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        req = ("GET %s HTTP/1.1\r\nHost: %s:%d\r\nUpgrade: websocket\r\n"
               "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
               "Sec-WebSocket-Version: 13\r\n" % (path, host, port, key))
        if protocol:
            req += "Sec-WebSocket-Protocol: %s\r\n" % protocol
        if origin:
            req += "Origin: %s\r\n" % origin
        self.s.sendall((req + "\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.s.recv(4096)
            if not chunk:
                raise ConnectionError("closed during the handshake: %r" % head)
            head += chunk
        head, self.buf = head.split(b"\r\n\r\n", 1)
        self.status = head.split(b"\r\n")[0].decode(errors="replace")
        if " 101 " not in self.status + " ":
            raise ConnectionError("handshake refused: " + self.status)
        self.close_code = None
        self.close_reason = ""

    def send(self, payload, opcode=1, fin=True):
        if isinstance(payload, str):
            payload = payload.encode()
        mask = os.urandom(4)
        n = len(payload)
        b0 = (0x80 if fin else 0) | opcode
        if n < 126:
            hdr = struct.pack("!BB", b0, 0x80 | n)
        elif n < 65536:
            hdr = struct.pack("!BBH", b0, 0x80 | 126, n)
        else:
            hdr = struct.pack("!BBQ", b0, 0x80 | 127, n)
        body = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.s.sendall(hdr + mask + body)

    def _need(self, n, deadline):
        while len(self.buf) < n:
            left = deadline - time.time()
            if left <= 0:
                return False
            r, _, _ = select.select([self.s], [], [], left)
            if not r:
                return False
            chunk = self.s.recv(65536)
            if not chunk:
                raise ConnectionError("closed")
            self.buf += chunk
        return True

    def recv(self, timeout=5.0):
        """(opcode, payload) or None on timeout; a close frame sets
        close_code and returns (8, payload)."""
        deadline = time.time() + timeout
        if not self._need(2, deadline):
            return None
        b0, b1 = self.buf[0], self.buf[1]
        n, off = b1 & 0x7F, 2
        if n == 126:
            if not self._need(4, deadline):
                return None
            n, off = struct.unpack("!H", self.buf[2:4])[0], 4
        elif n == 127:
            if not self._need(10, deadline):
                return None
            n, off = struct.unpack("!Q", self.buf[2:10])[0], 10
        if not self._need(off + n, deadline):
            return None
        payload, self.buf = self.buf[off:off + n], self.buf[off + n:]
        op = b0 & 0x0F
        if op == 8:
            self.close_code = struct.unpack("!H", payload[:2])[0] if len(payload) >= 2 else 1005
            self.close_reason = payload[2:].decode(errors="replace")
        return op, payload

    def texts(self, seconds):
        """Every text in the next seconds, decoded."""
        out, end = [], time.time() + seconds
        while time.time() < end:
            m = self.recv(max(0.01, end - time.time()))
            if m is None:
                continue
            if m[0] == 8:
                break
            if m[0] == 1:
                out.append(json.loads(m[1]))
        return out

    def reply(self, seconds=3.0):
        """The next "reply" text (skipping the stream), or a close."""
        end = time.time() + seconds
        while time.time() < end:
            m = self.recv(max(0.01, end - time.time()))
            if m is None:
                continue
            if m[0] == 8:
                return {"t": "close", "code": self.close_code,
                        "reason": self.close_reason}
            if m[0] == 1:
                j = json.loads(m[1])
                if j.get("t") == "reply":
                    return j
        return None

    def close(self):
        try:
            self.s.close()
        except OSError:
            pass


def result(**kv):
    for k, v in kv.items():
        print("result %s=%s" % (k, v))
    sys.stdout.flush()


# --- chromium over the DevTools protocol -----------------------------------
class CDP:
    def __init__(self, port, timeout=30.0):
        end = time.time() + timeout
        while True:
            try:
                with urllib.request.urlopen("http://127.0.0.1:%d/json/list" % port, timeout=2) as r:
                    pages = [p for p in json.load(r) if p.get("type") == "page"]
                if pages:
                    break
            except OSError:
                pass
            if time.time() > end:
                raise ConnectionError("no chromium page on DevTools port %d" % port)
            time.sleep(0.3)
        url = pages[0]["webSocketDebuggerUrl"]
        hostport, path = url[len("ws://"):].split("/", 1)
        host, p = hostport.split(":")
        self.ws = WS(host, int(p), "/" + path, protocol=None, timeout=30)
        self.n = 0

    def call(self, method, **params):
        self.n += 1
        self.ws.send(json.dumps({"id": self.n, "method": method, "params": params}))
        while True:
            m = self.ws.recv(60)
            if m is None:
                raise TimeoutError(method)
            if m[0] == 1:
                j = json.loads(m[1])
                if j.get("id") == self.n:
                    if "error" in j:
                        raise RuntimeError("%s: %s" % (method, j["error"]))
                    return j["result"]

    def js(self, expr):
        r = self.call("Runtime.evaluate", expression=expr, returnByValue=True)
        return r["result"].get("value")


def hex_rgb(h):
    return tuple(int(h[i:i + 2], 16) for i in (1, 3, 5))


def near(px, rgb, tol=40):
    return all(abs(int(a) - b) <= tol for a, b in zip(px[:3], rgb))


def browser(port, seconds, shot):
    from PIL import Image
    cdp = CDP(port)
    # the page's size, whatever the headless window's frame takes
    cdp.call("Emulation.setDeviceMetricsOverride", width=1280, height=800,
             deviceScaleFactor=1, mobile=False)
    end = time.time() + 20
    while time.time() < end and not cdp.js("window.mocapStats && mocapStats.skeletons > 0 && !!window.mocapView && mocapView.cams.length > 0"):
        time.sleep(0.2)
    t0, n0 = cdp.js("[performance.now(), mocapStats.skeletons]")
    time.sleep(seconds)
    t1, n1 = cdp.js("[performance.now(), mocapStats.skeletons]")
    rate = (n1 - n0) * 1000.0 / (t1 - t0)
    result(page_seconds="%.2f" % ((t1 - t0) / 1000), page_skeletons=n1 - n0,
           page_rate="%.2f" % rate,
           page_rate_inpage="%.2f" % cdp.js("mocapRate(%d)" % int(seconds)),
           page_malformed=cdp.js("mocapStats.malformed"),
           page_connects=cdp.js("mocapStats.connects"),
           page_latency_ms_p50="%.1f" % (cdp.js("mocapLatencyP50()") or -1),
           page_status_cams=cdp.js("mocapState.status ? mocapState.status.cams.filter(c => c.state === 1 && c.fps > %s).length : -1" % os.environ.get("MIN_FPS", "20")),
           page_take=cdp.js("mocapState.take ? mocapState.take.state : 'none'"))
    # The screenshot, and what the page says it drew, at the same moment:
    # the page freezes its drawing while the shot is taken.
    cdp.js("window.__freeze = 1")
    view = cdp.js("JSON.stringify(mocapView)")
    png = base64.b64decode(cdp.call("Page.captureScreenshot", format="png")["data"])
    with open(shot, "wb") as f:
        f.write(png)
    cdp.js("window.__freeze = 0")
    view = json.loads(view)
    colours = cdp.js("CAM_COLOURS_FOR_TESTS")
    img = Image.open(shot).convert("RGB")
    cams_ok = set()
    for c in view["cams"]:
        rgb = hex_rgb(colours[c["c"] % len(colours)])
        x, y = int(round(c["x"])), int(round(c["y"]))
        inside = [img.getpixel((x + dx, y + dy)) for dx in (-3, 0, 3) for dy in (-3, 0, 3)
                  if 0 <= x + dx < img.width and 0 <= y + dy < img.height]
        if inside and all(near(p, rgb) for p in inside):
            cams_ok.add(c["c"])
    joints_ok = 0
    sources = set()
    for j in view["joints"]:
        rgb = hex_rgb(colours[j["cam"] % len(colours)]) if j["cam"] >= 0 else (255, 255, 255)
        x, y = int(round(j["x"])), int(round(j["y"]))
        if 0 <= x < img.width and 0 <= y < img.height and near(img.getpixel((x, y)), rgb):
            joints_ok += 1
            sources.add(j["cam"])
    # and the whole picture: pixels of each camera's colour
    counts = [0] * 4
    small = img.resize((img.width // 2, img.height // 2), Image.NEAREST)
    for p in small.getdata():
        for k in range(4):
            if near(p, hex_rgb(colours[k]), 30):
                counts[k] += 1
    result(shot_width=img.width, shot_height=img.height,
           cams_drawn=len(view["cams"]), cams_pixels_ok=len(cams_ok),
           joints_drawn=len(view["joints"]), joints_pixels_ok=joints_ok,
           joint_sources=len(sources),
           colour_pixels=",".join(str(c) for c in counts))


# --- many clients ------------------------------------------------------------
def clients(hostport, n, seconds):
    host, port = hostport.split(":")
    conns = [WS(host, int(port)) for _ in range(n)]
    counts = [0] * n
    end = time.time() + seconds
    while time.time() < end:
        r, _, _ = select.select([c.s for c in conns], [], [], 0.2)
        for i, c in enumerate(conns):
            if c.s in r:
                try:
                    chunk = c.s.recv(65536)
                except OSError:
                    chunk = b""
                if not chunk:
                    continue
                c.buf += chunk
                while True:
                    m = c.recv(0)
                    if m is None:
                        break
                    if m[0] == 1 and m[1].startswith(b'{"t":"sk"'):
                        counts[i] += 1
    for c in conns:
        c.close()
    result(clients=n, min_rate="%.2f" % (min(counts) / seconds),
           max_rate="%.2f" % (max(counts) / seconds))


def wait_take(w, state, seconds):
    end = time.time() + seconds
    while time.time() < end:
        for t in w.texts(0.3):
            if t.get("t") == "tk" and t.get("state") == state:
                return t
    return None


# --- bad input ---------------------------------------------------------------
def bad(hostport, token):
    host, port = hostport.split(":")
    port = int(port)
    w = WS(host, port)
    w.send("{not json")
    r = w.reply()
    result(malformed_reply=json.dumps(r.get("error") if r else None).replace(" ", "_"))
    w.send(b"\x01\x02\x03", opcode=2)
    r = w.reply()
    result(binary_reply=json.dumps(r.get("error") if r else None).replace(" ", "_"))
    w.send('{"cmd":"start","token":"%s"}' % ("x" * 20))
    r = w.reply()
    result(wrong_token_reply=json.dumps(r.get("error") if r else None).replace(" ", "_"))
    w.send('{"cmd":"start"}')
    r = w.reply()
    result(no_token_reply=json.dumps(r.get("error") if r else None).replace(" ", "_"))
    if token:
        w.send('{"cmd":"start","token":"%s"}' % token)
        r = w.reply()
        result(right_token_ok=r.get("ok") if r else None)
        state = wait_take(w, "recording", 5)
        result(take_recording=state.get("n", -1) if state else -1)
        time.sleep(2)
        w.send('{"cmd":"stop","token":"%s"}' % token)
        state = wait_take(w, "idle", 5)
        result(take_stopped_length_s=state.get("length_s") if state else None,
               take_file=(state.get("file") or "none") if state else None)
    w.send("{" + '"cmd":"hello",' * 200 + "}")  # 2800 bytes
    r = w.reply()
    result(oversized_message=json.dumps(r).replace(" ", "_"))
    alive = w.texts(1.5)
    result(after_bad_stream_texts=len(alive))
    w.close()
    # a second connection that keeps sending garbage is closed
    w = WS(host, port)
    code = None
    for _ in range(15):
        try:
            w.send("garbage")
        except OSError:
            break
        r = w.reply(2)
        if r and r.get("t") == "close":
            code = r["code"]
            break
    result(garbage_close_code=code)
    w.close()
    # a frame far beyond the message limit
    w = WS(host, port)
    try:
        w.send("{" + " " * 100000 + "}")
        r = w.reply(3)
    except OSError:
        r = {"t": "close", "code": "reset"}
    result(huge_frame=json.dumps(r).replace(" ", "_"))
    w.close()
    # an HTTP request with 64 KB of headers
    s = socket.create_connection((host, port), timeout=5)
    try:
        s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + b"a" * 65536 + b"\r\n\r\n")
    except OSError:
        pass
    data = b""
    try:
        while True:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
    except OSError:
        pass
    s.close()
    result(oversized_request=(data.split(b"\r\n")[0].decode(errors="replace") or "closed").replace(" ", "_"))
    # a long URI
    s = socket.create_connection((host, port), timeout=5)
    s.sendall(b"GET /" + b"a" * 2000 + b" HTTP/1.1\r\nHost: x\r\n\r\n")
    data = b""
    try:
        while b"\r\n" not in data:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
    except OSError:
        pass
    s.close()
    result(long_uri=(data.split(b"\r\n")[0].decode(errors="replace") or "closed").replace(" ", "_"))
    # a cross-site page's WebSocket
    try:
        WS(host, port, origin="http://evil.example").close()
        result(cross_origin="accepted")
    except ConnectionError as e:
        result(cross_origin=str(e).replace(" ", "_"))
    # and the server still serves
    w = WS(host, port)
    t = w.texts(1.5)
    result(still_serving=len(t))
    w.close()


def sample(port):
    """One look at the page: its clock, skeletons and connections so far,
    what its connection badge and its canvas say."""
    cdp = CDP(port)
    v = cdp.js("JSON.stringify({t: performance.now(), n: mocapStats.skeletons, "
               "c: mocapStats.connects, conn: document.getElementById('conn').textContent, "
               "stale: !!mocapState.skel && performance.now() - mocapState.skelAt > 1000})")
    cdp.ws.close()
    j = json.loads(v)
    print("%.1f %d %d %s %d" % (j["t"], j["n"], j["c"], j["conn"].replace(" ", "_"),
                                1 if j["stale"] else 0))


def full(hostport, n):
    """Open n WebSockets and keep them: how many were accepted, and what
    the first refused one was told."""
    host, port = hostport.split(":")
    conns, refused = [], None
    for _ in range(n):
        try:
            conns.append(WS(host, int(port)))
        except ConnectionError as e:
            refused = refused or str(e).replace(" ", "_")
    result(accepted=len(conns), refused=refused)
    for c in conns:
        c.close()
    time.sleep(0.5)
    try:
        WS(host, int(port)).close()
        result(after_close="accepted")
    except ConnectionError as e:
        result(after_close=str(e).replace(" ", "_"))


def main():
    cmd = sys.argv[1]
    try:
        if cmd == "full":
            full(sys.argv[2], int(sys.argv[3]))
        elif cmd == "sample":
            sample(int(sys.argv[2]))
        elif cmd == "browser":
            browser(int(sys.argv[2]), float(sys.argv[3]), sys.argv[4])
        elif cmd == "clients":
            clients(sys.argv[2], int(sys.argv[3]), float(sys.argv[4]))
        elif cmd == "bad":
            bad(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else "")
        else:
            sys.exit("unknown command " + cmd)
    except (ConnectionError, OSError, TimeoutError) as e:
        print("web_client: %s" % e, file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
