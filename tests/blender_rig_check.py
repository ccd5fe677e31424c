"""Check the engine's rig against real Blender (PyPI ``bpy`` or ``blender --background --python``).

Builds each armature exactly as the add-on will (edit bones from head / tail / roll / parent / use_connect,
quaternion rotations and the root's location per frame), lets Blender evaluate the pose, and compares every
bone's head and tail with the engine's ``rig::evaluate_pose`` and with the take's joints. The JSON files come
from ``cargo test --release --test rig -- --ignored rig_json_for_blender``. Exit code 1 on a mismatch.

    python tests/blender_rig_check.py target/rig-check/*.json
"""

import json
import sys

import bpy
from mathutils import Vector

# Blender works in single precision: heads and tails agree with the engine's double-precision evaluation to
# about 1e-6 m (measured 8e-7 m); anything past 1e-4 m is a convention mismatch, not rounding.
TOLERANCE_M = 1e-4


def check(path: str) -> bool:
    with open(path) as f:
        d = json.load(f)
    rig = d["rig"]
    bones = rig["bones"]
    bpy.ops.wm.read_homefile(use_empty=True)
    arm = bpy.data.armatures.new("rig")
    ob = bpy.data.objects.new("rig", arm)
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="EDIT")
    edit = []
    for b in bones:
        eb = arm.edit_bones.new(b["name"])
        eb.head, eb.tail, eb.roll = b["head"], b["tail"], b["roll"]
        edit.append(eb)
    for b, eb in zip(bones, edit, strict=True):
        if b["parent"] is not None:
            eb.parent = edit[b["parent"]]
            eb.use_connect = b["connected"]
    bpy.ops.object.mode_set(mode="OBJECT")
    names = [b["name"] for b in bones]
    if sorted(b.name for b in arm.bones) != sorted(names):
        print(f"{path}: Blender renamed bones")
        return False
    nb = len(names)
    worst_engine = worst_excess = 0.0
    for f in range(rig["n_frames"]):
        for i, n in enumerate(names):
            pb = ob.pose.bones[n]
            pb.rotation_mode = "QUATERNION"
            pb.rotation_quaternion = rig["rotations"][f * nb + i]
        ob.pose.bones[names[0]].location = rig["root_location"][f]
        bpy.context.view_layer.update()
        for i, n in enumerate(names):
            pb = ob.pose.bones[n]
            head, tail = d["poses"][f][i]
            worst_engine = max(worst_engine, (pb.head - Vector(head)).length, (pb.tail - Vector(tail)).length)
            target = d["targets"][f][i]
            if target is not None:
                rest_len = (Vector(bones[i]["tail"]) - Vector(bones[i]["head"])).length
                err = (pb.tail - Vector(target)).length
                worst_excess = max(worst_excess, err - abs((Vector(target) - pb.head).length - rest_len))
    ok = worst_engine < TOLERANCE_M and worst_excess < TOLERANCE_M
    print(
        f"{d['take']}: Blender {bpy.app.version_string}, {nb} bones x {rig['n_frames']} frames: "
        f"Blender vs engine max {worst_engine:.2e} m, "
        f"tail beyond the length difference max {worst_excess:.2e} m {'ok' if ok else 'MISMATCH'}"
    )
    return ok


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    results = [check(p) for p in argv]
    sys.exit(0 if results and all(results) else 1)
