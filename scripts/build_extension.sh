#!/usr/bin/env bash
# Build the Blender extension: dist/footplant-<version>-<platform>.zip with the footplant wheel bundled
# (numpy is Blender's own), then validate it with the extension CLI that ships inside PyPI bpy.
#   bash scripts/build_extension.sh
set -euo pipefail
cd "$(dirname "$0")/.."
BPY_VERSION=${BPY_VERSION:-4.5.17}
VENV=target/venvs/bpy-$BPY_VERSION
version=$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1)

if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q "bpy==$BPY_VERSION"
fi
ext_cli=$(ls "$VENV"/lib/python3.11/site-packages/bpy/*/scripts/addons_core/bl_pkg/cli/blender_ext.py | head -1)

maturin build --release -q -o target/wheels
wheel=$(ls target/wheels/footplant-"$version"-cp311-abi3-manylinux_*_x86_64.whl | head -1)

stage=target/extension/footplant
rm -rf "$stage" && mkdir -p "$stage/wheels"
# The add-on's own files only (no caches, no README).
(cd addon && find . -name '*.py' -not -path '*/__pycache__/*') | while read -r f; do
  mkdir -p "$stage/$(dirname "$f")" && cp "addon/$f" "$stage/$f"
done
cp "$wheel" "$stage/wheels/"
sed -e "s|^version = .*|version = \"$version\"|" \
    -e "s|^wheels = \[\]|wheels = [\"./wheels/$(basename "$wheel")\"]|" \
    addon/blender_manifest.toml > "$stage/blender_manifest.toml"

mkdir -p dist
out="dist/footplant-$version-linux_x64.zip"
rm -f "$out"
"$VENV/bin/python" "$ext_cli" build --source-dir "$stage" --output-filepath "$out"
"$VENV/bin/python" "$ext_cli" validate "$out"
echo "built $out"
