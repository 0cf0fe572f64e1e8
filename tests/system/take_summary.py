#!/usr/bin/env python3
"""take_summary.py TAKE.lcmlog - what a take holds, read as any LCM client
would: LCM's Python EventLog and the Python bindings lcm-gen made of
lcm_types/ (in $BUILD/py). Prints key=value lines for the shell tests."""
import os
import sys

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm  # noqa: E402
from mocap import skeleton_t, trigger_t, camera_frame_t  # noqa: E402

counts = {}
frames = []
triggers = []
cameras = set()
for ev in lcm.EventLog(sys.argv[1], "r"):
    counts[ev.channel] = counts.get(ev.channel, 0) + 1
    if ev.channel == "MOCAP_SKELETON":
        frames.append(skeleton_t.decode(ev.data).frame)
    elif ev.channel == "MOCAP_TRIGGER":
        t = trigger_t.decode(ev.data)
        triggers.append("%d:%d:%d:%d" % (t.kind, t.action, t.source, t.take))
    elif ev.channel == "MOCAP_CAMERA":
        cameras.add(camera_frame_t.decode(ev.data).camera)
for ch, n in sorted(counts.items()):
    print("count_%s=%d" % (ch, n))
print("frames_min=%d" % (min(frames) if frames else -1))
print("frames_max=%d" % (max(frames) if frames else -1))
contiguous = frames == list(range(frames[0], frames[0] + len(frames))) if frames else False
print("frames_contiguous=%d" % contiguous)
print("cameras=%d" % len(cameras))
print("triggers=%s" % ",".join(triggers))
