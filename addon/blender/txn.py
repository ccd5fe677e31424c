"""All or nothing: the apply phase of every scene-changing operator runs inside a `Transaction`, which on any
exception puts back what it touched and re-raises (the operator then reports and returns CANCELLED).

Blender's undo cannot do this for us: an operator that raises or returns CANCELLED pushes no undo step, and
undoing from inside an operator is not allowed, so a failure midway would leave half-made objects, keys and
markers in the scene, and in the undo step of the *next* operator. The transaction records, on entry:

* the IDs in `bpy.data.objects/actions/armatures` (by `as_pointer()`): the new ones are removed on failure;
* the scene's timeline markers (name, frame, select, camera), frame range, current frame and frame rate;
* for each object involved: its custom properties (deep copies), its animation data (action, slot on 4.4+
  slotted actions, NLA tracks with their strips and mute) and, for armatures, every pose-bone constraint;
* actions the apply changes in place (the object's `<name>_footplant` plant keys, the lock empties'
  locations): `backup()` copies them with `Action.copy()`; on failure the copy takes the damaged one's place
  (`user_remap`, same name), on success the copy is deleted.

IDs the apply wants gone (a previous run's empties, the previous bake) go through `remove_later()`: renamed
out of the way at once so the new ones get the exact names, deleted on success, renamed back on failure. No
ID is freed inside a transaction, so a new ID can never reuse the address of a recorded one.
"""

from __future__ import annotations

import bpy

KINDS = ("objects", "armatures", "actions")  # removal order: users before what they use
_STASH = "~footplant~"  # appended to the names of IDs waiting for removal


def plain(v):
    """A deep, bpy-free copy of a custom property value (groups to dicts, arrays to lists)."""
    if hasattr(v, "to_dict"):
        return v.to_dict()
    if hasattr(v, "to_list"):
        return v.to_list()
    return v


def _ref(id_):
    return None if id_ is None else (id_.as_pointer(), id_)


def _has(struct, prop: str) -> bool:
    return prop in struct.bl_rna.properties


# What an NLA strip holds (what footplant sets, and what a user is likely to): compared after a failure,
# rebuilt if different. Strips are freed and re-made by a re-push, so they are compared by content.
_STRIP = ("name", "frame_start", "frame_end", "action_frame_start", "action_frame_end", "scale", "repeat")
_STRIP += ("mute", "blend_type", "extrapolation", "influence", "use_reverse")


def _strip_record(s) -> dict:
    rec = {p: getattr(s, p) for p in _STRIP}
    rec["action"] = _ref(s.action)
    if _has(s, "action_slot_handle"):
        rec["slot"] = s.action_slot_handle
    return rec


def _same_strip(s, rec, resolve) -> bool:
    now = _strip_record(s)
    return now["action"] == _ref(resolve(rec["action"])) and all(
        now[k] == rec[k] for k in rec if k != "action"
    )


def _constraint_record(c) -> dict:
    """Every writable RNA property of a constraint (IDs kept as references): enough to rebuild it."""
    out = {"type": c.type}
    for p in c.bl_rna.properties:
        if p.is_readonly or p.identifier in ("rna_type", "type", "active") or p.type == "COLLECTION":
            continue
        v = getattr(c, p.identifier)
        if p.type == "POINTER" and not isinstance(v, (bpy.types.ID, type(None))):
            continue
        out[p.identifier] = tuple(v) if getattr(p, "is_array", False) else v
    return out


class Transaction:
    def __init__(self, context, objects=(), actions=()):
        self.scene = context.scene
        self.objects = [o for o in objects if o is not None]
        self._want_backup = [a for a in actions if a is not None]
        self._backups: list[tuple] = []  # (original, copy)
        self._stashed: list[tuple] = []  # (collection, id, name)
        self._replaced: dict = {}  # address of a damaged action -> the backup that took its place

    # -- recording --------------------------------------------------------------------------------------
    def __enter__(self):
        scene = self.scene
        self._ids = {k: {i.as_pointer() for i in getattr(bpy.data, k)} for k in KINDS}
        self._markers = [(m.name, m.frame, m.select, m.camera) for m in scene.timeline_markers]
        self._scene = (
            scene.frame_start,
            scene.frame_end,
            scene.frame_current,
            scene.render.fps,
            scene.render.fps_base,
        )
        self._objs = [(o, self._record_object(o)) for o in self.objects]
        for a in self._want_backup:
            self.backup(a)
        return self

    def _record_object(self, obj) -> dict:
        rec: dict = {"props": {k: plain(obj[k]) for k in obj.keys()}}
        ad = obj.animation_data
        if ad is None:
            rec["anim"] = None
        else:
            rec["anim"] = {
                "action": _ref(ad.action),
                "slot": ad.action_slot_handle if _has(ad, "action_slot_handle") else None,
                "tracks": [
                    (t.as_pointer(), t.name, t.mute, [_strip_record(s) for s in t.strips])
                    for t in ad.nla_tracks
                ],
            }
        if obj.type == "ARMATURE" and obj.pose is not None:
            rec["constraints"] = {
                pb.name: [_constraint_record(c) for c in pb.constraints] for pb in obj.pose.bones
            }
        return rec

    def backup(self, action) -> None:
        """Keep a copy of `action` (changed in place by the apply) to put back on failure."""
        if action is None or any(a == action for a, _ in self._backups):
            return
        copy = action.copy()
        copy.use_fake_user = False  # a backup must not keep itself alive if something goes wrong
        self._backups.append((action, copy))

    def remove_later(self, id_) -> None:
        """Delete `id_` when the transaction succeeds; until then it only gives up its name."""
        # By class, not ID.id_type: Blender 3.4 has no id_type.
        coll = bpy.data.objects if isinstance(id_, bpy.types.Object) else bpy.data.actions
        name = id_.name
        id_.name = name[: 63 - len(_STASH)] + _STASH
        self._stashed.append((coll, id_, name))

    # -- the outcome ------------------------------------------------------------------------------------
    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self._commit()
            return False
        problems = self._rollback()
        if problems and exc is not None and hasattr(exc, "add_note"):
            exc.add_note("footplant: restoring the scene also failed: " + "; ".join(problems))
        return False  # re-raise

    def _commit(self) -> None:
        for _, copy in self._backups:
            bpy.data.actions.remove(copy)
        for coll, id_, _ in self._stashed:  # objects were stashed before their actions
            coll.remove(id_)

    def _rollback(self) -> list[str]:
        problems = []
        for step in (
            self._restore_backups,
            self._remove_new,
            self._unstash,
            self._restore_objects,
            self._restore_markers,
            self._restore_scene,
        ):
            try:
                step()
            except Exception as e:  # keep restoring the rest; the caller's exception says what failed
                problems.append(f"{step.__name__}: {type(e).__name__}: {e}")
        return problems

    def _restore_backups(self) -> None:
        for action, copy in self._backups:
            name, fake = action.name, action.use_fake_user
            ptr = action.as_pointer()
            action.user_remap(copy)
            bpy.data.actions.remove(action)
            copy.name = name
            copy.use_fake_user = fake
            self._replaced[ptr] = copy

    def _resolve(self, ref):
        if ref is None:
            return None
        ptr, id_ = ref
        return self._replaced.get(ptr, id_)

    def _remove_new(self) -> None:
        keep = {c.as_pointer() for c in self._replaced.values()}
        for kind in KINDS:
            coll = getattr(bpy.data, kind)
            for id_ in [i for i in coll if i.as_pointer() not in self._ids[kind]]:
                if id_.as_pointer() not in keep:
                    coll.remove(id_)

    def _unstash(self) -> None:
        for _, id_, name in reversed(self._stashed):
            id_.name = name

    def _restore_objects(self) -> None:
        for obj, rec in self._objs:
            self._restore_anim(obj, rec["anim"])
            if "constraints" in rec:
                self._restore_constraints(obj, rec["constraints"])
            props = rec["props"]
            for k in [k for k in obj.keys() if k not in props]:
                del obj[k]
            for k, v in props.items():
                if k not in obj or plain(obj[k]) != v:
                    obj[k] = v

    def _restore_anim(self, obj, rec) -> None:
        if rec is None:
            if obj.animation_data is not None:
                obj.animation_data_clear()
            return
        ad = obj.animation_data or obj.animation_data_create()
        want = {ptr for ptr, *_ in rec["tracks"]}
        for t in [t for t in ad.nla_tracks if t.as_pointer() not in want]:
            ad.nla_tracks.remove(t)
        tracks = {t.as_pointer(): t for t in ad.nla_tracks}
        for ptr, name, mute, strips in rec["tracks"]:
            t = tracks[ptr]
            t.name, t.mute = name, mute
            if len(t.strips) == len(strips) and all(
                _same_strip(s, r, self._resolve) for s, r in zip(t.strips, strips, strict=True)
            ):
                continue
            for s in list(t.strips):
                t.strips.remove(s)
            for r in strips:
                self._rebuild_strip(t, r)
        action = self._resolve(rec["action"])
        if ad.action != action:
            ad.action = action
        if rec["slot"] is not None and action is not None and ad.action_slot_handle != rec["slot"]:
            slot = next((s for s in action.slots if s.handle == rec["slot"]), None)
            if slot is not None:
                ad.action_slot = slot

    def _rebuild_strip(self, track, rec) -> None:
        action = self._resolve(rec["action"])
        s = track.strips.new(rec["name"], int(rec["frame_start"]), action)
        if "slot" in rec and action is not None:
            slot = next((x for x in action.slots if x.handle == rec["slot"]), None)
            if slot is not None:
                s.action_slot = slot
        # frame_start and frame_end follow from the action's range, scale and repeat (as when first made).
        for p in _STRIP[3:]:
            if getattr(s, p) != rec[p]:
                setattr(s, p, rec[p])
        s.name = rec["name"]

    def _restore_constraints(self, obj, rec) -> None:
        """Make each pose bone's stack what it was, matching constraints by name: ones that were not there
        are removed, missing ones rebuilt, every recorded property set back where it differs, order kept.
        (By name, not address: a constraint freed and re-made in the apply can reuse the old address.)"""
        for pb in obj.pose.bones:
            want = rec.get(pb.name, [])
            if [_constraint_record(c) for c in pb.constraints] == want:
                continue
            names = {r["name"]: r for r in want}
            for c in list(pb.constraints):
                r = names.get(c.name)
                if r is None or r["type"] != c.type:
                    pb.constraints.remove(c)
            for i, r in enumerate(want):
                c = pb.constraints.get(r["name"])
                if c is None:
                    c = pb.constraints.new(r["type"])
                    c.name = r["name"]
                # Targets first: some properties (subtarget, pole angle) only apply with a target.
                for k in sorted(r, key=lambda k: k not in ("target", "pole_target")):
                    if k not in ("type", "name"):
                        setattr(c, k, r[k])
                j = list(pb.constraints).index(c)
                if j != i:
                    pb.constraints.move(j, i)

    def _restore_markers(self) -> None:
        markers = self.scene.timeline_markers
        if [(m.name, m.frame, m.select, m.camera) for m in markers] == self._markers:
            return
        markers.clear()
        for name, frame, select, camera in self._markers:
            m = markers.new(name, frame=frame)
            m.select = select
            if camera is not None:
                m.camera = camera

    def _restore_scene(self) -> None:
        scene = self.scene
        start, end, current, fps, fps_base = self._scene
        for _ in range(2):  # setting one end of the range can push the other: twice settles both
            scene.frame_start, scene.frame_end = start, end
        scene.render.fps, scene.render.fps_base = fps, fps_base
        if scene.frame_current != current:
            scene.frame_set(current)
