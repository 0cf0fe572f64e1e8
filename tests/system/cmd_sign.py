#!/usr/bin/env python3
"""cmd_sign.py URL ACTION [key=HEXFILE] [age=SECS] [capture=FILE] [replay=FILE]
- a MOCAP_TRIGGER request from another process, as any client would send it
(lcm_types/ bindings in $BUILD/py): ACTION 1 start, 2 stop, 3 toggle; with
key=, signed with HMAC-SHA256 of the message encoded with a zero mac (Python's
own hmac module: no code shared with mocapd) and counter = now in µs; age=
dates utime SECS in the past; capture=FILE saves the bytes sent; replay=FILE
sends saved bytes again instead."""
import hashlib
import hmac
import os
import sys
import time

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm  # noqa: E402
from mocap import trigger_t  # noqa: E402

url, action = sys.argv[1], int(sys.argv[2])
opt = dict(a.split("=", 1) for a in sys.argv[3:])
lc = lcm.LCM(url)
if "replay" in opt:
    data = open(opt["replay"], "rb").read()
else:
    m = trigger_t()
    now = int(time.time() * 1e6)
    m.utime = now - int(float(opt.get("age", 0)) * 1e6)
    m.kind, m.source, m.action = trigger_t.KIND_REQUEST, trigger_t.SOURCE_LCM, action
    m.counter = now
    m.mac = bytes(32)
    if "key" in opt:
        key = bytes.fromhex(open(opt["key"]).read().strip())
        m.mac = hmac.new(key, m.encode(), hashlib.sha256).digest()
    data = m.encode()
if "capture" in opt:
    open(opt["capture"], "wb").write(data)
lc.publish("MOCAP_TRIGGER", data)
