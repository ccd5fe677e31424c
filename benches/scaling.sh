#!/usr/bin/env bash
# Filter and features throughput, and scaling with take length (docs/benchmarks.md, "Filter and features"):
# real Kinect v1 takes (Kinder-Gator) joined into takes of 1k, 10k, 100k and 1M frames (target/bench/, never
# committed), then per length:
#   * examples/stages.rs: wall and CPU time of every detection stage (read, samples, filter, fill, ground,
#     features, svm, the whole engine, write), median of REPEAT runs in one process, frames per CPU-second,
#     and the process's peak RSS;
#   * the whole `footplant detect` process under /usr/bin/time: wall time and peak RSS (median of REPEAT runs).
# Then the growth from each length to the next (10x the frames should cost ~10x, not 100x).
#
#   bash benches/scaling.sh                      # ~3 minutes on 2 cores
#
# Environment: SIZES (default "1000 10000 100000 1000000"), REPEAT (default 5; the 1M take runs 3 times),
# FOOTPLANT_DATA (default ../shared/data).
set -euo pipefail
cd "$(dirname "$0")/.."
data=${FOOTPLANT_DATA:-../shared/data}
sizes=${SIZES:-"1000 10000 100000 1000000"}
repeat=${REPEAT:-5}
kg="$data/kinect_v1/kinder_gator"
[ -d "$kg" ] || { echo "scaling.sh needs the Kinder-Gator takes ($kg); set FOOTPLANT_DATA" >&2; exit 3; }
cargo build --release --quiet --example stages
cargo build --release --quiet
mkdir -p target/bench
out=target/bench/scaling.jsonl
: > "$out"
echo "nproc $(nproc); $(grep -m1 'model name' /proc/cpuinfo | sed 's/\s*:\s*/: /'); load average $(cut -d' ' -f1-3 /proc/loadavg)"
for n in $sizes; do
  take=target/bench/scale_$n.csv
  [ -s "$take" ] || python3 benches/join_takes.py --frames "$n" -o "$take" "$kg"/*/*.csv > /dev/null
  r=$repeat
  [ "$n" -ge 1000000 ] && r=$(( repeat < 3 ? repeat : 3 ))
  stages=$(target/release/examples/stages "$take" --repeat "$r")
  walls=() rss=()
  for _ in $(seq "$r"); do
    /usr/bin/time -f "%e %M" -o target/bench/time.txt target/release/footplant detect "$take" \
      -o target/bench/scale_out.csv -q
    read -r w m < target/bench/time.txt
    walls+=("$w"); rss+=("$m")
  done
  python3 - "$n" "$(du -b "$take" | cut -f1)" "${walls[*]}" "${rss[*]}" "$stages" <<'EOF' | tee -a "$out"
import json, statistics, sys
n, size, walls, rss, stages = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3].split(), sys.argv[4].split(), json.loads(sys.argv[5])
print(json.dumps({"frames": n, "file_bytes": size, "detect_wall_s": statistics.median(map(float, walls)),
                  "detect_peak_rss_mb": statistics.median(int(x) for x in rss) / 1024, "stages": stages}))
EOF
done
python3 - "$out" <<'EOF'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print("\n| frames | file | `detect` wall | peak RSS | RSS per frame | filter: frames / CPU-s | features: frames / CPU-s | engine: frames / CPU-s | read: frames / CPU-s |")
print("|---|---|---|---|---|---|---|---|---|")
for r in rows:
    s = r["stages"]["stages"]
    print(f"| {r['frames']:,} | {r['file_bytes'] / 1e6:.1f} MB | {r['detect_wall_s']:.3f} s | {r['detect_peak_rss_mb']:.0f} MB | "
          f"{r['detect_peak_rss_mb'] * 1048576 / r['frames']:,.0f} B | {s['filter']['frames_per_cpu_s']:,.0f} | "
          f"{s['features']['frames_per_cpu_s']:,.0f} | {s['engine']['frames_per_cpu_s']:,.0f} | {s['read']['frames_per_cpu_s']:,.0f} |")
print("\n| from -> to | frames x | `detect` wall x | peak RSS x | filter CPU x | features CPU x | engine CPU x |")
print("|---|---|---|---|---|---|---|")
for a, b in zip(rows, rows[1:]):
    sa, sb = a["stages"]["stages"], b["stages"]["stages"]
    f = lambda k: sb[k]["cpu_s"] / sa[k]["cpu_s"]  # noqa: E731
    print(f"| {a['frames']:,} -> {b['frames']:,} | {b['frames'] / a['frames']:.0f} | {b['detect_wall_s'] / a['detect_wall_s']:.1f} | "
          f"{b['detect_peak_rss_mb'] / a['detect_peak_rss_mb']:.1f} | {f('filter'):.1f} | {f('features'):.1f} | {f('engine'):.1f} |")
EOF
