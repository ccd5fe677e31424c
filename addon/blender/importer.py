"""File > Import > Kinect Take: parse (engine) -> plan (engine rig: rest bones and per-frame rotations in
Blender's convention) -> apply (armature, one action per pose set, NLA tracks, scene settings).

The raw motion and the denoised one are separate actions in NLA tracks ("footplant raw" below, "footplant
denoised" above, the raw one muted while the denoised exists); the object's active action is left free for
the plant keys Detect writes, so nothing ever modifies the raw action.
"""

from __future__ import annotations

from pathlib import Path

import bpy
import numpy as np

from ..core import names
from ..engine import fp
from . import anim


def _pose_curves(
    coll, rig_bones: list[str], root: int, rotations: np.ndarray, root_loc: np.ndarray, first: int
):
    n = rotations.shape[0]
    frames = (first + np.arange(n)).astype(np.float32)
    for b, bone in enumerate(rig_bones):
        path = f'pose.bones["{bone}"].rotation_quaternion'
        for k in range(4):
            anim.write_curve(coll, path, k, frames, rotations[:, b, k], "LINEAR", bone)
    path = f'pose.bones["{rig_bones[root]}"].location'
    for k in range(3):
        anim.write_curve(coll, path, k, frames, root_loc[:, k], "LINEAR", rig_bones[root])


def _build_bones(context, obj, rig) -> None:
    view_layer = context.view_layer
    prev_active = view_layer.objects.active
    view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        eb = obj.data.edit_bones
        made = []
        heads, tails, rolls = np.asarray(rig.heads), np.asarray(rig.tails), np.asarray(rig.rolls)
        for i, name in enumerate(rig.bone_names):
            b = eb.new(name)
            b.head = heads[i].tolist()
            b.tail = tails[i].tolist()
            b.roll = float(rolls[i])
            made.append(b)
        for i, p in enumerate(rig.parents):
            if p >= 0:
                made[i].parent = made[p]
                made[i].use_connect = bool(rig.connected[i])
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
        view_layer.objects.active = prev_active if prev_active is not None else obj


def import_take(context, path: str, *, denoise: bool = True, read_options: dict | None = None, report=print):
    """Import one take as an armature; returns the object. A failure leaves the file unchanged."""
    engine = fp()
    opts = {k: v for k, v in (read_options or {}).items() if v not in (None, "", "auto")}
    take = engine.read_take(path, **opts)
    # One armature, two poses: the raw motion fixes bones and rest pose, the denoised one reuses them.
    made = engine.rigs(take, ["none", "abf"] if denoise else ["none"])
    rig, den = made[0], (made[1] if denoise else None)
    noise_mm = 1000.0 * take.noise_level_m

    name = Path(path).stem
    scene = context.scene
    first = 1
    created: list = []
    try:
        arm = bpy.data.armatures.new(name)
        created.append((bpy.data.armatures, arm))
        obj = bpy.data.objects.new(name, arm)
        created.append((bpy.data.objects, obj))
        context.collection.objects.link(obj)
        _build_bones(context, obj, rig)
        for pb in obj.pose.bones:
            pb.rotation_mode = "QUATERNION"

        raw, raw_slot = anim.new_action(name + names.RAW_SUFFIX, obj)
        created.append((bpy.data.actions, raw))
        _pose_curves(
            anim.fcurves(raw, raw_slot),
            rig.bone_names,
            rig.root_bone,
            np.asarray(rig.rotations),
            np.asarray(rig.root_locations),
            first,
        )
        anim.push_to_track(obj, raw, raw_slot, names.TRACK_RAW, first, mute=den is not None)
        if den is not None:
            d, d_slot = anim.new_action(name + names.DENOISED_SUFFIX, obj)
            created.append((bpy.data.actions, d))
            _pose_curves(
                anim.fcurves(d, d_slot),
                den.bone_names,
                den.root_bone,
                np.asarray(den.rotations),
                np.asarray(den.root_locations),
                first,
            )
            anim.push_to_track(obj, d, d_slot, names.TRACK_DENOISED, first)

        fps = take.fps
        scene.render.fps = max(1, round(fps))
        scene.render.fps_base = scene.render.fps / fps
        scene.frame_start = first
        scene.frame_end = first + take.n_frames - 1

        g = engine.ground(take)
        obj[names.PROP_SOURCE] = str(Path(path).resolve())
        obj[names.PROP_LAYOUT] = take.format
        obj[names.PROP_SKELETON] = take.skeleton
        obj[names.PROP_UNITS] = take.units
        obj[names.PROP_UP] = take.up_axis
        obj[names.PROP_FPS] = float(fps)
        obj[names.PROP_FLOOR] = [*g.normal, g.offset]
        obj[names.PROP_NOISE] = float(noise_mm)
        obj[names.PROP_FIRST_FRAME] = first
        obj[names.PROP_RIG_JOINTS] = list(rig.tail_joints)
        for k, v in opts.items():
            obj[f"footplant_read_{k}"] = v
    except Exception:
        for coll, idb in reversed(created):
            coll.remove(idb)
        raise
    report(
        {"INFO"},
        f"footplant: imported {take.n_frames} frames of {name} ({take.format}, {take.skeleton}, "
        f"{len(rig.bone_names)} bones, noise {noise_mm:.1f} mm)",
    )
    return obj
