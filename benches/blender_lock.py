"""Set Up and Update Foot Lock on a 10,000-frame take, timed in PyPI bpy (issue 5/6: "well under a second").

    target/venvs/bpy-4.5.17/bin/python benches/blender_lock.py [--frames 10000] [--runs 5]

The take is CMU 14_02 (committable mocap) played forward then backward until it has --frames rows, written
as a named-column CSV into target/ at run time. Prints medians over --runs.
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "blender_scripts"))
sys.path.insert(0, str(ROOT))

from footplant_batch import _engine_from_checkout  # noqa: E402

_engine_from_checkout()

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import addon  # noqa: E402
import footplant as fp  # noqa: E402


def long_csv(n: int) -> Path:
    src = ROOT.parent / "shared" / "data" / "mocap" / "cmu" / "14_02.bvh"
    if not src.exists():
        src = ROOT / "data" / "sample" / "cmu_02_01_walk.bvh"
    t = fp.read_take(src)
    p = t.positions[1:]  # frame 0 is CMU's calibration pose
    reps = []
    k = 0
    while sum(len(r) for r in reps) < n:
        reps.append(p if k % 2 == 0 else p[::-1])
        k += 1
    pos = np.concatenate(reps)[:n]
    out = ROOT / "target" / f"bench_lock_{n}.csv"
    cols = [f"{j} {a}" for j in t.joint_names for a in "XYZ"]
    flat = np.nan_to_num(pos.reshape(n, -1), nan=0.0)
    header = "Time," + ",".join(cols)
    times = np.arange(n) / t.fps
    np.savetxt(out, np.column_stack([times, flat]), delimiter=",", header=header, comments="", fmt="%.6f")
    return out


def timed(fn, runs):
    xs = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        xs.append(time.perf_counter() - t0)
    return statistics.median(xs), xs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=10_000)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    path = long_csv(a.frames)
    addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.footplant.import_take(filepath=str(path), denoise=False)
    obj = bpy.context.active_object
    bpy.ops.footplant.detect()
    setup, _ = timed(lambda: bpy.ops.footplant.lock_setup(), a.runs)
    update, _ = timed(lambda: bpy.ops.footplant.lock_update(), a.runs)
    scene = bpy.context.scene
    scene.use_preview_range = True
    scene.frame_preview_start, scene.frame_preview_end = 100, 160
    label, _ = timed(lambda: bpy.ops.footplant.label(foot="left", planted=False), a.runs)
    print(f"take: {path.name}, {len(obj.pose.bones)} bones, {a.frames} frames, bpy {bpy.app.version_string}")
    print(f"Set Up Foot Lock   median {setup * 1000:.0f} ms over {a.runs} runs")
    print(f"Update Foot Lock   median {update * 1000:.0f} ms over {a.runs} runs")
    print(f"Label (clear 61 frames, rebuild markers) median {label * 1000:.0f} ms")
    addon.unregister()


if __name__ == "__main__":
    main()
