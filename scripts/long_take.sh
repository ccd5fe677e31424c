#!/usr/bin/env bash
# Long takes: build 100k- and 1M-frame takes by joining real takes end to end (written into target/long/, never
# committed), run `footplant detect` and `footplant lock` on each under /usr/bin/time -v, and print wall time
# and peak RSS per frame. docs/reliability.md records the numbers and the bound.
#   bash scripts/long_take.sh [frames ...]      (default: 100000 1000000)
# Source takes: every Kinder-Gator CSV with the common header (real Kinect v1, 30 fps) when ../shared/data is
# there, else Kinect-like copies of the committed CMU sample made by `footplant simulate`.
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(100000 1000000)
cargo build --release -q
bin=target/release/footplant
dir=target/long
mkdir -p "$dir"
src=()
kg=../shared/data/kinect_v1/kinder_gator
if [ -d "$kg" ]; then
  first=$(ls "$kg"/*/*.csv | sort | head -1)
  header=$(head -1 "$first")
  for f in $(ls "$kg"/*/*.csv | sort); do
    [ "$(head -1 "$f")" = "$header" ] && src+=("$f")
  done
  what="${#src[@]} Kinder-Gator takes"
else
  for s in 1 2 3; do
    "$bin" simulate data/sample/cmu_02_01_walk.bvh --seed "$s" -o "$dir/sim_$s.csv"
    src+=("$dir/sim_$s.csv")
  done
  what="3 Kinect-like copies of the CMU sample"
fi
for n in "${sizes[@]}"; do
  take="$dir/joined_$n.csv"
  # The takes' rows one after another, repeated until n rows, with a fresh 30 Hz clock in the first column
  # (Timestamp in ms for Kinder-Gator, time in s for the simulated CSV).
  awk -F, -v OFS=, -v n="$n" -v ms=$([ -d "$kg" ] && echo 1 || echo 0) '
    FNR == 1 { if (!hdr) { print; hdr = 1 } next }
    { rows[++k] = $0 }
    END {
      for (i = 0; i < n; i++) {
        $0 = rows[i % k + 1]
        $1 = ms ? sprintf("%.3f", 1000 * i / 30) : sprintf("%.6f", i / 30)
        print
      }
    }' "${src[@]}" > "$take"
  echo "== $n frames from $what: $(du -h "$take" | cut -f1)"
  for verb in detect lock; do
    out="$dir/out_${verb}_$n.csv"
    /usr/bin/time -v "$bin" "$verb" "$take" -o "$out" 2> "$dir/time_${verb}_$n.txt" >/dev/null ||
      { echo "$verb failed:"; tail -5 "$dir/time_${verb}_$n.txt"; continue; }
    rss=$(awk -F': ' '/Maximum resident set size/ { print $2 }' "$dir/time_${verb}_$n.txt")
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ { print $2 }' "$dir/time_${verb}_$n.txt")
    user=$(awk -F': ' '/User time/ { print $2 }' "$dir/time_${verb}_$n.txt")
    awk -v v="$verb" -v n="$n" -v r="$rss" -v w="$wall" -v u="$user" 'BEGIN {
      printf "%-6s %8d frames: wall %s, user %.1f s, peak RSS %.0f MiB = %.0f bytes/frame\n", v, n, w, u, r / 1024, r * 1024 / n }'
    rm -f "$out"
  done
done
