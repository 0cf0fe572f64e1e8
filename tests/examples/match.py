#!/usr/bin/env python3
"""match.py POSES.jsonl CLIENT.txt local|global TOL - each "FRAME t=T
Bone=w,x,y,z ..." line a client printed (rotations in mocapd's axes) must
equal, within TOL, the local (or world) rotations of a pose_t heard on LCM,
in order. The joint -> HumanBodyBones table is docs/lcm.md's. Prints
frames=N matched=N max_err=E t_bad=N."""
import json
import sys

BONES = {0: "Hips", 1: "Spine", 2: "Chest", 3: "Head",
         4: "LeftUpperArm", 5: "LeftLowerArm", 6: "LeftHand",
         8: "RightUpperArm", 9: "RightLowerArm", 10: "RightHand",
         12: "LeftUpperLeg", 13: "LeftLowerLeg", 14: "LeftFoot",
         16: "RightUpperLeg", 17: "RightLowerLeg", 18: "RightFoot"}


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def expected(p, mode):
    if mode == "local":
        return {BONES[j]: p["rotation"][j] for j in BONES}
    g = {}

    def glob(j):
        if j not in g:
            par = p["parent"][j]
            g[j] = tuple(p["rotation"][j]) if par < 0 else qmul(glob(par), p["rotation"][j])
        return g[j]
    return {BONES[j]: glob(j) for j in BONES}


def err(a, b):
    return min(max(abs(x - y) for x, y in zip(a, b)), max(abs(x + y) for x, y in zip(a, b)))


poses = [json.loads(line) for line in open(sys.argv[1])]
mode, tol = sys.argv[3], float(sys.argv[4])
frames = matched = t_bad = 0
worst = 0.0
k = 0
last = None
for line in open(sys.argv[2]):
    if not line.startswith("FRAME "):
        continue
    frames += 1
    f = line.split()
    t = float(f[1][2:])
    got = {kv.split("=")[0]: tuple(float(x) for x in kv.split("=")[1].split(",")) for kv in f[2:]}
    for i in range(k, len(poses)):
        exp = expected(poses[i], mode)
        e = max(err(exp[b], got.get(b, (9, 9, 9, 9))) for b in exp)
        if e < tol:
            worst = max(worst, e)
            matched += 1
            k = i + 1
            if last is not None and abs((t - last[0]) - (poses[i]["utime"] - last[1]) * 1e-6) > 1e-3:
                t_bad += 1
            last = (t, poses[i]["utime"])
            break
print("frames=%d matched=%d max_err=%.3g t_bad=%d" % (frames, matched, worst, t_bad))
sys.exit(0 if frames and matched == frames and t_bad == 0 else 1)
