#!/usr/bin/env bash
# The README's main command: the whole Blender flow on the bundled sample take with the embedded model.
# Builds the wheel, makes a PyPI-bpy venv under target/ once, and runs the batch script:
#   sample_out/cmu_02_01_walk.blend, _plants.csv, _plants.png, summary.json
set -euo pipefail
cd "$(dirname "$0")/.."
BPY_VERSION=${BPY_VERSION:-4.5.17}
python3 -m pip install -q --disable-pip-version-check "maturin>=1.7,<2" 2>/dev/null || true
maturin build --release -q -o target/wheels
venv=target/venvs/bpy-$BPY_VERSION
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -c "import bpy" 2>/dev/null || "$venv/bin/python" -m pip install -q "bpy==$BPY_VERSION"
"$venv/bin/python" blender_scripts/footplant_batch.py data/sample/cmu_02_01_walk.bvh --out-dir sample_out "$@"
