"""Does a Kinect foot read higher over the fitted floor the farther it is from the sensor? For the record.

For every UCalgary Kinect v2 walk (the walkers approach the sensor from about 4.5 m to 1.3 m), the floor that
`footplant info --json` fits, and per 0.4 m bin of depth (camera z) the 20th percentile of the lower toe's
height over it, in cm: where a foot stands, that is about the stance's height. A floor whose error grows with
depth (Kinect's depth bias) would show as bins that climb or fall along a row. The last two columns: the
median over both feet of toe minus ankle in camera y (cm), beyond 3.5 m from the sensor and nearer than 2.5 m
(pelvis depth); a toe joint sits below its ankle, so a positive value is a foot the sensor tracks upside down.
docs/reliability.md, issue 18 section, "Is it depth?", quotes the result.

    cargo build --release && python3 scripts/floor_by_depth.py [../shared/data]

Plain Python (no numpy), reads the research-only recordings in place and writes nothing.
"""

import csv
import json
import math
import statistics
import subprocess
import sys
from pathlib import Path

FOOTPLANT = Path(__file__).resolve().parent.parent / "target" / "release" / "footplant"
# UCalgary GeometricPositions columns (x, y, z each): Foot Left 0, Ankle Left 3, Foot Right 12,
# Ankle Right 15, Spine Base 24.
TOES = (0, 12)
ANKLES = (3, 15)
PELVIS_Z = 26
BINS = [1.0 + 0.4 * k for k in range(10)]
MIN_SAMPLES = 8
# A row counts as flat when every bin is within this of the floor (cm); a good fit's inlier RMS is 0.5-2 cm.
FLAT_CM = 3.0


def percentile(v: list[float], q: float) -> float:
    s = sorted(v)
    x = q * (len(s) - 1)
    lo = math.floor(x)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (x - lo)


def profile(path: Path) -> tuple[dict, list[float | None], list[float | None]]:
    out = subprocess.run([str(FOOTPLANT), "info", "--json", str(path)], capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"{path}: footplant info failed: {out.stderr.strip()}")
    floor = json.loads(out.stdout)["floor"]
    n, off = floor["normal"], floor["offset_m"]
    by_bin: list[list[float]] = [[] for _ in BINS[:-1]]
    toe_over_ankle: tuple[list[float], list[float]] = ([], [])
    with path.open(newline="") as f:
        rows = csv.reader(f)
        next(rows)
        for r in rows:
            try:
                toes = [[float(r[c + k]) for k in range(3)] for c in TOES]
            except (ValueError, IndexError):
                continue
            # A frame without a body is all zeros.
            if any(all(v == 0.0 for v in t) for t in toes):
                continue
            pz = float(r[PELVIS_Z])
            for t, a in zip(TOES, ANKLES, strict=True):
                d = (float(r[t + 1]) - float(r[a + 1])) * 100.0
                if pz > 3.5:
                    toe_over_ankle[0].append(d)
                elif pz < 2.5:
                    toe_over_ankle[1].append(d)
            h = [sum(a * b for a, b in zip(n, t, strict=True)) + off for t in toes]
            low = 0 if h[0] <= h[1] else 1
            z = toes[low][2]
            for k in range(len(BINS) - 1):
                if BINS[k] <= z < BINS[k + 1]:
                    by_bin[k].append(h[low] * 100.0)
    prof = [percentile(b, 0.2) if len(b) >= MIN_SAMPLES else None for b in by_bin]
    return floor, prof, [statistics.median(v) if v else None for v in toe_over_ankle]


def main() -> None:
    data = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/data")
    takes = sorted((data / "kinect_v2" / "ucalgary").glob("sub*/Run*/*GeometricPositions*.csv"))
    if not takes:
        raise SystemExit(f"no UCalgary takes under {data}/kinect_v2/ucalgary")
    print("take          tilt  rms  | lower toe's 20th percentile over the floor (cm), by depth bin (m)")
    print(" " * 26 + " ".join(f"{b:5.1f}" for b in BINS[:-1]) + " |   far  near")
    off_rows = []
    columns: list[list[float]] = [[] for _ in BINS[:-1]]
    for t in takes:
        floor, prof, toe_ankle = profile(t)
        for col, v in zip(columns, prof, strict=True):
            if v is not None:
                col.append(v)
        name = "/".join(t.parts[-3:-1])
        cells = " ".join("    ." if v is None else f"{v:5.1f}" for v in prof)
        tilt, rms = floor["tilt_from_skeleton_deg"], floor["residual_m"] * 100
        ta = " ".join("    ." if v is None else f"{v:5.1f}" for v in toe_ankle)
        print(f"{name:12s} {tilt:5.1f} {rms:4.1f}  | {cells} | {ta}")
        seen = [v for v in prof if v is not None]
        if any(abs(v) > FLAT_CM for v in seen):
            off_rows.append((name, max(seen) - min(seen)))
    medians = " ".join(f"{statistics.median(c):5.1f}" if c else "    ." for c in columns)
    print(f"{'median over takes':24s}  | {medians}")
    print(f"{'takes in the bin':24s}  | " + " ".join(f"{len(c):5d}" for c in columns))
    flat = len(takes) - len(off_rows)
    print(f"\n{flat} of {len(takes)} takes have every bin within {FLAT_CM:g} cm of the floor;", end=" ")
    print("the others (spread, cm):")
    print(", ".join(f"{n} {s:.1f}" for n, s in off_rows))


if __name__ == "__main__":
    main()
