# vmc_live.py - Blender: drive an armature live from mocap-vmc's VMC stream.
#
#   blender -b --factory-startup --python examples/blender/vmc_live.py -- \
#       [--port 39539] [--frames N] [--out POSES.txt] [--save OUT.blend]
#
# (in a running Blender, from the Text Editor, it blocks the interface
# while it receives: give --frames). Builds an armature named
# "mocapd" whose bones carry Unity's HumanBodyBones names in a T-pose
# facing -y (mocapd's +z), then for every VMC bundle sets each bone's
# rotation (keyframed on frame 1, 2, ...). Axes (docs/lcm.md): VMC's
# rotation (x, y, z, w) is mocapd's (w, x, -y, -z); mocapd's frame goes
# to Blender's by +90 degrees about x: (x, y, z) -> (x, -z, y).
# With --out, after each bundle, every bone's evaluated world rotation is
# written back in mocapd's axes ("FRAME t=T Bone=w,x,y,z ..."), which
# tests/examples/test_examples.sh compares with pose_t.
import socket
import struct
import sys

import bpy
from mathutils import Matrix, Quaternion, Vector

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
opt = {"--port": "39539", "--frames": "0", "--out": "", "--save": ""}
for i in range(0, len(args) - 1, 2):
    opt[args[i]] = args[i + 1]

# bone: (parent, head in mocapd's rest frame (m), direction)
R = {"Hips": (None, (0, 1.0, 0), (0, 1, 0)),
     "Spine": ("Hips", (0, 1.17, 0), (0, 1, 0)),
     "Chest": ("Spine", (0, 1.50, 0), (0, 1, 0)),
     "Head": ("Chest", (0, 1.70, 0), (0, 1, 0))}
for side, s in (("Left", 1), ("Right", -1)):
    R[side + "UpperArm"] = ("Chest", (s * 0.17, 1.455, 0), (s, 0, 0))
    R[side + "LowerArm"] = (side + "UpperArm", (s * 0.495, 1.455, 0), (s, 0, 0))
    R[side + "Hand"] = (side + "LowerArm", (s * 0.75, 1.455, 0), (s, 0, 0))
    R[side + "UpperLeg"] = ("Hips", (s * 0.10, 0.96, 0), (0, -1, 0))
    R[side + "LowerLeg"] = (side + "UpperLeg", (s * 0.10, 0.53, 0), (0, -1, 0))
    R[side + "Foot"] = (side + "LowerLeg", (s * 0.10, 0.10, 0), (0, 0, 1))
Q_M = Quaternion((0.7071067811865476, 0.7071067811865476, 0, 0))  # mocapd -> Blender


def to_blender(v):
    return Vector((v[0], -v[2], v[1]))


def build():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)
    arm = bpy.data.armatures.new("mocapd")
    ob = bpy.data.objects.new("mocapd", arm)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="EDIT")
    for name, (parent, head, d) in R.items():
        b = arm.edit_bones.new(name)
        b.head = to_blender(head)
        b.tail = to_blender(tuple(h + 0.08 * x for h, x in zip(head, d)))
        if parent:
            b.parent = arm.edit_bones[parent]
    bpy.ops.object.mode_set(mode="POSE")
    for pb in ob.pose.bones:
        pb.rotation_mode = "QUATERNION"
    return ob


def osc_string(d, i):
    e = d.index(b"\0", i)
    return d[i:e].decode(), (e + 4) & ~3


def osc_elements(d):
    """(address, args) of every message in a datagram (bundles nested)."""
    if d.startswith(b"#bundle\0"):
        i = 16
        while i < len(d):
            (n,) = struct.unpack(">i", d[i:i + 4])
            yield from osc_elements(d[i + 4:i + 4 + n])
            i += 4 + n
        return
    addr, i = osc_string(d, 0)
    tags, i = osc_string(d, i)
    out = []
    for t in tags[1:]:
        if t == "f":
            out.append(struct.unpack(">f", d[i:i + 4])[0]); i += 4
        elif t == "i":
            out.append(struct.unpack(">i", d[i:i + 4])[0]); i += 4
        elif t == "s":
            s, i = osc_string(d, i); out.append(s)
    yield addr, out


def apply(ob, local, frame):
    """local: bone -> mocapd-axes local rotation (w, x, y, z)."""
    for pb in ob.pose.bones:
        if pb.name not in local:
            continue
        rest = pb.bone.matrix_local.to_quaternion()
        lb = Q_M @ Quaternion(local[pb.name]) @ Q_M.inverted()
        pb.rotation_quaternion = rest.inverted() @ lb @ rest
        pb.keyframe_insert("rotation_quaternion", frame=frame)
    bpy.context.view_layer.update()


def read_back(ob):
    out = {}
    for pb in ob.pose.bones:
        rest = pb.bone.matrix_local.to_quaternion()
        g = pb.matrix.to_quaternion() @ rest.inverted()
        out[pb.name] = Q_M.inverted() @ g @ Q_M
    return out


def main():
    ob = build()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", int(opt["--port"])))
    sock.settimeout(20)
    out = open(opt["--out"], "w") if opt["--out"] else None
    print("vmc_live: listening on %s" % opt["--port"], flush=True)
    frames, want = 0, int(opt["--frames"])
    while not want or frames < want:
        try:
            d = sock.recv(65536)
        except socket.timeout:
            break
        local, t = {}, 0.0
        for addr, a in osc_elements(d):
            if addr == "/VMC/Ext/Bone/Pos" and len(a) == 8:
                x, y, z, w = a[4:8]
                local[a[0]] = (w, x, -y, -z)
            elif addr == "/VMC/Ext/T":
                t = a[0]
        frames += 1
        apply(ob, local, frames)
        if out:
            g = read_back(ob)
            out.write("FRAME t=%f %s\n" % (t, " ".join(
                "%s=%.7f,%.7f,%.7f,%.7f" % ((n,) + tuple(q)) for n, q in g.items())))
    if out:
        out.close()
    if opt["--save"]:
        bpy.ops.wm.save_as_mainfile(filepath=opt["--save"])
    print("vmc_live: %d frames" % frames, flush=True)


main()
