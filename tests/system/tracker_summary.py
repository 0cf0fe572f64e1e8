#!/usr/bin/env python3
"""tracker_summary.py (--log FILE | --live URL SECONDS) [--truth LOG] - what
a stream or a
take says about the tracker, read as any LCM client would (LCM's Python
module and the bindings lcm-gen made of lcm_types/ in $BUILD/py).

Prints key=value lines for the shell tests:
  count_<CHANNEL>      messages per channel
  cam_frames           MOCAP_CAMERA* frames; cam_layout0 of them without a
                       skeleton; cam_conv1 with the body's convention (the
                       tracker's); cam_tracked with >= 10 joints TRACKED;
                       cam_scores_ok: every tracked joint's score and the
                       skeleton's confidence within 0..1, a score > 0
  cam_err_cm           camera skeletons against MOCAP_TRUTH (the nearest in
                       time, within 16 ms), through the extrinsics of
                       MOCAP_CALIBRATION source 0 (the simulator's truth),
                       mean over TRACKED joints; with --truth both come
                       from LOG (a replay's recording) instead
  cam_err_n            joints in it
  fused, fused_tracked MOCAP_SKELETON messages, those with >= 15 joints
                       TRACKED; fused_err_cm against the nearest MOCAP_TRUTH
                       (TRACKED or INFERRED joints both have)
  trk_state_<c>        tracker_state of camera c in the last MOCAP_STATUS
  status_message       its message (spaces as _)
"""
import bisect
import math
import os
import select
import sys
import time

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm  # noqa: E402
from mocap import (calibration_t, camera_frame_t, skeleton_t,  # noqa: E402
                   status_t)

counts = {}
truth_by_utime = {}
use_truth = True
fused = {}
cams = []
extr = {}
last_status = None


def on(channel, data):
    global last_status
    base = channel.split("/")[0]
    counts[base] = counts.get(base, 0) + 1
    if channel == "MOCAP_TRUTH":
        if use_truth:
            t = skeleton_t.decode(data)
            truth_by_utime[t.utime] = t
    elif channel == "MOCAP_SKELETON":
        u = skeleton_t.decode(data)
        fused[u.frame] = u
    elif base == "MOCAP_CAMERA":
        cams.append(camera_frame_t.decode(data))
    elif channel == "MOCAP_CALIBRATION":
        m = calibration_t.decode(data)
        if use_truth and m.source == calibration_t.SOURCE_TRUTH:
            for p in m.cameras[:m.ncameras]:
                if p.valid:
                    extr[p.camera] = (p.rotation, p.translation)
    elif channel == "MOCAP_STATUS":
        last_status = status_t.decode(data)


if "--truth" in sys.argv:
    for ev in lcm.EventLog(sys.argv[sys.argv.index("--truth") + 1], "r"):
        if ev.channel in ("MOCAP_CALIBRATION", "MOCAP_TRUTH"):
            on(ev.channel, ev.data)
    counts.clear()
    use_truth = False
if sys.argv[1] == "--log":
    for ev in lcm.EventLog(sys.argv[2], "r"):
        on(ev.channel, ev.data)
else:
    lc = lcm.LCM(sys.argv[2])
    lc.subscribe("MOCAP_.*", on)
    end = time.monotonic() + float(sys.argv[3])
    while time.monotonic() < end:
        if select.select([lc.fileno()], [], [], 0.1)[0]:
            lc.handle()


truth_times = sorted(truth_by_utime)


def truth_at(utime):
    i = bisect.bisect_left(truth_times, utime)
    best = None
    for k in (i - 1, i):
        if 0 <= k < len(truth_times) and abs(truth_times[k] - utime) <= 16000:
            if best is None or abs(truth_times[k] - utime) < abs(best - utime):
                best = truth_times[k]
    return truth_by_utime[best] if best is not None else None


def world(cam, p):
    r, t = extr[cam]
    return [sum(r[3 * i + k] * p[k] for k in range(3)) + t[i]
            for i in range(3)]


layout0 = conv1 = tracked = 0
scores_ok = 1
cerr, cn = 0.0, 0
for f in cams:
    s = f.skeleton
    if s.layout == 0:
        layout0 += 1
        continue
    conv1 += f.skeleton_convention == 1
    nt = sum(1 for j in s.joints[:s.layout] if j.state == 2)
    tracked += nt >= 10
    if not 0 <= f.skeleton_confidence <= 1:
        scores_ok = 0
    for j in s.joints[:s.layout]:
        if j.state == 2 and not 0 < j.score <= 1:
            scores_ok = 0
    t = truth_at(f.utime)
    if t is None or f.camera not in extr:
        continue
    for k in range(s.layout):
        if s.joints[k].state == 2 and t.joints[k].state > 0:
            cerr += math.dist(world(f.camera, s.joints[k].position),
                              t.joints[k].position)
            cn += 1
ferr, fn, ftracked = 0.0, 0, 0
for fr, u in fused.items():
    ftracked += sum(1 for j in u.joints[:u.layout] if j.state == 2) >= 15
    t = truth_at(u.utime)
    if not t:
        continue
    for k in range(u.layout):
        if u.joints[k].state > 0 and t.joints[k].state > 0:
            ferr += math.dist(u.joints[k].position, t.joints[k].position)
            fn += 1
for ch, n in sorted(counts.items()):
    print("count_%s=%d" % (ch, n))
print("cam_frames=%d" % len(cams))
print("cam_layout0=%d" % layout0)
print("cam_conv1=%d" % conv1)
print("cam_tracked=%d" % tracked)
print("cam_scores_ok=%d" % scores_ok)
print("cam_err_cm=%.2f" % (100 * cerr / cn if cn else -1))
print("cam_err_n=%d" % cn)
print("fused=%d" % len(fused))
print("fused_tracked=%d" % ftracked)
print("fused_err_cm=%.2f" % (100 * ferr / fn if fn else -1))
if last_status:
    for c in range(last_status.ncameras):
        print("trk_state_%d=%d" % (c, last_status.cameras[c].tracker_state))
    print("status_message=%s" % last_status.message.replace(" ", "_"))
