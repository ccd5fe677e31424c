#!/usr/bin/env python3
"""Blender: our import + denoise + detect against Blender's own BVH importer, on one BVH, in one process
(docs/benchmarks.md, "Blender"). Run with PyPI bpy (or inside Blender):

    target/venvs/bpy-4.5.17/bin/python benches/blender_import.py ../shared/data/mocap/cmu/14_02.bvh --runs 5

Each run starts from an empty file (`wm.read_homefile(use_empty=True)`, not timed). Timed, alternating:
  * Blender: `bpy.ops.import_anim.bvh(filepath=...)` with its defaults: an armature and one action keyed on
    every frame;
  * footplant: `addon.blender.importer.import_take` (engine read, rig, armature, raw and denoised actions,
    properties) then `addon.blender.detect.detect` (engine read and detection, plant and probability keys on
    every frame, a marker per plant start and end): what File > Import > Kinect Take and Detect Foot Plants
    do, without the operator wrappers. The two parts are also reported apart.
Prints one JSON line; medians and every run. The engine is the wheel built in this checkout (target/wheels).
"""

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "blender_scripts"))

import bpy  # noqa: E402
from footplant_batch import _engine_from_checkout  # noqa: E402

_engine_from_checkout()

import addon  # noqa: E402
from addon.blender import detect, importer  # noqa: E402
from addon.core import names  # noqa: E402


def _argv():
    if "--" in sys.argv:
        return sys.argv[sys.argv.index("--") + 1 :]
    return sys.argv[1:]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bvh")
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args(_argv())
    path = str(Path(a.bvh).resolve())
    addon.register()
    quiet = lambda *args, **kw: None  # noqa: E731
    blender, ours, ours_import, ours_detect = [], [], [], []
    info = {}
    for _ in range(a.runs):
        bpy.ops.wm.read_homefile(use_empty=True)
        t = time.perf_counter()
        assert bpy.ops.import_anim.bvh(filepath=path) == {"FINISHED"}
        blender.append(time.perf_counter() - t)
        arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
        info["blender_bones"] = len(arm.data.bones)
        act = arm.animation_data.action if arm.animation_data else None
        if act is not None:
            a0, a1 = act.frame_range
            info["blender_frames"] = int(round(a1 - a0)) + 1

        bpy.ops.wm.read_homefile(use_empty=True)
        t = time.perf_counter()
        obj = importer.import_take(bpy.context, path, denoise=True, report=quiet)
        t1 = time.perf_counter()
        s = detect.detect(bpy.context, obj, report=quiet)
        t2 = time.perf_counter()
        ours.append(t2 - t)
        ours_import.append(t1 - t)
        ours_detect.append(t2 - t1)
        info["ours_bones"] = len(obj.data.bones)
        info["ours_frames"] = s["take"].n_frames
        info["ours_markers"] = sum(
            1 for m in bpy.context.scene.timeline_markers if names.is_our_marker(m.name)
        )
        info["ours_actions"] = len(bpy.data.actions)
    med = statistics.median
    res = {
        "bvh": a.bvh,
        "bpy": bpy.app.version_string,
        "runs": a.runs,
        "blender_import_anim_bvh_s": med(blender),
        "footplant_import_denoise_detect_s": med(ours),
        "footplant_import_s": med(ours_import),
        "footplant_detect_s": med(ours_detect),
        "ratio": med(ours) / med(blender),
        **info,
        "all_runs": {"blender": blender, "footplant": ours, "import": ours_import, "detect": ours_detect},
    }
    print(json.dumps(res))
    addon.unregister()


if __name__ == "__main__":
    main()
