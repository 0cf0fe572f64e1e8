#!/usr/bin/env python3
"""vmc_receive.py URL PORT SECONDS DIR - an independent VMC receiver: every UDP
datagram on 127.0.0.1:PORT decoded by python-osc (OscBundle / OscMessage),
and MOCAP_POSE (pose_t) heard on LCM at URL meanwhile, with the lcm-gen
Python bindings. Each bundle is matched to the pose_t it came from (in
order) by its bone rotations, mapped to Unity's axes as docs/lcm.md says
(not by mocap-vmc's code). It writes how many bundles came to DIR/count;
the shell arms mocap-vmc's allocation counter and touches DIR/armed, then
DIR/disarmed: window_bundles is how many came in between. After
DIR/disarmed (never while counting) it publishes two malformed MOCAP_POSE
messages (random bytes; a NaN rotation), which mocap-vmc must drop, and
ends when it has 100 bundles and half a second has passed, or at SECONDS.
Prints key=value lines for test_vmc.sh."""
import math
import os
import random
import select
import socket
import struct
import sys
import time

sys.path.insert(0, os.path.join(os.environ.get("BUILD", "build"), "py"))
import lcm  # noqa: E402
from mocap import pose_t  # noqa: E402
from pythonosc.osc_bundle import OscBundle  # noqa: E402
from pythonosc.osc_message import OscMessage  # noqa: E402

# docs/lcm.md, "VMC": joint -> HumanBodyBones (Kinect v1 order)
BONES = {0: "Hips", 1: "Spine", 2: "Chest", 3: "Head",
         4: "LeftUpperArm", 5: "LeftLowerArm", 6: "LeftHand",
         8: "RightUpperArm", 9: "RightLowerArm", 10: "RightHand",
         12: "LeftUpperLeg", 13: "LeftLowerLeg", 14: "LeftFoot",
         16: "RightUpperLeg", 17: "RightLowerLeg", 18: "RightFoot"}

url, port, secs, d = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
at_arm = at_disarm = None
bad_at = None
lc = lcm.LCM(url)
poses = []          # (arrival, pose_t)
bundles = []        # (arrival, {address: [params...]})
decode_errors = 0
datagrams = 0


def on_pose(channel, data):
    try:
        poses.append((time.monotonic(), pose_t.decode(data)))
    except Exception:  # the malformed ones we sent ourselves
        pass


lc.subscribe("MOCAP_POSE", on_pose)
sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
sock.bind(("127.0.0.1", port))
t0 = time.monotonic()
sent_bad = False
while time.monotonic() - t0 < secs:
    if at_arm is None and os.path.exists(d + "/armed"):
        at_arm = len(bundles)
    if at_arm is not None and at_disarm is None and os.path.exists(d + "/disarmed"):
        at_disarm = len(bundles)
    if sent_bad and len(bundles) >= 100 and time.monotonic() - bad_at > 0.5:
        # the poses of the last bundles may still be on their way over
        # LCM: hear them, take no more bundles
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            if select.select([lc.fileno()], [], [], 0.05)[0]:
                lc.handle()
        break
    if not sent_bad and at_disarm is not None:
        bad_at = time.monotonic()
        lc.publish("MOCAP_POSE", bytes(random.getrandbits(8) for _ in range(1087)))
        p = pose_t()
        p.layout = 20
        p.parent = [-1, 0, 1, 2, 2, 4, 5, 6, 2, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18] + [-1] * 5
        p.rest_offset = [[0.0] * 3 for _ in range(25)]
        p.offset = [[0.0] * 3 for _ in range(25)]
        p.rotation = [[1.0, 0.0, 0.0, 0.0] for _ in range(25)]
        p.rotation[3] = [float("nan"), 0.0, 0.0, 0.0]
        p.state = [0] * 25
        lc.publish("MOCAP_POSE", p.encode())
        sent_bad = True
    r, _, _ = select.select([lc.fileno(), sock], [], [], 0.05)
    if lc.fileno() in r:
        lc.handle()
    if sock in r:
        dgram = sock.recv(65536)
        datagrams += 1
        try:
            b = OscBundle(dgram)
            msgs = {}
            for m in b:
                if not isinstance(m, OscMessage):
                    raise ValueError("nested bundle")
                msgs.setdefault(m.address, []).append(m.params)
            bundles.append((time.monotonic(), msgs))
            with open(d + "/count.tmp", "w") as cf:
                cf.write("%d\n" % len(bundles))
            os.replace(d + "/count.tmp", d + "/count")
        except Exception as e:  # noqa: BLE001
            decode_errors += 1
            print("# not decoded: %s" % e)


def unity(q):
    w, x, y, z = q
    return (x, -y, -z, w)


def bone_rot(msgs):
    return {p[0]: tuple(p[4:8]) for p in msgs.get("/VMC/Ext/Bone/Pos", [])}


matched = 0
worst = 0.0
well_formed = 0
t_bad = 0
hips_bad = 0
j = 0
last = None
for arr, msgs in bundles:
    ok_form = (msgs.get("/VMC/Ext/OK") == [[1]] and len(msgs.get("/VMC/Ext/T", [])) == 1
               and msgs.get("/VMC/Ext/Root/Pos", [[None]])[0][0] == "root"
               and sorted(bone_rot(msgs)) == sorted(BONES.values()))
    well_formed += ok_form
    rots = bone_rot(msgs)
    # the pose it came from: the next one (in order) whose rotations agree
    found = None
    for k in range(j, len(poses)):
        p = poses[k][1]
        err = max(abs(a - b) for jj, name in BONES.items()
                  for a, b in zip(unity(p.rotation[jj]), rots.get(name, (9, 9, 9, 9))))
        if err < 1e-4:
            found = k
            worst = max(worst, err)
            break
    if found is None:
        continue
    matched += 1
    p = poses[found][1]
    j = found + 1
    hp = [m for m in msgs["/VMC/Ext/Bone/Pos"] if m[0] == "Hips"][0]
    if max(abs(hp[1] + p.root_position[0]), abs(hp[2] - p.root_position[1]),
           abs(hp[3] - p.root_position[2])) > 1e-5:
        hips_bad += 1
    t = msgs["/VMC/Ext/T"][0][0]
    if last is not None:
        dt_pose = (p.utime - last[1]) * 1e-6
        if abs((t - last[0]) - dt_pose) > 1e-3:
            t_bad += 1
    last = (t, p.utime)

# poses heard while bundles were coming (the window both saw)
if bundles:
    lo, hi = bundles[0][0] - 0.2, bundles[-1][0]
    win = [a for a, _ in poses if lo <= a <= hi]
    window = len(win)
    span = bundles[-1][0] - bundles[0][0]
    pspan = win[-1] - win[0] if len(win) > 1 else 0
else:
    window, span, pspan = 0, 0, 0
print("window_bundles=%d" % (at_disarm - at_arm if at_arm is not None and at_disarm is not None else -1))
print("sent_bad=%d" % sent_bad)
print("datagrams=%d" % datagrams)
print("decoded=%d" % len(bundles))
print("decode_errors=%d" % decode_errors)
print("well_formed=%d" % well_formed)
print("matched=%d" % matched)
print("poses=%d" % len(poses))
print("poses_in_window=%d" % window)
print("max_rot_err=%.3g" % worst)
print("t_bad=%d" % t_bad)
print("hips_bad=%d" % hips_bad)
print("rate_hz=%.2f" % ((len(bundles) - 1) / span if span > 0 else 0))
print("pose_rate_hz=%.2f" % ((window - 1) / pspan if pspan > 0 else 0))
