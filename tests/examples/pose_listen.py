#!/usr/bin/env python3
"""pose_listen.py URL SECONDS OUT [STOPFILE] - every MOCAP_POSE heard for
SECONDS at most (or until STOPFILE exists), one JSON line each (frame,
utime, layout, parent, rotation), for match.py."""
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm  # noqa: E402
from mocap import pose_t  # noqa: E402

url, secs, path = sys.argv[1], float(sys.argv[2]), sys.argv[3]
out = open(path, "w")


def on(channel, data):
    p = pose_t.decode(data)
    out.write(json.dumps({"frame": p.frame, "utime": p.utime, "layout": p.layout,
                          "parent": list(p.parent), "rotation": [list(q) for q in p.rotation]}) + "\n")
    out.flush()


lc = lcm.LCM(url)
lc.subscribe("MOCAP_POSE", on)
t0 = time.monotonic()
stop = sys.argv[4] if len(sys.argv) > 4 else None
while time.monotonic() - t0 < secs and not (stop and os.path.exists(stop)):
    lc.handle_timeout(100)
out.close()
