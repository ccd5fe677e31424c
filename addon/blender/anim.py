"""Actions, slots, NLA and bulk F-curve writes across Blender versions.

Blender 4.4 made actions *slotted* (layers -> strips -> channelbags per slot); 5.0 removed the legacy
`Action.fcurves`. Before 4.4 (Debian's 3.4, 4.2 LTS) the action's own `fcurves` is all there is. Keys are
written with `keyframe_points.add(n)` + `foreach_set`, never one Python call per key (as glTF-Blender-IO).
"""

from __future__ import annotations

import bpy
import numpy as np

# Slotted actions (4.4+): the RNA has Action.slots. (Checked on the RNA, not with hasattr: RNA properties
# are not class attributes.)
SLOTTED = "slots" in bpy.types.Action.bl_rna.properties


def _ensure_channelbag(action, slot):
    """The channelbag of `slot`, creating layer, strip and bag as needed: what 5.0's
    `bpy_extras.anim_utils.action_ensure_channelbag_for_slot` does, which 4.4 and 4.5 lack."""
    layer = action.layers[0] if len(action.layers) else action.layers.new("Layer")
    strip = layer.strips[0] if len(layer.strips) else layer.strips.new(type="KEYFRAME")
    return strip.channelbag(slot, ensure=True)


_INTERP = {
    item.identifier: item.value for item in bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items
}


def new_action(name: str, owner: bpy.types.ID) -> tuple[bpy.types.Action, object]:
    """A new action with a slot for `owner` (4.4+; None before). Kept with a fake user so it survives
    while it only lives in the NLA or is unassigned."""
    action = bpy.data.actions.new(name)
    action.use_fake_user = True
    slot = None
    if SLOTTED:
        slot = action.slots.new(id_type=owner.id_type, name=owner.name)
    return action, slot


def fcurves(action: bpy.types.Action, slot) -> object:
    """What holds the F-curves of `slot` in `action`: its channelbag (4.4+) or the action itself. Both have
    `.fcurves` and `.groups`."""
    if SLOTTED:
        if slot is None:
            slot = action.slots[0] if len(action.slots) else action.slots.new(id_type="OBJECT", name="Object")
        return _ensure_channelbag(action, slot)
    return action


def find_fcurves(action: bpy.types.Action, slot) -> object | None:
    """What `fcurves` returns, but only if it exists: reading never creates a slot, layer or channelbag
    (Train and the lock planners read keys without changing the scene)."""
    if not SLOTTED:
        return action
    if slot is None:
        if not len(action.slots):
            return None
        slot = action.slots[0]
    for layer in action.layers:
        for strip in layer.strips:
            bag = strip.channelbag(slot)
            if bag is not None:
                return bag
    return None


def _new_fcurve(bag, data_path: str, index: int, group: str):
    if not SLOTTED:
        return bag.fcurves.new(data_path, index=index, action_group=group)
    fc = bag.fcurves.new(data_path, index=index)
    g = bag.groups.get(group) if hasattr(bag.groups, "get") else None
    fc.group = g or bag.groups.new(group)
    return fc


def write_curve(bag, data_path: str, index: int, frames, values, interpolation: str, group: str):
    """Replace (never duplicate) the F-curve `data_path[index]` with keys at frames/values."""
    old = bag.fcurves.find(data_path, index=index)
    if old is not None:
        bag.fcurves.remove(old)
    fc = _new_fcurve(bag, data_path, index, group)
    n = len(frames)
    kp = fc.keyframe_points
    kp.add(n)
    co = np.empty(2 * n, dtype=np.float32)
    co[0::2] = frames
    co[1::2] = values
    kp.foreach_set("co", co)
    kp.foreach_set("interpolation", np.full(n, _INTERP[interpolation], dtype=np.int32))
    fc.update()
    return fc


def read_curve(bag, data_path: str, index: int = 0) -> tuple[np.ndarray, np.ndarray] | None:
    fc = bag.fcurves.find(data_path, index=index)
    if fc is None:
        return None
    n = len(fc.keyframe_points)
    co = np.empty(2 * n, dtype=np.float32)
    fc.keyframe_points.foreach_get("co", co)
    return co[0::2].copy(), co[1::2].copy()


def assign(owner: bpy.types.ID, action: bpy.types.Action, slot) -> None:
    ad = owner.animation_data or owner.animation_data_create()
    ad.action = action
    if SLOTTED and slot is not None:
        ad.action_slot = slot


def active(owner: bpy.types.ID) -> tuple[bpy.types.Action | None, object]:
    ad = owner.animation_data
    if ad is None or ad.action is None:
        return None, None
    return ad.action, (ad.action_slot if SLOTTED else None)


def push_to_track(owner: bpy.types.ID, action, slot, track_name: str, start: int, mute: bool = False):
    """Put `action` in an NLA track of its own (created or reused) as one strip starting at `start`."""
    ad = owner.animation_data or owner.animation_data_create()
    track = ad.nla_tracks.get(track_name) or ad.nla_tracks.new()
    track.name = track_name
    for s in list(track.strips):
        track.strips.remove(s)
    strip = track.strips.new(action.name, int(start), action)
    if SLOTTED and slot is not None and hasattr(strip, "action_slot"):
        strip.action_slot = slot
    track.mute = mute
    return track
