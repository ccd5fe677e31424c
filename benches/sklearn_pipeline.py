#!/usr/bin/env python3
"""footplant's detection pipeline re-implemented with NumPy + scikit-learn, for the side-by-side speed
benchmark (docs/benchmarks.md, run by benches/compare_sklearn.sh).

Scope: a named-column Kinect v1 CSV as `footplant simulate` writes it (columns `frame`, `time` in seconds,
`<Joint>X/Y/Z` in metres with +y up, optional `<Joint>State` 0/1/2) or as Kinder-Gator recorded it
(`Timestamp` in ms, other columns such as `User-ID` and the text `Action` skipped), the same stages as
`footplant detect` with the embedded default model:

  read -> samples (rows sharing a time or repeating the previous pose are merged, src/signal/sampling.rs) ->
  robust adaptive bilateral filter `abf` (src/signal/denoise.rs) -> fill gaps by linear interpolation ->
  ground plane (the same Tukey IRLS ridge fit as src/signal/ground.rs) -> the features the model names
  (src/signal/features.rs: F1-F10 and the extended ones, definitions v1 or v2) -> StandardScaler ->
  sklearn.svm.NuSVC (RBF) decision_function -> Platt sigmoid -> height gate (src/pipeline.rs, when the model
  has one) -> the model's smoothing (the pair decoder over both feet, src/detect/support.rs, as the shipped
  model has it; or a two-state HMM per foot decoded by Viterbi, src/detect/smooth.rs; or p > 0.5) ->
  segment clean-up (drop plants < 0.1 s, fill gaps <= 0.05 s, src/detect/segments.rs) ->
  CSV `frame,time,left,right,left_p,right_p`.

Not covered (footplant handles them, this script refuses or ignores them): other layouts (BVH, text, JSON), a
file floor clip plane (`FloorClipPlane*` columns: refused), unit and up-axis conversion (metres and +y are
checked and required), joint-map presets other than Kinect v1/v2 names.

Sub-commands:
  train   fit the sklearn model on simulated training takes (+ their label CSVs), like `footplant train`
  detect  run the pipeline on one take and write the detect CSV (prints per-stage times with --stages)
  check-shipped  run this pipeline with the *shipped* model's support vectors (NumPy RBF, no sklearn) and
          compare its probabilities with a footplant detect CSV: checks that reading, filter, ground and
          features match
  bench   time `footplant detect` (a subprocess) and this pipeline (in this warm interpreter), alternating
"""

import argparse
import io
import json
import math
import os
import pickle
import re
import statistics
import subprocess
import sys
import time

_T_IMPORT0 = time.perf_counter()
try:
    import numpy as np
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import NuSVC
except ImportError as e:  # pragma: no cover - the message is the point
    sys.stderr.write(
        f"sklearn_pipeline.py needs NumPy and scikit-learn ({e}).\n"
        "Install them with:  python3 -m pip install numpy scikit-learn\n"
    )
    sys.exit(3)
try:  # optional: the CSV reader a scikit-learn pipeline would normally use (about 6x faster than np.loadtxt)
    import pandas as pd
except ImportError:
    pd = None
IMPORT_SECONDS = time.perf_counter() - _T_IMPORT0
READER = "pandas.read_csv" if pd is not None else "numpy.loadtxt"

# -----------------------------------------------------------------------------------------------------------
# Reading
# -----------------------------------------------------------------------------------------------------------

MISSING, INFERRED, TRACKED = 0, 1, 2

# Role -> accepted joint names (Kinect v1 first, then v2/Azure spellings), compared case-insensitively.
ROLE_NAMES = {
    "pelvis": ["hipcenter", "spinebase", "pelvis"],
    "left_hip": ["hipleft"],
    "left_knee": ["kneeleft"],
    "left_ankle": ["ankleleft"],
    "left_toe": ["footleft"],
    "right_hip": ["hipright"],
    "right_knee": ["kneeright"],
    "right_ankle": ["ankleright"],
    "right_toe": ["footright"],
}

_AXIS = re.compile(r"^(.*?)[ _.]?([xyz])$", re.IGNORECASE)
_STATE = re.compile(r"^(.*?)[ _.]?state$", re.IGNORECASE)


class Take:
    """times (nf,), positions (nf, nj, 3) metres +y up with NaN where missing, tracking (nf, nj) 0/1/2."""

    def __init__(self, times, positions, tracking, names, roles):
        self.times = times
        self.positions = positions
        self.tracking = tracking
        self.names = names
        self.roles = roles


def _parse_numbers(body, usecols):
    # Empty cells are missing joints: make them "nan" so NumPy's C parser takes the whole block at once.
    body = body.replace("\r", "")
    body = body.replace(",,", ",nan,").replace(",,", ",nan,")
    body = body.replace(",\n", ",nan\n")
    if body.endswith(","):
        body += "nan"
    return np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, dtype=np.float64, usecols=usecols)


def _time_column(lower):
    """(index, divisor to seconds) of the clock column, as src/take/csv.rs names it: `time` in s,
    `Timestamp` in ms (divided, not multiplied by 1e-3, to round as footplant does)."""
    for c, h in enumerate(lower):
        if h in ("time", "times", "time_s"):
            return c, 1.0
        if h in ("timestamp", "time_ms", "timestamp_ms"):
            return c, 1000.0
    return None, None


def _take_columns(header):
    """The columns footplant reads: the clock, joint axes and joint states (Kinder-Gator's text `Action` and
    its `User-ID` are skipped, as footplant skips them). Returns (time index, unit, joint names, per joint
    {axis: column, 'state': column})."""
    lower = [h.strip().lower() for h in header]
    tcol, unit = _time_column(lower)
    joints = {}  # name -> {axis: col, 'state': col}
    order = []
    for c, h in enumerate(header):
        h = h.strip()
        if c == tcol or h.lower() == "frame":
            continue
        m = _STATE.match(h)
        if m and m.group(1):
            joints.setdefault(m.group(1), {})["state"] = c
            continue
        m = _AXIS.match(h)
        if m and m.group(1):
            name = m.group(1)
            if name not in joints:
                joints[name] = {}
            if name not in order:
                order.append(name)
            joints[name][m.group(2).lower()] = c
    names = [n for n in order if all(a in joints[n] for a in "xyz")]
    return tcol, unit, names, joints


def read_csv_matrix(path, usecols):
    """Float matrix of the columns `usecols` (in file order), NaN for empty cells: pandas' C reader when
    installed, else NumPy's."""
    if pd is not None:
        df = pd.read_csv(path, dtype=np.float64, skipinitialspace=True, usecols=usecols)
        return df.to_numpy(dtype=np.float64)
    with open(path, encoding="utf-8") as f:
        f.readline()
        body = f.read()
    return _parse_numbers(body, usecols)


def read_take(path):
    with open(path, encoding="utf-8") as f:
        header = f.readline().rstrip("\r\n").split(",")
    lower = [h.strip().lower() for h in header]
    if any(h.startswith("floorclipplane") for h in lower):
        raise ValueError(f"{path}: file floor clip planes are not implemented in this re-implementation")
    tcol, unit, names, joints = _take_columns(header)
    if tcol is None:
        raise ValueError(f"{path}: needs a `time` column in seconds or a `Timestamp` in ms")
    used = sorted({tcol} | {c for n in names for c in joints[n].values()})
    data = read_csv_matrix(path, used)
    at = {c: k for k, c in enumerate(used)}
    nf = data.shape[0]
    nj = len(names)
    pos = np.empty((nf, nj, 3))
    trk = np.full((nf, nj), TRACKED, dtype=np.int8)
    for j, n in enumerate(names):
        for a, ax in enumerate("xyz"):
            pos[:, j, a] = data[:, at[joints[n][ax]]]
        if "state" in joints[n]:
            s = data[:, at[joints[n]["state"]]]
            trk[:, j] = np.where(np.isnan(s), TRACKED, s).astype(np.int8)
    # Missing: NaN, exactly (0,0,0), or state 0.
    zero = np.all(pos == 0.0, axis=2)
    miss = np.isnan(pos).any(axis=2) | zero | (trk == MISSING)
    pos[miss] = np.nan
    trk[miss] = MISSING
    if np.isinf(pos).any():
        raise ValueError(f"{path}: infinite coordinate")
    low = {n.lower(): j for j, n in enumerate(names)}
    roles = {}
    for role, cands in ROLE_NAMES.items():
        for c in cands:
            if c in low:
                roles[role] = low[c]
                break
        else:
            raise ValueError(f"{path}: no joint for role {role}")
    # Units and up axis: this re-implementation handles metres, +y up only (footplant detects both).
    top = pos[:, roles["pelvis"]]
    d = np.concatenate([top - pos[:, roles["left_ankle"]], top - pos[:, roles["right_ankle"]]])
    acc = np.nansum(d, axis=0)
    if not (np.argmax(np.abs(acc)) == 1 and acc[1] > 0):
        raise ValueError(f"{path}: the skeleton's up axis is not +y; not implemented here")
    legs = []
    for s in ("left", "right"):
        h, k, a = (pos[:, roles[f"{s}_{p}"]] for p in ("hip", "knee", "ankle"))
        legs.append(np.linalg.norm(h - k, axis=1) + np.linalg.norm(k - a, axis=1))
    leg = np.nanmedian(np.concatenate(legs))
    if not (0.2 < leg < 2.0):
        raise ValueError(f"{path}: leg length {leg:.3f} is not metres; other units are not implemented here")
    _mask_calibration_first_frame(pos, trk)
    times = data[:, at[tcol]] / unit
    times -= times[0]
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) < 0):
        raise ValueError(f"{path}: time must be finite and non-decreasing")
    return Take(times, pos, trk, names, roles)


def _mask_calibration_first_frame(pos, trk):
    nf = pos.shape[0]
    if nf < 4:
        return
    step = np.linalg.norm(pos[1:] - pos[:-1], axis=2)  # (nf-1, nj), NaN where either is missing
    step = np.where(np.isnan(step), -np.inf, step).max(axis=1)
    step = np.maximum(step, 0.0)  # a frame pair with no joint present counts 0, as in footplant
    first = step[0]
    typical = float(np.median(step[1:])) if nf > 2 else 0.0
    if first > 0.25 and first > 10.0 * typical:
        pos[0] = np.nan
        trk[0] = MISSING


# -----------------------------------------------------------------------------------------------------------
# Samples (src/signal/sampling.rs)
# -----------------------------------------------------------------------------------------------------------


class Samples:
    def __init__(self, times, positions, tracking, frame_to_sample, ends):
        self.times = times
        self.positions = positions
        self.tracking = tracking
        self.frame_to_sample = frame_to_sample
        self.ends = ends  # time of each sample's last row


def make_samples(take):
    t, p, s = take.times, take.positions, take.tracking
    nf = len(t)
    same_time = np.zeros(nf, dtype=bool)
    same_pose = np.zeros(nf, dtype=bool)
    if nf > 1:
        same_time[1:] = t[1:] == t[:-1]
        a, b = p[1:], p[:-1]
        pa, pb = ~np.isnan(a).any(axis=2), ~np.isnan(b).any(axis=2)
        eq = (pa == pb) & (~pa | np.all(a == b, axis=2))
        same_pose[1:] = eq.all(axis=1) & (pa.any(axis=1))
    join = same_time | same_pose
    # footplant compares the time with the run's *first* row; that differs from "same as the previous row"
    # only after a row that joined by pose, which the exact loop below handles (rare: never in simulated
    # takes).
    odd = np.flatnonzero(same_time & ~same_pose)
    if len(odd):
        start = np.maximum.accumulate(np.where(~join, np.arange(nf), 0))
        for f in odd:
            if t[f] != t[start[f - 1]]:
                join[f] = False
                start = np.maximum.accumulate(np.where(~join, np.arange(nf), 0))
    new = ~join
    new[0] = True
    f2s = np.cumsum(new) - 1
    if new.all():
        return Samples(t.copy(), p.copy(), s.copy(), f2s, t.copy())
    ns = f2s[-1] + 1
    present = ~np.isnan(p).any(axis=2)
    cnt = np.zeros((ns, p.shape[1]))
    np.add.at(cnt, f2s, present)
    acc = np.zeros((ns, p.shape[1], 3))
    np.add.at(acc, f2s, np.where(present[..., None], p, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        pos = np.where(cnt[..., None] > 0, acc / cnt[..., None], np.nan)
    trk = np.zeros((ns, p.shape[1]), dtype=np.int8)
    np.maximum.at(trk, f2s, np.where(present, s, MISSING).astype(np.int8))
    ends = np.zeros(ns)
    np.maximum.at(ends, f2s, t)
    return Samples(t[new], pos, trk, f2s, ends)


# -----------------------------------------------------------------------------------------------------------
# Robust adaptive bilateral filter `abf` (src/signal/denoise.rs), vectorised over samples and joints
# -----------------------------------------------------------------------------------------------------------


def noise_sigma(pos):
    """Per-joint 3D noise: per axis 1.4826 MAD of second differences / sqrt 6, in quadrature; NaN when < 5."""
    d2 = pos[:-2] - 2.0 * pos[1:-1] + pos[2:]  # (n-2, nj, 3), NaN unless all three present
    ok = ~np.isnan(d2).any(axis=2)
    nj = pos.shape[1]
    per_axis = np.full((nj, 3), np.nan)
    if ok.all():
        med = np.median(d2, axis=0)
        per_axis = np.median(np.abs(d2 - med), axis=0)
    else:
        for j in range(nj):
            v = d2[ok[:, j], j]
            if len(v):
                med = np.median(v, axis=0)
                per_axis[j] = np.median(np.abs(v - med), axis=0)
    per_axis = 1.4826 * per_axis / math.sqrt(6.0)
    sn = np.sqrt((per_axis**2).sum(axis=1))
    sn[ok.sum(axis=0) < 5] = np.nan
    return sn


def abf(samples, radius=3, inferred_weight=0.3, noise=None):
    """`noise`, per joint (NaN: none), replaces the take's own noise levels (denoise.rs
    `denoise_joints_with`)."""
    p, trk, t = samples.positions, samples.tracking, samples.times
    n, nj, _ = p.shape
    out = p.copy()
    if n < 2:
        return out
    r = max(radius, 1)
    mdt = max(float(np.median(np.diff(t))), 1e-9)
    present = (trk != MISSING) & ~np.isnan(p).any(axis=2)
    sn = noise_sigma(p)
    if noise is not None:
        sn = np.where(np.isnan(noise), sn, noise)
    sn = np.maximum(np.where(np.isnan(sn), 0.01, sn), 0.001)
    # sigma_d = 2 sigma_n and the similarity's sigma_u = 2 sigma_n: one Gaussian of the distance serves both.
    inv2s = 1.0 / (2.0 * (2.0 * sn) ** 2)
    # Missing values are put 1 km away: their Gaussian weight underflows to exactly 0, with no masking needed.
    big = 1e3
    q = np.where(present[..., None], p, big)
    qp = np.full((n + 2 * r, nj, 3), big)
    qp[r : r + n] = q
    pres = np.zeros((n + 2 * r, nj), dtype=bool)
    pres[r : r + n] = present
    wp = np.zeros((n + 2 * r, nj))
    wp[r : r + n] = np.where(trk == TRACKED, 1.0, np.where(trk == INFERRED, inferred_weight, 0.0))
    tp = np.zeros(n + 2 * r)
    tp[r : r + n] = t
    diff, gd = {}, {}
    for d in range(-r, r + 1):
        if d:
            diff[d] = qp[r + d : r + d + n] - q
            gd[d] = np.exp(-np.einsum("ijk,ijk->ij", diff[d], diff[d]) * inv2s)
    # sigma_t from the similarity s = mean over r of U(i, j, r), U = mean over the present of i-r, i+r.
    sim_acc = np.zeros((n, nj))
    sim_k = np.zeros((n, nj))
    for rr in range(1, r + 1):
        k = pres[r - rr : r - rr + n].astype(np.float64) + pres[r + rr : r + rr + n]
        fin = k > 0
        sim_acc += np.where(fin, (gd[-rr] + gd[rr]) / np.maximum(k, 1.0), 0.0)
        sim_k += fin
    sim = np.where(sim_k > 0, sim_acc / np.maximum(sim_k, 1.0), 0.0)
    sigma_t = 0.5 + (r - 0.5) * sim
    inv2st = 1.0 / (2.0 * sigma_t * sigma_t)
    acc = np.zeros((n, nj, 3))
    wsum = np.ones((n, nj))  # the centre: weight 1, offset 0
    for d in range(-r, r + 1):
        if d:
            dt = (tp[r + d : r + d + n] - t) / mdt
            g = wp[r + d : r + d + n] * np.exp(-(dt * dt)[:, None] * inv2st) * gd[d]
            acc += g[..., None] * diff[d]
            wsum += g
    good = present & np.isfinite(wsum) & (wsum > 0)
    filt = p + acc / wsum[..., None]
    out[good] = filt[good]
    return out


def fill_missing(times, pos):
    n, nj, _ = pos.shape
    miss = np.isnan(pos).any(axis=2)
    for j in np.flatnonzero(miss.any(axis=0)):
        ok = ~miss[:, j]
        if not ok.any():
            continue
        for a in range(3):
            pos[miss[:, j], j, a] = np.interp(times[miss[:, j]], times[ok], pos[ok, j, a])
    return pos


# -----------------------------------------------------------------------------------------------------------
# Ground plane (src/signal/ground.rs): skeleton up, lower toe per sample, Tukey IRLS ridge fit of height on
# the floor coordinates
# -----------------------------------------------------------------------------------------------------------


def _normalize(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, v / n, 0.0)


def _mad_sigma(v):
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return None
    m = np.median(v)
    return float(np.median(np.abs(v - m)) * 1.4826)


def _tukey(r, c):
    x = r / c
    t = 1.0 - x * x
    return np.where(np.abs(x) >= 1.0, 0.0, t * t)


SEEN_SHARE_MIN = 0.5  # features.rs SEEN_SHARE_MIN
FOOT_ROLES = ("left_toe", "right_toe", "left_ankle", "right_ankle")


def seen_samples(tracking, j):
    """features.rs seen_samples: per sample whether joint j's state is not Inferred (1), or None when every
    sample counts (no inferred sample, or fewer than SEEN_SHARE_MIN seen)."""
    if tracking is None:
        return None
    seen = tracking[:, j] != 1
    k = int(seen.sum())
    return seen if k < len(seen) and k >= SEEN_SHARE_MIN * len(seen) else None


def seen_feet(pos, tracking, roles):
    """pipeline.rs seen_feet: pos with the foot joints' inferred samples missing, for the floor fit."""
    out = pos
    for r in FOOT_ROLES:
        seen = seen_samples(tracking, roles[r])
        if seen is not None:
            if out is pos:
                out = pos.copy()
            out[~seen, roles[r]] = np.nan
    return out


def ground_plane(pos, roles):
    """(normal, d): height(p) = normal . p + d."""
    pel, al, ar = pos[:, roles["pelvis"]], pos[:, roles["left_ankle"]], pos[:, roles["right_ankle"]]
    ok = ~(np.isnan(pel).any(1) | np.isnan(al).any(1) | np.isnan(ar).any(1))
    acc = _normalize(pel[ok] - 0.5 * (al[ok] + ar[ok])).sum(axis=0)
    u = _normalize(acc)
    if not np.linalg.norm(u) > 0.5:
        u = np.array([0.0, 1.0, 0.0])
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = _normalize(np.cross(u, a))
    e2 = np.cross(u, e1)
    tl, tr = pos[:, roles["left_toe"]], pos[:, roles["right_toe"]]
    okl, okr = ~np.isnan(tl).any(1), ~np.isnan(tr).any(1)

    def lower(normal, d):
        hl, hr = tl @ normal + d, tr @ normal + d
        pick_l = okl & (~okr | (hl <= hr))
        pts = np.where(pick_l[:, None], tl, tr)
        return pts[okl | okr]

    first = lower(u, 0.0)
    heights = first @ u
    if len(first) < 10:
        base = float(np.quantile(heights, 0.05)) if len(heights) else 0.0
        return u, -base
    m = first.mean(axis=0)
    c0 = np.array([float(np.quantile(heights, 0.2)), 0.0, 0.0])

    def to_plane(c):
        nrm = u - e1 * c[1] - e2 * c[2]
        ln = np.linalg.norm(nrm)
        d = -(c[0] - c[1] * (e1 @ m) - c[2] * (e2 @ m))
        return nrm / ln, d / ln

    ridge = 0.25 * 0.25

    def irls(anneal):
        c = c0
        for it in range(12 + len(anneal)):
            nrm, d = to_plane(c)
            pts = lower(nrm, d)
            res = pts @ nrm + d
            s = _mad_sigma(res)
            s = max(0.01 if s is None else s, 0.01, anneal[it] if it < len(anneal) else 0.0)
            w = np.where(res > 0, _tukey(res, 2.0 * s), _tukey(res, 4.685 * s))
            keep = w != 0.0
            w, p = w[keep], pts[keep]
            wsum = w.sum()
            if wsum <= 0:
                break
            q = p - m
            rows = np.stack([np.ones(len(p)), q @ e1, q @ e2], axis=1)
            ata = (rows * w[:, None]).T @ rows
            atb = (rows * w[:, None]).T @ (p @ u)
            ata[1, 1] += wsum * ridge
            ata[2, 2] += wsum * ridge
            try:
                sol = np.linalg.solve(ata, atb)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(sol)):
                break
            c = sol
        return c

    # The plain fit and the annealed one (ground.rs step 5: ANNEAL_SCALES_M, CONSENSUS_BAND_M); the annealed
    # plane is kept where more lower-toe candidates lie within 2 cm of it.
    def consensus(c):
        nrm, d = to_plane(c)
        return int((np.abs(lower(nrm, d) @ nrm + d) < 0.02).sum())

    plain, annealed = irls([]), irls([0.32, 0.16, 0.08, 0.04, 0.02])
    c = annealed if consensus(annealed) > consensus(plain) else plain
    return to_plane(c)


# -----------------------------------------------------------------------------------------------------------
# Features (src/signal/features.rs, extended set: F1-F10 + 12)
# -----------------------------------------------------------------------------------------------------------

# Column names as in the model file: F1-F10 and the extended features, whose definitions have a version
# (src/signal/features.rs FEATURE_VERSION). v1 has 12 extended features (22 columns); v2 replaces the
# sample-count windows by time windows, takes floor levels after a running median and adds two wide-baseline
# speeds (24 columns; the shipped model may use a subset). `features()` computes whichever columns the model
# names.
PAPER = [
    "f1_toe_height",
    "f2_ankle_height",
    "f3_knee_angle",
    "f4_thigh_pelvis_angle",
    "f5_ankle_angle",
    "f6_toe_x",
    "f7_toe_y",
    "f8_toe_z",
    "f9_toe_speed",
    "f10_ankle_speed",
]
EXTENDED_V1 = PAPER + [
    "toe_height_rel",
    "ankle_height_rel",
    "toe_fwd",
    "toe_lat",
    "toe_up",
    "toe_vspeed",
    "toe_hspeed",
    "ankle_vspeed",
    "ankle_hspeed",
    "toe_height_min3",
    "toe_speed_med5",
    "other_toe_height_rel",
]
EXTENDED_V2 = PAPER + [
    "toe_height_rel",
    "ankle_height_rel",
    "toe_fwd",
    "toe_lat",
    "toe_up",
    "toe_vspeed",
    "toe_hspeed",
    "ankle_vspeed",
    "ankle_hspeed",
    "toe_height_min",
    "toe_speed_med",
    "other_toe_height_rel",
    "toe_speed_wide",
    "ankle_speed_wide",
]
# v3 (src/signal/features.rs FEATURE_VERSION 3) adds eight windowed context columns to v2's (32 columns).
EXTENDED_V3 = EXTENDED_V2 + [
    "ankle_height_min",
    "toe_height_med",
    "ankle_height_med",
    "toe_speed_wide2",
    "ankle_speed_wide2",
    "ankle_speed_med",
    "toe_height_max",
    "ankle_height_max",
]
COLUMNS = set(EXTENDED_V1) | set(EXTENDED_V3)  # a model may use any subset, in any order


def sink_clamp(feature_version):
    """v4 (src/signal/features.rs SINK_CLAMP_M) clamps the relative toe and ankle heights at 5 cm below their
    floor levels; the column names stay v3's."""
    return 0.05 if feature_version >= 4 else None


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _angle_deg(a, b):
    na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    ok = (na > 0) & (nb > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.clip(_dot(a, b) / (na * nb), -1.0, 1.0)
    return np.where(ok, np.degrees(np.arccos(c)), np.nan)


def _speeds(times, p):
    n = len(times)
    a = np.concatenate([[0], np.arange(n - 1)])
    b = np.concatenate([[min(1, n - 1)], np.arange(1, n)])
    dt = times[b] - times[a]
    with np.errstate(invalid="ignore", divide="ignore"):
        v = (p[b] - p[a]) / dt[:, None]
    return np.where((dt > 0)[:, None], v, 0.0)


def _window(v, lo, hi, fill):
    """Stack v[i+lo..=i+hi] as columns, padded with `fill`."""
    n = len(v)
    pad = np.concatenate([np.full(-lo, fill), v, np.full(hi, fill)])
    return np.stack([pad[k : k + n] for k in range(hi - lo + 1)], axis=1)


def _time_windows(times, half):
    """v2: per sample the samples within +-half seconds (inclusive, 1e-9 s slack), as index ranges lo..hi."""
    lo = np.searchsorted(times, times - half - 1e-9, side="left")
    hi = np.maximum(np.searchsorted(times, times + half + 1e-9, side="right"), lo + 1)
    return lo, hi


def _gather(v, lo, hi, fill):
    width = int((hi - lo).max())
    idx = lo[:, None] + np.arange(width)[None, :]
    ok = idx < hi[:, None]
    return np.where(ok, v[np.minimum(idx, len(v) - 1)], fill), hi - lo


def _window_median(v, lo, hi):
    g, cnt = _gather(v, lo, hi, np.inf)
    g = np.sort(g, axis=1)
    a = np.take_along_axis(g, ((cnt - 1) // 2)[:, None], axis=1)[:, 0]
    b = np.take_along_axis(g, (cnt // 2)[:, None], axis=1)[:, 0]
    return a + (b - a) * 0.5


def leg_length(pos, roles):
    """Hip-knee plus knee-ankle, the median over samples and both legs; 0.8 without a leg (features.rs)."""
    P = lambda role: pos[:, roles[role]]  # noqa: E731
    legs = np.concatenate(
        [
            np.linalg.norm(P(f"{s}_hip") - P(f"{s}_knee"), axis=1)
            + np.linalg.norm(P(f"{s}_knee") - P(f"{s}_ankle"), axis=1)
            for s in ("left", "right")
        ]
    )
    legs = legs[np.isfinite(legs)]
    leg = float(np.median(legs)) if len(legs) else 0.0
    return leg if leg > 1e-3 else 0.8


def features(
    times,
    pos,
    roles,
    normal,
    d,
    names=EXTENDED_V2,
    clamp=None,
    pooled=None,
    levels_out=None,
    leg=None,
    tracking=None,
):
    """Per foot (left, right) an (n, len(names)) matrix of the named columns. Names of the v1 set (22 columns,
    `toe_height_min3`, `toe_speed_med5`) select v1's floor level as well; `clamp` (m, `sink_clamp`) bounds the
    relative heights from below. `pooled`, ([toe L, toe R], [ankle L, ankle R]) floor levels, replaces the
    take's own when one of them lies within POOLED_LEVEL_MATCH_M of it (features.rs `compute_with`);
    `levels_out`, a list, receives the levels used in that layout; `leg` (m) replaces the take's leg
    length. `tracking` (n, nj) states: a foot joint's own level leaves its inferred samples out
    (features.rs seen_samples)."""
    n = len(times)
    level_v1 = "toe_height_min3" in names or "toe_speed_med5" in names
    P = lambda role: pos[:, roles[role]]  # noqa: E731
    feet = [
        (P("left_hip"), P("left_knee"), P("left_ankle"), P("left_toe")),
        (P("right_hip"), P("right_knee"), P("right_ankle"), P("right_toe")),
    ]
    hc = P("pelvis")
    up = normal
    if leg is None:
        leg = leg_length(pos, roles)
    toe_h = [f[3] @ normal + d for f in feet]
    ank_h = [f[2] @ normal + d for f in feet]

    w_med = _time_windows(times, 0.067)

    def level(v, role):
        # A joint's floor level: the 5th percentile of its height after a running median over +-0.067 s (since
        # FEATURE_VERSION 2; v1 took the 5th percentile of the raw heights); only where the sensor saw the
        # joint when it has inferred samples to leave out.
        seen = seen_samples(tracking, roles[role])
        if level_v1:
            m = v[np.isfinite(v)]
        elif seen is not None:
            lo, hi = w_med
            m = np.array([np.median(v[lo[i] : hi[i]][seen[lo[i] : hi[i]]]) for i in np.flatnonzero(seen)])
            m = m[np.isfinite(m)]
        else:
            m = _window_median(v, *w_med)
            m = m[np.isfinite(m)]
        return float(np.quantile(m, 0.05)) if len(m) else 0.0

    toe_lv = [level(h, r) for h, r in zip(toe_h, ("left_toe", "right_toe"), strict=True)]
    ank_lv = [level(h, r) for h, r in zip(ank_h, ("left_ankle", "right_ankle"), strict=True)]
    if pooled is not None:
        nearest = min(abs(a - b) for a, b in zip([*toe_lv, *ank_lv], [*pooled[0], *pooled[1]], strict=True))
        if nearest <= POOLED_LEVEL_MATCH_M:
            toe_lv, ank_lv = list(pooled[0]), list(pooled[1])
    if levels_out is not None:
        levels_out[:] = [toe_lv, ank_lv]
    toe_rel = [h - lv for h, lv in zip(toe_h, toe_lv, strict=True)]
    ank_rel = [h - lv for h, lv in zip(ank_h, ank_lv, strict=True)]
    if clamp is not None:
        toe_rel = [np.maximum(v, -clamp) for v in toe_rel]
        ank_rel = [np.maximum(v, -clamp) for v in ank_rel]
    hl, hr = feet[0][0], feet[1][0]
    pn = np.cross(hl - hc, hr - hc)
    hip_axis = hr - hl
    degenerate = np.linalg.norm(pn, axis=1) < 1e-6 * np.maximum(_dot(hip_axis, hip_axis), 1e-12)
    if degenerate.any():
        pn = np.where(degenerate[:, None], np.cross(hip_axis, up), pn)
    lat = _normalize(hip_axis - np.outer(hip_axis @ up, up))
    fwd = np.cross(up, lat)
    want = set(names)
    # Time windows of the v2/v3 context columns (src/signal/features.rs `windows`): +-0.1, 0.067, 0.133,
    # 0.2 s.
    w1 = _time_windows(times, 0.1)
    w2 = _time_windows(times, 0.067)
    w133 = _time_windows(times, 0.133)
    w200 = _time_windows(times, 0.2)

    def wmin(v, w):
        return _gather(v, *w, np.inf)[0].min(axis=1)

    def wmax(v, w):
        return _gather(v, *w, -np.inf)[0].max(axis=1)

    def wide(p, w):
        a, b = w[0], w[1] - 1
        dt = times[b] - times[a]
        with np.errstate(invalid="ignore", divide="ignore"):
            v = np.linalg.norm(p[b] - p[a], axis=1) / dt / leg
        return np.where(dt > 0, v, 0.0)

    out = []
    for fi, (hip, knee, ankle, toe) in enumerate(feet):
        toe_v = _speeds(times, toe)
        ank_v = _speeds(times, ankle)
        toe_speed = np.linalg.norm(toe_v, axis=1)
        thigh, shank, foot = knee - hip, ankle - knee, toe - ankle
        rel = toe - hc
        tv = toe_v @ up
        av = ank_v @ up
        col = {}
        col["f1_toe_height"] = toe_h[fi]
        col["f2_ankle_height"] = ank_h[fi]
        col["f3_knee_angle"] = _angle_deg(thigh, shank)
        col["f4_thigh_pelvis_angle"] = _angle_deg(thigh, pn)
        col["f5_ankle_angle"] = _angle_deg(shank, foot)
        col["f6_toe_x"], col["f7_toe_y"], col["f8_toe_z"] = toe[:, 0], toe[:, 1], toe[:, 2]
        col["f9_toe_speed"] = toe_speed
        col["f10_ankle_speed"] = np.linalg.norm(ank_v, axis=1)
        col["toe_height_rel"] = toe_rel[fi]
        col["ankle_height_rel"] = ank_rel[fi]
        col["toe_fwd"] = _dot(rel, fwd) / leg
        col["toe_lat"] = _dot(rel, lat) / leg
        col["toe_up"] = (rel @ up) / leg
        col["toe_vspeed"] = tv / leg
        col["toe_hspeed"] = np.linalg.norm(toe_v - np.outer(tv, up), axis=1) / leg
        col["ankle_vspeed"] = av / leg
        col["ankle_hspeed"] = np.linalg.norm(ank_v - np.outer(av, up), axis=1) / leg
        col["other_toe_height_rel"] = toe_rel[1 - fi]
        if "toe_height_min3" in want:  # v1: 3 samples either side
            col["toe_height_min3"] = _window(toe_rel[fi], -3, 3, np.inf).min(axis=1)
        if (
            "toe_speed_med5" in want
        ):  # v1: median of 5 samples (fewer at the ends: the median of what is there)
            med = np.median(_window(toe_speed, -2, 2, 0.0), axis=1)
            for i in list(range(min(2, n))) + list(range(max(n - 2, 2), n)):
                med[i] = np.median(toe_speed[max(i - 2, 0) : min(i + 2, n - 1) + 1])
            col["toe_speed_med5"] = med
        if "toe_height_min" in want:  # v2: within 0.1 s either side
            col["toe_height_min"] = wmin(toe_rel[fi], w1)
        if "toe_speed_med" in want:  # v2: median within 0.067 s either side
            col["toe_speed_med"] = _window_median(toe_speed, *w2)
        if "toe_speed_wide" in want or "ankle_speed_wide" in want:
            col["toe_speed_wide"] = wide(toe, w2)
            col["ankle_speed_wide"] = wide(ankle, w2)
        # v3: more context over the same kind of windows.
        if "ankle_height_min" in want:
            col["ankle_height_min"] = wmin(ank_rel[fi], w1)
        if "toe_height_med" in want:
            col["toe_height_med"] = _window_median(toe_rel[fi], *w1)
        if "ankle_height_med" in want:
            col["ankle_height_med"] = _window_median(ank_rel[fi], *w1)
        if "toe_speed_wide2" in want or "ankle_speed_wide2" in want:
            col["toe_speed_wide2"] = wide(toe, w133)
            col["ankle_speed_wide2"] = wide(ankle, w133)
        if "ankle_speed_med" in want:
            col["ankle_speed_med"] = _window_median(np.linalg.norm(ank_v, axis=1), *w2)
        if "toe_height_max" in want:
            col["toe_height_max"] = wmax(toe_rel[fi], w200)
        if "ankle_height_max" in want:
            col["ankle_height_max"] = wmax(ank_rel[fi], w200)
        X = np.column_stack([col[c] for c in names])
        X[~np.isfinite(X)] = 0.0
        out.append(X)
    return out


# -----------------------------------------------------------------------------------------------------------
# Analysis, classification, clean-up, output
# -----------------------------------------------------------------------------------------------------------


def analyse(take, names, clamp=None):
    s = make_samples(take)
    filt = abf(s)
    filt = fill_missing(s.times, filt)
    normal, d = ground_plane(seen_feet(filt, s.tracking, take.roles), take.roles)
    f = features(s.times, filt, take.roles, normal, d, names, clamp, tracking=s.tracking)
    return s, f


def sigmoid_predict(h, a, b):
    fapb = h * a + b
    e = np.exp(-np.abs(fapb))
    return np.where(fapb >= 0, e / (1.0 + e), 1.0 / (1.0 + e))


def viterbi(p, times, switch_time_s, threshold=0.5):
    """src/detect/smooth.rs: two-state HMM (planted / not) decoded by Viterbi; switching chance
    1 - exp(-dt / tau).
    Sequential by nature, so a Python loop over precomputed NumPy terms; `math` (libm, as Rust's f64::ln and
    exp) rather than NumPy's own log/exp, so ties break exactly as footplant's do."""
    n = len(p)
    if n == 0:
        return np.zeros(0, dtype=bool)
    v = np.clip(p, 1e-4, 1.0 - 1e-4).tolist()
    log = math.log
    # Emissions divided by the threshold's odds (src/detect/smooth.rs viterbi_at).
    thr = min(max(threshold, 1e-3), 1.0 - 1e-3)
    lt, lnt = log(thr), log(1.0 - thr)
    e1 = [log(x) - lt for x in v]
    e0 = [log(1.0 - x) - lnt for x in v]
    tau = max(switch_time_s, 1e-6)
    t = times.tolist()
    s0, s1 = e0[0], e1[0]
    back0 = bytearray(n)  # previous state of the best path ending in state 0 / 1 at i
    back1 = bytearray(n)
    back1[0] = 1
    for i in range(1, n):
        dt = max(t[i] - t[i - 1], 0.0)
        sw = min(max(1.0 - math.exp(-dt / tau), 1e-12), 0.5)
        ls, lk = log(sw), log(1.0 - sw)
        stay, come = s0 + lk, s1 + ls
        if stay >= come:
            n0 = stay
        else:
            n0, back0[i] = come, 1
        stay, come = s1 + lk, s0 + ls
        if stay >= come:
            n1, back1[i] = stay, 1
        else:
            n1 = come
        s0, s1 = n0 + e0[i], n1 + e1[i]
    state = 1 if s1 > s0 else 0
    out = np.zeros(n, dtype=bool)
    for i in range(n - 1, -1, -1):
        out[i] = state == 1
        state = back1[i] if state else back0[i]
    return out


def decide(p, times, smoothing):
    """src/detect/smooth.rs `decide`: the model's smoothing (HMM or p > threshold, 0.5 unless the model
    says)."""
    thr = (smoothing or {}).get("threshold", 0.5)
    if smoothing and smoothing.get("kind") == "hmm":
        return viterbi(p, times, smoothing["switch_time_s"], thr)
    return p > thr


G = 9.80665


def _ramp(x, lo, hi):
    """src/detect/support.rs `ramp`: 0 below lo, 1 above hi, linear between; non-finite gives 0."""
    x = np.asarray(x, dtype=float)
    fin = np.isfinite(x)
    if hi <= lo:
        r = (x >= hi).astype(float)
    else:
        r = np.clip((np.where(fin, x, lo) - lo) / (hi - lo), 0.0, 1.0)
    return np.where(fin, r, 0.0)


def _around(y, times, h):
    """src/detect/support.rs `around`: y interpolated at t - h and t + h of each sample (NaN where either
    falls outside the stretch)."""
    n = len(y)

    def at(t):
        ok = (t >= times[0]) & (t <= times[-1])
        j = np.minimum(np.searchsorted(times, t, side="left"), n - 1)
        jm = np.maximum(j - 1, 0)
        t0, t1 = times[jm], times[j]
        w = np.where(t1 > t0, (t - t0) / np.where(t1 > t0, t1 - t0, 1.0), 1.0)
        v = np.where(j == 0, y[0], y[jm] + w * (y[j] - y[jm]))
        return np.where(ok, v, np.nan)

    return at(times - h), at(times + h)


def _rose_before(vel, times, st):
    """src/detect/support.rs `rose_before`: whether the pelvis rose at `ballistic_rise_mps` or faster (`vel`)
    at some sample within `ballistic_rise_s` before each sample."""
    n = len(times)
    w = st.get("ballistic_rise_s", 0.5)
    if w <= 0.0:
        return np.ones(n, dtype=bool)
    with np.errstate(invalid="ignore"):
        fast = vel >= st.get("ballistic_rise_mps", 0.3)
    idx = np.arange(n)
    last_i = np.maximum.accumulate(np.where(fast, idx, -1))
    last_t = np.where(last_i >= 0, times[np.maximum(last_i, 0)], -np.inf)
    return times - last_t <= w


def flight_evidence(toe, ankle, pelvis, times, st):
    """src/detect/support.rs `flight_evidence`: both feet clearly up (lift ramp on the lowest foot joint), or
    the pelvis falling ballistically, after it rose, while the feet are off the floor."""
    low = np.minimum(np.minimum(toe[0], ankle[0]), np.minimum(toe[1], ankle[1]))
    low = np.where(np.isfinite(toe[0] + ankle[0] + toe[1] + ankle[1]), low, np.nan)
    n = len(times)
    h = st["ballistic_h_s"]
    if st["ballistic_hi_g"] > 0.0 and pelvis is not None and len(pelvis) == n and n > 0 and h > 0:
        # Acceleration and velocity from the same interpolated heights, as in the engine.
        a, b = _around(pelvis, times, h)
        acc = (a - 2.0 * pelvis + b) / (h * h)
        rose = _rose_before((b - a) / (2.0 * h), times, st)
    else:
        acc = np.full(n, np.nan)
        rose = np.ones(n, dtype=bool)
    lift = _ramp(low, st["lift_lo_m"], st["lift_hi_m"]) if st["lift_hi_m"] > 0.0 else np.zeros(n)
    with np.errstate(invalid="ignore"):
        fall = np.where(
            (low >= st["ballistic_min_lift_m"]) & rose,
            _ramp(-acc / G, st["ballistic_lo_g"], st["ballistic_hi_g"]),
            0.0,
        )
    return np.maximum(lift, fall)


def _upper_median_windows(x, lo, hi):
    """Per sample i, the upper median (sorted index len // 2) of the finite values of x[lo[i]:hi[i]]; NaN
    where none is finite (as src/detect/support.rs `seated_evidence` takes it)."""
    n = len(x)
    w = int((hi - lo).max()) if n else 0
    idx = lo[:, None] + np.arange(w)[None, :]
    inside = idx < hi[:, None]
    v = np.where(inside, x[np.minimum(idx, n - 1)], np.nan)
    v = np.where(np.isfinite(v), v, np.nan)
    k = np.isfinite(v).sum(axis=1)
    srt = np.sort(v, axis=1)  # NaN sort last
    pick = np.take_along_axis(srt, np.minimum(k // 2, max(w - 1, 0))[:, None], axis=1)[:, 0]
    return np.where(k > 0, pick, np.nan)


def seated_evidence(low, pelvis_h, along, leg, times, st):
    """src/detect/support.rs `seated_evidence`: 1 where, over +-`seated_span_s`, both feet's lower joints
    stay up (median over `seated_lift_m`), the pelvis moves under `seated_still_mps` along the floor and
    stands under `seated_reach_legs` leg lengths over the lower foot: a seat holds the body."""
    n = len(times)
    lift = st.get("seated_lift_m", 0.05)
    if (
        lift <= 0.0
        or n == 0
        or not (np.isfinite(leg) and leg > 0.0)
        or pelvis_h is None
        or len(pelvis_h) != n
    ):
        return np.zeros(n)
    span = st.get("seated_span_s", 0.5)
    lo = np.searchsorted(times, times - span, side="left")
    hi = np.searchsorted(times, times + span, side="right")
    a, b = along[lo], along[hi - 1]
    dt = times[hi - 1] - times[lo]
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        still = (dt > 0.0) & (
            np.sqrt(dx * dx + dy * dy) / np.where(dt > 0.0, dt, 1.0) < st.get("seated_still_mps", 0.15)
        )
        both = np.isfinite(low[0]) & np.isfinite(low[1])
        reach = (pelvis_h - np.minimum(low[0], low[1])) / leg
        near = both & (reach < st.get("seated_reach_legs", 0.8))
        m0 = _upper_median_windows(low[0], lo, hi)
        m1 = _upper_median_windows(low[1], lo, hi)
        up = (m0 > lift) & (m1 > lift)
    return np.where(still & near & up, 1.0, 0.0)


def plane_axes(u):
    """src/geom.rs `plane_axes`: two unit vectors perpendicular to u and to each other."""
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    e1 = np.cross(u, a)
    e1 = e1 / np.sqrt(e1 @ e1)
    return e1, np.cross(u, e1)


def context_openers(e, times, alone_s):
    """src/detect/support.rs `context_openers`: evidence 0.5 or more, with another such sample within
    `alone_s` seconds (0: every such sample)."""
    strong = e >= 0.5
    if alone_s <= 0.0:
        return strong
    idx = np.flatnonzero(strong)
    t = times[idx]
    gap = np.diff(t) <= alone_s
    keep = np.zeros(len(idx), dtype=bool)
    keep[1:] |= gap
    keep[:-1] |= gap
    out = np.zeros(len(e), dtype=bool)
    out[idx[keep]] = True
    return out


def flight_context(ev, times, st):
    """src/detect/support.rs `flight_context`: within `context_s` of a sample that opens a flight context;
    with `context_s` 0, wherever there is evidence."""
    e = np.clip(ev, 0.0, 1.0)
    if st["context_s"] <= 0.0:
        return ev > 0.0
    strong = context_openers(e, times, st.get("context_alone_s", 1.0))
    idx = np.arange(len(e))
    last_i = np.maximum.accumulate(np.where(strong, idx, -1))
    next_i = np.minimum.accumulate(np.where(strong, idx, len(e))[::-1])[::-1]
    last_t = np.where(last_i >= 0, times[np.maximum(last_i, 0)], -np.inf)
    next_t = np.where(next_i < len(e), times[np.minimum(next_i, len(e) - 1)], np.inf)
    return (times - last_t <= st["context_s"]) | (next_t - times <= st["context_s"])


def unsupported_costs(ev, near, st):
    """src/detect/support.rs `unsupported_costs_in`: the cost of "neither foot planted" per sample; small in
    a flight context (`near`, from `flight_context`), `unsupported_cost` elsewhere."""
    e = np.clip(ev, 0.0, 1.0)
    if st["context_s"] <= 0.0:
        return max(st["unsupported_cost"], 0.0) * (1.0 - e)
    return np.where(near, max(st["flight_context_cost"], 0.0) * (1.0 - e), max(st["unsupported_cost"], 0.0))


def fast_foot_costs(ev, in_context, toe_v, ankle_v, st):
    """src/detect/support.rs `fast_foot_costs`: in a flight context, a foot whose toe and ankle both move
    faster than `fast_foot_mps` costs `fast_foot_cost` x evidence more as planted. Model files from before it
    lack its fields; the engine's serde defaults are these."""
    c = st.get("fast_foot_cost", 4.0)
    if c <= 0.0:
        return np.zeros(len(ev))
    v = np.minimum(toe_v, ankle_v)
    with np.errstate(invalid="ignore"):
        fast = in_context & np.isfinite(v) & (v > st.get("fast_foot_mps", 0.5))
    return np.where(fast, c * np.clip(ev, 0.0, 1.0), 0.0)


def decode_pair(p, times, none_cost, planted_cost, switch_time_s, threshold):
    """src/detect/support.rs `decode_pair`: Viterbi over both / left / right / neither (bit 0 left, bit 1
    right). Sequential; a Python loop over precomputed terms, `math` for the logs as in `viterbi`."""
    n = len(times)
    if n == 0:
        return [np.zeros(0, dtype=bool), np.zeros(0, dtype=bool)]
    thr = min(max(threshold, 1e-3), 1.0 - 1e-3)
    lt, lnt = math.log(thr), math.log(1.0 - thr)
    log = math.log
    em = []
    for f in range(2):
        v = np.clip(p[f], 1e-4, 1.0 - 1e-4).tolist()
        # Per-element `math.log` (libm, as Rust's f64::ln), so ties break as footplant's do.
        em.append((np.array([log(1.0 - x) - lnt for x in v]), np.array([log(x) - lt for x in v])))
    # Emission of each joint state, (n, 4), summed in the order src/detect/support.rs sums them.
    e = np.empty((n, 4))
    for s in range(4):
        e[:, s] = em[0][s & 1] + em[1][(s >> 1) & 1]
        if s == 0:
            e[:, s] -= none_cost
        if s & 1:
            e[:, s] -= planted_cost[0]
        if s & 2:
            e[:, s] -= planted_cost[1]
    e = e.tolist()
    t = times.tolist()
    tau = max(switch_time_s, 1e-6)
    score = list(e[0])
    back = [bytes((0, 1, 2, 3))]
    flips = [[bin(s ^ q).count("1") for q in range(4)] for s in range(4)]
    for i in range(1, n):
        dt = max(t[i] - t[i - 1], 0.0)
        sw = min(max(1.0 - math.exp(-dt / tau), 1e-12), 0.5)
        ls, lk = math.log(sw), math.log(1.0 - sw)
        # (score + flips * ls) + (2 - flips) * lk, as support.rs adds them.
        step_s, step_k = (0.0 * ls, ls, 2.0 * ls), (2.0 * lk, lk, 0.0 * lk)
        nxt = [0.0] * 4
        b = bytearray(4)
        ei = e[i]
        for s in range(4):
            fl = flips[s]
            best, bq = -math.inf, 0
            for q in range(4):
                v = score[q] + step_s[fl[q]] + step_k[fl[q]]
                if v > best:
                    best, bq = v, q
            nxt[s] = best + ei[s]
            b[s] = bq
        score = nxt
        back.append(bytes(b))
    st = max(range(4), key=lambda k: (score[k], k))
    out = [np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)]
    for i in range(n - 1, -1, -1):
        out[0][i] = bool(st & 1)
        out[1][i] = bool(st & 2)
        st = back[i][st]
    return out


def clear_where_unseen(ev, seen, times, h):
    """src/detect/support.rs `clear_where_unseen`: no evidence where the +-h difference reaches a sample
    without the pelvis (the gap filling's kink, not a fall)."""
    if seen.all():
        return ev
    unseen = np.concatenate([[0], np.cumsum(~seen)])
    lo = np.searchsorted(times, times - h - 1e-9, side="left")
    hi = np.searchsorted(times, times + h + 1e-9, side="right")
    return np.where(unseen[hi] > unseen[lo], 0.0, ev)


def support_decide(
    p, times, ends, toe, ankle, pelvis, smoothing, along=None, leg=None, seen=None, toe_v=None, ankle_v=None
):
    """src/pipeline.rs `support_decisions`: the pair decoder, the per-foot clean-up, then the decoder's
    support put back where the clean-up left both feet up without evidence of flight (`keep_support`).
    `along`: the pelvis's two coordinates along the floor, `leg` the features' leg length (seated
    evidence); `seen`: whether the pelvis was seen on each sample (before the gap filling); `toe_v`,
    `ankle_v`: per foot, the toe's and the ankle's speeds (F9, F10; the moving foot's cost in flight)."""
    st = smoothing["support"]
    ev = flight_evidence(toe, ankle, pelvis, times, st)
    if seen is not None:
        ev = clear_where_unseen(ev, seen, times, st["ballistic_h_s"])
    if along is not None and leg is not None and st.get("seated_lift_m", 0.05) > 0.0:
        low = [np.minimum(toe[f], ankle[f]) for f in range(2)]
        ev = np.maximum(ev, seated_evidence(low, pelvis, along, leg, times, st))
    ctx = flight_context(ev, times, st)
    costs = unsupported_costs(ev, ctx, st)
    c = max(st["foot_lift_cost"], 0.0)
    # Model files from before the clear-lift cost lack its fields; the engine's serde defaults are these.
    c2 = max(st.get("clear_lift_cost", 4.0), 0.0)
    hi2 = st.get("clear_lift_hi_m", 0.15)
    lift = [
        c * _ramp(np.minimum(toe[f], ankle[f]), st["foot_lift_lo_m"], st["foot_lift_hi_m"])
        + c2 * _ramp(np.minimum(toe[f], ankle[f]), st["foot_lift_hi_m"], hi2)
        for f in range(2)
    ]
    if toe_v is not None and ankle_v is not None:
        lift = [lift[f] + fast_foot_costs(ev, ctx, toe_v[f], ankle_v[f], st) for f in range(2)]
    raw = decode_pair(p, times, costs, lift, smoothing["switch_time_s"], smoothing.get("threshold", 0.5))
    cleaned = [clean_spans(raw[f], times, ends) for f in range(2)]
    gap = ~cleaned[0] & ~cleaned[1] & (ev < 0.5)
    return [np.where(gap, raw[f], cleaned[f]) for f in range(2)]


def _spans(lab):
    x = np.concatenate([[False], lab, [False]]).astype(np.int8)
    dx = np.diff(x)
    return np.flatnonzero(dx == 1), np.flatnonzero(dx == -1) - 1


def clean_spans(labels, starts, ends, min_plant=0.1, max_gap=0.05):
    d = np.diff(starts)
    d = d[d > 0]
    dt = float(np.median(d)) if len(d) else 1.0 / 30.0
    out = labels.copy()
    eps = 1e-6
    a, b = _spans(labels)
    short = ends[b] - starts[a] + dt < min_plant - eps
    for s, e in zip(a[short], b[short], strict=True):
        out[s : e + 1] = False
    a, b = _spans(out)
    if len(a) > 1:
        gap_end, gap_start = b[:-1], a[1:]
        fill = starts[gap_start] - ends[gap_end] - dt <= max_gap + eps
        for s, e in zip(gap_end[fill], gap_start[fill], strict=True):
            out[s:e] = True
    return out


def write_detect_csv(path, times, labels, probs):
    lines = ["frame,time,left,right,left_p,right_p"]
    ll, rl = labels[0].astype(np.int8).tolist(), labels[1].astype(np.int8).tolist()
    lp, rp = probs[0].tolist(), probs[1].tolist()
    tt = times.tolist()
    # %-formatting of whole tuples: the fastest pure-Python way to write 11,000 rows.
    fmt = "%d,%.6f,%d,%d,%.4f,%.4f"
    lines += [fmt % row for row in zip(range(len(tt)), tt, ll, rl, lp, rp, strict=True)]  # noqa: UP031
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines))
        f.write("\n")
    os.replace(tmp, path)


class SklearnModel:
    """StandardScaler + NuSVC + Platt (A, B) on the grouped out-of-fold decision values."""

    def __init__(self, scaler, svc, platt, names, gate=None, smoothing=None, clamp=None):
        self.scaler, self.svc, self.platt, self.names, self.gate = scaler, svc, platt, names, gate
        self.smoothing, self.clamp = smoothing, clamp

    def decision(self, X):
        return self.svc.decision_function(self.scaler.transform(X))

    def n_sv(self):
        return int(self.svc.support_vectors_.shape[0])


def save_model(model, path):
    # Plain components, so the pickle does not depend on the module name this file was run under.
    with open(path, "wb") as f:
        pickle.dump(
            {
                "scaler": model.scaler,
                "svc": model.svc,
                "platt": model.platt,
                "names": model.names,
                "gate": model.gate,
                "smoothing": model.smoothing,
                "clamp": model.clamp,
            },
            f,
        )


def load_model(path):
    with open(path, "rb") as f:
        d = pickle.load(f)
    return SklearnModel(
        d["scaler"],
        d["svc"],
        tuple(d["platt"]),
        d["names"],
        d.get("gate"),
        d.get("smoothing"),
        d.get("clamp"),
    )


class ShippedModel:
    """The footplant model file's SVM evaluated in NumPy (for check-shipped only: not sklearn, not timed)."""

    def __init__(self, path):
        with open(path) as f:
            full = json.load(f)
        m = full["svm"]
        self.gate = full.get("height_gate_m")
        self.smoothing = full.get("smoothing")
        self.names = m["features"]
        self.clamp = sink_clamp(full["feature_version"])
        unknown = [c for c in self.names if c not in COLUMNS]
        if unknown:
            raise ValueError(f"{path}: features {unknown} are not implemented here")
        self.mean = np.array(m["scaler"]["mean"])
        self.std = np.array(m["scaler"]["std"])
        self.sv = np.array(m["support_vectors"], dtype=np.float64).reshape(m["n_sv"], m["dims"])
        self.coef = np.array(m["dual_coef"])
        self.bias, self.gamma = m["bias"], m["gamma"]
        self.platt = (m["platt_a"], m["platt_b"])

    def decision(self, X):
        Z = (X - self.mean) / self.std
        d2 = (Z * Z).sum(1)[:, None] + (self.sv * self.sv).sum(1)[None, :] - 2.0 * Z @ self.sv.T
        return np.exp(-self.gamma * np.maximum(d2, 0.0)) @ self.coef + self.bias

    def n_sv(self):
        return self.sv.shape[0]


GATE_COLUMNS = ["toe_height_rel", "ankle_height_rel"]


def with_gate_columns(names):
    """The model's columns, then the height-gate inputs it lacks (footplant computes every column)."""
    return list(names) + [c for c in GATE_COLUMNS if c not in names]


def gate_height(x, names):
    """min(toe, ankle) height above their floor levels, from a `with_gate_columns(names)` matrix."""
    cols = with_gate_columns(names)
    return np.minimum(x[:, cols.index(GATE_COLUMNS[0])], x[:, cols.index(GATE_COLUMNS[1])])


# Track breaks (src/take/plausible.rs, src/pipeline.rs): where every detection joint jumps more than
# BREAK_M between two frames (and faster than a body moves), the take is cut into stretches, each detected as
# a take of its own, with the floor fitted once on the whole take with every stretch moved back by its jump.
# Joined real takes have such a jump where two recordings meet (the 11,000-frame bench take has one, at frame
# 9930). The per-frame plausibility masks of issue 18 (scrambled frames, swaps, bone lengths) are not
# re-implemented: no frame of the bench take is masked (`footplant info --json` lists none), and the
# faithfulness check would show it if one were.
BREAK_M = 0.5
BODY_SPEED_M_S = 4.0
RIGID_JUMP_SPREAD_M = 0.5  # pipeline.rs
JUMP_SIDE_FRAMES, JUMP_SIDE_MAX_S = 2, 0.1  # pipeline.rs central_step
POOLED_LEVEL_MATCH_M = 0.05  # features.rs
REQUIRED_ROLES = (
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_toe",
    "right_toe",
)


def _break_joints(take):
    return sorted({take.roles[r] for r in (*REQUIRED_ROLES, "pelvis")})


def track_breaks(take):
    """Frames where the whole body jumps (plausible.rs's break rule): the first frame of each new stretch."""
    used = _break_joints(take)
    pos = take.positions[:, used]
    present = np.isfinite(pos).all(axis=2)
    idx = np.flatnonzero(present.sum(axis=1) >= 3)
    if len(idx) < 2:
        return []
    prev, here = idx[:-1], idx[1:]
    common = present[prev] & present[here]
    dist = np.where(common, np.linalg.norm(pos[here] - pos[prev], axis=2), np.inf)
    least = dist.min(axis=1)
    allowed = np.maximum(BREAK_M, BODY_SPEED_M_S * (take.times[here] - take.times[prev]))
    return [int(f) for f in here[(common.sum(axis=1) >= 3) & (least > allowed)]]


def _central_steps(take, pos, present, p, a, own):
    """pipeline.rs central_step: where the JUMP_SIDE_FRAMES + 1 frames either side of adjacent frames p, a
    hold the joint within JUMP_SIDE_MAX_S, its step is the two sides' mean positions' difference less the mean
    of their velocities over the time between the means (the same operations in the same order as there)."""
    k, t = JUMP_SIDE_FRAMES, take.times
    if a != p + 1 or p < k or a + k >= len(pos):
        return own
    if t[p] - t[p - k] > JUMP_SIDE_MAX_S or t[a + k] - t[a] > JUMP_SIDE_MAX_S:
        return own
    ok = present[p - k : a + k + 1].all(axis=0)

    def side(f0, f1):
        n = f1 - f0 + 1
        mean = pos[f0 : f1 + 1].sum(axis=0) * (1.0 / n)
        mean_t = t[f0 : f1 + 1].sum() / n
        v = (pos[f1] - pos[f0]) * (1.0 / (t[f1] - t[f0]))
        return mean, mean_t, v

    pb, tb, vb = side(p - k, p)
    pa, ta, va = side(a, a + k)
    step = (pa - pb) - ((vb + va) * 0.5) * (ta - tb)
    out = own.copy()
    out[ok] = step[ok]
    return out


def stretch_offsets(take, breaks):
    """The whole body's summed jump at each stretch's start, and per break whether the body moved as one
    (pipeline.rs stretch_offsets): each joint's step (less its own motion when the frames are adjacent, from
    both sides' velocities where the frames around allow), the per-axis median,
    rigid when the frames are adjacent and no joint lies more than RIGID_JUMP_SPREAD_M from it; otherwise the
    mean of the raw steps."""
    pos = take.positions[:, _break_joints(take)]
    present = np.isfinite(pos).all(axis=2)
    enough = present.sum(axis=1) >= 3
    acc = np.zeros(3)
    out, rigid = [acc.copy()], []
    for b in breaks:
        after = next((f for f in range(b, len(pos)) if enough[f]), None)
        before = next((f for f in range(b - 1, -1, -1) if enough[f]), None)
        one = False
        if after is not None and before is not None:
            both = present[after] & present[before]
            if both.any():
                raw = pos[after, both] - pos[before, both]
                own = raw.copy()
                dt0 = take.times[before] - take.times[before - 1] if before > 0 else 0.0
                if dt0 > 0 and after == before + 1:
                    seen = present[before - 1, both]
                    v = pos[before, both] - pos[before - 1, both]
                    gap = (take.times[after] - take.times[before]) / dt0
                    own[seen] = raw[seen] - v[seen] * gap
                own = _central_steps(take, pos[:, both], present[:, both], before, after, own)
                jump = np.median(own, axis=0)
                # Only a step between adjacent frames can be rigid (pipeline.rs: across a gap the joints' own
                # motion is in the steps).
                one = after == before + 1 and bool(
                    (np.linalg.norm(own - jump, axis=1) <= RIGID_JUMP_SPREAD_M).all()
                )
                acc = acc + (jump if one else raw.mean(axis=0))
        rigid.append(one)
        out.append(acc.copy())
    return out, rigid


def _bodies(rigid, n):
    """The stretches joined by rigid jumps into one body, as (first, last + 1) (pipeline.rs bodies)."""
    out, first = [], 0
    for k in range(n):
        if k + 1 < n and rigid[k]:
            continue
        out.append((first, k + 1))
        first = k + 1
    return out


def pooled_body(take, ranges, rigid, whole, model):
    """Per stretch (floor levels, per-joint noise, leg length) of the stretches one body is followed through
    (pipeline.rs pooled_body): each group joined by rigid jumps read from the re-levelled take; None alone."""
    s, filt, (normal, d), noise = whole
    out = []
    for first, end in _bodies(rigid, len(ranges)):
        lv = None
        if end - first > 1:
            sa, sb = s.frame_to_sample[ranges[first][0]], s.frame_to_sample[ranges[end - 1][1] - 1] + 1
            lv = []
            cols = with_gate_columns(model.names)
            features(
                s.times[sa:sb],
                filt[sa:sb],
                take.roles,
                normal,
                d,
                cols,
                model.clamp,
                levels_out=lv,
                tracking=s.tracking[sa:sb],
            )
            lv = (lv, noise[first], leg_length(filt[sa:sb], take.roles))
        out.extend([lv] * (end - first))
    return out


def _sub_take(take, a, b, positions=None):
    pos = take.positions if positions is None else positions
    return Take(take.times[a:b], pos[a:b], take.tracking[a:b], take.names, take.roles)


def _moved_back(s, ss, a, b, filt, o, out):
    """pipeline.rs moved_back: the stretch's filtered samples, moved back by its jump, into the re-levelled
    take's samples where both are made of the same rows."""
    w, v = s.frame_to_sample, ss.frame_to_sample
    fw = np.flatnonzero(np.r_[True, w[1:] != w[:-1]])
    cw = np.diff(np.r_[fw, len(w)])
    fs = np.flatnonzero(np.r_[True, v[1:] != v[:-1]]) + a
    cs = np.diff(np.r_[fs, b])
    k = np.flatnonzero((fw >= a) & (fw + cw <= b))
    j = v[fw[k] - a]
    own = (fs[j] == fw[k]) & (cs[j] == cw[k])
    out[k[own]] = filt[j[own]] - o


def stretch_planes(take, ranges, offsets, rigid, stages):
    """One floor for every stretch: fitted on the re-levelled take, moved with each stretch (pipeline.rs
    relevel, stretch_planes). Each stretch is filtered once, on its own with its body's noise levels, and the
    re-levelled take is those stretches moved back. Also returns the re-levelled take's samples, filtered
    joints, floor and per-stretch noise, and each stretch's samples and filtered, filled joints."""
    t0 = time.perf_counter()
    level = take.positions.copy()
    for (a, b), o in zip(ranges, offsets, strict=True):
        level[a:b] -= o  # NaN (missing) stays NaN
    s = make_samples(_sub_take(take, 0, len(take.times), level))
    noise = [None] * len(ranges)
    for first, end in _bodies(rigid, len(ranges)):
        if end - first > 1:
            sa, sb = s.frame_to_sample[ranges[first][0]], s.frame_to_sample[ranges[end - 1][1] - 1] + 1
            nz = noise_sigma(s.positions[sa:sb])
            noise[first:end] = [nz] * (end - first)
    whole = s.positions.copy()
    prepared = []
    for (a, b), o, nz in zip(ranges, offsets, noise, strict=True):
        ss = make_samples(_sub_take(take, a, b))
        filt = abf(ss, noise=nz)
        _moved_back(s, ss, a, b, filt, o, whole)
        prepared.append((ss, fill_missing(ss.times, filt)))
    t1 = time.perf_counter()
    whole = fill_missing(s.times, whole)
    normal, d = ground_plane(seen_feet(whole, s.tracking, take.roles), take.roles)
    stages["samples+filter+fill"] = stages.get("samples+filter+fill", 0.0) + t1 - t0
    stages["ground"] = stages.get("ground", 0.0) + time.perf_counter() - t1
    planes = [(normal, d - float(normal @ o)) for o in offsets]
    return planes, (s, whole, (normal, d), noise), prepared


def detect_stretch(take, model, plane, stages, pooled=None, prepared=None):
    """Labels and probabilities per frame of one stretch (or a take without breaks); stage seconds added.
    `prepared`, (samples, filtered and filled joints), from stretch_planes."""
    t = [time.perf_counter()]
    levels, noise, leg = (None, None, None) if pooled is None else pooled
    if prepared is None:
        s = make_samples(take)
        filt = abf(s, noise=noise)
        filt = fill_missing(s.times, filt)
    else:
        s, filt = prepared
    t.append(time.perf_counter())
    normal, d = ground_plane(seen_feet(filt, s.tracking, take.roles), take.roles) if plane is None else plane
    t.append(time.perf_counter())
    k = len(model.names)
    f = features(
        s.times,
        filt,
        take.roles,
        normal,
        d,
        with_gate_columns(model.names),
        model.clamp,
        levels,
        leg=leg,
        tracking=s.tracking,
    )
    t.append(time.perf_counter())
    n = len(s.times)
    h = model.decision(np.vstack([x[:, :k] for x in f]))
    p = sigmoid_predict(h, *model.platt)
    if model.gate is not None:
        p = np.where(
            np.concatenate([gate_height(x, model.names) for x in f]) > model.gate, np.minimum(p, 0.01), p
        )
    t.append(time.perf_counter())
    labels, probs = [], []
    pfs = [p[foot * n : (foot + 1) * n] for foot in range(2)]
    if model.smoothing and model.smoothing.get("kind") == "support":
        cols = with_gate_columns(model.names)
        toe = [x[:, cols.index("toe_height_rel")] for x in f]
        ankle = [x[:, cols.index("ankle_height_rel")] for x in f]
        pelvis = filt[:, take.roles["pelvis"]] @ normal + d
        e1, e2 = plane_axes(normal)
        pp = filt[:, take.roles["pelvis"]]
        along = np.stack([pp @ e1, pp @ e2], axis=1)
        leg_used = leg if leg is not None else leg_length(filt, take.roles)
        decided = support_decide(
            pfs,
            s.times,
            s.ends,
            toe,
            ankle,
            pelvis,
            model.smoothing,
            along=along,
            leg=leg_used,
            seen=~np.isnan(s.positions[:, take.roles["pelvis"]]).any(axis=1),
            toe_v=[x[:, cols.index("f9_toe_speed")] for x in f],
            ankle_v=[x[:, cols.index("f10_ankle_speed")] for x in f],
        )
    else:
        decided = [clean_spans(decide(pf, s.times, model.smoothing), s.times, s.ends) for pf in pfs]
    for foot in range(2):
        labels.append(decided[foot][s.frame_to_sample])
        probs.append(np.clip(pfs[foot], 0.0, 1.0)[s.frame_to_sample])
    t.append(time.perf_counter())
    for k, name in enumerate(["samples+filter+fill", "ground", "features", "scale+predict+platt", "cleanup"]):
        stages[name] = stages.get(name, 0.0) + t[k + 1] - t[k]
    return labels, probs, n


def detect(path, model, out_path, stages=None):
    """The whole pipeline on one file. `stages`, when a dict, receives per-stage seconds."""
    st = {}
    t0 = time.perf_counter()
    take = read_take(path)
    nf = len(take.times)
    breaks = track_breaks(take)
    st["read"] = time.perf_counter() - t0
    if breaks:
        ranges = list(zip([0, *breaks], [*breaks, nf], strict=True))
        offsets, rigid = stretch_offsets(take, breaks)
        planes, whole, prepared = stretch_planes(take, ranges, offsets, rigid, st)
        t2 = time.perf_counter()
        pooled = pooled_body(take, ranges, rigid, whole, model)
        st["ground"] += time.perf_counter() - t2
    else:
        ranges, planes, pooled, prepared = [(0, nf)], [None], [None], [None]
    labels, probs, n = [[], []], [[], []], 0
    for (a, b), plane, lv, pre in zip(ranges, planes, pooled, prepared, strict=True):
        sub = take if len(ranges) == 1 else _sub_take(take, a, b)
        lab, pr, m = detect_stretch(sub, model, plane, st, lv, pre)
        n += m
        for foot in range(2):
            labels[foot].append(lab[foot])
            probs[foot].append(pr[foot])
    labels = [np.concatenate(v) for v in labels]
    probs = [np.concatenate(v) for v in probs]
    t2 = time.perf_counter()
    write_detect_csv(out_path, take.times, labels, probs)
    st["write"] = time.perf_counter() - t2
    if stages is not None:
        order = ["read", "samples+filter+fill", "ground", "features", "scale+predict+platt", "cleanup"]
        stages.update({k: st.get(k, 0.0) for k in [*order, "write"]})
    return n


# -----------------------------------------------------------------------------------------------------------
# Training (like `footplant train --simulate 3`: the same takes, sample order, Cap(12000) subsample as
# src/detect/svm.rs DEFAULT_MAX_SAMPLES, nu, gamma)
# -----------------------------------------------------------------------------------------------------------


def read_labels(path, nf):
    with open(path) as f:
        header = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    li, ri = header.index("left"), header.index("right")
    if data.shape[0] != nf:
        raise ValueError(f"{path}: {data.shape[0]} label rows for {nf} frames")
    return data[:, li] > 0.5, data[:, ri] > 0.5


def subsample_cap(groups, cap):
    """src/detect/svm/subsample.rs `Subsample::Cap`: every m-th sample of each group, smallest m leaving at
    most `cap`."""
    n = len(groups)
    _, inv, sizes = np.unique(groups, return_inverse=True, return_counts=True)
    # Running index of each sample within its group.
    order = np.argsort(inv, kind="stable")
    rank = np.empty(n, dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    rank[order] = np.arange(n) - np.repeat(starts, sizes)
    m = max(-(-n // cap), 1)
    longest = sizes.max()
    while True:
        idx = np.flatnonzero(rank % m == 0)
        if len(idx) <= cap or m > longest:
            return idx
        m += 1


def grouped_folds(groups, folds):
    """src/detect/svm.rs `grouped_folds`: groups dealt largest first to the fold with the fewest samples."""
    g, sizes = np.unique(groups, return_counts=True)
    order = sorted(zip(g.tolist(), sizes.tolist(), strict=True), key=lambda x: (-x[1], x[0]))
    load = [0] * folds
    fold_of = {}
    for gi, s in order:
        f = min(range(folds), key=lambda k: (load[k], k))
        load[f] += s
        fold_of[gi] = f
    return np.array([fold_of[x] for x in groups.tolist()])


def sigmoid_train(dec, labels):
    """libsvm's Platt fit (Lin, Lin & Weng 2007), as libsvm-rs's `sigmoid_train`."""
    prior1 = float((labels > 0).sum())
    prior0 = float(len(labels) - prior1)
    hi, lo = (prior1 + 1.0) / (prior1 + 2.0), 1.0 / (prior0 + 2.0)
    t = np.where(labels > 0, hi, lo)
    a, b = 0.0, math.log((prior0 + 1.0) / (prior1 + 1.0))

    def fval(a, b):
        f = dec * a + b
        return float(
            np.where(f >= 0, t * f + np.log1p(np.exp(-f)), (t - 1.0) * f + np.log1p(np.exp(f))).sum()
        )

    fv = fval(a, b)
    for _ in range(100):
        f = dec * a + b
        e = np.exp(-np.abs(f))
        p = np.where(f >= 0, e / (1 + e), 1 / (1 + e))
        q = np.where(f >= 0, 1 / (1 + e), e / (1 + e))
        d2 = p * q
        h11 = 1e-12 + (dec * dec * d2).sum()
        h22 = 1e-12 + d2.sum()
        h21 = (dec * d2).sum()
        d1 = t - p
        g1, g2 = (dec * d1).sum(), d1.sum()
        if abs(g1) < 1e-5 and abs(g2) < 1e-5:
            break
        det = h11 * h22 - h21 * h21
        da = -(h22 * g1 - h21 * g2) / det
        db = -(-h21 * g1 + h11 * g2) / det
        gd = g1 * da + g2 * db
        step = 1.0
        while step >= 1e-10:
            na, nb = a + step * da, b + step * db
            nf = fval(na, nb)
            if nf < fv + 0.0001 * step * gd:
                a, b, fv = na, nb, nf
                break
            step /= 2.0
        if step < 1e-10:
            break
    return a, b


def fit_svc(X, y, nu, gamma):
    sc = StandardScaler().fit(X)
    svc = NuSVC(nu=nu, kernel="rbf", gamma=gamma, tol=1e-3, cache_size=200, shrinking=True)
    svc.fit(sc.transform(X), y)
    return sc, svc


def cmd_train(a):
    with open(a.model_json) as f:
        full = json.load(f)
    shipped = full["svm"]
    names = shipped["features"]
    unknown = [c for c in names if c not in COLUMNS]
    if unknown:
        sys.exit(f"{a.model_json}: features {unknown} are not implemented here")
    nu = shipped["nu"] if a.nu is None else a.nu
    gamma = shipped["gamma"] if a.gamma is None else a.gamma
    clamp = sink_clamp(full["feature_version"])
    with open(a.list) as f:
        items = [line.split() for line in f if line.strip()]
    subjects = sorted({it[2] for it in items})
    X, Y, G = [], [], []
    nframes = 0
    for take_path, label_path, subject in items:
        take = read_take(take_path)
        lab = read_labels(label_path, len(take.times))
        s, feats = analyse(take, with_gate_columns(names), clamp)
        first = np.unique(s.frame_to_sample, return_index=True)[1]  # a sample's label is its first frame's
        g = subjects.index(subject)
        for foot in range(2):
            X.append(feats[foot])
            Y.append(lab[foot][first])
            G.append(np.full(len(s.times), g))
        nframes += len(take.times)
    X, Y, G = np.vstack(X), np.concatenate(Y), np.concatenate(G)
    # footplant's height gate (when its model has one): the 99.5th percentile, over planted samples, of the
    # lower of toe and ankle height above their floor levels.
    low = gate_height(X, names)[Y]
    gate = float(np.quantile(low[np.isfinite(low)], 0.995)) if "height_gate_m" in full else None
    X = X[:, : len(names)]
    used = subsample_cap(G, a.cap)
    Xu, Yu, Gu = X[used], Y[used], G[used]
    t0 = time.perf_counter()
    # Platt on grouped out-of-fold decision values (3 folds, scaler refitted per fold), as footplant does.
    folds = min(3, len(np.unique(Gu)))
    fold = grouped_folds(Gu, folds)
    oof = np.zeros(len(Yu))
    for k in range(folds):
        tr, te = fold != k, fold == k
        sc, svc = fit_svc(Xu[tr], Yu[tr], nu, gamma)
        oof[te] = svc.decision_function(sc.transform(Xu[te]))
    cv_acc = float(((oof > 0) == Yu).mean())
    platt = sigmoid_train(oof, np.where(Yu, 1.0, -1.0))
    sc, svc = fit_svc(Xu, Yu, nu, gamma)
    secs = time.perf_counter() - t0
    model = SklearnModel(sc, svc, platt, names, gate, full.get("smoothing"), clamp)
    save_model(model, a.output)
    info = {
        "takes": len(items),
        "frames": nframes,
        "samples": int(len(Y)),
        "used": int(len(used)),
        "planted_share": float(Y.mean()),
        "features": len(names),
        "nu": nu,
        "gamma": gamma,
        "shipped_n_sv": shipped["n_sv"],
        "height_gate_m": gate,
        "shipped_height_gate_m": full.get("height_gate_m"),
        "n_sv": model.n_sv(),
        "grouped_cv_accuracy": cv_acc,
        "platt": platt,
        "train_seconds": secs,
    }
    print(json.dumps(info))


def cmd_detect(a):
    model = load_model(a.model)
    st = {}
    n = detect(a.take, model, a.output, st)
    if a.stages:
        tot = sum(st.values())
        for k, v in st.items():
            print(f"{k:22s} {1e3 * v:8.1f} ms  {100 * v / tot:5.1f}%")
        print(f"{'total':22s} {1e3 * tot:8.1f} ms  ({n} samples)")


def read_detect_csv(path):
    with open(path) as f:
        f.readline()
        d = np.loadtxt(f, delimiter=",", ndmin=2)
    return d  # frame, time, left, right, left_p, right_p


def agreement(a_path, b_path):
    a, b = read_detect_csv(a_path), read_detect_csv(b_path)
    if a.shape != b.shape:
        raise ValueError(f"{a_path} has {a.shape[0]} rows, {b_path} {b.shape[0]}")
    lab = a[:, 2:4] == b[:, 2:4]
    pd = np.abs(a[:, 4:6] - b[:, 4:6])
    return {
        "frames": int(a.shape[0]),
        "label_agreement": float(lab.mean()),
        "label_agreement_left": float(lab[:, 0].mean()),
        "label_agreement_right": float(lab[:, 1].mean()),
        "frames_both_feet_agree": float(lab.all(axis=1).mean()),
        "raw_p_side_agreement": float(((a[:, 4:6] > 0.5) == (b[:, 4:6] > 0.5)).mean()),
        "p_max_abs_diff": float(pd.max()),
        "p_mean_abs_diff": float(pd.mean()),
        "time_max_abs_diff": float(np.abs(a[:, 1] - b[:, 1]).max()),
    }


def cmd_check_shipped(a):
    model = ShippedModel(a.model_json)
    detect(a.take, model, a.output)
    print(json.dumps(agreement(a.footplant_csv, a.output)))


def _median(xs):
    return statistics.median(xs)


def cmd_bench(a):
    import threadpoolctl

    t0 = time.perf_counter()
    model = load_model(a.model)
    load_s = time.perf_counter() - t0
    fp_out = os.path.join(a.out_dir, "footplant_plants.csv")
    fp_dual_out = os.path.join(a.out_dir, "footplant_dual_plants.csv")
    py_out = os.path.join(a.out_dir, "sklearn_plants.csv")
    nframes = len(read_take(a.take).times)
    extra = ["--model", a.footplant_model] if a.footplant_model else []
    fp_cmd = [a.footplant, "detect", a.take, "-o", fp_out, "-q"] + extra
    fp_dual_cmd = [a.footplant, "detect", a.take, "-o", fp_dual_out, "-q", "--method", "dual"] + extra

    import resource

    cpu_of = {}

    def run_proc(cmd):
        # Wall time, and the child's CPU time (user + system, all its threads) from its rusage: on a shared
        # machine wall time carries the other sessions' load, CPU time much less.
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_of[id(cmd)] = cpu_of.get(id(cmd), []) + [r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime]
        return wall

    # One untimed warm-up of each (page cache, CPU frequency), then N alternating timed runs.
    run_proc(fp_cmd)
    run_proc(fp_dual_cmd)
    detect(a.take, model, py_out)
    cpu_of.clear()
    fp, fp_dual, py, py_cpu = [], [], [], []
    stage_runs = []
    for _ in range(a.runs):
        fp.append(run_proc(fp_cmd))
        st = {}
        c = time.process_time()
        t = time.perf_counter()
        detect(a.take, model, py_out, st)
        py.append(time.perf_counter() - t)
        py_cpu.append(time.process_time() - c)
        stage_runs.append(st)
        fp_dual.append(run_proc(fp_dual_cmd))
    fp_cpu, fp_dual_cpu = cpu_of[id(fp_cmd)], cpu_of[id(fp_dual_cmd)]
    stages = {k: _median([s[k] for s in stage_runs]) for k in stage_runs[0]}
    # Predict only: scaler + decision_function on this take's feature rows (both feet), then one foot.
    take = read_take(a.take)
    s, f = analyse(take, model.names, model.clamp)
    Xb = np.vstack(f)
    pred_both, pred_one, pred_dec = [], [], []
    for _ in range(a.runs):
        t = time.perf_counter()
        sigmoid_predict(model.decision(Xb), *model.platt)
        pred_both.append(time.perf_counter() - t)
        t = time.perf_counter()
        model.decision(f[0])
        pred_one.append(time.perf_counter() - t)
        Z = model.scaler.transform(Xb)
        t = time.perf_counter()
        model.svc.decision_function(Z)
        pred_dec.append(time.perf_counter() - t)

    # Start-up: a bare interpreter, and one that imports what this pipeline needs (median of 5 each).
    def startup(code):
        return _median([run_proc([sys.executable, "-c", code]) for _ in range(5)])

    bare = startup("pass")
    imports = startup("import numpy, sklearn.svm, sklearn.preprocessing")
    res = {
        "frames": nframes,
        "samples": int(len(s.times)),
        "runs": a.runs,
        "footplant_detect_s": fp,
        "footplant_detect_dual_s": fp_dual,
        "sklearn_pipeline_s": py,
        "median_footplant_s": _median(fp),
        "median_footplant_dual_s": _median(fp_dual),
        "median_sklearn_s": _median(py),
        "ratio": _median(py) / _median(fp),
        "footplant_detect_cpu_s": fp_cpu,
        "footplant_detect_dual_cpu_s": fp_dual_cpu,
        "sklearn_pipeline_cpu_s": py_cpu,
        "median_footplant_cpu_s": _median(fp_cpu),
        "median_footplant_dual_cpu_s": _median(fp_dual_cpu),
        "median_sklearn_cpu_s": _median(py_cpu),
        "cpu_ratio": _median(py_cpu) / _median(fp_cpu),
        "load_average": os.getloadavg(),
        "sklearn_stages_median_s": stages,
        "sklearn_predict_both_feet_s": _median(pred_both),
        "sklearn_predict_one_foot_s": _median(pred_one),
        "sklearn_decision_function_only_both_feet_s": _median(pred_dec),
        "sklearn_n_sv": model.n_sv(),
        "footplant_command": fp_cmd,
        "python_startup_s": bare,
        "python_startup_plus_imports_s": imports,
        "model_unpickle_s": load_s,
        "module_import_in_this_process_s": IMPORT_SECONDS,
        "threadpools": threadpoolctl.threadpool_info(),
        "env_OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
        "env_OPENBLAS_L2_SIZE": os.environ.get("OPENBLAS_L2_SIZE"),
        "reader": READER,
        "numpy": np.__version__,
        "sklearn": __import__("sklearn").__version__,
        "python": sys.version.split()[0],
        "agreement": agreement(fp_out, py_out),
    }
    with open(os.path.join(a.out_dir, "bench_results.json"), "w") as f:
        json.dump(res, f, indent=1)
    us = lambda s: 1e6 * s / nframes  # noqa: E731
    print(
        f"take: {a.take}, {nframes} frames ({res['samples']} samples); {a.runs} alternating runs each; "
        f"Python reads with {READER}"
    )
    for label, key in (
        ("footplant detect (whole process)", "median_footplant_s"),
        ("footplant detect --method dual (no SVM)", "median_footplant_dual_s"),
        ("sklearn pipeline (warm interpreter)", "median_sklearn_s"),
    ):
        print(f"  {label:44s} median {1e3 * res[key]:8.1f} ms  {us(res[key]):6.2f} us/frame")
    print(f"  ratio sklearn / footplant: {res['ratio']:.1f}x")
    print(
        "  CPU time (user + system, all threads), medians: footplant"
        f" {1e3 * res['median_footplant_cpu_s']:.1f} ms"
        f" (--method dual {1e3 * res['median_footplant_dual_cpu_s']:.1f} ms), sklearn pipeline"
        f" {1e3 * res['median_sklearn_cpu_s']:.1f} ms: ratio {res['cpu_ratio']:.1f}x"
        f" (load average {res['load_average'][0]:.1f})"
    )
    print("  sklearn stages (median):", ", ".join(f"{k} {v * 1e3:.1f} ms" for k, v in stages.items()))
    print(
        f"  sklearn predict only ({res['sklearn_n_sv']} SVs): both feet ({2 * res['samples']} rows) "
        f"{res['sklearn_predict_both_feet_s'] * 1e3:.1f} ms, decision_function alone "
        f"{res['sklearn_decision_function_only_both_feet_s'] * 1e3:.1f} ms, one foot "
        f"{res['sklearn_predict_one_foot_s'] * 1e3:.1f} ms"
    )
    print(
        f"  python start-up {bare * 1e3:.0f} ms, start-up + imports {imports * 1e3:.0f} ms, "
        f"model unpickle {load_s * 1e3:.1f} ms (all excluded from the sklearn time)"
    )
    ag = res["agreement"]
    print(
        f"  per-frame label agreement footplant vs sklearn: {100 * ag['label_agreement']:.2f}% "
        f"(left {100 * ag['label_agreement_left']:.2f}%, right {100 * ag['label_agreement_right']:.2f}%), "
        f"mean |p diff| {ag['p_mean_abs_diff']:.3f}"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("train", help="fit the sklearn model")
    t.add_argument("--list", required=True, help="text file: one 'take.csv labels.csv subject' a line")
    t.add_argument("--model-json", required=True, help="the footplant model: features, nu and gamma")
    t.add_argument("--nu", type=float, help="override the model's nu")
    t.add_argument("--gamma", type=float, help="override the model's gamma")
    t.add_argument("--cap", type=int, default=12000)  # src/detect/svm.rs DEFAULT_MAX_SAMPLES
    t.add_argument("-o", "--output", required=True)
    d = sub.add_parser("detect", help="run the pipeline on one take")
    d.add_argument("take")
    d.add_argument("--model", required=True)
    d.add_argument("-o", "--output", required=True)
    d.add_argument("--stages", action="store_true")
    c = sub.add_parser("check-shipped", help="this pipeline with the shipped model's SVs vs a footplant CSV")
    c.add_argument("take")
    c.add_argument("--model-json", required=True)
    c.add_argument("--footplant-csv", required=True)
    c.add_argument("-o", "--output", required=True)
    b = sub.add_parser("bench", help="alternating timed runs of footplant detect and this pipeline")
    b.add_argument("take")
    b.add_argument("--model", required=True)
    b.add_argument("--footplant", required=True)
    b.add_argument("--footplant-model", help="model file for footplant (default: its embedded model)")
    b.add_argument("--runs", type=int, default=7)
    b.add_argument("--out-dir", required=True)
    a = ap.parse_args()
    {"train": cmd_train, "detect": cmd_detect, "check-shipped": cmd_check_shipped, "bench": cmd_bench}[a.cmd](
        a
    )


if __name__ == "__main__":
    main()
