#!/usr/bin/env python3
"""Write the committed fuzz seeds (fuzz/seeds/<target>/): synthetic takes of someone stepping in place in each
layout, a trimmed copy of the default model (CMU-trained, so committable), and CMU excerpts of the committed
sample. Nothing here comes from research-only data; fuzz/seed_corpus.sh adds excerpts of ../shared/data at run
time into the (uncommitted) working corpora.

    python3 fuzz/make_seeds.py
"""

import json
import math
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SEEDS = HERE / "seeds"

V1 = [
    "HipCenter",
    "Spine",
    "ShoulderCenter",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
]
# Kinect v2 order: v1's 20 (SpineBase..FootRight) then SpineShoulder and the hand extras.
V2_EXTRA = ["SpineShoulder", "HandTipLeft", "ThumbLeft", "HandTipRight", "ThumbRight"]
AZURE = [
    "PELVIS",
    "SPINE_NAVEL",
    "SPINE_CHEST",
    "NECK",
    "CLAVICLE_LEFT",
    "SHOULDER_LEFT",
    "ELBOW_LEFT",
    "WRIST_LEFT",
    "HAND_LEFT",
    "HANDTIP_LEFT",
    "THUMB_LEFT",
    "CLAVICLE_RIGHT",
    "SHOULDER_RIGHT",
    "ELBOW_RIGHT",
    "WRIST_RIGHT",
    "HAND_RIGHT",
    "HANDTIP_RIGHT",
    "THUMB_RIGHT",
    "HIP_LEFT",
    "KNEE_LEFT",
    "ANKLE_LEFT",
    "FOOT_LEFT",
    "HIP_RIGHT",
    "KNEE_RIGHT",
    "ANKLE_RIGHT",
    "FOOT_RIGHT",
    "HEAD",
    "NOSE",
    "EYE_LEFT",
    "EAR_LEFT",
    "EYE_RIGHT",
    "EAR_RIGHT",
]

REST = [
    [0.0, 0.95, 2.5],
    [0.0, 1.15, 2.5],
    [0.0, 1.45, 2.5],
    [0.0, 1.65, 2.5],
    [0.18, 1.42, 2.5],
    [0.22, 1.15, 2.5],
    [0.24, 0.92, 2.5],
    [0.25, 0.85, 2.5],
    [-0.18, 1.42, 2.5],
    [-0.22, 1.15, 2.5],
    [-0.24, 0.92, 2.5],
    [-0.25, 0.85, 2.5],
    [0.09, 0.90, 2.5],
    [0.10, 0.50, 2.5],
    [0.10, 0.10, 2.5],
    [0.10, 0.05, 2.4],
    [-0.09, 0.90, 2.5],
    [-0.10, 0.50, 2.5],
    [-0.10, 0.10, 2.5],
    [-0.10, 0.05, 2.4],
]


def walk(frames):
    """Kinect v1 joints (metres, y up) stepping in place at 30 fps, one step a second per foot."""
    out = []
    for f in range(frames):
        s = math.sin(2 * math.pi * f / 30)
        lift = [0.1 * max(s, 0), 0.1 * max(-s, 0)]
        p = [list(q) for q in REST]
        for side, (knee, ankle, foot) in enumerate([(13, 14, 15), (17, 18, 19)]):
            p[knee][1] += 0.5 * lift[side]
            for j in (ankle, foot):
                p[j][1] += lift[side]
                p[j][2] -= 0.3 * lift[side]
        out.append(p)
    return out


def write(target, name, data):
    d = SEEDS / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode())


def csv_seeds():
    fr = walk(24)
    head = "Timestamp," + ",".join(f"{j}X,{j}Y,{j}Z" for j in V1)
    rows = [
        f"{5000 + f * 1000 / 30:.3f}," + ",".join(f"{v:.4f}" for q in p for v in q) for f, p in enumerate(fr)
    ]
    write("take_csv", "v1_walk.csv", head + "\n" + "\n".join(rows) + "\n")
    # States, floor clip plane, seconds clock, a trailing comma and a non-joint column.
    head2 = (
        "time,"
        + ",".join(f"{j}_x,{j}_y,{j}_z,{j}_state" for j in V1)
        + ",FloorClipPlaneX,FloorClipPlaneY,FloorClipPlaneZ,FloorClipPlaneW,Action,"
    )
    rows2 = []
    for f, p in enumerate(fr[:12]):
        cells = [f"{f / 30:.4f}"]
        for k, q in enumerate(p):
            st = "Tracked" if (f + k) % 7 else "Inferred"
            cells += [f"{v:.4f}" for v in q] + [st]
        cells += ["0", "1", "0", "0.0", "Walk", ""]
        rows2.append(",".join(cells))
    write("take_csv", "states_floor.csv", head2 + "\n" + "\n".join(rows2) + "\n")
    # UCalgary-style continuation headers (`Foot Left X, Y, Z`), lower body only, missing cells.
    legs = [
        ("Foot Left", 15),
        ("Ankle Left", 14),
        ("Knee Left", 13),
        ("Hip Left", 12),
        ("Foot Right", 19),
        ("Ankle Right", 18),
        ("Knee Right", 17),
        ("Hip Right", 16),
        ("Spine Base", 0),
    ]
    head3 = ",".join(f"{n} X, Y, Z" for n, _ in legs) + ", HipDX"
    rows3 = []
    for f, p in enumerate(fr[:12]):
        cells = []
        for _n, j in legs:
            cells += ["" if (f == 3 and j == 15) else f"{v:.4f}" for v in p[j]]
        rows3.append(",".join(cells) + ",0.2")
    write("take_csv", "synthetic_v2_geometric_layout.csv", head3 + "\n" + "\n".join(rows3) + "\n")
    # A track break (issue 18): 2.4 s of stepping in place, every joint 2 m to the side from frame 36 on, so
    # both stretches last over 1 s and share their floor levels across the rigid jump
    # (pipeline::pooled_levels).
    jump = walk(72)
    for p in jump[36:]:
        for q in p:
            q[0] += 2.0
    # The lower-body layout above keeps it under the fuzzer's 20 kB input limit.
    rows4 = [",".join(f"{v:.3f}" for _n, j in legs for v in p[j]) + ",0.2" for p in jump]
    write("take_csv", "jump_break.csv", head3 + "\n" + "\n".join(rows4) + "\n")
    # A short stretch of the same body (take::plausible::SHORT_STRETCH_S): 1.2 s in place, 0.6 s 2 m to the
    # side (a rigid jump between adjacent frames), then another body (mirrored: each joint steps otherwise).
    short = walk(72)
    for f, p in enumerate(short):
        for q in p:
            if 36 <= f < 54:
                q[0] += 2.0
            elif f >= 54:
                q[0] = -6.0 - q[0]
    rows5 = [",".join(f"{v:.3f}" for _n, j in legs for v in p[j]) + ",0.2" for p in short]
    write("take_csv", "short_stretch.csv", head3 + "\n" + "\n".join(rows5) + "\n")
    # As Windows tools write a take: Excel's `sep=;` first line, `;` with decimal commas and CRLF; Excel's
    # "Unicode Text" export (UTF-16LE with a byte-order mark, tabs, CRLF); big-endian UTF-16 without a mark.
    semi = [r.replace(",", ";").replace(".", ",") for r in rows[:12]]
    write(
        "take_csv",
        "excel_sep_semicolon_crlf.csv",
        "sep=;\r\n" + head.replace(",", ";") + "\r\n" + "\r\n".join(semi) + "\r\n",
    )
    tabbed = [head3.replace(",", "\t")] + [r.replace(",", "\t") for r in rows3]
    write(
        "take_csv", "unicode_text_utf16le.csv", ("\ufeff" + "\r\n".join(tabbed) + "\r\n").encode("utf-16-le")
    )
    write("take_csv", "utf16be_without_mark.csv", ("\n".join([head3] + rows3[:6]) + "\n").encode("utf-16-be"))


def text_seeds():
    fr = walk(16)
    lines = []
    for f, p in enumerate(fr):
        lines.append(" ".join([str(10 + 2 * f - (f == 5))] + [f"{v:.5f}" for q in p for v in q]))
    write("take_text", "synthetic_v1_frame_id_layout.txt", "\n".join(lines) + "\n")
    # Kinect v2 stream: frame, ms, 25 x (state x y z qx qy qz qw); an empty-frame line of 177 zeros.
    lines = ["0 10 " + " ".join(["0"] * 175)]
    for f, p in enumerate(fr[:10]):
        v2 = p + [p[2], p[7], p[7], p[11], p[11]]
        cells = [str(f + 1), f"{40 + f * 33.3:.1f}"]
        for k, q in enumerate(v2):
            st = 2 if (f + k) % 9 else 1
            cells += [str(st)] + [f"{v:.5f}" for v in q] + ["0", "0", "0", "1"]
        lines.append(" ".join(cells))
    write("take_text", "kinect_v2_stream.txt", "\n".join(lines) + "\n")
    # Excel's "Unicode Text" export saved as .txt: UTF-16LE, tabs, a header of joint columns (read as a CSV).
    head = "\t".join(f"{j}X\t{j}Y\t{j}Z" for j in V1)
    rows = ["\t".join(f"{v:.4f}" for q in p for v in q) for p in fr[:10]]
    write(
        "take_text",
        "unicode_text_utf16le.txt",
        ("\ufeff" + "\r\n".join([head] + rows) + "\r\n").encode("utf-16-le"),
    )


def azure_seeds():
    fr = walk(12)
    # Map the v1 skeleton onto the Azure joints by name (mm, y down as the SDK writes it).
    v1_of = {
        "PELVIS": 0,
        "SPINE_NAVEL": 1,
        "SPINE_CHEST": 1,
        "NECK": 2,
        "HEAD": 3,
        "NOSE": 3,
        "EYE_LEFT": 3,
        "EAR_LEFT": 3,
        "EYE_RIGHT": 3,
        "EAR_RIGHT": 3,
        "CLAVICLE_LEFT": 2,
        "SHOULDER_LEFT": 4,
        "ELBOW_LEFT": 5,
        "WRIST_LEFT": 6,
        "HAND_LEFT": 7,
        "HANDTIP_LEFT": 7,
        "THUMB_LEFT": 7,
        "CLAVICLE_RIGHT": 2,
        "SHOULDER_RIGHT": 8,
        "ELBOW_RIGHT": 9,
        "WRIST_RIGHT": 10,
        "HAND_RIGHT": 11,
        "HANDTIP_RIGHT": 11,
        "THUMB_RIGHT": 11,
        "HIP_LEFT": 12,
        "KNEE_LEFT": 13,
        "ANKLE_LEFT": 14,
        "FOOT_LEFT": 15,
        "HIP_RIGHT": 16,
        "KNEE_RIGHT": 17,
        "ANKLE_RIGHT": 18,
        "FOOT_RIGHT": 19,
    }
    frames = []
    for f, p in enumerate(fr):
        jp = [
            [
                round(1000 * p[v1_of[n]][0], 1),
                round(-1000 * p[v1_of[n]][1], 1),
                round(1000 * p[v1_of[n]][2], 1),
            ]
            for n in AZURE
        ]
        bodies = [] if f == 4 else [{"body_id": 1, "joint_positions": jp, "joint_confidence": [2] * 32}]
        frames.append(
            {
                "frame_id": f,
                "timestamp_usec": 1000000 + f * 33333,
                "num_bodies": len(bodies),
                "bodies": bodies,
            }
        )
    write(
        "take_azure",
        "azure.json",
        json.dumps({"joint_names": AZURE, "frames": frames}, separators=(",", ":")),
    )
    write("take_azure", "azure_no_names.json", json.dumps({"frames": frames[:5]}, separators=(",", ":")))


def bvh_excerpt(text, frames):
    """The hierarchy and the first `frames` frame lines, with a matching Frames: line."""
    head, motion = text.split("MOTION", 1)
    lines = motion.strip("\n").splitlines()
    body = "\n".join(lines[2 : 2 + frames])
    return f"{head}MOTION\nFrames: {frames}\n{lines[1].strip()}\n{body}\n"


def bvh_seeds():
    cmu = (ROOT / "data/sample/cmu_02_01_walk.bvh").read_text()
    write("take_bvh", "cmu_02_01_head.bvh", bvh_excerpt(cmu, 12))
    # A Bandai-like layout (synthetic): 6 channels on every joint, positions replacing the offsets, cm.
    joints = [
        ("Hips", None, (0, 93, 0)),
        ("UpperLeg_L", 0, (9, -5, 0)),
        ("LowerLeg_L", 1, (0, -42, 0)),
        ("Foot_L", 2, (0, -40, 0)),
        ("Toes_L", 3, (0, -5, 12)),
        ("UpperLeg_R", 0, (-9, -5, 0)),
        ("LowerLeg_R", 5, (0, -42, 0)),
        ("Foot_R", 6, (0, -40, 0)),
        ("Toes_R", 7, (0, -5, 12)),
    ]
    ch = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"

    def emit(i, depth):
        name, _, off = joints[i]
        pad = "  " * depth
        kw = "ROOT" if i == 0 else "JOINT"
        s = f"{pad}{kw} {name}\n{pad}{{\n{pad}  OFFSET {off[0]} {off[1]} {off[2]}\n{pad}  {ch}\n"
        kids = [k for k, j in enumerate(joints) if j[1] == i]
        for k in kids:
            s += emit(k, depth + 1)
        if not kids:
            s += f"{pad}  End Site\n{pad}  {{\n{pad}    OFFSET 0 0 5\n{pad}  }}\n"
        return s + f"{pad}}}\n"

    order = []

    def walk_order(i):
        order.append(i)
        for k, j in enumerate(joints):
            if j[1] == i:
                walk_order(k)

    walk_order(0)
    rows = []
    for f in range(12):
        t = 2 * math.pi * f / 30
        vals = []
        for i in order:
            off = joints[i][2]
            rx = -25 * max(math.sin(t), 0) if i == 1 else (-25 * max(-math.sin(t), 0) if i == 5 else 0)
            vals += [off[0] + (2 * math.sin(t) if i == 0 else 0), off[1], off[2], 0, round(rx, 3), 0]
        rows.append(" ".join(f"{v:g}" for v in vals))
    bvh = "HIERARCHY\n" + emit(0, 0) + "MOTION\nFrames: 12\nFrame Time: 0.0333333\n" + "\n".join(rows) + "\n"
    write("take_bvh", "six_channels.bvh", bvh)


def model_seeds():
    m = json.loads((ROOT / "models/default.json").read_text())
    # Keep 6 support vectors and 12 KNN points: the same schema, small enough to mutate quickly.
    svm = m["svm"]
    d = svm["dims"]
    svm["support_vectors"] = svm["support_vectors"][: 6 * d]
    svm["dual_coef"] = svm["dual_coef"][:3] + svm["dual_coef"][-3:]
    svm["n_sv"] = 6
    knn = m["knn"]
    knn["points"] = knn["points"][: 12 * knn["dims"]]
    knn["labels"] = knn["labels"][:12]
    pv = m["provenance"]
    m["provenance"] = dict(
        pv, command="footplant train (trimmed for fuzzing)", data=pv["data"][:1], metrics={}, how_measured=""
    )
    write("model", "small_model.json", json.dumps(m, separators=(",", ":")))
    no_classifiers = dict(m, knn=None, svm=None, default_method="dual")
    write("model", "thresholds_only.json", json.dumps(no_classifiers, separators=(",", ":")))


# MSR Action3D's file order by Kinect v1 name (src/take/msr_action3d.rs settles it).
MSR = [
    "ShoulderLeft", "ShoulderRight", "ShoulderCenter", "Spine", "HipLeft", "HipRight", "HipCenter",
    "ElbowLeft", "ElbowRight", "WristLeft", "WristRight", "HandLeft", "HandRight", "KneeLeft", "KneeRight",
    "AnkleLeft", "AnkleRight", "FootLeft", "FootRight", "Head",
]  # fmt: skip


def kinect_file_seeds():
    """NTU .skeleton (two bodies in some frames, none in one), MSR Action3D, MSRC-12, KinectReader CSV."""
    fr = walk(12)
    v2 = [p + [p[2], p[7], p[7], p[11], p[11]] for p in fr]
    lines = [str(len(v2))]
    for f, p in enumerate(v2):
        ids = [] if f == 4 else [72057594037931101, 72057594037931187] if f in (6, 7) else [72057594037931101]
        lines.append(str(len(ids)))
        for b, i in enumerate(ids):
            lines += [f"{i} 0 1 1 1 1 0 0.02764709 0.05745083 2", "25"]
            for k, q in enumerate(p):
                st = 2 if (f + k) % 9 else 1
                x, y, z = q[0] + b, q[1] - 0.9, q[2] + 1.2
                rest = "277.419 191.8218 1036.233 519.1677 -0.2059 0.0535 0.9692 -0.1239"
                lines.append(f"{x:.7f} {y:.7f} {z:.6f} {rest} {st}")
    write("take_ntu", "two_bodies.skeleton", "\n".join(lines) + "\n")
    lines = []
    for f, p in enumerate(fr):
        for k, name in enumerate(MSR):
            q = p[V1.index(name)]
            c = [1.0, 0.0, 0.43][(f + k) % 3]
            lines.append(f"{q[0]:.6f} {q[1] - 1.0:.6f} {q[2]:.6f} {c:.6f}")
    write("take_msr_action3d", "synthetic_skeleton3D.txt", "\n".join(lines) + "\n")
    lines = []
    for f, p in enumerate(fr):
        cells = [str(642926216 + 33165 * f)]
        for q in p:
            cells += ["0"] * 4 if f < 2 else [f"{v:.6f}" for v in q] + ["1.000000"]
        lines.append(" ".join(cells))
    write("take_msrc12", "P1_synthetic.csv", "\n".join(lines) + "\n")
    lines = []
    for f, p in enumerate(v2):
        cells = [str(31867373716 + 330010 * f)]
        for k, q in enumerate(p):
            cells += [f"{v:.6g}" for v in q] + [str(2 if (f + k) % 9 else 1)]
        lines.append(",".join(cells) + ",")
    write("take_kinect_v2_csv", "kinectreader_synthetic.csv", "\r\n".join(lines) + "\r\n")


if __name__ == "__main__":
    kinect_file_seeds()
    csv_seeds()
    text_seeds()
    azure_seeds()
    bvh_seeds()
    model_seeds()
    for p in sorted(SEEDS.rglob("*")):
        if p.is_file():
            print(p.relative_to(HERE), p.stat().st_size)
