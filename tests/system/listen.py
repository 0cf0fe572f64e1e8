#!/usr/bin/env python3
"""listen.py URL SECONDS - what mocapd publishes for a while, read as any
LCM client would (LCM's Python module and the bindings lcm-gen made of
lcm_types/ in $BUILD/py). Prints key=value lines for the shell tests:
count_<CHANNEL>, the unified skeleton's mean error against MOCAP_TRUTH of
the same frame (err_cm, over joints both have), and per camera the
dropped count of the last MOCAP_STATUS (dropped_<c>) and its ncameras,
and MOCAP_CALIBRATION messages by their source field (calib_source_<n>)."""
import math
import os
import select
import sys
import time

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm  # noqa: E402
from mocap import calibration_t, skeleton_t, status_t  # noqa: E402

url, secs = sys.argv[1], float(sys.argv[2])
lc = lcm.LCM(url)
counts, truth, unified, last_status = {}, {}, {}, None
calib = {}


def on(channel, data):
    global last_status
    counts[channel] = counts.get(channel, 0) + 1
    if channel == "MOCAP_TRUTH":
        t = skeleton_t.decode(data)
        truth[t.frame] = t
    elif channel == "MOCAP_SKELETON":
        u = skeleton_t.decode(data)
        unified[u.frame] = u
    elif channel == "MOCAP_STATUS":
        last_status = status_t.decode(data)
    elif channel == "MOCAP_CALIBRATION":
        src = calibration_t.decode(data).source
        calib[src] = calib.get(src, 0) + 1


lc.subscribe("MOCAP_.*", on)
end = time.monotonic() + secs
while time.monotonic() < end:
    r, _, _ = select.select([lc.fileno()], [], [], 0.1)
    if r:
        lc.handle()
for ch, n in sorted(counts.items()):
    print("count_%s=%d" % (ch, n))
errs = []
for f, u in unified.items():
    t = truth.get(f)
    if not t:
        continue
    for j in range(u.layout):
        a, b = u.joints[j], t.joints[j]
        if a.state > 0 and b.state > 0:
            errs.append(math.dist(a.position, b.position))
print("err_cm=%.2f" % (100 * sum(errs) / len(errs) if errs else -1))
for src, n in sorted(calib.items()):
    print("calib_source_%d=%d" % (src, n))
print("matched=%d" % len(errs))
if last_status:
    print("ncameras=%d" % last_status.ncameras)
    for c in range(last_status.ncameras):
        print("dropped_%d=%d" % (c, last_status.cameras[c].dropped))
