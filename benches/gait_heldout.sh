#!/usr/bin/env bash
# The physical track by held-out subject for a model trained on CMU and the gait recordings (issue 17,
# docs/evaluation.md, "Training on the gait recordings, measured again"). Writes the physical track's
# Kinect-like copies (footplant eval --physical --physical-out), the CMU clips' copies (footplant simulate,
# seeds 1-3, with their reference labels), then trains one model on the CMU copies only and one per gait
# subject on the CMU copies plus the other subjects' gait copies, and scores each with
# `footplant eval --physical --model`; each subject's figure is read from the model that left it out.
#   bash benches/gait_heldout.sh            (about 8 minutes on two cores; output in target/gait_heldout/)
# GAIT_COPIES=k0: train on the first Kinect-like copy of each gait clip only (of the three), scoring all.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${FOOTPLANT_DATA:-../shared/data}
[ -d "$data/gait" ] && [ -d "$data/mocap/cmu" ] || { echo "gait_heldout: $data/gait or $data/mocap/cmu is absent; nothing to measure"; exit 0; }
cargo build --release --quiet
B=$(pwd)/target/release/footplant
w=target/gait_heldout${GAIT_COPIES:+_$GAIT_COPIES}
mkdir -p "$w/cmu"
"$B" eval --physical "$data" --physical-out "$w/phys" > "$w/r_shipped.txt"
for f in "$data"/mocap/cmu/*.bvh; do
  s=$(basename "$f" .bvh)
  for seed in 1 2 3; do
    [ -f "$w/cmu/${s}_s$seed.csv" ] || "$B" simulate "$f" --seed $seed -o "$w/cmu/${s}_s$seed.csv" --labels "$w/cmu/${s}_s${seed}_labels.csv" 2>/dev/null
  done
done
train() { # model, left-out subject ("all": no gait copies)
  local takes=() labs=()
  for c in "$w"/cmu/*_s[123].csv; do takes+=("$c"); labs+=("${c%.csv}_labels.csv"); done
  if [ "$2" != all ]; then
    while IFS=, read -r copy subject _; do
      [ "$copy" = copy ] || [ "$subject" = "$2" ] && continue
      [ -z "${GAIT_COPIES:-}" ] || [[ "$copy" == *_"$GAIT_COPIES" ]] || continue
      takes+=("$w/phys/$copy.csv"); labs+=("$w/phys/${copy}_labels.csv")
    done < "$w/phys/manifest.csv"
  fi
  "$B" train "${takes[@]}" --labels "${labs[@]}" -o "$1" -q
}
subjects=$(tail -n +2 "$w/phys/manifest.csv" | cut -d, -f2 | sort -u)
train "$w/m_cmu.json" all
"$B" eval --physical "$data" --model "$w/m_cmu.json" > "$w/r_cmu.txt"
for s in $subjects; do
  train "$w/m_no_$s.json" "$s"
  "$B" eval --physical "$data" --model "$w/m_no_$s.json" > "$w/r_no_$s.txt"
done
# Per subject: its column of the shipped decoder's row, from the CMU-only model and from the model without it.
python3 - "$w" $subjects <<'PY'
import sys
w, subjects = sys.argv[1], sys.argv[2:]
def row(path):
    lines = [l for l in open(path) if l.startswith('|')]
    head = [c.strip() for c in lines[0].strip('|\n').split('|')]
    body = [c.strip() for c in next(l for l in lines if 'pair decoder' in l).strip('|\n').split('|')]
    return dict(zip(head, body))
cmu = row(f'{w}/r_cmu.txt')
tot = {'cmu': 0.0, 'gait': 0.0}
n_all = 0
import csv
man = list(csv.DictReader(open(f'{w}/phys/manifest.csv')))
pairs = {}
for s in subjects:
    # scored pairs per subject: the labels' 0/1 cells
    n = 0
    for m in man:
        if m['subject'] != s:
            continue
        for r in csv.DictReader(open(f"{w}/phys/{m['copy']}_labels.csv")):
            n += (r['left'] != '') + (r['right'] != '')
    pairs[s] = n
print('subject | pairs | CMU only | CMU + other subjects\' gait copies')
for s in subjects:
    g = row(f'{w}/r_no_{s}.txt')
    print(f'{s} | {pairs[s]} | {cmu[s]} | {g[s]}')
    tot['cmu'] += float(cmu[s]) * pairs[s]
    tot['gait'] += float(g[s]) * pairs[s]
    n_all += pairs[s]
print(f"all | {n_all} | {tot['cmu'] / n_all:.2f} | {tot['gait'] / n_all:.2f}")
PY
