"""Blender safety (issue 7, "Reliability"): every scene-changing operator is undoable; a failure midway leaves
no half-made objects, markers or keys; running an operator twice gives the scene running it once gives; the
imported raw action is never modified; bad input is a report and an unchanged scene.

"The scene" is `helpers.scene_fingerprint()`: names and counts of objects, actions and armatures, each
object's custom properties, animation data (action, slot, NLA tracks and strips, mute) and pose-bone
constraints, every action's keyframes (bit for bit), markers, frame range and frame rate.

Failures midway are injected by making a function that runs late in the apply phase raise (after doing its
work, or on its Nth call); the operator must return CANCELLED with an ERROR report, and the fingerprint must
equal the one before. The operators' execute() is called directly for that (`helpers.execute`): through
bpy.ops an ERROR report becomes a RuntimeError, which hides the returned set.

Real undo: PyPI bpy in background mode has a window after `read_homefile`, and `bpy.ops.ed.undo_push()` /
`bpy.ops.ed.undo()` / `redo()` work there (4.2, 4.5, 5.0; `ed.undo`'s poll is true once two steps exist), so
undo and redo after each operator are tested for real; where the undo operators cannot run (their poll
fails), that check skips and says so.
"""

import bpy
import numpy as np
import pytest
from helpers import (
    SAMPLE,
    action_fingerprint,
    assert_same_scene,
    execute,
    scene_fingerprint,
)

from addon.blender import anim, importer, operators
from addon.blender import detect as detect_mod
from addon.blender import labels as labels_mod
from addon.blender import lock as lock_mod
from addon.core import names

SCENE_CHANGING = ("import_take", "detect", "label", "lock_setup", "lock_update", "lock_bake")


class Injected(RuntimeError):
    """The failure a test puts into the apply phase."""


def fail_in(monkeypatch, module, name, *, after=0, run=True):
    """Make `module.name` raise Injected on its call number `after + 1` (having done its work first if
    `run`); earlier calls behave normally. Returns the call counter."""
    real = getattr(module, name)
    calls = {"n": 0}

    def wrapper(*args, **kw):
        calls["n"] += 1
        if calls["n"] <= after:
            return real(*args, **kw)
        if run:
            real(*args, **kw)
        raise Injected(f"injected failure in {name} (call {calls['n']})")

    monkeypatch.setattr(module, name, wrapper)
    return calls


def cancels_and_leaves_the_scene(idname, calls=None, match="injected failure", **props):
    before = scene_fingerprint()
    result, reports = execute(f"footplant.{idname}", **props)
    if calls is not None:
        assert calls["n"] > 0, "the injected failure was never reached"
    assert result == {"CANCELLED"}, (result, reports)
    errors = [msg for level, msg in reports if "ERROR" in level]
    assert errors and any(match in m for m in errors), reports
    assert_same_scene(before, what=f"a failed {idname}")


def imported(denoise=True):
    assert bpy.ops.footplant.import_take(filepath=str(SAMPLE), denoise=denoise) == {"FINISHED"}
    return bpy.context.active_object


def detected(denoise=True, **kw):
    obj = imported(denoise)
    assert bpy.ops.footplant.detect(**kw) == {"FINISHED"}
    return obj


def locked(**kw):
    obj = detected()
    assert bpy.ops.footplant.lock_setup(**kw) == {"FINISHED"}
    return obj


def preview(start=100, end=130):
    scene = bpy.context.scene
    scene.use_preview_range = True
    scene.frame_preview_start, scene.frame_preview_end = start, end


def blender_bvh():
    from test_detect_existing import import_with_blender

    return import_with_blender(SAMPLE)


# -- undo ------------------------------------------------------------------------------------------------


def test_every_scene_changing_operator_is_undoable_and_train_is_file_only():
    for op in SCENE_CHANGING:
        cls = operators.__dict__[f"FOOTPLANT_OT_{op}"]
        assert "UNDO" in cls.bl_options and "REGISTER" in cls.bl_options, op
    # Train writes a model file and the preferences only: no undo step, and no scene change (below).
    assert "UNDO" not in operators.FOOTPLANT_OT_train.bl_options


def test_train_changes_no_scene_data(tmp_path):
    obj = detected(denoise=False)
    scene = bpy.context.scene
    scene.frame_set(37)
    for o in bpy.context.selected_objects:
        o.select_set(False)
    obj.select_set(True)
    objs = [obj]
    if bpy.app.version >= (3, 5, 0):  # an armature footplant did not import: Train evaluates its legs
        other = blender_bvh()
        assert bpy.ops.footplant.detect() == {"FINISHED"}
        other.select_set(True)
        objs.append(other)
    scene.frame_set(37)
    before = scene_fingerprint()
    assert bpy.ops.footplant.train(filepath=str(tmp_path / "m.json")) == {"FINISHED"}
    assert (tmp_path / "m.json").exists()
    assert_same_scene(before, what="Train")


UNDO_CASES = {
    # operator: (prepare the scene, the operator's properties)
    "import_take": (lambda: None, {"filepath": str(SAMPLE)}),
    "detect": (lambda: imported(), {}),
    "label": (lambda: (detected(), preview()), {"foot": "left", "planted": True}),
    "lock_setup": (lambda: detected(), {}),
    "lock_update": (
        lambda: (locked(), preview(60, 90), bpy.ops.footplant.label(foot="right", planted=False)),
        {},
    ),
    "lock_bake": (lambda: locked(), {}),
}


@pytest.mark.parametrize("idname", list(UNDO_CASES))
def test_undo_restores_the_scene(idname):
    prepare, props = UNDO_CASES[idname]
    prepare()
    if not bpy.ops.ed.undo_push.poll():
        pytest.skip("bpy.ops.ed.undo_push cannot run here (its poll fails: no window in background mode)")
    bpy.ops.ed.undo_push(message="before")
    before = scene_fingerprint()
    # bpy.ops pushes an undo step only when asked to (the second positional argument), as the UI does.
    op = getattr(bpy.ops.footplant, idname)
    assert op("EXEC_DEFAULT", True, **props) == {"FINISHED"}
    after = scene_fingerprint()
    assert after != before
    if not bpy.ops.ed.undo.poll():
        pytest.skip("bpy.ops.ed.undo cannot run here (its poll fails after two undo steps)")
    assert bpy.ops.ed.undo() == {"FINISHED"}
    assert_same_scene(before, what=f"{idname} then undo")
    assert bpy.ops.ed.redo() == {"FINISHED"}
    assert_same_scene(after, what=f"{idname}, undo, redo")


# -- failure midway --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "where",
    ["first curve", "denoised curves", "second track", "scene settings", "over an earlier import"],
)
def test_failed_import_leaves_nothing(monkeypatch, where):
    if where == "over an earlier import":
        imported()
        bpy.context.scene.timeline_markers.new("mine", frame=3)
        bpy.context.scene.frame_end = 77
    spots = {
        "first curve": (anim, "write_curve", 0, False),
        "denoised curves": (anim, "write_curve", 100, False),  # the sample has 21 bones: 87 curves each
        "second track": (anim, "push_to_track", 1, True),
        "scene settings": (importer, "_apply_scene", 0, True),
        "over an earlier import": (importer, "_apply_scene", 0, True),
    }
    module, name, after, run = spots[where]
    calls = fail_in(monkeypatch, module, name, after=after, run=run)
    cancels_and_leaves_the_scene("import_take", calls, filepath=str(SAMPLE), denoise=True)


@pytest.mark.parametrize("rerun", [False, True], ids=["first run", "rerun"])
@pytest.mark.parametrize("where", ["keys", "markers"])
def test_failed_detect_leaves_nothing(monkeypatch, rerun, where):
    obj = imported()
    if rerun:
        # Different results than the failing run would write, so a partial write would show.
        assert bpy.ops.footplant.detect(method="dual", min_plant=0.3) == {"FINISHED"}
        preview()
        assert bpy.ops.footplant.label(foot="left", planted=True) == {"FINISHED"}
    if where == "keys":
        calls = fail_in(monkeypatch, anim, "write_curve", after=2, run=False)
    else:
        calls = fail_in(monkeypatch, detect_mod, "apply_markers")
    cancels_and_leaves_the_scene("detect", calls)
    assert bpy.context.active_object == obj


@pytest.mark.parametrize("rerun", [False, True], ids=["first run", "rerun"])
def test_failed_detect_on_a_blender_import_leaves_its_action_active(monkeypatch, rerun):
    obj = blender_bvh()
    if rerun:
        assert bpy.ops.footplant.detect(method="height") == {"FINISHED"}
    motion = obj.animation_data.action.name
    calls = fail_in(monkeypatch, detect_mod, "apply_markers")
    cancels_and_leaves_the_scene("detect", calls)
    if not rerun:  # the motion action went back from the NLA to the active slot
        assert obj.animation_data.action.name == motion and not obj.animation_data.nla_tracks


@pytest.mark.parametrize("where", ["keys", "markers"])
def test_failed_label_leaves_nothing(monkeypatch, where):
    detected()
    preview()
    if where == "keys":
        calls = fail_in(monkeypatch, anim, "write_curve", after=1, run=True)
    else:
        calls = fail_in(monkeypatch, labels_mod, "apply_markers")
    cancels_and_leaves_the_scene("label", calls, foot="both", planted=False)


@pytest.mark.parametrize("rerun", [False, True], ids=["first run", "rerun"])
@pytest.mark.parametrize("where", ["empties", "influence"])
def test_failed_lock_setup_leaves_nothing(monkeypatch, rerun, where):
    obj = locked() if rerun else detected()
    if where == "empties":
        calls = fail_in(monkeypatch, anim, "write_curve", after=4, run=False)
    else:
        calls = fail_in(monkeypatch, lock_mod, "_key_influence")
    cancels_and_leaves_the_scene("lock_setup", calls, blend_frames=5, toe_pivot=True)
    if rerun:  # the previous locks are whole again and still target their empties
        ik = obj.pose.bones["shin.L"].constraints[lock_mod.IK_NAME]
        assert ik.target is not None and ik.target.name == lock_mod._empty_name(obj, "target", "left")


def test_failed_lock_update_leaves_nothing(monkeypatch):
    locked()
    preview(60, 90)
    assert bpy.ops.footplant.label(foot="right", planted=False) == {"FINISHED"}
    calls = fail_in(monkeypatch, lock_mod, "_key_influence")
    cancels_and_leaves_the_scene("lock_update", calls)


@pytest.mark.parametrize("rerun", [False, True], ids=["first run", "rerun"])
def test_failed_lock_bake_leaves_nothing(monkeypatch, rerun):
    locked()
    if rerun:
        assert bpy.ops.footplant.lock_bake() == {"FINISHED"}
        preview(60, 90)
        assert bpy.ops.footplant.label(foot="right", planted=False) == {"FINISHED"}
        for pb in bpy.context.active_object.pose.bones:  # the bake mutes them; a failed one must not
            for c in pb.constraints:
                c.mute = False
    calls = fail_in(monkeypatch, lock_mod, "_mute_locks")
    cancels_and_leaves_the_scene("lock_bake", calls)


def test_failure_through_bpy_ops_is_a_runtime_error_with_the_message(monkeypatch):
    detected()
    before = scene_fingerprint()
    fail_in(monkeypatch, detect_mod, "apply_markers")
    with pytest.raises(RuntimeError, match="injected failure"):
        bpy.ops.footplant.detect(method="dual")
    assert_same_scene(before, what="a failed Detect through bpy.ops")


# -- twice == once ---------------------------------------------------------------------------------------


def _twice_equals_once(run):
    run()
    once = scene_fingerprint()
    run()
    assert_same_scene(once, what="a second run")
    assert not [n for kind in once["names"].values() for n in kind if ".0" in n], once["names"]


def test_detect_twice_is_detect_once():
    imported()
    _twice_equals_once(lambda: bpy.ops.footplant.detect())


def test_detect_twice_on_a_blender_import_is_detect_once():
    blender_bvh()
    _twice_equals_once(lambda: bpy.ops.footplant.detect())


def test_label_twice_is_label_once():
    detected()
    preview()
    _twice_equals_once(lambda: bpy.ops.footplant.label(foot="left", planted=True))


def test_lock_setup_twice_is_setup_once():
    detected()
    _twice_equals_once(lambda: bpy.ops.footplant.lock_setup())


def test_lock_update_twice_is_update_once():
    locked()
    preview(60, 90)
    assert bpy.ops.footplant.label(foot="right", planted=False) == {"FINISHED"}
    _twice_equals_once(lambda: bpy.ops.footplant.lock_update())


def test_lock_bake_twice_is_bake_once():
    locked()
    _twice_equals_once(lambda: bpy.ops.footplant.lock_bake())


def test_a_second_import_adds_an_armature_and_leaves_the_first_alone():
    """Import, like Blender's own importers, adds a new armature each time (documented in the operator's
    tooltip): twice is two armatures, and the second leaves the first, its actions and markers as they
    were (only the scene's frame range and rate follow the latest import)."""
    first = detected()
    fp = scene_fingerprint()
    mine = {first.name, *(o.name for o in bpy.data.objects if o.parent == first)}
    second = imported()
    assert second != first and second.name == first.name + ".001"
    assert bpy.data.actions.get(second.name + names.RAW_SUFFIX) is not None
    after = scene_fingerprint()
    for kind in ("objects", "actions"):
        for n in fp[kind]:
            if kind == "objects" and n not in mine:
                continue
            assert after[kind][n] == fp[kind][n], f"{kind} {n} changed"
    assert after["markers"] == fp["markers"]
    assert set(after["names"]["armatures"]) == {first.data.name, second.data.name}


# -- the raw action --------------------------------------------------------------------------------------


def test_raw_action_is_never_modified():
    obj = imported(denoise=True)
    raw = bpy.data.actions[obj.name + names.RAW_SUFFIX]
    before = action_fingerprint(raw)
    assert bpy.ops.footplant.detect() == {"FINISHED"}
    preview(60, 90)
    assert bpy.ops.footplant.label(foot="right", planted=False) == {"FINISHED"}
    assert bpy.ops.footplant.lock_setup() == {"FINISHED"}
    assert bpy.ops.footplant.lock_update() == {"FINISHED"}
    assert bpy.ops.footplant.lock_bake() == {"FINISHED"}
    assert bpy.ops.footplant.detect() == {"FINISHED"}
    after = action_fingerprint(bpy.data.actions[obj.name + names.RAW_SUFFIX])
    assert after == before, "the raw action changed"
    # ... and it still drives the raw track.
    track = obj.animation_data.nla_tracks[names.TRACK_RAW]
    assert track.strips[0].action.name == raw.name


# -- bad input -------------------------------------------------------------------------------------------


def test_bad_file_is_a_report_and_an_unchanged_scene(tmp_path):
    imported()
    bad = tmp_path / "bad.csv"
    bad.write_text("HipLeft X,HipLeft Y,HipLeft Z\n1,2,3\n1,2\n")
    before = scene_fingerprint()
    for path in (bad, tmp_path / "missing.bvh"):
        result, reports = execute("footplant.import_take", filepath=str(path))
        assert result == {"CANCELLED"}
        assert [m for level, m in reports if "ERROR" in level and path.name in m], reports
        assert_same_scene(before, what=f"importing {path.name}")


def _legless():
    arm = bpy.data.armatures.new("blob")
    obj = bpy.data.objects.new("blob", arm)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    b = arm.edit_bones.new("Bone")
    b.tail = (0, 0, 1)
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


@pytest.mark.parametrize(
    "idname, match",
    [
        ("detect", "no bones found"),
        ("label", "run Detect Foot Plants first"),
        ("lock_setup", "run Detect Foot Plants first"),
        ("lock_update", "no foot lock to update"),
        ("lock_bake", "needs an armature imported by footplant"),
    ],
)
def test_an_armature_without_legs_is_a_report_and_an_unchanged_scene(idname, match):
    _legless()
    bpy.context.scene.timeline_markers.new("mine", frame=5)
    cancels_and_leaves_the_scene(idname, match=match)


@pytest.mark.parametrize(
    "idname, match",
    [("label", "run Detect Foot Plants first"), ("lock_update", "no foot lock to update")],
)
def test_operators_before_their_prerequisites_report_and_change_nothing(idname, match):
    imported()
    cancels_and_leaves_the_scene(idname, match=match)


def test_detect_with_a_missing_model_file_changes_nothing(tmp_path):
    detected(method="dual")
    cancels_and_leaves_the_scene("detect", match="nope.json", model_path=str(tmp_path / "nope.json"))


def test_rollback_restores_plant_keys_bit_for_bit(monkeypatch):
    """A direct look at the plant action after a failed rerun (the fingerprint covers it too)."""
    obj = detected(method="dual")
    bag = anim.fcurves(*anim.active(obj))
    before = anim.read_curve(bag, f'["{names.PROP_PROB["left"]}"]')
    fail_in(monkeypatch, detect_mod, "apply_markers")
    assert execute("footplant.detect")[0] == {"CANCELLED"}
    assert obj.animation_data.action.name == obj.name + names.PLANTS_SUFFIX
    after = anim.read_curve(anim.fcurves(*anim.active(obj)), f'["{names.PROP_PROB["left"]}"]')
    assert np.array_equal(before[0], after[0]) and np.array_equal(before[1], after[1])
