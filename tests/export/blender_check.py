# blender_check.py - run inside Blender (blender -b --python THIS -- ARGS):
# import each BVH with Blender's bundled importer (io_anim_bvh, default
# options: Y up, -Z forward, scale 1, so 1 Blender unit = 1 cm), then step
# through every frame and compare each bone's head in world space with
# the take's unified skeleton (read from the .lcmlog itself with the
# lcm-gen Python bindings, not from the exporter's output).
#
# ARGS: PYDIR TAKE.lcmlog OUT.bvh [TAKE2.lcmlog OUT2.bvh ...]
# Prints per take: "RESULT name frames=N checked=N max_cm=X p99_cm=Y missing=M".
import struct
import sys

import bpy
from io_anim_bvh import import_bvh

# Debian's Blender 3.4 runs on Python 3.11, where open() no longer takes
# mode 'rU', and its bundled importer still asks for it (read_bvh:
# "ValueError: invalid mode: 'rU'"): the importer's module gets an open()
# that drops the U (universal newlines are Python 3's default anyway).
_open = open


def _open_no_u(path, mode="r", *a, **k):
    return _open(path, mode.replace("U", ""), *a, **k)


import_bvh.open = _open_no_u

argv = sys.argv[sys.argv.index("--") + 1:]
sys.path.insert(0, argv[0])
from mocap import skeleton_t  # noqa: E402

NAMES = ["hip_center", "spine", "shoulder_center", "head",
         "shoulder_left", "elbow_left", "wrist_left", "hand_left",
         "shoulder_right", "elbow_right", "wrist_right", "hand_right",
         "hip_left", "knee_left", "ankle_left", "foot_left",
         "hip_right", "knee_right", "ankle_right", "foot_right"]


def read_take(path):
    """frame -> [(x, y, z, state)] of every MOCAP_SKELETON in the log."""
    out = {}
    with open(path, "rb") as f:
        while True:
            h = f.read(28)
            if len(h) < 28:
                break
            _, _, _, cl, dl = struct.unpack(">IqqII", h)
            ch = f.read(cl).decode()
            data = f.read(dl)
            if ch != "MOCAP_SKELETON" or len(data) < dl:
                continue
            s = skeleton_t.decode(data)
            out[s.frame] = [(j.position[0], j.position[1], j.position[2], j.state)
                            for j in s.joints[:s.layout]]
    return out


def check(take, bvh):
    truth = read_take(take)
    first = min(truth)
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)
    bpy.ops.import_anim.bvh(filepath=bvh, frame_start=1, use_fps_scale=False,
                            update_scene_fps=True, update_scene_duration=True)
    arm = [o for o in bpy.data.objects if o.type == "ARMATURE"][0]
    scene = bpy.context.scene
    act = arm.animation_data.action
    nframes = int(round(act.frame_range[1] - act.frame_range[0])) + 1
    errs = []
    missing = 0
    checked = 0
    for i in range(nframes):
        scene.frame_set(1 + i)
        fr = first + i
        if fr not in truth:
            missing += 1
            continue
        checked += 1
        for j, name in enumerate(NAMES[:len(truth[fr])]):
            x, y, z, st = truth[fr][j]
            if st != 2:
                continue
            pb = arm.pose.bones.get(name)
            h = arm.matrix_world @ pb.head
            # Blender z up, -y forward: BVH (x, y, z) = Blender (x, z, -y)
            d = ((h.x - 100 * x) ** 2 + (h.z - 100 * y) ** 2 + (-h.y - 100 * z) ** 2) ** 0.5
            errs.append(d)
    errs.sort()
    mx = errs[-1] if errs else float("nan")
    p99 = errs[int(0.99 * (len(errs) - 1))] if errs else float("nan")
    name = bvh.rsplit("/", 1)[-1]
    print("RESULT %s frames=%d checked=%d joints=%d max_cm=%.4f p99_cm=%.4f missing=%d fps=%.3f"
          % (name, nframes, checked, len(errs), mx, p99, missing,
             scene.render.fps / scene.render.fps_base), flush=True)


for k in range(1, len(argv) - 1, 2):
    check(argv[k], argv[k + 1])
