"""The wheel's API without Blender: numpy in and out, the exception table, GIL release, model files.

Run by scripts/test_python.sh against the freshly built wheel. Real takes come from ../shared/data and the
tests that need them skip with a message when it is absent; the bundled CMU sample is always there.
"""

import inspect
import json
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import footplant as fp

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "data" / "sample" / "cmu_02_01_walk.bvh"
DATA = ROOT.parent / "shared" / "data"
CLI = ROOT / "target" / "release" / "footplant"


def real(rel: str) -> Path:
    p = DATA / rel
    if not p.exists():
        pytest.skip(f"real data not found: {p} (only present inside the workplace)")
    return p


def kinect_take() -> Path:
    d = real("kinect_v1/kinder_gator/Adults")
    files = sorted(d.glob("*Walk-in-place*.csv"))
    if not files:
        pytest.skip(f"no walk-in-place take under {d}")
    return files[0]


def test_read_take_canonical_arrays():
    t = fp.read_take(SAMPLE)
    assert t.format == "bvh" and t.n_frames == 344 and len(t) == 344
    assert t.positions.shape == (344, t.n_joints, 3) and t.positions.dtype == np.float64
    assert t.times.shape == (344,) and abs(t.fps - 120.0) < 0.01
    assert t.tracking.shape == (344, t.n_joints)
    assert t.roles["left_ankle"] == "LeftFoot" and t.roles["pelvis"] == "Hips"
    # Canonical space: +y up, metres: the pelvis is roughly a metre above the ankles.
    p = t.positions
    hip = p[1:, t.joint_names.index("Hips"), 1]
    ankle = p[1:, t.joint_names.index("LeftFoot"), 1]
    assert 0.6 < float(np.nanmedian(hip - ankle)) < 1.2


def test_detect_matches_cli_csv(tmp_path):
    if not CLI.exists():
        pytest.skip(f"{CLI} not built (cargo build --release)")
    take = kinect_take()
    out = tmp_path / "cli.csv"
    subprocess.run([str(CLI), "detect", str(take), "-o", str(out), "--quiet"], check=True)
    d = fp.detect(fp.read_take(take))
    assert d.to_csv() == out.read_text()
    assert d.model == "default" and d.method == "svm"
    lines = out.read_text().splitlines()
    assert len(lines) - 1 == len(d.left)
    # The CSV's 0/1 columns are the arrays.
    left = np.array([int(r.split(",")[2]) for r in lines[1:]], dtype=bool)
    assert np.array_equal(left, d.left)


def test_a_take_as_windows_tools_write_it_reads_like_the_original(tmp_path):
    # Excel's "Unicode Text" (UTF-16LE, tabs, CRLF, .txt) and a `sep=;` file with decimal commas: the same
    # arrays and the same detection as the comma file, and the take says how it was read.
    take = kinect_take()
    text = take.read_text()
    lines = text.splitlines()
    semi = "\n".join(
        [lines[0].replace(",", ";")] + [r.replace(",", ";").replace(".", ",") for r in lines[1:]]
    )
    copies = {
        "unicode.txt": ("\r\n".join(lines).replace(",", "\t") + "\r\n").encode("utf-16"),
        "sep.csv": ("sep=;\n" + semi + "\n").encode(),
    }
    want = fp.read_take(take)
    for name, data in copies.items():
        p = tmp_path / name
        p.write_bytes(data)
        got = fp.read_take(p)
        assert np.array_equal(got.positions, want.positions, equal_nan=True), name
        assert np.array_equal(got.times, want.times), name
        assert fp.detect(got).to_csv() == fp.detect(want).to_csv(), name
    assert fp.read_take(tmp_path / "unicode.txt").metadata == {
        "csv_delimiter": "\t",
        "text_encoding": "UTF-16LE",
    }
    assert fp.read_take(tmp_path / "sep.csv").metadata == {"csv_delimiter": ";", "csv_decimal": ","}


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("order", ["C", "F", "strided"])
def test_arrays_any_dtype_and_memory_order(dtype, order):
    t = fp.read_take(kinect_take())
    p = t.positions
    if order == "F":
        a = np.asfortranarray(p.astype(dtype))
    elif order == "strided":
        big = np.zeros((p.shape[0], p.shape[1] * 2, 3), dtype=dtype)
        big[:, ::2, :] = p
        a = big[:, ::2, :]
        assert not a.flags["C_CONTIGUOUS"]
    else:
        a = np.ascontiguousarray(p.astype(dtype))
    t2 = fp.take_from_arrays(a, t.joint_names, times=t.times)
    assert t2.format == "array" and t2.n_frames == t.n_frames
    d1, d2 = fp.detect(t), fp.detect(t2)
    tol = 1e-6 if dtype == np.float64 else 1e-3
    assert np.nanmax(np.abs(t2.positions - t.positions)) < tol
    agree = np.mean(d1.left == d2.left)
    assert agree == 1.0 if dtype == np.float64 else agree > 0.99


def test_detection_arrays_and_segments():
    d = fp.detect(fp.read_take(kinect_take()), min_plant_s=0.2)
    assert d.left.dtype == np.bool_ and d.left_p.dtype == np.float64
    assert ((d.left_p >= 0) & (d.left_p <= 1)).all()
    segs = d.segments
    assert set(segs) == {"left", "right"}
    for foot in ("left", "right"):
        labels = getattr(d, foot)
        for s in segs[foot]:
            assert labels[s["start_frame"] : s["end_frame"] + 1].all()
            assert s["end_time"] - s["start_time"] >= 0.2 - 1e-6 or s["start_frame"] == 0
        assert sum(s["end_frame"] - s["start_frame"] + 1 for s in segs[foot]) == int(labels.sum())
    assert abs(d.min_plant_s - 0.2) < 1e-12


@pytest.mark.parametrize("method", ["svm", "knn", "height", "velocity", "dual"])
def test_every_method_runs(method):
    d = fp.detect(fp.read_take(SAMPLE), method=method)
    assert d.method == method and d.left.shape == (344,)
    # A walk: both feet spend part of the time planted and part in the air.
    assert 0.2 < d.left.mean() < 0.9 and 0.2 < d.right.mean() < 0.9


def test_denoise_ground_features():
    t = fp.read_take(kinect_take())
    raw = t.positions
    for kind in ("abf", "abf-paper", "none"):
        f = fp.denoise(t, filter=kind)
        assert f.shape == raw.shape
        ok = ~np.isnan(raw)
        if kind == "none":
            assert np.allclose(f[ok], raw[ok])
    # The filter smooths: frame-to-frame jitter of a foot joint drops.
    j = t.joint_names.index(t.roles["left_toe"])
    f = fp.denoise(t)
    jit = lambda a: np.nanmedian(np.abs(np.diff(a[:, j, :], n=2, axis=0)))  # noqa: E731
    assert jit(f) < jit(raw)
    g = fp.ground(t)
    n = np.array(g.normal)
    assert abs(np.linalg.norm(n) - 1) < 1e-9 and n[1] > 0.9
    assert g.source in ("file", "estimated", "fallback")
    feats = fp.features(t)
    assert feats["left"].shape == (t.n_frames, len(feats["names"]))
    assert "toe_height_rel" in feats["names"]


def test_errors_are_typed(tmp_path):
    with pytest.raises(FileNotFoundError):
        fp.read_take(tmp_path / "missing.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("")
    with pytest.raises(fp.TakeContentError) as e:
        fp.read_take(bad)
    assert str(bad) in str(e.value)
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("HipLeft X,HipLeft Y\n1,2\n1\n")
    with pytest.raises(fp.FootplantError):
        fp.read_take(ragged)
    with pytest.raises(fp.InvalidArgumentError):
        fp.take_from_arrays(np.zeros((3, 2)), ["a", "b"])
    with pytest.raises(fp.InvalidArgumentError):
        fp.take_from_arrays(np.zeros((3, 2, 3), dtype=np.int32), ["a", "b"])
    with pytest.raises(fp.InvalidArgumentError):
        fp.read_take(SAMPLE, units="furlongs")
    with pytest.raises(fp.InvalidArgumentError):
        fp.detect(fp.read_take(SAMPLE), method="magic")
    t = fp.read_take(SAMPLE)
    pos = t.positions.copy()
    pos[5, 3, 1] = np.inf
    with pytest.raises(fp.BadValueError) as e:
        fp.take_from_arrays(pos, t.joint_names)
    assert "frame 5" in str(e.value)
    with pytest.raises(fp.TakeContentError):
        fp.take_from_arrays(np.random.rand(10, 2, 3), ["a", "b"])
    model = tmp_path / "m.json"
    model.write_text('{"format": "footplant-model", "version": 999}')
    with pytest.raises(fp.ModelError):
        fp.FootplantModel.load(model)
    model.write_text(fp.FootplantModel.default().to_json()[:500])
    with pytest.raises(fp.ModelError):
        fp.FootplantModel.load(model)
    assert issubclass(fp.TakeFormatError, fp.FootplantError)
    assert not issubclass(fp.FootplantError, (ValueError, OSError))


def test_model_round_trip_and_train(tmp_path):
    m = fp.FootplantModel.default()
    assert "svm" in m.methods and m.origin == "default"
    assert any("cmu" in d for d in m.provenance["data"])
    p = tmp_path / "copy.json"
    m.save(p)
    m2 = fp.FootplantModel.load(p)
    assert m2.to_json() == m.to_json() and m2.origin == str(p)
    # Train a thresholds+KNN model on the clean sample's reference labels and check it detects them back.
    t = fp.read_take(SAMPLE)
    left, right = fp.reference_labels(t)
    assert 0.2 < left.mean() < 0.9
    trained = fp.train([t], [(left, right)], svm=False)
    assert trained.default_method == "knn" and "svm" not in trained.methods
    d = fp.detect(t, trained, method="dual")
    assert np.mean(d.left == left) > 0.85
    assert fp.detect(t, trained).model == "trained"
    with pytest.raises(fp.LabelsError):
        fp.train([t], [(left[:-1], right)], svm=False)


def test_train_max_samples_caps_the_svm_training_set():
    t = fp.read_take(SAMPLE)
    left, right = fp.reference_labels(t)
    # Two groups (the same take twice) so the grouped cross-validation has folds.
    m = fp.train([t, t], [(left, right)] * 2, groups=[0, 1], knn=False, max_samples=300)
    svm = json.loads(m.to_json())["svm"]
    # Support vectors are a subset of the training samples, so the cap bounds them.
    assert 0 < svm["n_sv"] <= 300
    assert np.mean(fp.detect(t, m).left == left) > 0.85
    assert inspect.signature(fp.train).parameters["max_samples"].default == 12000
    with pytest.raises(fp.InvalidArgumentError, match="max_samples must be at least 2"):
        fp.train([t], [(left, right)], max_samples=1)


def test_training_for_contact_labels_and_stance_slips():
    t = fp.read_take(SAMPLE)
    ref = fp.reference_labels(t)
    con = fp.contact_labels(t)
    # Contact labels are the reference labels plus the support rule's plants: every reference plant stays.
    for r, c in zip(ref, con, strict=True):
        assert c.dtype == np.bool_ and len(c) == t.n_frames
        assert not np.any(r & ~c)
    with pytest.raises(fp.InvalidArgumentError, match="needs simulate"):
        fp.train([t], [con], slips=True, svm=False)
    plain = json.loads(fp.train([t], [con], simulate=3, svm=False).to_json())
    slipped = json.loads(fp.train([t], [con], simulate=3, slips=True, svm=False).to_json())
    # The slips move supporting feet in the copies (about one slip per 100 single-support frames), so what is
    # fitted on them moves too.
    assert slipped["knn"] != plain["knn"] and slipped["thresholds"] != plain["thresholds"]


def test_labels_csv(tmp_path):
    t = fp.read_take(SAMPLE)
    d = fp.detect(t)
    p = tmp_path / "plants.csv"
    d.write_csv(p)
    left, right = fp.read_labels(p, t)
    assert np.array_equal(left, d.left) and np.array_equal(right, d.right)
    png = tmp_path / "plants.png"
    d.write_figure(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def long_take(n_copies: int = 12):
    t = fp.read_take(kinect_take())
    p = np.concatenate([t.positions] * n_copies)
    return fp.take_from_arrays(p, t.joint_names, fps=30.0)


def test_gil_released_during_detect():
    take = long_take()
    done = threading.Event()
    result = {}

    def work():
        t0 = time.perf_counter()
        result["det"] = fp.detect(take)
        result["secs"] = time.perf_counter() - t0
        done.set()

    ticks = 0
    th = threading.Thread(target=work)
    th.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    th.join()
    # With the GIL held for the whole detection this thread could not wake up until it finished; released,
    # it ticks throughout (about one tick per millisecond, a fifth of that on a loaded machine).
    assert result["secs"] > 0.02
    assert ticks > 0.2 * result["secs"] * 1000


def test_two_detections_in_threads_match_sequential():
    takes = [long_take(4), fp.read_take(SAMPLE)]
    seq = [fp.detect(t).to_csv() for t in takes]
    out: list[str | None] = [None, None]

    def run(i):
        out[i] = fp.detect(takes[i]).to_csv()

    ths = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for th in ths:
        th.start()
    for th in ths:
        th.join()
    assert out == seq


def _api_calls(take, model):
    """Every engine entry point of the wheel that does real work, as (name, call) pairs whose result is
    reduced to something comparable (bytes or arrays)."""
    d = fp.detect(take)
    return [
        ("read_take", lambda: fp.read_take(SAMPLE).positions.tobytes()),
        (
            "take_from_arrays",
            lambda: fp.take_from_arrays(take.positions, take.joint_names, fps=take.fps).positions.tobytes(),
        ),
        ("denoise", lambda: fp.denoise(take).tobytes()),
        ("ground", lambda: (fp.ground(take).normal, fp.ground(take).offset)),
        ("features", lambda: fp.features(take)["left"].tobytes()),
        ("detect", lambda: fp.detect(take, model).to_csv()),
        ("detect_knn", lambda: fp.detect(take, method="knn").to_csv()),
        ("reference_labels", lambda: [a.tobytes() for a in fp.reference_labels(take)]),
        ("contact_labels", lambda: [a.tobytes() for a in fp.contact_labels(take)]),
        ("lock", lambda: fp.lock(take, d.left, d.right)["positions"].tobytes()),
        ("rigs", lambda: fp.rigs(take, ["none", "abf"])[1].rotations.tobytes()),
        ("model_json", lambda: fp.FootplantModel.from_json(model.to_json()).to_json()),
    ]


def test_every_api_call_from_many_threads_matches_sequential():
    # Eight threads run every entry point on one shared Take and one shared model, three rounds each, in
    # different orders: no crash, no deadlock, and every result bit-for-bit the single-threaded one.
    take = fp.read_take(SAMPLE)
    model = fp.FootplantModel.default()
    calls = _api_calls(take, model)
    want = {name: f() for name, f in calls}
    got: dict[int, list] = {}
    errors: list[BaseException] = []

    def run(k):
        order = calls[k % len(calls) :] + calls[: k % len(calls)]
        out = []
        try:
            for _ in range(3):
                out.extend((name, f()) for name, f in order)
        except BaseException as e:  # noqa: BLE001 - reported below, the test must not hang
            errors.append(e)
        got[k] = out

    ths = [threading.Thread(target=run, args=(k,)) for k in range(8)]
    for th in ths:
        th.start()
    for th in ths:
        th.join(timeout=600)
    assert not any(th.is_alive() for th in ths), "a thread did not finish"
    assert not errors, errors
    assert len(got) == 8
    for out in got.values():
        assert len(out) == 3 * len(calls)
        for name, r in out:
            assert r == want[name], name


def _ticks_during(work):
    """Run work() in a thread; count how often the main thread wakes meanwhile (1 ms sleeps)."""
    done = threading.Event()
    res = {}

    def run():
        t0 = time.perf_counter()
        work()
        res["secs"] = time.perf_counter() - t0
        done.set()

    ticks = 0
    th = threading.Thread(target=run)
    th.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    th.join()
    return ticks, res["secs"]


@pytest.mark.parametrize("what", ["read_take", "denoise", "features", "lock", "train"])
def test_gil_released_during_engine_work(what, tmp_path):
    # One call must last well beyond Python's 5 ms switch interval, or a held GIL would still let the main
    # thread tick between calls: long takes (about 15k frames; 36k for the fast reader).
    take = long_take(48)
    if what == "read_take":
        take = long_take(120)  # reading is fast: a longer file, so the call lasts long enough to be seen
        path = tmp_path / "long.csv"
        names = take.joint_names
        cols = ["time"] + [f"{n}{a}" for n in names for a in "XYZ"]
        flat = np.column_stack([take.times, take.positions.reshape(take.n_frames, -1)])
        np.savetxt(path, flat, delimiter=",", header=",".join(cols), comments="", fmt="%.5f")
        work = lambda: fp.read_take(path)  # noqa: E731
    elif what == "denoise":
        work = lambda: fp.denoise(take)  # noqa: E731
    elif what == "features":
        work = lambda: fp.features(take)  # noqa: E731
    elif what == "lock":
        d = fp.detect(take)
        work = lambda: fp.lock(take, d.left, d.right)  # noqa: E731
    else:
        short = fp.read_take(kinect_take())
        lab = fp.reference_labels(short)
        work = lambda: fp.train([short, short], [lab, lab], groups=[0, 1], knn=False)  # noqa: E731
    ticks, secs = _ticks_during(work)
    # Held for the whole call, the main thread could not wake until the end; released, it ticks throughout.
    assert secs > 0.02, f"{what} too quick ({secs:.3f} s) to show anything"
    assert ticks > 0.2 * secs * 1000, f"{what}: {ticks} ticks in {secs:.3f} s"


def test_lock_keeps_bones_and_holds_plants():
    t = fp.read_take(SAMPLE)
    d = fp.detect(t)
    res = fp.lock(t, d.left, d.right)
    p = res["positions"]
    assert p.shape == t.positions.shape
    j = {n: t.joint_names.index(n) for n in ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase")}
    ok = ~np.isnan(t.positions[:, j["LeftFoot"], 0])
    for a, b in (("LeftUpLeg", "LeftLeg"), ("LeftLeg", "LeftFoot")):
        before = np.linalg.norm(t.positions[ok, j[a]] - t.positions[ok, j[b]], axis=1)
        after = np.linalg.norm(p[ok, j[a]] - p[ok, j[b]], axis=1)
        assert np.abs(after - before).max() < 1e-6
    # During a detected plant the toe barely moves after locking.
    seg = res["left"]["anchors"][0]
    rows = np.arange(seg["start_frame"], seg["end_frame"] + 1)
    toe = p[rows, j["LeftToeBase"]]
    assert np.ptp(toe[:, [0, 2]], axis=0).max() < 0.005
    assert res["left"]["influence"].shape == (t.n_frames,)
    assert "feet" in res["report"]


def test_rigs_and_plan_foot_lock():
    t = fp.read_take(SAMPLE)
    raw, den = fp.rigs(t, ["none", "abf"])
    assert raw.bone_names == den.bone_names and np.array_equal(raw.heads, den.heads)
    assert raw.rotations.shape == (t.n_frames, len(raw.bone_names), 4)
    heads, tails = raw.pose_points()
    b = raw.bone_names.index("shin.L")
    f = raw.bone_names.index("foot.L")
    d = fp.detect(t)
    plan = fp.plan_foot_lock(
        tails[:, b],
        tails[:, f],
        tails[:, raw.bone_names.index("shin.R")],
        tails[:, raw.bone_names.index("foot.R")],
        d.left,
        d.right,
        fps=t.fps,
    )
    infl = plan["left"]["influence"]
    assert np.all(infl[d.left] == 1.0) and infl.min() == 0.0
    assert plan["left"]["target"].shape == (t.n_frames, 3)
    with pytest.raises(fp.LabelsError):
        fp.plan_foot_lock(tails[:, b], tails[:, f], tails[:, b], tails[:, f], d.left[:-1], d.right)


def _csv_of(take) -> tuple[str, list[str]]:
    """The take as a named-column CSV (time in s, <Joint>X/Y/Z in metres): header and data lines."""
    cols = ["time"] + [f"{n}{a}" for n in take.joint_names for a in "XYZ"]
    flat = np.column_stack([take.times, take.positions.reshape(take.n_frames, -1)])
    rows = [",".join(f"{v:.6f}" for v in r) for r in np.nan_to_num(flat, nan=0.0)]
    return ",".join(cols), rows


def _malformed_inputs(tmp_path) -> list[tuple[str, Path]]:
    """The malformed-input kinds of issue 7, made from the committed sample (CSV, BVH), plus Azure JSON and
    model files. The exact CLI line of each kind is pinned in tests/cli.rs; here the wheel must raise a
    FootplantError subclass carrying that same message."""
    header, rows = _csv_of(fp.read_take(SAMPLE))
    ncol = header.count(",") + 1

    def csv(name, head, body):
        p = tmp_path / f"{name}.csv"
        p.write_text("\n".join([head, *body]) + "\n" if head else "")
        return name, p

    def cells(r, f):
        return ",".join(f(i, v) for i, v in enumerate(r.split(",")))

    bvh = SAMPLE.read_text()
    motion = bvh.index("MOTION")
    frame_lines = bvh[motion:].splitlines()

    def bvh_case(name, text):
        p = tmp_path / f"{name}.bvh"
        p.write_text(text)
        return name, p

    out = [
        csv("empty", "", []),
        csv("header_only", header, []),
        csv("ragged", header, rows[:5] + [",".join(rows[5].split(",")[:4])] + rows[6:20]),
        csv(
            "text_in_number",
            header,
            rows[:3] + [cells(rows[3], lambda i, v: "left-foot" if i == 7 else v)] + rows[4:20],
        ),
        csv("nan_everywhere", header, [cells(r, lambda i, v: v if i == 0 else "nan") for r in rows[:20]]),
        csv("inf", header, rows[:4] + [cells(rows[4], lambda i, v: "inf" if i == 5 else v)] + rows[5:20]),
        csv("zeros", header, [cells(r, lambda i, v: v if i == 0 else "0") for r in rows[:20]]),
        csv("head_only", "time,HeadX,HeadY,HeadZ", [f"{i / 30:.4f},0,1.7,2" for i in range(20)]),
        csv("one_frame", header, rows[:1]),
        csv("same_time", header, [cells(r, lambda i, v: "0.5" if i == 0 else v) for r in rows[:20]]),
        csv("backwards", header, rows[:8] + [rows[9], rows[8]] + rows[10:20]),
        csv("huge", header, rows[:2] + [cells(rows[2], lambda i, v: "1e30" if i == 1 else v)] + rows[3:20]),
        csv(
            "mixed_units",
            header,
            rows[:10]
            + [cells(r, lambda i, v: v if i == 0 else f"{1000 * float(v):.3f}") for r in rows[10:40]],
        ),
        bvh_case("seven_channels", bvh.replace("CHANNELS 6", "CHANNELS 7", 1)),
        bvh_case("truncated_motion", bvh[:motion] + "\n".join(frame_lines[: len(frame_lines) // 2]) + "\n"),
        bvh_case(
            "no_frame_time",
            bvh[:motion]
            + "\n".join(line for line in frame_lines if not line.startswith("Frame Time"))
            + "\n",
        ),
        bvh_case("zero_frames", bvh[:motion] + "MOTION\nFrames: 0\nFrame Time: 0.0083333\n"),
    ]
    p = tmp_path / "not_azure.json"
    p.write_text('{"something": []}')
    out.append(("not_azure", p))
    assert ncol > 10
    return out


def test_malformed_inputs_raise_typed_errors_with_the_cli_message(tmp_path):
    if not CLI.exists():
        pytest.skip(f"{CLI} not built (cargo build --release)")
    seen = {}
    for name, path in _malformed_inputs(tmp_path):
        cli = subprocess.run(
            [str(CLI), "detect", str(path), "-o", str(tmp_path / "out.csv")], capture_output=True, text=True
        )
        assert cli.returncode == 2, (name, cli.returncode, cli.stderr)
        assert not (tmp_path / "out.csv").exists(), name
        line = cli.stderr.strip()
        assert line.startswith("footplant: error: ") and "\n" not in line, (name, line)
        with pytest.raises(fp.FootplantError) as e:
            fp.detect(fp.read_take(path))
        assert type(e.value) is not fp.FootplantError, f"{name}: untyped {e.value}"
        assert str(e.value) == line[len("footplant: error: ") :], name
        seen[name] = type(e.value).__name__
    # Each kind maps to the class a caller would catch for it.
    assert seen["empty"] == seen["header_only"] == "TakeContentError"
    assert seen["text_in_number"] == seen["ragged"] == "TakeFormatError"
    assert seen["inf"] == seen["huge"] == "BadValueError"
    models = tmp_path / "models"
    models.mkdir()
    full = fp.FootplantModel.default().to_json()
    for name, text in [
        ("model_v99", full.replace('"version":1', '"version":99', 1)),
        ("model_truncated", full[: len(full) // 2]),
        ("model_empty", ""),
    ]:
        m = models / f"{name}.json"
        m.write_text(text)
        cli = subprocess.run(
            [str(CLI), "detect", str(SAMPLE), "--model", str(m), "-o", str(tmp_path / "out.csv")],
            capture_output=True,
            text=True,
        )
        assert cli.returncode == 2 and not (tmp_path / "out.csv").exists(), (name, cli.stderr)
        with pytest.raises(fp.ModelError) as e:
            fp.FootplantModel.load(m)
        assert str(e.value) == cli.stderr.strip()[len("footplant: error: ") :], name


# The downloaded Kinect layouts (issue 21), read in place from ../shared/data/layouts.
LAYOUTS = {
    "layouts/ntu_rgbd/S001C001P001R001A001.skeleton": "ntu-skeleton",
    "layouts/msr_action3d/a14_s01_e01_skeleton3D.txt": "msr-action3d",
    "layouts/msrc12/P1_1_1_p06.csv": "msrc12",
    "layouts/kinect_v2_kinectreader/joints.csv": "kinect-v2-csv",
}


@pytest.mark.parametrize("rel", sorted(LAYOUTS))
def test_kinect_layouts_read_and_detect(rel):
    t = fp.read_take(real(rel))
    assert t.format == LAYOUTS[rel] and t.units == "m" and t.up_axis == "+y"
    assert fp.read_take(real(rel), format=LAYOUTS[rel]).n_frames == t.n_frames
    d = fp.detect(t)
    assert len(d.left) == t.n_frames


def two_body_ntu(tmp_path: Path, copy_frames: int = 60, offset: float = 1.0) -> tuple[Path, int, int, int]:
    """The NTU sample with a copy of its body `offset` m to the side (the next id) in the first `copy_frames`
    frames, written into tmp_path: (path, actor id, copy id, frames)."""
    src = [x.strip() for x in real(next(iter(LAYOUTS))).read_text().splitlines() if x.strip()]
    nf = int(src[0])
    out, i = [src[0]], 1
    actor = int(src[2].split()[0])
    for f in range(nf):
        block = src[i + 1 : i + 28]
        i += 28
        out.append("2" if f < copy_frames else "1")
        out += block
        if f < copy_frames:
            out.append(" ".join([str(actor + 1), *block[0].split()[1:]]))
            out.append(block[1])
            for line in block[2:]:
                v = line.split()
                out.append(" ".join([repr(float(v[0]) + offset), *v[1:]]))
    p = tmp_path / "two_bodies.skeleton"
    p.write_text("\n".join(out) + "\n")
    return p, actor, actor + 1, nf


def test_read_take_follows_the_body_seen_most_or_the_one_asked(tmp_path):
    p, actor, copy, nf = two_body_ntu(tmp_path)
    t = fp.read_take(p)
    assert t.bodies == [(actor, nf), (copy, 60)] and t.body_id == actor
    c = fp.read_take(p, body=copy)
    assert c.body_id == copy and c.n_frames == nf
    a, b = c.positions, t.positions
    seen = np.isfinite(b[:60, :, 0])
    assert np.allclose((a[:60, :, 0] - b[:60, :, 0])[seen], 1.0)
    assert np.isnan(a[60:]).all() and (c.tracking[60:] == 0).all()
    with pytest.raises(fp.TakeContentError, match=f"no body 5 in the file; its bodies: {actor} "):
        fp.read_take(p, body=5)
    with pytest.raises(fp.InvalidArgumentError, match="--body applies to layouts with several bodies"):
        fp.read_take(SAMPLE, body=1)
    assert fp.read_take(SAMPLE).bodies == [] and fp.read_take(SAMPLE).body_id is None


# ---------------------------------------------------------------------------------------------------------
# Tracking glitches (issue 18): one take of each kind, an answer with one FootplantWarning


def _glitched(pos: np.ndarray, kind: str) -> np.ndarray:
    p = pos.copy()
    mid = len(p) // 2
    if kind == "scrambled":
        row = p[mid]
        c = np.nanmean(row, axis=0)
        p[mid] = c + 4.0 * (row[::-1] - c)
    elif kind == "jump":
        p[mid:, :, 0] += 2.0
    else:
        p[mid : mid + 15] = 0.0
    return p


@pytest.mark.parametrize("kind", ["scrambled", "jump", "zeros"])
def test_glitches_give_labels_and_one_warning(kind):
    import warnings

    data = Path(__file__).resolve().parents[2].parent / "shared" / "data"
    root = data / "kinect_v1" / "kinder_gator" / "Adults"
    files = sorted(root.glob("*Walk-in-place*.csv")) if root.is_dir() else []
    if not files:
        pytest.skip(f"real data not found under {root} (only present inside the workplace)")
    t = fp.read_take(files[0])
    clean = fp.take_from_arrays(t.positions, t.joint_names, times=t.times)
    with warnings.catch_warnings():
        warnings.simplefilter("error", fp.FootplantWarning)
        ref = fp.detect(clean)
    assert ref.masked_frames == [] and ref.breaks == []
    bad = fp.take_from_arrays(_glitched(t.positions, kind), t.joint_names, times=t.times)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        det = fp.detect(bad)
    ours = [w for w in caught if issubclass(w.category, fp.FootplantWarning)]
    assert len(ours) == 1, [str(w.message) for w in caught]
    assert issubclass(fp.FootplantWarning, UserWarning)
    n, mid = len(t.times), len(t.times) // 2
    assert len(det.left) == n and len(det.right) == n
    if kind == "scrambled":
        assert det.masked_frames == [mid] and det.breaks == []
    elif kind == "jump":
        assert det.breaks == [mid] and "track break at frame" in str(ours[0].message)
    else:
        assert "15 frames without a body" in str(ours[0].message)
    far = np.ones(n, bool)
    far[max(0, mid - 10) : mid + 25] = False
    same = (det.left[far] == ref.left[far]).sum() + (det.right[far] == ref.right[far]).sum()
    assert same >= 0.95 * 2 * far.sum()


def test_read_take_c3d():
    # Plug-in-Gait markers to joints, metres, +y up; the file's rate.
    t = fp.read_take(real("gait/gaitalytics/test_small.c3d"))
    assert t.format == "c3d" and t.n_frames == 337 and abs(t.fps - 100.0) < 0.01
    assert t.roles["left_heel"] == "left_heel" and t.roles["pelvis"] == "pelvis"
    p = t.positions
    pelvis = p[:, t.joint_names.index("pelvis"), 1]
    ankle = p[:, t.joint_names.index("left_ankle"), 1]
    assert 0.7 < float(np.nanmedian(pelvis - ankle)) < 1.1


def test_detection_events_match_segments():
    d = fp.detect(fp.read_take(SAMPLE))
    ev = d.events
    assert ev and all(isinstance(e, tuple) and len(e) == 4 for e in ev)
    frames = [e[2] for e in ev]
    assert frames == sorted(frames)
    for foot in ("left", "right"):
        segs = d.segments[foot]
        strikes = [e[2] for e in ev if e[0] == foot and e[1] == "heel_strike"]
        offs = [e[2] for e in ev if e[0] == foot and e[1] == "toe_off"]
        assert strikes == [s["start_frame"] for s in segs if s["start_frame"] > 0]
        assert offs == [s["end_frame"] + 1 for s in segs if s["end_frame"] + 1 < len(d.left)]
    lines = d.events_csv().splitlines()
    assert lines[0] == "foot,event,frame,time" and len(lines) == len(ev) + 1
    foot, event, frame, t = lines[1].split(",")
    assert (foot, event, int(frame)) == ev[0][:3] and abs(float(t) - ev[0][3]) < 1e-6
