#!/usr/bin/env python3
"""Join real takes into one long take for the benchmarks (docs/benchmarks.md).

    python3 benches/join_takes.py --frames 11000 -o target/bench/kinect_11k.csv \
        ../shared/data/kinect_v1/kinder_gator/*/*.csv

The inputs must share one header (the Kinder-Gator CSVs do: `Timestamp` in ms, 20 Kinect v1 joints, `User-ID`,
`Action`). Rows are copied as they are, text and all, except the clock: each part's `Timestamp` (ms) or
`time` (s) column is shifted so that the part starts one of its own median steps after the previous part's
last row, keeping the joined take's clock continuous and increasing; a `frame` column is renumbered. The
inputs are cycled until `--frames` rows are written, so a take of any length is made of real recordings only
(1M frames repeats the 13,786 Kinder-Gator frames ~73 times).

The output is derived from research data: write it under target/ (the benchmark scripts do), never commit it.
"""

import argparse
import statistics
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+")
    ap.add_argument("--frames", type=int, required=True)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    if a.frames < 1:
        sys.exit("--frames must be at least 1")
    parts = []
    header = None
    for p in sorted(a.inputs):
        with open(p, encoding="utf-8", newline="") as f:
            h = f.readline().rstrip("\r\n")
            rows = [line.rstrip("\r\n") for line in f if line.strip()]
        if header is None:
            header = h
        elif h != header:
            sys.exit(f"{p}: a different header from {a.inputs[0]}")
        if rows:
            parts.append(rows)
    if not parts:
        sys.exit("no rows in the inputs")
    names = [c.strip().lower() for c in header.split(",")]
    tcol = next((i for i, n in enumerate(names) if n in ("timestamp", "time")), None)
    if tcol is None:
        sys.exit("the header has no Timestamp (ms) or time (s) column")
    fcol = names.index("frame") if "frame" in names else None
    # Steps in the file's own unit; the number of decimals kept is the input's (Kinder-Gator writes 4).
    decimals = max((len(r.split(",", tcol + 1)[tcol].partition(".")[2]) for r in parts[0][:50]), default=0)
    out = [header]
    t_next = 0.0
    n = 0
    while n < a.frames:
        for rows in parts:
            cells = [r.split(",") for r in rows]
            ts = [float(c[tcol]) for c in cells]
            steps = [b - a_ for a_, b in zip(ts, ts[1:], strict=False) if b > a_]
            step = statistics.median(steps) if steps else 1.0
            shift = t_next - ts[0]
            for c, t in zip(cells, ts, strict=True):
                c[tcol] = f"{t + shift:.{decimals}f}"
                if fcol is not None:
                    c[fcol] = str(n)
                out.append(",".join(c))
                n += 1
                if n == a.frames:
                    break
            t_next = ts[-1] + shift + step
            if n == a.frames:
                break
    with open(a.output, "w", encoding="utf-8", newline="") as f:
        f.write("\n".join(out) + "\n")
    print(f"{a.output}: {n} frames from {len(parts)} takes (cycled {max(1, -(-n // sum(map(len, parts))))}x)")


if __name__ == "__main__":
    main()
