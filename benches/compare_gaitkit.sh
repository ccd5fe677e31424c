#!/usr/bin/env bash
# footplant next to every gait-event method of the `gaitkit` package (PyPI gaitkit 1.5.0, MIT), on the same takes,
# in one run (benches/gaitkit_compare.py). gaitkit lives in its own venv, target/venvs/gaitkit, made here on first
# use: it is never a dependency of footplant. What it measures and the latest numbers: docs/gaitkit.md.
# Run from the repository root:
#
#   bash benches/compare_gaitkit.sh          # about 15-20 minutes on 2 shared cores once built
#
# Tracks: (a) the annotated optical walks (gaitkit's example clips, the Plug-in-Gait C3D walks of gait/btk and
# gait/gaitalytics: truth = their events); (b) Kinect-like copies made here with `footplant simulate` of those
# walks (truth: their annotated events) and of the CMU walks (truth: the reference contact labels the simulator
# carries over), plus every labelled folder in PHYSICAL (space-separated; each holds <stem>.csv +
# <stem>_labels.csv [+ <stem>_events.csv]); (c) the real Kinect v2 walks (UCalgary walks and limps, the
# Khokhlova walk) for walking consistency.
# Environment: FOOTPLANT_DATA (default ../shared/data), SEEDS (simulate seeds per walk, default "1 2 3"),
# PHYSICAL (labelled folders in the layout of benches/PHYSICAL.md; default: the copies `footplant eval
# --physical` writes, when the binary has that option), METHODS (comma-separated gaitkit methods; default all), PYTHON (the python
# that makes the venv, default python3). Everything generated goes to target/gaitkit_compare/.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${FOOTPLANT_DATA:-../shared/data}
work=target/gaitkit_compare
venv=target/venvs/gaitkit
bin=target/release/footplant
seeds=${SEEDS:-1 2 3}

for need in gait/gaitkit mocap/cmu kinect_v2/ucalgary kinect_v2/khokhlova; do
  if [ ! -d "$data/$need" ]; then
    echo "compare_gaitkit.sh: needs $data/$need; set FOOTPLANT_DATA" >&2
    exit 3
  fi
done

if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import gaitkit, onnxruntime" 2>/dev/null; then
  echo "== venv $venv: gaitkit 1.5.0 (+ onnxruntime, IntellEvent's optional dependency)"
  "${PYTHON:-python3}" -m venv "$venv"
  "$venv/bin/pip" install -q "gaitkit[onnx]==1.5.0" numpy
fi
"$venv/bin/python" -c "import sys, gaitkit, numpy; print('python', sys.version.split()[0], 'gaitkit', gaitkit.__version__, 'numpy', numpy.__version__)"

echo "== build (release)"
cargo build --release --quiet
echo "source: $(git rev-parse --short HEAD 2>/dev/null || echo '?'), $(git status --porcelain -- src models Cargo.toml 2>/dev/null | wc -l) uncommitted change(s) in src/, models/, Cargo.toml"

# CMU clips that walk straight ahead (cmu_index.csv: walk, slow / brisk walk, exaggerated stride); gaitkit's
# methods take one progression axis per take, so clips that turn or go backwards are left out.
walks=(02_01 07_01 07_04 07_12 08_01 08_07 16_15)
copies=$work/cmu_copies
mkdir -p "$copies"
echo "== Kinect-like copies: ${#walks[@]} CMU walks x seeds ($seeds), footplant simulate"
for w in "${walks[@]}"; do
  for s in $seeds; do
    "$bin" simulate "$data/mocap/cmu/$w.bvh" -o "$copies/${w}_s$s.csv" --labels "$copies/${w}_s${s}_labels.csv" \
      --seed "$s"
  done
done

# The annotated optical walks: gaitkit's clips and the overground Plug-in-Gait C3D walks (BTK, gaitalytics; the
# Fukuchi treadmill trials are left out: their stance feet ride the belt).
gait=(--gaitkit-json "$data/gait/gaitkit")
for f in "$data"/gait/btk/PiG_Motion-FlatFoot-*.c3d "$data"/gait/btk/PlugInC3D.c3d "$data"/gait/btk/sub_labels.c3d \
  "$data"/gait/gaitalytics/test_small.c3d; do
  gait+=(--c3d "$f")
done
clips=$work/clip_copies
echo "== Kinect-like copies of the annotated walks (seeds $seeds); truth = their annotated events"
rm -rf "$clips"
"$venv/bin/python" benches/gaitkit_compare.py --footplant "$bin" "${gait[@]}" --make-clip-copies "$clips" \
  --seeds "$seeds"

args=(--footplant "$bin" "${gait[@]}"
  --labelled "physical: Kinect-like copies of the annotated walks=$clips"
  --labelled "Kinect-like CMU walks (reference contact labels)=$copies" --out-dir "$work")
# The project's own physical track writes its copies (benches/PHYSICAL.md) when the binary has it: the same
# frames `footplant eval --protocol` scores, so gaitkit is measured on them too.
physical=${PHYSICAL:-}
if [ -z "$physical" ] && "$bin" eval --help 2>/dev/null | grep -q -- '--physical-out'; then
  echo "== the physical track's copies: footplant eval --physical $data --physical-out $work/physical"
  rm -rf "$work/physical"
  "$bin" eval --physical "$data" --physical-out "$work/physical" > "$work/physical_eval.md"
  physical=$work/physical
fi
for p in $physical; do
  args+=(--labelled "physical: $(basename "$p")=$p")
done
# Each recording once: UCalgary ships three walks twice, byte for byte (sub4 Run1 and Run2 as sub10 Run1 and
# Run2, sub6 Run5 as Run6), and a copy would weigh double on both sides; `footplant eval --protocol` reads each
# file once too (src/eval/experiment.rs, once_each). The first in `sort -V` order stays.
once_each() { xargs -r -d '\n' md5sum | awk '!seen[$1]++ { sub(/^[0-9a-f]+  /, ""); print }'; }
mapfile -t normal < <(ls "$data"/kinect_v2/ucalgary/sub*/Run*/*_GeometricPositions_N.csv | sort -V | once_each)
mapfile -t limp < <(ls "$data"/kinect_v2/ucalgary/sub*/Run*/*_GeometricPositions_A[LR].csv | sort -V | once_each)
for f in "${normal[@]}"; do args+=(--walk "UCalgary walks (real Kinect v2)=$f"); done
for f in "${limp[@]}"; do args+=(--walk "UCalgary limps (real Kinect v2)=$f"); done
args+=(--walk "Khokhlova walk (real Kinect v2)=$data/kinect_v2/khokhlova/JointsInfo_withZeros.txt")
if [ -n "${METHODS:-}" ]; then args+=(--methods "$METHODS"); fi

echo "== compare: ${#normal[@]} UCalgary walks, ${#limp[@]} limps, the Khokhlova walk; gaitkit clips; copies"
nice -n 10 "$venv/bin/python" benches/gaitkit_compare.py "${args[@]}"
echo "== done; $work/report.md, $work/results.json"
