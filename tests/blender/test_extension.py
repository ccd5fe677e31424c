"""The extension zip (scripts/build_extension.sh) installs with Blender's own extension operator and runs
Import and Detect through the installed copy, with its bundled wheel (not this checkout's)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT, kinect_take

SCRIPT = r"""
import json, os, sys
import bpy
zip_path, take = sys.argv[1], sys.argv[2]
bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
import footplant
bpy.ops.wm.read_homefile(use_empty=True)
assert bpy.ops.footplant.import_take(filepath=take) == {"FINISHED"}
assert bpy.ops.footplant.detect() == {"FINISHED"}
obj = bpy.context.active_object
print("RESULT " + json.dumps({
    "engine": footplant.__file__,
    "addon": [m for m in sys.modules if m.startswith("bl_ext.") and m.endswith(".footplant")],
    "left": obj["footplant_left"] in (0, 1),
    "markers": len(bpy.context.scene.timeline_markers),
    "method": obj["footplant_method"],
}))
"""


def test_extension_installs_and_runs(tmp_path):
    import bpy

    if bpy.app.version < (4, 2, 0):
        pytest.skip(f"extensions need Blender 4.2+ (this is {bpy.app.version_string})")
    if os.environ.get("FOOTPLANT_IN_BLENDER"):
        pytest.skip("installs into a fresh PyPI-bpy process; not from inside a Blender binary")
    version = next(
        line.split('"')[1]
        for line in (ROOT / "Cargo.toml").read_text().splitlines()
        if line.startswith("version")
    )
    zips = sorted((ROOT / "dist").glob(f"footplant-{version}-*.zip"))
    if not zips:
        pytest.skip("dist/ has no extension zip: run scripts/build_extension.sh")
    take = kinect_take()
    res = tmp_path / "resources"
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(res))
    env.pop("PYTHONPATH", None)
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(zips[-1]), str(take)],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    assert p.returncode == 0 and lines, p.stdout[-3000:] + p.stderr[-3000:]
    r = json.loads(lines[-1][len("RESULT ") :])
    # The engine came from the wheel the extension bundled, installed under the temporary resources.
    assert Path(r["engine"]).resolve().is_relative_to(res.resolve()), r["engine"]
    assert r["addon"], "the add-on did not load as an extension (bl_ext.*.footplant)"
    assert r["left"] and r["markers"] > 0 and r["method"] == "svm"
