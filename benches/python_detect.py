#!/usr/bin/env python3
"""The Python wheel's detection on numpy input against the engine's time inside the CLI
(docs/benchmarks.md, "Python"):

    python3 benches/python_detect.py target/bench/bench.csv --stages target/release/examples/stages --runs 7

The take's positions and times are loaded into numpy first (not timed): a (frames, joints, 3) float64 array
and seconds. Timed, alternating, `--runs` times each (medians):
  * `footplant.take_from_arrays(positions, names, times=times)`: the one copy into the engine, validation,
    units and axes;
  * `footplant.detect(take)`: the engine (pipeline::detect, the GIL released);
  * the same engine call in Rust on the take read from the file: `examples/stages.rs`'s `engine` stage, the
    call `footplant detect` makes between reading and writing.
Checks first that the wheel's CSV (`Detection.to_csv()`) is the CLI's, byte for byte (`--cli`).
"""

import argparse
import json
import statistics
import subprocess
import sys
import time

import numpy as np

try:
    import footplant
except ImportError as e:  # pragma: no cover - the message is the point
    sys.exit(f"python_detect.py needs the footplant wheel ({e}): maturin build --release -o target/wheels")


def load(path):
    """Positions (frames, joints, 3) and times (s) of a CSV with `<Joint>X/Y/Z` columns and a Timestamp (ms)
    or time (s) column, read with numpy (any other column skipped)."""
    with open(path) as f:
        header = f.readline().rstrip("\r\n").split(",")
    low = [h.strip().lower() for h in header]
    tcol = next(i for i, h in enumerate(low) if h in ("timestamp", "time"))
    unit = 1000.0 if low[tcol] == "timestamp" else 1.0
    names = []
    for h in header:
        h = h.strip()
        if len(h) > 1 and h[-1] in "XYZ" and h[:-1] not in names and h.lower() not in ("time",):
            if all(h[:-1] + a in header for a in "XYZ"):
                names.append(h[:-1])
    cols = [tcol] + [header.index(n + a) for n in names for a in "XYZ"]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=cols, ndmin=2)
    times = data[:, 0] / unit
    pos = np.ascontiguousarray(data[:, 1:].reshape(len(times), len(names), 3))
    return names, pos, times


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("take")
    ap.add_argument("--stages", required=True, help="target/release/examples/stages")
    ap.add_argument("--cli", help="footplant binary, for the byte-for-byte check")
    ap.add_argument("--runs", type=int, default=7)
    a = ap.parse_args()
    names, pos, times = load(a.take)
    take = footplant.take_from_arrays(pos, names, times=times)
    det = footplant.detect(take)
    if a.cli:
        cli = subprocess.run(
            [a.cli, "detect", a.take, "-q"], check=True, capture_output=True, text=True
        ).stdout
        if det.to_csv() != cli:
            sys.exit("the wheel's detection CSV differs from footplant detect's")
    t_arrays, t_detect, t_engine = [], [], []
    for _ in range(a.runs):
        t = time.perf_counter()
        take = footplant.take_from_arrays(pos, names, times=times)
        t_arrays.append(time.perf_counter() - t)
        t = time.perf_counter()
        det = footplant.detect(take)
        t_detect.append(time.perf_counter() - t)
        out = subprocess.run([a.stages, a.take, "--repeat", "1"], check=True, capture_output=True, text=True)
        t_engine.append(json.loads(out.stdout)["stages"]["engine"]["wall_s"])
    med = statistics.median
    res = {
        "take": a.take,
        "frames": int(len(times)),
        "joints": len(names),
        "runs": a.runs,
        "take_from_arrays_s": med(t_arrays),
        "detect_s": med(t_detect),
        "wheel_total_s": med([x + y for x, y in zip(t_arrays, t_detect, strict=True)]),
        "engine_in_rust_s": med(t_engine),
        "detect_over_engine": med(t_detect) / med(t_engine),
        "wheel_total_over_engine": med([x + y for x, y in zip(t_arrays, t_detect, strict=True)])
        / med(t_engine),
        "same_csv_as_cli": bool(a.cli),
        "all_runs": {"take_from_arrays": t_arrays, "detect": t_detect, "engine": t_engine},
    }
    print(json.dumps(res))


if __name__ == "__main__":
    main()
