#!/usr/bin/env python3
"""hostile_listen.py URL SECONDS - what mocapd publishes while it is fed
hostile input, read as any LCM client would ($BUILD/py bindings). Prints
key=value lines: skeletons (MOCAP_SKELETON count), far_m (the farthest
joint of any of them from the world origin, TRACKED or INFERRED), backward
(skeletons whose utime is not after the previous one's), and from the last
MOCAP_STATUS refused_<c>_<reason> for every non-zero gate counter."""
import math
import os
import select
import sys
import time

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm  # noqa: E402
from mocap import skeleton_t, status_t  # noqa: E402

url, secs = sys.argv[1], float(sys.argv[2])
lc = lcm.LCM(url)
st = {"n": 0, "far": 0.0, "back": 0, "last": None, "status": None}


def on_skel(channel, data):
    u = skeleton_t.decode(data)
    st["n"] += 1
    for j in range(u.layout):
        if u.joints[j].state > 0:
            st["far"] = max(st["far"], math.hypot(*u.joints[j].position))
    if st["last"] is not None and u.utime <= st["last"]:
        st["back"] += 1
    st["last"] = u.utime


def on_status(channel, data):
    st["status"] = status_t.decode(data)


lc.subscribe("MOCAP_SKELETON", on_skel)
lc.subscribe("MOCAP_STATUS", on_status)
end = time.monotonic() + secs
while time.monotonic() < end:
    r, _, _ = select.select([lc.fileno()], [], [], 0.1)
    if r:
        lc.handle()
print("skeletons=%d" % st["n"])
print("far_m=%.1f" % st["far"])
print("backward=%d" % st["back"])
names = ["depth", "lateral", "bone", "speed", "skeleton", "time"]
s = st["status"]
if s:
    print("status_message=%s" % s.message.replace(" ", "_"))
    for c in range(s.ncameras):
        for r, n in enumerate(s.cameras[c].refused):
            if n:
                print("refused_%d_%s=%d" % (c, names[r], n))
