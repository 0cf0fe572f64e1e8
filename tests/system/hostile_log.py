#!/usr/bin/env python3
"""hostile_log.py IN OUT [EDIT...] - an LCM log with hostile camera frames,
for the shell tests of issue 13. Every MOCAP_CAMERA event is decoded with
the bindings lcm-gen made of lcm_types/ ($BUILD/py), edited, re-encoded;
every other event is copied as it is. Edits:
  joint=CAM:J:X,Y,Z   camera CAM's joint J at (X, Y, Z) m in every frame
                      (and TRACKED)
  stamp=CAM:N:SECS    camera CAM's N-th frame (0-based) stamped SECS later
  step=N:SECS         every camera frame from the N-th MOCAP_CAMERA event
                      on stamped SECS later (a clock step; SECS < 0 back)
Prints how many frames each edit touched."""
import os
import struct
import sys

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
from mocap import camera_frame_t  # noqa: E402

SYNC = 0xEDA1DA01
src, dst = sys.argv[1], sys.argv[2]
joints, stamps, steps = [], [], []
for e in sys.argv[3:]:
    k, v = e.split("=", 1)
    if k == "joint":
        c, j, p = v.split(":")
        joints.append((int(c), int(j), [float(x) for x in p.split(",")]))
    elif k == "stamp":
        c, n, s = v.split(":")
        stamps.append((int(c), int(n), int(float(s) * 1e6)))
    elif k == "step":
        n, s = v.split(":")
        steps.append((int(n), int(float(s) * 1e6)))
    else:
        sys.exit("unknown edit " + e)
touched = {"joint": 0, "stamp": 0, "step": 0}
seen = {}
ncam = 0
with open(src, "rb") as f, open(dst, "wb") as out:
    while True:
        h = f.read(28)
        if len(h) < 28:
            break
        sync, num, ts, cl, dl = struct.unpack(">IqqII", h)
        assert sync == SYNC
        ch = f.read(cl)
        data = f.read(dl)
        if ch == b"MOCAP_CAMERA":
            m = camera_frame_t.decode(data)
            k = seen.get(m.camera, 0)
            seen[m.camera] = k + 1
            for c, j, p in joints:
                if m.camera == c:
                    m.skeleton.joints[j].position = p
                    m.skeleton.joints[j].state = 2
                    touched["joint"] += 1
            for c, n, s in stamps:
                if m.camera == c and k == n:
                    m.utime += s
                    touched["stamp"] += 1
            for n, s in steps:
                if ncam >= n:
                    m.utime += s
                    touched["step"] += 1
            ncam += 1
            data = m.encode()
        out.write(struct.pack(">IqqII", sync, num, ts, len(ch), len(data)))
        out.write(ch)
        out.write(data)
print(" ".join("%s=%d" % kv for kv in sorted(touched.items())))
