"""Shared checks for the Blender tests (no fixtures here)."""

from pathlib import Path

import bpy
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "data" / "sample" / "cmu_02_01_walk.bvh"
DATA = ROOT.parent / "shared" / "data"


def real(rel: str) -> Path:
    import pytest

    p = DATA / rel
    if not p.exists():
        pytest.skip(f"real data not found: {p} (only present inside the workplace)")
    return p


def kinect_take() -> Path:
    import pytest

    d = real("kinect_v1/kinder_gator/Adults")
    files = sorted(d.glob("*Walk-in-place*.csv"))
    if not files:
        pytest.skip(f"no walk-in-place take under {d}")
    return files[0]


def fcurves_of(obj):
    from addon.blender import anim

    action, slot = anim.active(obj)
    assert action is not None, f"{obj.name} has no active action"
    return anim.fcurves(action, slot)


def keyed_values(obj, prop: str) -> tuple[np.ndarray, np.ndarray]:
    from addon.blender import anim

    cur = anim.read_curve(fcurves_of(obj), f'["{prop}"]')
    assert cur is not None, f"no F-curve for {prop}"
    return cur


def evaluated_per_frame(obj, prop: str, frames) -> np.ndarray:
    """The property's animated value at each frame as Blender evaluates it (one frame_set per frame)."""
    scene = bpy.context.scene
    out = []
    for f in frames:
        scene.frame_set(int(f))
        out.append(float(obj.evaluated_get(bpy.context.evaluated_depsgraph_get())[prop]))
    return np.array(out)


def our_markers(scene):
    from addon.core import names

    return [m for m in scene.timeline_markers if names.is_our_marker(m.name)]
