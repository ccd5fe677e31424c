"""File > Import > Kinect Take: the armature follows the take, in Blender's convention, not mirrored."""

import re
import warnings

import bpy
import numpy as np
import pytest
from helpers import SAMPLE, assert_same_scene, kinect_take, real, scene_fingerprint

import footplant as fp
from addon.core import bones, names


def import_take(path, **kw):
    assert bpy.ops.footplant.import_take(filepath=str(path), **kw) == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj is not None and obj.type == "ARMATURE"
    return obj


def evaluated_tails(obj, frames):
    scene = bpy.context.scene
    out = []
    nb = len(obj.pose.bones)
    buf = np.empty(nb * 3, dtype=np.float32)
    for f in frames:
        scene.frame_set(int(f))
        obj.pose.bones.foreach_get("tail", buf)
        out.append(buf.reshape(nb, 3).copy())
    return np.array(out)


@pytest.mark.parametrize("which", ["kinect_v1", "cmu"])
def test_import_follows_the_take(which):
    path = kinect_take() if which == "kinect_v1" else SAMPLE
    obj = import_take(path, denoise=False)
    take = fp.read_take(path)
    (rig,) = fp.rigs(take)
    scene = bpy.context.scene
    assert scene.frame_start == 1 and scene.frame_end == take.n_frames
    assert abs(scene.render.fps / scene.render.fps_base - take.fps) < 1e-3
    assert [b.name for b in obj.pose.bones] == bones.blender_bone_names(rig.bone_names)
    # One naming scheme (issue 20): lower-case words, the side as .L / .R.
    for b in obj.pose.bones:
        assert re.fullmatch(r"[a-z][a-z0-9_]*(\.[LR])?(\.\d{3})?", b.name), b.name
    # Blender's own evaluation of the imported action puts the bones where the engine's pose says.
    frames = np.linspace(1, take.n_frames, 12).astype(int)
    _, tails = rig.pose_points()
    got = evaluated_tails(obj, frames)
    err = np.abs(got - tails[frames - 1]).max()
    assert err < 1e-4, f"Blender's evaluated tails differ from the engine's pose by {err:.2e} m"
    # ... and that pose follows the take's joints (to the per-frame bone-length difference on Kinect).
    joints = rig.to_blender_points(take.positions)[frames - 1][:, rig.tail_joints]
    ok = ~np.isnan(joints).any(axis=2)
    d = np.linalg.norm(got - joints, axis=2)[ok]
    assert np.median(d) < (0.001 if which == "cmu" else 0.03), np.median(d)
    # Provenance properties.
    assert obj[names.PROP_SOURCE].endswith(path.name) and obj[names.PROP_LAYOUT] == take.format
    assert obj[names.PROP_UNITS] == take.units and len(obj[names.PROP_FLOOR]) == 4
    assert obj[names.PROP_NOISE] >= 0


def test_not_mirrored_and_on_the_floor():
    obj = import_take(SAMPLE, denoise=False)
    bones = obj.data.bones
    # Rest pose: the actor's left leg on +X, toes toward -Y (facing -Y), feet on the floor z = 0.
    assert bones["thigh.L"].tail_local.x > 0.05 > -0.05 > bones["thigh.R"].tail_local.x
    assert bones["foot.L"].tail_local.y < bones["foot.L"].head_local.y
    frames = np.arange(1, 345, 5)
    tails = evaluated_tails(obj, frames)
    names_ = [b.name for b in obj.pose.bones]
    lt, rt = names_.index("foot.L"), names_.index("foot.R")
    pel = names_.index("pelvis")
    heads = []
    for f in frames:
        bpy.context.scene.frame_set(int(f))
        heads.append(np.array(obj.pose.bones["pelvis"].head))
    heads = np.array(heads)
    # Over the take, the left foot stays on the +X side of the body in the facing frame (-Y forward).
    assert np.mean(tails[:, lt, 0] - heads[:, 0]) > np.mean(tails[:, rt, 0] - heads[:, 0])
    toe_z = np.concatenate([tails[:, lt, 2], tails[:, rt, 2]])
    assert abs(np.percentile(toe_z, 5)) < 0.03, "the floor is not at z = 0"
    assert pel == 0


def test_denoised_action_is_separate_and_raw_untouched():
    obj = import_take(kinect_take(), denoise=True)
    ad = obj.animation_data
    tracks = {t.name: t for t in ad.nla_tracks}
    assert set(tracks) == {names.TRACK_RAW, names.TRACK_DENOISED}
    raw = tracks[names.TRACK_RAW].strips[0].action
    den = tracks[names.TRACK_DENOISED].strips[0].action
    assert raw != den and raw.name.endswith(names.RAW_SUFFIX) and tracks[names.TRACK_RAW].mute
    from addon.blender import anim

    def values(action):
        slot = action.slots[0] if anim.SLOTTED else None
        cur = anim.read_curve(anim.fcurves(action, slot), 'pose.bones["shin.L"].rotation_quaternion', 1)
        return cur[1]

    before = values(raw).copy()
    bpy.ops.footplant.detect()
    assert np.array_equal(values(raw), before), "Detect changed the raw action"
    # The denoised motion is smoother: smaller frame-to-frame change of the shin's rotation.
    assert np.median(np.abs(np.diff(values(den), 2))) < np.median(np.abs(np.diff(before, 2)))


def test_bad_file_reports_and_leaves_the_scene(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("HipLeft X,HipLeft Y,HipLeft Z\n1,2,3\n1,2\n")
    import_take(SAMPLE, denoise=False)  # a scene with something in it
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="bad.csv"):
        bpy.ops.footplant.import_take(filepath=str(bad))
    assert_same_scene(before, what="importing a bad file")


@pytest.mark.parametrize(
    "rel",
    [
        "kinect_v2/khokhlova/JointsInfo_withZeros.txt",
        "kinect_v1/utkinect/joints_s01_e01.txt",
        "kinect_v2/ucalgary/sub12/Run1/subject12_Seq_1_Gen_F_GeometricPositions_N.csv",
        "mocap/bandai/dataset-1_walk-left_tired_001.bvh",
        "layouts/ntu_rgbd/S001C001P001R001A001.skeleton",
        "layouts/msr_action3d/a14_s01_e01_skeleton3D.txt",
        "layouts/msrc12/P1_1_1_p06.csv",
        "layouts/kinect_v2_kinectreader/joints.csv",
    ],
)
def test_every_real_layout_imports_and_detects(rel):
    p = real(rel)
    obj = import_take(p, denoise=True)
    take = fp.read_take(p)
    assert len(obj.pose.bones) >= 10 and bpy.context.scene.frame_end == take.n_frames
    assert bpy.ops.footplant.detect() == {"FINISHED"}
    # The keys are the engine's detection, row for row (what footplant detect writes).
    from helpers import planted_rows

    # One FootplantWarning for a take with glitches, none for a clean one: of these files only the Khokhlova
    # walk has any (its sensor lost the body for 143 frames).
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        det = fp.detect(take)
    got = [str(w.message) for w in caught if issubclass(w.category, fp.FootplantWarning)]
    assert len(got) == (1 if "withZeros" in rel else 0), got
    for foot in names.FEET:
        _, v = planted_rows(obj, foot)
        assert np.array_equal(v.astype(bool), getattr(det, foot))


def test_body_field_picks_the_body_and_detect_rereads_it(tmp_path):
    """A two-body NTU file made from the sample (its body copied 1 m to the side, with the next id, in the
    first 60 frames): empty Body follows the body seen most, a Body ID the other, and Detect re-reads it."""
    src = [x.strip() for x in real("layouts/ntu_rgbd/S001C001P001R001A001.skeleton").read_text().splitlines()]
    src = [x for x in src if x]
    out, i, actor = [src[0]], 1, int(src[2].split()[0])
    for f in range(int(src[0])):
        block = src[i + 1 : i + 28]
        i += 28
        out += ["2" if f < 60 else "1", *block]
        if f < 60:
            out += [" ".join([str(actor + 1), *block[0].split()[1:]]), block[1]]
            out += [" ".join([repr(float(v.split()[0]) + 1.0), *v.split()[1:]]) for v in block[2:]]
    p = tmp_path / "two_bodies.skeleton"
    p.write_text("\n".join(out) + "\n")
    obj = import_take(p, denoise=False)
    assert obj[names.PROP_BODY] == str(actor)
    assert obj[names.PROP_BODIES] == f"{actor} (103 frames), {actor + 1} (60 frames)"
    other = import_take(p, denoise=False, body=str(actor + 1))
    assert other[names.PROP_BODY] == str(actor + 1)
    assert bpy.ops.footplant.detect() == {"FINISHED"}
    from helpers import evaluated_per_frame

    det = fp.detect(fp.read_take(p, body=actor + 1))
    # The 0/1 plants are keyed only at plant edges (issue 20): read them as Blender evaluates them.
    scene = bpy.context.scene
    v = evaluated_per_frame(other, names.PROP_PLANT["left"], range(scene.frame_start, scene.frame_end + 1))
    assert np.array_equal(v.astype(bool), det.left)
    before = scene_fingerprint()
    with pytest.raises(RuntimeError, match="Body must be a body ID"):
        bpy.ops.footplant.import_take(filepath=str(p), body="first")
    assert_same_scene(before, what="a Body that is not an ID")
