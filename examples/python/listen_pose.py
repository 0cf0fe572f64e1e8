#!/usr/bin/env python3
"""listen_pose.py - mocapd's stream as a Python LCM client sees it.

    python3 examples/python/listen_pose.py [--url URL] [--count N] [--py DIR]

Needs LCM's Python module (pip install lcm) and the bindings lcm-gen makes
of lcm_types/ (make puts them in build/py; --py DIR elsewhere). Prints,
per MOCAP_POSE, the frame, the root position and, from the pose's own
forward kinematics (rotations and offsets, docs/lcm.md "Poses"), the left
hand's world position next to the MOCAP_SKELETON of the same frame: the
two agree (within float rounding) for a tracked hand.
"""
import argparse
import os
import sys

ap = argparse.ArgumentParser()
ap.add_argument("--url", default="udpm://239.255.76.67:7667?ttl=0")
ap.add_argument("--count", type=int, default=0, help="stop after N poses (0: never)")
ap.add_argument("--py", default=os.path.join(os.environ.get("BUILD", "build"), "py"))
args = ap.parse_args()
sys.path.insert(0, args.py)
import lcm  # noqa: E402
from mocap import pose_t, skeleton_t  # noqa: E402

HAND_LEFT = 7  # Kinect v1 order (docs/lcm.md)


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def qrot(q, v):
    w, x, y, z = qmul(qmul(q, (0.0,) + tuple(v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


def forward(p):
    """World positions of every joint: P_c = P_parent + G_parent * offset_c."""
    g, pos = {}, {}
    order = sorted(range(p.layout), key=lambda j: depth(p, j))
    for j in order:
        par = p.parent[j]
        if par < 0:
            g[j], pos[j] = tuple(p.rotation[j]), tuple(p.root_position)
            continue
        o = qrot(g[par], p.offset[j])
        pos[j] = tuple(a + b for a, b in zip(pos[par], o))
        g[j] = qmul(g[par], tuple(p.rotation[j]))
    return pos


def depth(p, j):
    d = 0
    while p.parent[j] >= 0:
        j, d = p.parent[j], d + 1
    return d


skeletons = {}
seen = 0


def on_skeleton(channel, data):
    s = skeleton_t.decode(data)
    skeletons[s.frame] = s
    for f in [f for f in skeletons if f < s.frame - 30]:
        del skeletons[f]


def on_pose(channel, data):
    global seen
    p = pose_t.decode(data)
    pos = forward(p)
    s = skeletons.get(p.frame)
    hand = pos[HAND_LEFT]
    line = "frame %d root %.3f %.3f %.3f  hand_left fk %.3f %.3f %.3f" % (
        (p.frame,) + tuple(p.root_position) + hand)
    if s is not None:
        j = s.joints[HAND_LEFT]
        line += "  skeleton %.3f %.3f %.3f state %d" % (tuple(j.position) + (j.state,))
    print(line, flush=True)
    seen += 1


lc = lcm.LCM(args.url)
lc.subscribe("MOCAP_SKELETON", on_skeleton)
lc.subscribe("MOCAP_POSE", on_pose)
while not args.count or seen < args.count:
    lc.handle_timeout(1000)
