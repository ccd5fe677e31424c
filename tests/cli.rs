//! The `footplant` binary end to end: a corpus of malformed inputs (each must fail with exit status 2, one
//! line on stderr naming the file, and no output left behind), the success paths of every subcommand, and,
//! where `../shared/data` exists, one real file of each layout.
//!
//! Every input is written by the test itself into a fresh temporary directory.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

mod common;
use common::*;

/// Deterministic xorshift64* stream (no `rand` dependency).
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [-1, 1).
    fn sym(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| (self.next_u64() >> 56) as u8).collect()
    }
}

// ---------------------------------------------------------------------------------------------------------
// Synthetic takes

/// Joint positions of a standing adult (metres, Kinect camera space: y up, 2.5 m from the sensor).
fn rest_pose() -> [[f64; 3]; 20] {
    [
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
}

const PERIOD: f64 = 30.0;

/// Foot lift (metres) of the left and right foot at frame `f` when walking in place: each foot is up for half
/// a 1 s cycle, 10 cm at the peak, and flat on the floor for the other half.
fn lifts(f: usize, phase: f64) -> [f64; 2] {
    let s = (2.0 * std::f64::consts::PI * f as f64 / PERIOD + phase).sin();
    [0.10 * s.max(0.0), 0.10 * (-s).max(0.0)]
}

/// Walking in place at 30 fps with 1 mm of jitter.
fn walk_frames(frames: usize, phase: f64, seed: u64) -> Vec<[[f64; 3]; 20]> {
    let mut rng = Rng(seed);
    (0..frames)
        .map(|f| {
            let mut p = rest_pose();
            let l = lifts(f, phase);
            for (side, knee, ankle, foot) in [(0, 13, 14, 15), (1, 17, 18, 19)] {
                p[knee][1] += 0.5 * l[side];
                p[knee][2] -= 0.5 * l[side];
                for j in [ankle, foot] {
                    p[j][1] += l[side];
                    p[j][2] -= 0.3 * l[side];
                }
            }
            for q in p.iter_mut() {
                for v in q.iter_mut() {
                    *v += 0.001 * rng.sym();
                }
            }
            p
        })
        .collect()
}

fn v1_header() -> String {
    let mut h = String::from("Timestamp");
    for j in V1 {
        h.push_str(&format!(",{j}X,{j}Y,{j}Z"));
    }
    h
}

/// Timestamps in ms (Kinect's sensor clock does not start at 0).
fn stamp(f: usize) -> f64 {
    5000.0 + f as f64 * 1000.0 / 30.0
}

fn v1_csv(frames: &[[[f64; 3]; 20]]) -> String {
    let mut s = v1_header() + "\n";
    for (f, p) in frames.iter().enumerate() {
        s.push_str(&format!("{:.3}", stamp(f)));
        for q in p {
            s.push_str(&format!(",{:.5},{:.5},{:.5}", q[0], q[1], q[2]));
        }
        s.push('\n');
    }
    s
}

/// A rows-of-cells CSV with the v1 header whose every joint cell is `cell` (Timestamp kept valid).
fn v1_csv_filled(frames: usize, cell: &str) -> String {
    let mut s = v1_header() + "\n";
    for f in 0..frames {
        s.push_str(&format!("{:.3}", stamp(f)));
        for _ in 0..60 {
            s.push(',');
            s.push_str(cell);
        }
        s.push('\n');
    }
    s
}

/// A small BVH (cm, y up, Mixamo-style leg names) of someone stepping in place: the hips sway and each thigh
/// swings forward in turn.
fn small_bvh(frames: usize) -> String {
    let mut s = String::from(
        "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
    );
    for (side, x) in [("Left", 9.0), ("Right", -9.0)] {
        s.push_str(&format!(
            "  JOINT {side}UpLeg\n  {{\n    OFFSET {x} -5 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT {side}Leg\n    {{\n      OFFSET 0 -42 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n      JOINT {side}Foot\n      {{\n        OFFSET 0 -40 0\n        CHANNELS 3 Zrotation Xrotation Yrotation\n        JOINT {side}ToeBase\n        {{\n          OFFSET 0 -5 12\n          CHANNELS 3 Zrotation Xrotation Yrotation\n          End Site\n          {{\n            OFFSET 0 0 5\n          }}\n        }}\n      }}\n    }}\n  }}\n"
        ));
    }
    s.push_str(&format!(
        "}}\nMOTION\nFrames: {frames}\nFrame Time: 0.0333333\n"
    ));
    for f in 0..frames {
        let t = 2.0 * std::f64::consts::PI * f as f64 / PERIOD;
        let (l, r) = (-25.0 * t.sin().max(0.0), -25.0 * (-t.sin()).max(0.0));
        // Hips: 6 values; then per leg joint (UpLeg, Leg, Foot, ToeBase) Z X Y rotations, left leg first.
        s.push_str(&format!(
            "{:.3} 92 0 0 0 0  0 {l:.3} 0  0 {:.3} 0  0 0 0  0 0 0  0 {r:.3} 0  0 {:.3} 0  0 0 0  0 0 0\n",
            2.0 * t.sin(),
            -l,
            -r
        ));
    }
    s
}

// ---------------------------------------------------------------------------------------------------------
// Failure contract

/// `footplant detect INPUT -o out/OUT.csv [extra]` must exit 2 with one stderr line that mentions `mention`
/// (the offending file's name), and leave the output directory empty (no OUT.csv, no temporary file).
fn assert_rejected(input: &Path, out_dir: &Path, extra: &[&str], mention: &str) -> String {
    let out = out_dir.join("OUT.csv");
    let mut args: Vec<&OsStr> = vec![OsStr::new("detect"), input.as_os_str(), OsStr::new("-o")];
    args.push(out.as_os_str());
    args.extend(extra.iter().map(OsStr::new));
    let o = run(&args);
    let err = stderr(&o);
    let what = input.file_name().unwrap().to_string_lossy();
    assert_eq!(o.status.code(), Some(2), "{what}: stderr: {err}");
    let t = err.trim();
    assert!(!t.is_empty(), "{what}: empty stderr");
    assert_eq!(t.lines().count(), 1, "{what}: not one line: {err}");
    assert!(
        t.contains(mention),
        "{what}: the message does not name {mention}: {t}"
    );
    assert!(!t.contains("panicked"), "{what}: {t}");
    assert!(!out.exists(), "{what}: OUT.csv was written");
    assert!(
        files_in(out_dir).is_empty(),
        "{what}: files left in the output directory: {:?}",
        files_in(out_dir)
    );
    assert!(o.stdout.is_empty(), "{what}: stdout: {:?}", o.stdout);
    t.to_string()
}

fn reject_take(name: &str, contents: impl AsRef<[u8]>) -> String {
    let (d, out) = workdir();
    let p = write(d.path(), name, contents);
    assert_rejected(&p, &out, &[], name)
}

#[test]
fn rejects_empty_csv() {
    let e = reject_take("empty.csv", "");
    assert!(e.contains("empty"), "{e}");
}

#[test]
fn rejects_header_only() {
    let e = reject_take("header_only.csv", v1_header() + "\n");
    assert!(e.contains("no frames"), "{e}");
}

#[test]
fn rejects_ragged_rows() {
    let mut csv = v1_csv(&walk_frames(10, 0.0, 1));
    csv.push_str("5500.0,0.1,0.2,2.5\n");
    let e = reject_take("ragged.csv", csv);
    // The offending row is the 12th line (header + 10 rows + this one).
    assert!(e.contains("ragged") && e.contains("line 12"), "{e}");
}

#[test]
fn rejects_text_in_number_fields() {
    let csv = v1_csv(&walk_frames(10, 0.0, 2));
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let mut cells: Vec<&str> = lines[4].split(',').collect();
    cells[47] = "left-foot"; // FootLeftY
    lines[4] = cells.join(",");
    let e = reject_take("text.csv", lines.join("\n") + "\n");
    assert!(
        e.contains("left-foot") && e.contains("line 5") && e.contains("FootLeftY"),
        "{e}"
    );
}

#[test]
fn rejects_nan_everywhere() {
    let e = reject_take("nan.csv", v1_csv_filled(20, "NaN"));
    assert!(e.contains("no frame has a tracked foot"), "{e}");
}

#[test]
fn rejects_all_joints_zero() {
    let e = reject_take("zeros.csv", v1_csv_filled(20, "0"));
    assert!(e.contains("no frame has a tracked foot"), "{e}");
}

#[test]
fn rejects_all_joints_untracked() {
    // Valid coordinates, but a state column says every joint is not tracked.
    let frames = walk_frames(20, 0.0, 3);
    let mut s = v1_header();
    for j in V1 {
        s.push_str(&format!(",{j}State"));
    }
    s.push('\n');
    for (f, p) in frames.iter().enumerate() {
        s.push_str(&format!("{:.3}", stamp(f)));
        for q in p {
            s.push_str(&format!(",{},{},{}", q[0], q[1], q[2]));
        }
        s.push_str(&",NotTracked".repeat(20));
        s.push('\n');
    }
    let e = reject_take("untracked.csv", s);
    assert!(e.contains("no frame has a tracked foot"), "{e}");
}

#[test]
fn rejects_take_without_foot_joints() {
    let mut s = String::from("Timestamp,HeadX,HeadY,HeadZ\n");
    for f in 0..30 {
        s.push_str(&format!("{:.3},0.01,1.65,2.5\n", stamp(f)));
    }
    let e = reject_take("head_only.csv", s);
    assert!(e.contains("left_ankle") && e.contains("--joint-map"), "{e}");
}

#[test]
fn rejects_one_frame() {
    let e = reject_take("one_frame.csv", v1_csv(&walk_frames(1, 0.0, 4)));
    assert!(e.contains("1 frame"), "{e}");
}

#[test]
fn rejects_non_monotonic_times() {
    let csv = v1_csv(&walk_frames(20, 0.0, 5));
    let mut lines: Vec<&str> = csv.lines().collect();
    lines.swap(8, 9);
    let e = reject_take("backwards.csv", lines.join("\n") + "\n");
    assert!(e.contains("backwards") && e.contains("line 10"), "{e}");
}

#[test]
fn rejects_huge_coordinates() {
    let e = reject_take("huge.csv", v1_csv_filled(20, "1e30"));
    assert!(e.contains("implausible"), "{e}");
    // One absurd joint among plausible ones is caught as well.
    let csv = v1_csv(&walk_frames(20, 0.0, 6));
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let mut cells: Vec<&str> = lines[3].split(',').collect();
    cells[1] = "1e30";
    lines[3] = cells.join(",");
    let e = reject_take("one_huge.csv", lines.join("\n") + "\n");
    assert!(e.contains("implausible") && e.contains("line 4"), "{e}");
}

#[test]
fn rejects_random_bytes_for_every_extension() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for ext in ["bvh", "csv", "txt", "json", "skeleton"] {
        for k in 0..3 {
            let n = format!("random{k}.{ext}");
            reject_take(&n, rng.bytes(256 + 700 * k));
        }
    }
}

#[test]
fn rejects_truncated_bvh() {
    let bvh = small_bvh(40);
    let motion = bvh.find("MOTION").unwrap();
    // Mid-line inside the frame data: a short frame line.
    let mid = motion + (bvh.len() - motion) / 2;
    let e = reject_take("cut_mid_line.bvh", &bvh[..mid]);
    assert!(
        e.contains("values on a frame line") || e.contains("truncated"),
        "{e}"
    );
    // At a line boundary: fewer frame lines than "Frames:" says.
    let cut = bvh[..mid].rfind('\n').unwrap() + 1;
    let e = reject_take("cut_at_line.bvh", &bvh[..cut]);
    assert!(e.contains("truncated MOTION"), "{e}");
    // Inside the MOTION header.
    let e = reject_take("cut_header.bvh", &bvh[..motion + 12]);
    assert!(e.contains("MOTION") || e.contains("Frame"), "{e}");
}

#[test]
fn rejects_bvh_with_wrong_channel_counts() {
    let bvh = small_bvh(20);
    // The CHANNELS line announces fewer names than it lists.
    let fewer = bvh.replacen("CHANNELS 3 Zrotation", "CHANNELS 2 Zrotation", 1);
    let e = reject_take("fewer_channels.bvh", fewer);
    assert!(e.contains("line"), "{e}");
    // ... or more than it lists.
    let more = bvh.replacen("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation", 1);
    let e = reject_take("more_channels.bvh", more);
    assert!(e.contains("channel"), "{e}");
    // Frame lines one value short of the hierarchy's 30 channels.
    let mut lines: Vec<String> = bvh.lines().map(str::to_string).collect();
    let last = lines.len() - 1;
    let cut = lines[last].rfind(' ').unwrap();
    lines[last].truncate(cut);
    let e = reject_take("short_frame.bvh", lines.join("\n") + "\n");
    assert!(e.contains("29 values") && e.contains("30 channels"), "{e}");
}

#[test]
fn rejects_bvh_without_motion() {
    let bvh = small_bvh(20);
    let e = reject_take("no_motion.bvh", &bvh[..bvh.find("MOTION").unwrap()]);
    assert!(e.contains("MOTION"), "{e}");
}

#[test]
fn rejects_absurdly_nested_bvh() {
    // Regression: the recursive hierarchy parser used to overflow the stack (abort) on deep nesting.
    let deep = format!(
        "HIERARCHY\nROOT a\n{{\nOFFSET 0 0 0\n{}{}MOTION\nFrames: 1\nFrame Time: 0.1\n0\n",
        "JOINT a\n{\nOFFSET 0 0 0\n".repeat(50_000),
        "}\n".repeat(50_001)
    );
    let e = reject_take("deep.bvh", deep);
    assert!(e.contains("nested"), "{e}");
}

#[test]
fn rejects_broken_json() {
    let e = reject_take(
        "broken.json",
        r#"{"frames": [{"timestamp_usec": 0, "bodies": [{"body_id": 1, "joint_positions": [[1, 2"#,
    );
    assert!(e.contains("JSON"), "{e}");
    let e = reject_take("not_azure.json", r#"{"frames": 3}"#);
    assert!(e.contains("frames"), "{e}");
}

#[test]
fn rejects_unknown_extension() {
    let e = reject_take(
        "garbage.xyz",
        b"\x00\x01 this is not a take \xff\xfe\n1 2 3\n",
    );
    assert!(e.contains("unknown take format"), "{e}");
}

#[test]
fn rejects_corrupt_models() {
    let (d, out) = workdir();
    let take = write(d.path(), "walk.csv", v1_csv(&walk_frames(60, 0.0, 7)));
    let model = footplant::model::DEFAULT_MODEL_JSON;
    let trunc = write(d.path(), "truncated_model.json", &model[..model.len() / 2]);
    let e = assert_rejected(
        &take,
        &out,
        &["--model", trunc.to_str().unwrap()],
        "truncated_model.json",
    );
    assert!(e.contains("corrupt or truncated"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(model).unwrap();
    v["version"] = serde_json::json!(99);
    let v99 = write(d.path(), "model_v99.json", v.to_string());
    let e = assert_rejected(
        &take,
        &out,
        &["--model", v99.to_str().unwrap()],
        "model_v99.json",
    );
    assert!(e.contains("version 99"), "{e}");

    let other = write(
        d.path(),
        "other.json",
        r#"{"format": "something-else", "version": 1}"#,
    );
    let e = assert_rejected(
        &take,
        &out,
        &["--model", other.to_str().unwrap()],
        "other.json",
    );
    assert!(e.contains("not a footplant model"), "{e}");
}

// ---------------------------------------------------------------------------------------------------------
// The malformed-input table (docs/reliability.md): every case with the exact line it must print, through both
// `detect` and `lock`.

/// One malformed input. `expect` is the whole stderr line with `{take}` standing for the take's path and
/// `{model}` for the model's (when `model` is given, it is passed with --model).
struct Case {
    name: &'static str,
    contents: Vec<u8>,
    model: Option<Vec<u8>>,
    expect: String,
}

fn case(name: &'static str, contents: impl Into<Vec<u8>>, expect: &'static str) -> Case {
    Case {
        name,
        contents: contents.into(),
        model: None,
        expect: expect.to_string(),
    }
}

/// A v1 CSV of `n` walking frames with the cell at (data row `row`, column `col`) replaced.
fn v1_csv_with(n: usize, seed: u64, edits: &[(usize, usize, &str)]) -> String {
    let csv = v1_csv(&walk_frames(n, 0.0, seed));
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    for (row, col, v) in edits {
        let mut cells: Vec<String> = lines[row + 1].split(',').map(str::to_string).collect();
        cells[*col] = v.to_string();
        lines[row + 1] = cells.join(",");
    }
    lines.join("\n") + "\n"
}

/// A v1 CSV whose timestamps are given (ms).
fn v1_csv_times(times: &[f64], seed: u64) -> String {
    let frames = walk_frames(times.len(), 0.0, seed);
    let csv = v1_csv(&frames);
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    for (f, t) in times.iter().enumerate() {
        let rest = lines[f + 1].split_once(',').unwrap().1.to_string();
        lines[f + 1] = format!("{t:.3},{rest}");
    }
    lines.join("\n") + "\n"
}

/// Kinect v2's 25 joints from the v1 walk: v1's 20 (SpineBase..FootRight) then SpineShoulder and the hands
/// again for the hand tips and thumbs.
fn v2_frames(frames: usize, seed: u64) -> Vec<Vec<[f64; 3]>> {
    walk_frames(frames, 0.0, seed)
        .into_iter()
        .map(|p| {
            let mut v = p.to_vec();
            v.extend([p[2], p[7], p[7], p[11], p[11]]);
            v
        })
        .collect()
}

/// An NTU RGB+D `.skeleton` of `frames` frames, one body (id 72057594037931101) in each.
fn ntu_file(frames: usize) -> String {
    let mut s = format!("{frames}\n");
    for p in v2_frames(frames, 31) {
        s.push_str("1\n72057594037931101 0 1 1 1 1 0 0.02764709 0.05745083 2\n25\n");
        for q in p {
            s.push_str(&format!(
                "{:.7} {:.7} {:.6} 277.419 191.8218 1036.233 519.1677 -0.2059 0.0535 0.9692 -0.1239 2\n",
                q[0], q[1], q[2]
            ));
        }
    }
    s
}

/// An MSR Action3D `_skeleton3D.txt`: 20 lines of `x y z c` a frame in the reader's joint order.
fn msr_file(frames: usize) -> String {
    let order: Vec<usize> = footplant::take::msr_action3d::JOINTS
        .iter()
        .map(|n| V1.iter().position(|v| v == n).unwrap())
        .collect();
    let mut s = String::new();
    for p in walk_frames(frames, 0.0, 32) {
        for j in &order {
            let q = p[*j];
            s.push_str(&format!(
                "{:.6} {:.6} {:.6} 1.000000\n",
                q[0],
                q[1] - 1.0,
                q[2]
            ));
        }
    }
    s
}

/// MSRC-12 (`msrc = true`: spaces, µs, 20 joints) or KinectReader (commas, 100 ns ticks, 25 joints, trailing
/// comma) rows.
fn kinect_rows(frames: usize, msrc: bool) -> String {
    let rows: Vec<Vec<[f64; 3]>> = if msrc {
        walk_frames(frames, 0.0, 33)
            .into_iter()
            .map(|p| p.to_vec())
            .collect()
    } else {
        v2_frames(frames, 34)
    };
    let (sep, tick, state, end) = if msrc {
        (" ", 33_165, "1.000000", "")
    } else {
        (",", 330_010, "2", ",")
    };
    let mut s = String::new();
    for (f, p) in rows.iter().enumerate() {
        s.push_str(&(642_926_216 + tick * f as u64).to_string());
        for q in p {
            s.push_str(&format!(
                "{sep}{:.6}{sep}{:.6}{sep}{:.6}{sep}{state}",
                q[0], q[1], q[2]
            ));
        }
        s.push_str(end);
        s.push('\n');
    }
    s
}

/// `text` with its (1-based) line `n` replaced by `f(line)`.
fn edit_line(text: &str, n: usize, f: impl Fn(&str) -> String) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == n { f(l) } else { l.to_string() } + "\n")
        .collect()
}

/// The first `n` lines of `text`.
fn first_lines(text: &str, n: usize) -> String {
    text.lines().take(n).map(|l| format!("{l}\n")).collect()
}

/// The malformed cases of the downloaded Kinect layouts (issue 21): truncated frames, counts that lie, joint
/// counts other than the layout's, non-numeric fields.
fn kinect_layout_cases() -> Vec<Case> {
    let ntu = ntu_file(3);
    let msr = msr_file(3);
    let msrc = kinect_rows(6, true);
    let kr = kinect_rows(6, false);
    vec![
        // 3 frames of 28 lines; cut inside frame 3's joints.
        case("ntu_truncated.skeleton", first_lines(&ntu, 70), "{take}, line 71: the file ends in frame 3 of the 3 its first line announces, where a joint line was expected; is it truncated?"),
        case("ntu_body_count_lies.skeleton", edit_line(&ntu, 2, |_| "2".into()), "{take}, line 30: 1 fields where body 2 of frame 1's info line has 10 (bodyID clippedEdges ... trackingState); does the body count on line 2 (2) lie?"),
        case("ntu_body_count_short.skeleton", edit_line(&ntu, 30, |_| "0".into()), "{take}, line 31: 10 fields where frame 3's body count (one whole number) was expected; does the body count on line 30 (0) lie?"),
        case("ntu_frame_count_lies.skeleton", edit_line(&ntu, 1, |_| "2".into()), "{take}, line 58: more lines after the 2 frames the first line announces; does the frame count on line 1 lie?"),
        case("ntu_20_joints.skeleton", edit_line(&ntu, 4, |_| "20".into()), "{take}, line 4: joint count 20 where NTU RGB+D bodies have 25 (Kinect v2)"),
        case("ntu_short_joint_line.skeleton", edit_line(&ntu, 9, |l| l.rsplit_once(' ').unwrap().0.to_string()), "{take}, line 9: 11 fields where an NTU joint line has 12 (x y z depthX depthY colorX colorY orientW orientX orientY orientZ trackingState)"),
        case("ntu_not_a_number.skeleton", edit_line(&ntu, 6, |l| { let mut t: Vec<&str> = l.split(' ').collect(); t[1] = "abc"; t.join(" ") }), "{take}, line 6, column field 2: not a number: 'abc'"),
        case("ntu_float_body_id.skeleton", edit_line(&ntu, 3, |l| l.replacen("72057594037931101", "7.2e16", 1)), "{take}, line 3, column field 1: the body ID must be a whole number (a 64-bit tracking id), got '7.2e16'"),
        case("msr_truncated_skeleton3D.txt", first_lines(&msr, 50), "{take}, line 50: the file ends inside frame 3 after 10 of its 20 joint lines; is it truncated?"),
        case("msr_five_fields_skeleton3D.txt", edit_line(&msr, 23, |l| format!("{l} 0.5")), "{take}, line 23: 5 fields where an MSR Action3D line has 4 (x y z confidence)"),
        case("msr_not_a_number_skeleton3D.txt", edit_line(&msr, 7, |l| l.replacen(' ', " x", 1)), "{take}, line 7, column field 2: not a number: 'x-0.049299'"),
        case("msr_text_skeleton3D.txt", edit_line(&msr, 7, |l| { let t: Vec<&str> = l.split(' ').collect(); format!("{} {} n/a {}", t[0], t[1], t[3]) }), "{take}, line 7, column field 3: not a number: 'n/a'"),
        case("msr_confidence_skeleton3D.txt", edit_line(&msr, 12, |l| l.replace(" 1.000000", " 3.5")), "{take}, line 12, column field 4: confidence 3.5 outside 0..1"),
        case("msrc12_truncated.csv", msrc[..msrc.len() - 300].to_string(), "{take}, line 6: 49 fields where the MSRC-12 layout has 81 (time + 20 joints x (x y z state)); a truncated or foreign row?"),
        case("msrc12_not_a_number.csv", edit_line(&msrc, 3, |l| l.replacen(" 1.000000", " yes", 2).replacen(" yes", " 1.000000", 1)), "{take}, line 3, column field 9: not a number: 'yes'"),
        case("msrc12_state.csv", edit_line(&msrc, 4, |l| l.replacen(" 1.000000", " 2.5", 1)), "{take}, line 4, column field 5: tracking state 2.5 (expected 0 or 1)"),
        case("kinectreader_truncated.csv", kr[..kr.len() - 500].to_string(), "{take}, line 6: 34 fields where the KinectReader layout has 101 (time + 25 joints x (x y z state)); a truncated or foreign row?"),
        case("kinectreader_20_joints.csv", edit_line(&kr, 2, |l| l.split(',').take(81).collect::<Vec<_>>().join(",") + ","), "{take}, line 2: 81 fields where the KinectReader layout has 101 (time + 25 joints x (x y z state)); a truncated or foreign row?"),
        case("kinectreader_not_a_number.csv", edit_line(&kr, 5, |l| l.replacen(",2,", ",two,", 1)), "{take}, line 5, column field 5: not a number: 'two'"),
        case("kinectreader_state.csv", edit_line(&kr, 5, |l| l.replacen(",2,", ",7,", 1)), "{take}, line 5, column field 5: tracking state 7 (expected 0, 1 or 2)"),
    ]
}

fn malformed_cases() -> Vec<Case> {
    let walk = v1_csv(&walk_frames(20, 0.0, 21));
    let bvh = small_bvh(20);
    let motion = bvh.find("MOTION").unwrap();
    let mut cases = vec![
        case("empty.csv", "", "{take}: empty file: no header and no frames"),
        case("blank_lines.csv", "\n \n\n", "{take}: empty file: no header and no frames"),
        case("header_only.csv", v1_header() + "\n", "{take}, line 1: header only: the file has no frames"),
        case("ragged.csv", walk.clone() + "5700.0,0.1,0.2,2.5\n", "{take}, line 22: ragged row: 4 fields where the header has 61"),
        case("text_in_number.csv", v1_csv_with(20, 22, &[(3, 47, "left-foot")]), "{take}, line 5, column FootLeftY: not a number: 'left-foot'"),
        case("nan_everywhere.csv", v1_csv_filled(20, "NaN"), "{take}: no frame has a tracked foot or ankle joint (all missing, zero or NaN)"),
        case("quoted_decimal_comma.csv", v1_csv_with(20, 22, &[(3, 47, "\"0,25\"")]), "{take}, line 5, column FootLeftY: not a number: '0,25' (a comma inside a number in a comma-separated file: save it with ';' or tabs between the fields if the comma is a decimal comma, or without thousands separators)"),
        case("inf.csv", v1_csv_with(20, 23, &[(4, 46, "inf")]), "{take}, line 6, frame 4, column FootLeft: infinite coordinate"),
        case("neg_infinity.csv", v1_csv_with(20, 23, &[(7, 2, "-Infinity")]), "{take}, line 9, frame 7, column HipCenter: infinite coordinate"),
        case("zeros.csv", v1_csv_filled(20, "0"), "{take}: no frame has a tracked foot or ankle joint (all missing, zero or NaN)"),
        case("head_only.csv", {
            let mut s = String::from("Timestamp,HeadX,HeadY,HeadZ\n");
            for f in 0..30 {
                s.push_str(&format!("{:.3},0.01,1.65,2.5\n", stamp(f)));
            }
            s
        }, "{take}: no joint found for left_hip, right_hip, left_knee, right_knee, left_ankle, right_ankle, left_toe, right_toe among the take's joints (Head); name them with --joint-map"),
        case("one_frame.csv", v1_csv(&walk_frames(1, 0.0, 24)), "{take}, line 2, frame 0: the take has 1 frame; at least 2 are needed to measure motion"),
        case("same_time.csv", v1_csv_times(&[5000.0; 20], 25), "{take}: every frame has the same time; give the frame rate with --fps"),
        case("backwards.csv", v1_csv_times(&(0..20).map(|f| if f == 9 { stamp(7) } else { stamp(f) }).collect::<Vec<_>>(), 26), "{take}, line 11, frame 9: time goes backwards (0.2333 s after 0.2667 s); frames must be in time order"),
        case("nan_time.csv", v1_csv_with(20, 27, &[(5, 0, "nan")]), "{take}, line 7, column Timestamp: time is empty or not finite"),
        case("huge.csv", v1_csv_filled(20, "1e30"), "{take}, line 2, frame 0, column HipCenter: coordinate 1.000e30 m is implausible for a body (limit 1000 m); wrong --units?"),
        case("one_huge.csv", v1_csv_with(20, 28, &[(2, 1, "1e30")]), "{take}, line 4, frame 2, column HipCenter: coordinate 1.000e30 m is implausible for a body (limit 1000 m); wrong --units?"),
        case("mixed_units.csv", {
            // Rows 0-9 in metres, 10-19 in millimetres.
            let mut frames = walk_frames(20, 0.0, 29);
            for p in frames.iter_mut().skip(10) {
                for q in p.iter_mut() {
                    for v in q.iter_mut() {
                        *v *= 1000.0;
                    }
                }
            }
            v1_csv(&frames)
        }, "{take}: nothing usable is left: the take has a track break at frame 10 and no stretch between breaks lasts 1 s with both feet tracked (longest 0.33 s)"),
        case("not_utf8.csv", {
            let mut b = walk.clone().into_bytes();
            let i = b.iter().position(|c| *c == b'\n').unwrap() + 3;
            b[i] = 0xff;
            b
        }, "{take}, line 2: not UTF-8 text (is this a binary file?)"),
        case("fewer_channels.bvh", bvh.replacen("CHANNELS 3 Zrotation", "CHANNELS 2 Zrotation", 1), "{take}, line 9: expected JOINT, End Site or '}', found 'Yrotation' (more channel names than the CHANNELS count?)"),
        case("more_channels.bvh", bvh.replacen("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation", 1), "{take}, line 10: unknown channel 'JOINT' (wrong channel count on the CHANNELS line?)"),
        case("seven_channels.bvh", bvh.replacen("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 7 Zrotation Xrotation Yrotation Xposition Yposition Zposition Xrotation", 1), "{take}, line 9: 7 channels on one joint; at most 6 exist"),
        case("short_frame.bvh", {
            let mut lines: Vec<String> = bvh.lines().map(str::to_string).collect();
            let last = lines.len() - 1;
            let cut = lines[last].rfind(' ').unwrap();
            lines[last].truncate(cut);
            lines.join("\n") + "\n"
        }, "{take}, line 77: 29 values on a frame line where the hierarchy has 30 channels"),
        case("truncated_motion.bvh", {
            let cut = bvh[..motion + (bvh.len() - motion) / 2].rfind('\n').unwrap() + 1;
            bvh[..cut].to_string()
        }, "{take}, line 66: truncated MOTION: 'Frames: 20' but only 9 frame lines"),
        case("no_motion.bvh", &bvh[..motion], "{take}: no MOTION section (is the file truncated?)"),
        case("no_frame_time.bvh", bvh.replace("Frame Time: 0.0333333\n", ""), "{take}, line 57: expected 'Frame Time: seconds', found '0.000 92 0 0 0 0  0 -0.000 0  0 0.000 0 …'"),
        case("zero_frame_time.bvh", bvh.replace("Frame Time: 0.0333333", "Frame Time: 0"), "{take}, line 57: Frame Time must be positive, got 0"),
        case("zero_frames.bvh", format!("{}MOTION\nFrames: 0\nFrame Time: 0.0333333\n", &bvh[..motion]), "{take}, line 56: the BVH has zero frames"),
        case("no_frames_line.bvh", bvh.replace("Frames: 20\n", ""), "{take}, line 56: expected 'Frames: N', found 'Frame Time: 0.0333333'"),
        case("channel_less_joints.bvh", {
            // 3000 end sites under a root with one channel: every 2-byte frame line would add 3001 positions
            // (72 kB), so a small file could ask for gigabytes.
            let mut s = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n");
            s.push_str(&"End Site\n{\nOFFSET 0 0 0\n}\n".repeat(3000));
            s.push_str("}\nMOTION\nFrames: 5000\nFrame Time: 0.01\n");
            s.push_str(&"0\n".repeat(5000));
            s
        }, "{take}, line 12829: 3001 joints a frame pass 2458048 positions from a 88092-byte file (over 16 a byte); is the skeleton corrupt?"),
        case("azure_many_joints.json", {
            let names: Vec<String> = (0..20_000).map(|j| format!("J{j}")).collect();
            let frames: Vec<serde_json::Value> = (0..500)
                .map(|f| serde_json::json!({"timestamp_usec": f, "bodies": []}))
                .collect();
            serde_json::json!({"joint_names": names, "frames": frames}).to_string()
        }, "{take}, frame 201: 20000 joints a frame pass 4029504 positions from a 186308-byte file (over 16 a byte); is the skeleton corrupt?"),
        case("not_azure.json", r#"{"frames": 3}"#, "{take}: Azure Kinect JSON: no \"frames\" array at the top level (is this an offline-processor output?)"),
        case("broken.json", r#"{"frames": [{"timestamp_usec": 0, "bodies": [{"body_id": 1, "joint_positions": [[1, 2"#, "{take}, line 1, column 85: broken JSON: EOF while parsing a list"),
        case("azure_empty_frames.json", r#"{"frames": []}"#, "{take}: Azure Kinect JSON: \"frames\" is empty"),
        case("azure_no_timestamp.json", r#"{"frames": [{"bodies": []}]}"#, "{take}, frame 0: Azure Kinect JSON: frame without a numeric \"timestamp_usec\""),
        case("azure_short_body.json", r#"{"frames": [{"timestamp_usec": 0, "bodies": [{"body_id": 1, "joint_positions": [[1, 2, 3]]}]}]}"#, "{take}, frame 0: Azure Kinect JSON: 1 joint positions where there are 32 joint names"),
        case("azure_string_coordinate.json", {
            let jp: Vec<serde_json::Value> = (0..32).map(|j| if j == 3 { serde_json::json!([1, "2", 3]) } else { serde_json::json!([1, 2, 3]) }).collect();
            serde_json::json!({"frames": [{"timestamp_usec": 0, "bodies": [{"body_id": 1, "joint_positions": jp}]}]}).to_string()
        }, "{take}, frame 0, column NECK: Azure Kinect JSON: a coordinate is not a number"),
        case("utkinect_short_line.txt", {
            let row = |id: usize| format!("{id}{}\n", " 0.5".repeat(60));
            row(1) + &row(2) + "3 0.5 0.5\n"
        }, "{take}, line 3: 3 fields where the UTKinect layout has 61 (frame id + 20 joints x 3)"),
        case("sep_pipe.csv", "sep=|\n".to_string() + &v1_csv(&walk_frames(40, 0.0, 5)).replace(',', "|"), "{take}, line 1: the 'sep=' line names '|' as the delimiter; footplant reads files separated by ',', ';' or tabs"),
        case("utf16_cut.csv", {
            // Excel's "Unicode Text" (UTF-16LE with a byte-order mark), its last byte lost: half of the LF that ends line 41.
            let b: Vec<u8> = [0xFF, 0xFE].into_iter().chain(v1_csv(&walk_frames(40, 0.0, 5)).encode_utf16().flat_map(u16::to_le_bytes)).collect();
            b[..b.len() - 1].to_vec()
        }, "{take}, line 41: UTF-16LE text with an odd number of bytes (the file is cut off)"),
        case("unknown.xyz", &b"\x00\x01 this is not a take \xff\xfe\n1 2 3\n"[..], "{take}: unknown take format (extension '.xyz' and content match no reader; use --format csv|utkinect|kinect-v2-stream|bvh|azure-json|ntu-skeleton|msr-action3d|msrc12|kinect-v2-csv|c3d)"),
        case("junk.c3d", &b"frame,time\n0,0\n"[..], "{take}: not a C3D file (too short, or header byte 2 is not 0x50)"),
        case("cut.c3d", [&[2u8, 0x50][..], &[0u8; 598][..]].concat(), "{take}: truncated: 600 bytes, a C3D file has a header block and a parameter block (1024 bytes) at least"),
    ];
    cases.extend(kinect_layout_cases());
    let model = footplant::model::DEFAULT_MODEL_JSON;
    let mut v: serde_json::Value = serde_json::from_str(model).unwrap();
    v["version"] = serde_json::json!(99);
    for (name, m, expect) in [
        ("model_v99", v.to_string(), format!("{{model}}: model file version 99; this footplant (v{}) reads version 1: retrain it with `footplant train`", env!("CARGO_PKG_VERSION"))),
        // Cut inside its first fields (a fixed prefix, so the position does not move when the model is retrained).
        ("model_truncated", model[..model.find("\"feature_set\"").map(|i| i + 15).unwrap_or(20)].to_string(), "{model}, line 1, column 55: not a valid model file (corrupt or truncated JSON: EOF while parsing a string)".to_string()),
        ("model_other_format", r#"{"format": "something-else", "version": 1}"#.to_string(), "{model}: not a footplant model (format tag Some(\"something-else\"), expected \"footplant-model\")".to_string()),
        ("model_huge_radius", {
            let mut h: serde_json::Value = serde_json::from_str(model).unwrap();
            h["filter"]["radius"] = serde_json::json!(100_000_000);
            h.to_string()
        }, "{model}: model setting filter.radius (at most 256 samples) = 100000000 is out of range".to_string()),
        ("model_empty", String::new(), "{model}, line 1, column 0: not a valid model file (corrupt or truncated JSON: EOF while parsing a value)".to_string()),
    ] {
        cases.push(Case {
            name,
            contents: walk.clone().into_bytes(),
            model: Some(m.into_bytes()),
            expect,
        });
    }
    cases
}

#[test]
fn malformed_input_table() {
    let mut wrong = Vec::new();
    for c in malformed_cases() {
        for verb in ["detect", "lock"] {
            let (d, out) = workdir();
            let take_name = if c.model.is_some() {
                "walk.csv"
            } else {
                c.name
            };
            let take = write(d.path(), take_name, &c.contents);
            let model = c
                .model
                .as_ref()
                .map(|m| write(d.path(), &format!("{}.json", c.name), m));
            let target = out.join("OUT.csv");
            let mut args: Vec<&OsStr> = vec![
                OsStr::new(verb),
                take.as_os_str(),
                OsStr::new("-o"),
                target.as_os_str(),
            ];
            if let Some(m) = &model {
                args.extend([OsStr::new("--model"), m.as_os_str()]);
            }
            let o = run(&args);
            let err = stderr(&o);
            let want = c
                .expect
                .replace("{take}", &take.display().to_string())
                .replace(
                    "{model}",
                    &model
                        .as_ref()
                        .map(|m| m.display().to_string())
                        .unwrap_or_default(),
                );
            let want = format!("footplant: error: {want}");
            let ok = o.status.code() == Some(2)
                && err.trim_end() == want
                && err.lines().count() == 1
                && o.stdout.is_empty()
                && files_in(&out).is_empty();
            if !ok {
                wrong.push(format!(
                    "{} ({verb}): exit {:?}, files {:?}\n  got:  {}\n  want: {want}",
                    c.name,
                    o.status.code(),
                    files_in(&out),
                    err.trim_end()
                ));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "{} cases differ:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}

#[test]
fn lock_rejects_bad_plants_files() {
    // `lock --plants` reads a labels file against the take: each bad one is one line naming it, exit 2, no
    // output.
    let walk = v1_csv(&walk_frames(24, 0.0, 30));
    let rows = |f: &dyn Fn(usize) -> String| {
        let mut s = String::from("frame,left,right\n");
        for i in 0..24 {
            s.push_str(&f(i));
        }
        s
    };
    let cases: [(&str, String, &str); 5] = [
        ("empty.csv", String::new(), "{p}, line 1: empty labels file"),
        (
            "short.csv",
            "frame,left,right\n0,1,0\n".into(),
            "{p}: 1 label rows for a take of 24 frames",
        ),
        (
            "no_right.csv",
            "frame,left\n0,1\n".into(),
            "{p}, line 1: labels need 'left' and 'right' columns (the detect CSV layout)",
        ),
        (
            "two.csv",
            rows(&|i| format!("{i},{},0\n", if i == 5 { 2 } else { 1 })),
            "{p}, line 7: label '2' is not 0 or 1",
        ),
        (
            "newline.csv",
            rows(&|i| {
                if i == 3 {
                    "3,\"1\n0\",0\n".into()
                } else {
                    format!("{i},1,0\n")
                }
            }),
            "{p}, line 5: label '1\\n0' is not 0 or 1",
        ),
    ];
    for (name, labels, expect) in cases {
        let (d, out) = workdir();
        let take = write(d.path(), "walk.csv", &walk);
        let plants = write(d.path(), name, labels);
        let target = out.join("OUT.csv");
        let o = run([
            OsStr::new("lock"),
            take.as_os_str(),
            OsStr::new("-o"),
            target.as_os_str(),
            OsStr::new("--plants"),
            plants.as_os_str(),
        ]);
        let want = format!(
            "footplant: error: {}",
            expect.replace("{p}", &plants.display().to_string())
        );
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert_eq!(stderr(&o).trim_end(), want, "{name}");
        assert!(files_in(&out).is_empty(), "{name}: {:?}", files_in(&out));
    }
}

#[test]
fn missing_input_file_is_one_line() {
    let (d, out) = workdir();
    let e = assert_rejected(&d.path().join("absent.csv"), &out, &[], "absent.csv");
    assert!(!e.is_empty());
}

// ---------------------------------------------------------------------------------------------------------
// Success paths

/// Parse a detect CSV: (frame, time, left, right, left_p, right_p) rows after checking the header.
fn parse_detect_csv(text: &str) -> Vec<(usize, f64, bool, bool, f64, f64)> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("frame,time,left,right,left_p,right_p"));
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 6, "row {l}");
            let b = |s: &str| match s {
                "0" => false,
                "1" => true,
                _ => panic!("label {s}"),
            };
            (
                c[0].parse().unwrap(),
                c[1].parse().unwrap(),
                b(c[2]),
                b(c[3]),
                c[4].parse().unwrap(),
                c[5].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn detect_writes_the_contract_csv() {
    let (d, out) = workdir();
    let n = 60;
    let input = write(d.path(), "walk.csv", v1_csv(&walk_frames(n, 0.0, 8)));
    let o_path = out.join("walk_plants.csv");
    let o = run([
        OsStr::new("detect"),
        input.as_os_str(),
        OsStr::new("-o"),
        o_path.as_os_str(),
    ]);
    assert_ok(&o, "detect");
    assert_eq!(files_in(&out), vec!["walk_plants.csv"], "stray files");
    let text = std::fs::read_to_string(&o_path).unwrap();
    let rows = parse_detect_csv(&text);
    assert_eq!(rows.len(), n);
    for (f, r) in rows.iter().enumerate() {
        assert_eq!(r.0, f);
        let want = (stamp(f) - stamp(0)) / 1000.0;
        assert!(
            (r.1 - want).abs() < 2e-6,
            "time of frame {f}: {} vs {want}",
            r.1
        );
        assert!((0.0..=1.0).contains(&r.4) && (0.0..=1.0).contains(&r.5));
    }
    // The synthetic walk is unambiguous: a foot 9-10 cm up and moving is not planted, a foot that has been
    // flat and still for a quarter of a second is.
    for (f, row) in rows.iter().enumerate() {
        let settled = |side: usize| {
            (f.saturating_sub(4)..=(f + 4).min(n - 1)).all(|k| lifts(k, 0.0)[side] == 0.0)
        };
        for (side, lift) in lifts(f, 0.0).into_iter().enumerate() {
            let label = if side == 0 { row.2 } else { row.3 };
            if lift > 0.09 {
                assert!(
                    !label,
                    "frame {f}: foot {side} is {lift:.3} m up but planted"
                );
            }
            if settled(side) {
                assert!(
                    label,
                    "frame {f}: foot {side} is flat and still but not planted"
                );
            }
        }
    }
    // Without -o the same CSV goes to standard output.
    let o = run([OsStr::new("detect"), input.as_os_str()]);
    assert_ok(&o, "detect to stdout");
    assert_eq!(String::from_utf8(o.stdout).unwrap(), text);
}

#[test]
fn detect_a_perfectly_still_take_is_planted() {
    // Regression: bit-identical rows merge into one sample, whose plant used to count as one frame long
    // (dropped as shorter than the minimum plant) although the pose is held for two seconds.
    let (d, out) = workdir();
    let frame = walk_frames(1, 0.0, 9)[0];
    let input = write(d.path(), "still.csv", v1_csv(&vec![frame; 60]));
    let o_path = out.join("still_plants.csv");
    let o = run([
        OsStr::new("detect"),
        input.as_os_str(),
        OsStr::new("-o"),
        o_path.as_os_str(),
    ]);
    assert_ok(&o, "detect still");
    let rows = parse_detect_csv(&std::fs::read_to_string(&o_path).unwrap());
    assert_eq!(rows.len(), 60);
    for r in &rows {
        // Labels follow the probabilities when nothing moves.
        assert_eq!(r.2, r.4 > 0.5, "{r:?}");
        assert_eq!(r.3, r.5 > 0.5, "{r:?}");
        assert!(
            r.2 && r.3,
            "a motionless standing pose must be planted: {r:?}"
        );
    }
}

#[test]
fn detect_out_dir_with_two_takes() {
    let (d, out) = workdir();
    let a = write(d.path(), "take_a.csv", v1_csv(&walk_frames(45, 0.0, 10)));
    let b = write(d.path(), "take_b.bvh", small_bvh(50));
    let o = run([
        OsStr::new("detect"),
        a.as_os_str(),
        b.as_os_str(),
        OsStr::new("--out-dir"),
        out.as_os_str(),
    ]);
    assert_ok(&o, "detect --out-dir");
    assert_eq!(
        files_in(&out),
        vec!["take_a_plants.csv", "take_b_plants.csv"],
        "exactly one CSV per take, no temporary files"
    );
    for (stem, n) in [("take_a", 45), ("take_b", 50)] {
        let text = std::fs::read_to_string(out.join(format!("{stem}_plants.csv"))).unwrap();
        assert_eq!(parse_detect_csv(&text).len(), n, "{stem}");
    }
    // Several takes need --out-dir.
    let o = run([OsStr::new("detect"), a.as_os_str(), b.as_os_str()]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(stderr(&o).trim().lines().count(), 1, "{}", stderr(&o));
}

/// Check segments JSON against the detect CSV of the same run: the arrays are exactly the runs of 1s.
fn check_segments(json: &str, csv: &str) {
    let v: serde_json::Value = serde_json::from_str(json).expect("segments JSON parses");
    let rows = parse_detect_csv(csv);
    assert_eq!(v["frames"].as_u64(), Some(rows.len() as u64));
    for (foot, key) in ["left", "right"].iter().enumerate() {
        let arr = v[key]
            .as_array()
            .unwrap_or_else(|| panic!("no \"{key}\" array: {v}"));
        let mut from_json = vec![false; rows.len()];
        for s in arr {
            let (a, b) = (
                s["start_frame"].as_u64().unwrap() as usize,
                s["end_frame"].as_u64().unwrap() as usize,
            );
            assert!(a <= b && b < rows.len(), "{s}");
            assert!((s["start_time"].as_f64().unwrap() - rows[a].1).abs() < 1e-5);
            assert!((s["end_time"].as_f64().unwrap() - rows[b].1).abs() < 1e-5);
            from_json[a..=b].fill(true);
        }
        let from_csv: Vec<bool> = rows
            .iter()
            .map(|r| if foot == 0 { r.2 } else { r.3 })
            .collect();
        assert_eq!(from_json, from_csv, "{key} segments vs CSV labels");
        assert!(!arr.is_empty(), "the synthetic walk has {key} plants");
    }
}

#[test]
fn detect_segments_json() {
    let (d, out) = workdir();
    let input = write(d.path(), "walk.csv", v1_csv(&walk_frames(90, 0.5, 11)));
    // An explicit path.
    let csv = out.join("walk_plants.csv");
    let seg = out.join("walk_segments.json");
    let o = run([
        OsStr::new("detect"),
        input.as_os_str(),
        OsStr::new("-o"),
        csv.as_os_str(),
        OsStr::new("--segments"),
        seg.as_os_str(),
    ]);
    assert_ok(&o, "detect --segments PATH");
    check_segments(
        &std::fs::read_to_string(&seg).unwrap(),
        &std::fs::read_to_string(&csv).unwrap(),
    );
    // The bare flag with --out-dir writes <stem>_segments.json beside each CSV (regression: the empty value
    // standing for "no path" used to be rejected by the argument parser).
    let od = d.path().join("od");
    let o = run([
        OsStr::new("detect"),
        input.as_os_str(),
        OsStr::new("--out-dir"),
        od.as_os_str(),
        OsStr::new("--segments"),
    ]);
    assert_ok(&o, "detect --out-dir D --segments");
    assert_eq!(files_in(&od), vec!["walk_plants.csv", "walk_segments.json"]);
    check_segments(
        &std::fs::read_to_string(od.join("walk_segments.json")).unwrap(),
        &std::fs::read_to_string(od.join("walk_plants.csv")).unwrap(),
    );
    // ... and beside -o.
    let o_csv = d.path().join("flag.csv");
    let o = run([
        OsStr::new("detect"),
        input.as_os_str(),
        OsStr::new("-o"),
        o_csv.as_os_str(),
        OsStr::new("--segments"),
    ]);
    assert_ok(&o, "detect -o F --segments");
    check_segments(
        &std::fs::read_to_string(d.path().join("flag.segments.json")).unwrap(),
        &std::fs::read_to_string(&o_csv).unwrap(),
    );
}

#[test]
fn info_json() {
    let (d, _out) = workdir();
    let input = write(d.path(), "walk.csv", v1_csv(&walk_frames(60, 0.0, 12)));
    let o = run([OsStr::new("info"), OsStr::new("--json"), input.as_os_str()]);
    assert_ok(&o, "info --json");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("info --json prints JSON");
    assert_eq!(v["frames"].as_u64(), Some(60), "{v}");
    assert_eq!(v["skeleton"].as_str(), Some("kinect_v1"));
    assert_eq!(v["units"].as_str(), Some("m"));
    assert_eq!(v["joints"].as_array().map(Vec::len), Some(20));
    let b = write(d.path(), "steps.bvh", small_bvh(30));
    let o = run([
        OsStr::new("info"),
        OsStr::new("--json"),
        input.as_os_str(),
        b.as_os_str(),
    ]);
    assert_ok(&o, "info --json, two takes");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let frames: Vec<u64> = v
        .as_array()
        .expect("an array for several takes")
        .iter()
        .map(|t| t["frames"].as_u64().unwrap())
        .collect();
    assert_eq!(frames, vec![60, 30]);
}

#[test]
fn denoise_keeps_the_input_layout() {
    let (d, out) = workdir();
    // Kinder-Gator style: trailing columns that are not joints, and a trailing comma.
    let frames = walk_frames(50, 0.0, 13);
    let base = v1_csv(&frames);
    let mut lines = base.lines();
    let mut csv = format!("{},User-ID,Action,\n", lines.next().unwrap());
    for l in lines {
        csv.push_str(&format!("{l},565,Walk-in-place,\n"));
    }
    let input = write(d.path(), "walk.csv", &csv);
    let o_path = out.join("walk_denoised.csv");
    let o = run([
        OsStr::new("denoise"),
        input.as_os_str(),
        OsStr::new("-o"),
        o_path.as_os_str(),
    ]);
    assert_ok(&o, "denoise");
    assert_eq!(files_in(&out), vec!["walk_denoised.csv"]);
    let text = std::fs::read_to_string(&o_path).unwrap();
    let (inl, outl): (Vec<&str>, Vec<&str>) = (csv.lines().collect(), text.lines().collect());
    assert_eq!(outl[0], inl[0], "same header, same column order");
    assert_eq!(outl.len(), inl.len(), "one row per input row");
    for (f, (a, b)) in inl[1..].iter().zip(&outl[1..]).enumerate() {
        let (ca, cb): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
        assert_eq!(ca.len(), cb.len(), "row {f}");
        // Timestamp and the non-joint columns are copied.
        assert_eq!(ca[0], cb[0]);
        assert_eq!(ca[61..], cb[61..], "row {f}");
        // Joint values are the filtered input: finite, within a few mm of it (1 mm jitter, 10 cm steps).
        for k in 1..61 {
            let (x, y): (f64, f64) = (ca[k].parse().unwrap(), cb[k].parse().unwrap());
            assert!(
                y.is_finite() && (x - y).abs() < 0.02,
                "row {f} col {k}: {x} -> {y}"
            );
        }
    }
}

/// Two synthetic walks in a fresh work dir, trained into `out/model.json` with `extra` arguments: (input dir,
/// output dir, first walk, model path, the train run).
fn train_on_two_walks(
    extra: &[&str],
) -> (
    tempfile::TempDir,
    PathBuf,
    PathBuf,
    PathBuf,
    std::process::Output,
) {
    let (d, out) = workdir();
    let a = write(d.path(), "a.csv", v1_csv(&walk_frames(90, 0.0, 14)));
    let b = write(d.path(), "b.csv", v1_csv(&walk_frames(75, 1.3, 15)));
    let model = out.join("model.json");
    let mut args = vec![
        OsStr::new("train"),
        a.as_os_str(),
        b.as_os_str(),
        OsStr::new("-o"),
        model.as_os_str(),
        OsStr::new("-q"),
    ];
    args.extend(extra.iter().map(OsStr::new));
    let o = run(args);
    (d, out, a, model, o)
}

fn read_model(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).expect("model is JSON")
}

#[test]
fn train_then_detect_with_the_model() {
    let (_d, out, a, model, o) = train_on_two_walks(&[]);
    assert_ok(&o, "train");
    assert_eq!(files_in(&out), vec!["model.json"]);
    let m = read_model(&model);
    assert_eq!(m["format"].as_str(), Some("footplant-model"));
    let data = m["provenance"]["data"].as_array().expect("provenance data");
    assert_eq!(data.len(), 2, "{m}");
    let csv = out.join("a_plants.csv");
    let o = run([
        OsStr::new("detect"),
        a.as_os_str(),
        OsStr::new("--model"),
        model.as_os_str(),
        OsStr::new("-o"),
        csv.as_os_str(),
    ]);
    assert_ok(&o, "detect --model");
    let rows = parse_detect_csv(&std::fs::read_to_string(&csv).unwrap());
    assert_eq!(rows.len(), 90);
    // Trained on these very takes, the model sees both states.
    assert!(
        rows.iter().any(|r| r.2) && rows.iter().any(|r| !r.2),
        "left foot never changes"
    );
}

#[test]
fn train_max_samples_caps_the_svm_and_refuses_nonsense() {
    let (_d, out, a, model, o) = train_on_two_walks(&["--max-samples", "60"]);
    assert_ok(&o, "train --max-samples 60");
    let m = read_model(&model);
    // Support vectors are a subset of the (at most 60) training samples.
    let n_sv = m["svm"]["n_sv"].as_u64().expect("n_sv");
    assert!((1..=60).contains(&n_sv), "{n_sv} support vectors");
    std::fs::remove_file(&model).unwrap();
    let o = run([
        OsStr::new("train"),
        a.as_os_str(),
        OsStr::new("-o"),
        model.as_os_str(),
        OsStr::new("--max-samples"),
        OsStr::new("1"),
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(stderr(&o).contains("--max-samples"));
    assert!(files_in(&out).is_empty(), "no model written");
}

#[test]
fn train_for_contact_with_contact_labels_and_stance_slips() {
    // --slips adds slips to the simulator's copies: without --simulate it is refused, and nothing is written.
    let (_d, out, _a, model, o) = train_on_two_walks(&["--slips"]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    assert!(stderr(&o).contains("--simulate"), "{}", stderr(&o));
    assert!(files_in(&out).is_empty(), "no model written");
    let (_d, _out, _a, model2, o) = train_on_two_walks(&[
        "--labels",
        "contact",
        "--simulate",
        "2",
        "--slips",
        "--no-svm",
    ]);
    assert_ok(&o, "train --labels contact --simulate 2 --slips");
    let m = read_model(&model2);
    let how = m["provenance"]["how_measured"].as_str().unwrap();
    assert!(how.contains("contact labels"), "{how}");
    let data = m["provenance"]["data"].as_array().unwrap();
    assert!(
        data.iter()
            .any(|d| d.as_str().unwrap().contains("stance slips")),
        "{data:?}"
    );
    assert!(!model.exists());
}

#[test]
fn contact_labels_plant_the_feet_the_reference_rule_leaves_sliding() {
    // CMU 16_08 (run, sudden stop): the support rule plants a foot within 5 cm of its floor level while the
    // other is clearly up, whatever its speed; the reference rule leaves such a foot lifted where it moves
    // faster than 0.5 m/s. On this clip the contact labels plant 5 points more of the samples.
    let Some(p) = data_file("mocap/cmu/16_08.bvh") else {
        return;
    };
    let (_d, out) = workdir();
    let share = |labels: &[&str]| -> f64 {
        let model = out.join("m.json");
        let mut args = vec![
            OsStr::new("train"),
            p.as_os_str(),
            OsStr::new("--no-svm"),
            OsStr::new("-q"),
            OsStr::new("-o"),
            model.as_os_str(),
        ];
        args.extend(labels.iter().map(OsStr::new));
        let o = run(args);
        assert_ok(&o, "train");
        read_model(&model)["provenance"]["metrics"]["train_planted_share"]
            .as_f64()
            .unwrap()
    };
    let (reference, contact) = (share(&[]), share(&["--labels", "contact"]));
    eprintln!("planted share: reference {reference:.4}, contact {contact:.4}");
    assert!(contact > reference + 0.01, "{reference} {contact}");
}

#[test]
fn method_svm_with_the_embedded_model() {
    let (d, out) = workdir();
    let input = write(d.path(), "walk.csv", v1_csv(&walk_frames(60, 0.0, 16)));
    let csv = out.join("walk_plants.csv");
    let o = run([
        OsStr::new("detect"),
        input.as_os_str(),
        OsStr::new("--method"),
        OsStr::new("svm"),
        OsStr::new("-o"),
        csv.as_os_str(),
    ]);
    if o.status.success() {
        // The SVM has landed in the embedded model: then it must produce a full detection.
        eprintln!("note: the embedded model now carries an SVM");
        assert_eq!(
            parse_detect_csv(&std::fs::read_to_string(&csv).unwrap()).len(),
            60
        );
        return;
    }
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(e.contains("svm"), "the message names the method: {e}");
    assert!(
        e.contains("--method"),
        "the message says what to use instead: {e}"
    );
    assert!(files_in(&out).is_empty(), "{:?}", files_in(&out));
}

// ---------------------------------------------------------------------------------------------------------
// Real files (only inside the workplace)

#[test]
fn detect_one_real_file_of_each_layout() {
    let Some(root) = data_dir() else { return };
    let first = |rel: &str, keep: &dyn Fn(&str) -> bool| -> PathBuf {
        let mut v: Vec<PathBuf> = Vec::new();
        let mut stack = vec![root.join(rel)];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if keep(&p.file_name().unwrap().to_string_lossy()) {
                    v.push(p);
                }
            }
        }
        v.sort();
        v.into_iter()
            .next()
            .unwrap_or_else(|| panic!("no file in {rel}"))
    };
    let picks = [
        first("kinect_v1/kinder_gator", &|n| n.ends_with(".csv")),
        first("kinect_v1/utkinect", &|n| n.starts_with("joints_")),
        first("kinect_v2/ucalgary", &|n| n.contains("GeometricPositions")),
        first("kinect_v2/khokhlova", &|n| n.starts_with("JointsInfo")),
        first("mocap/cmu", &|n| n == "02_01.bvh"),
        first("mocap/bandai", &|n| n.contains("_walk_normal_")),
    ];
    let (_d, out) = workdir();
    let model = footplant::model::Model::embedded().expect("embedded model loads");
    for p in &picks {
        let n = p.file_name().unwrap().to_string_lossy().into_owned();
        let csv = out.join(format!("{n}.csv"));
        let o = run([
            OsStr::new("detect"),
            p.as_os_str(),
            OsStr::new("-o"),
            csv.as_os_str(),
        ]);
        assert_ok(&o, &n);
        let text = std::fs::read_to_string(&csv).unwrap();
        // The binary writes exactly what the library computes.
        let take = footplant::take::read(p, &Default::default()).unwrap();
        let det = footplant::pipeline::detect(&take, &model, &Default::default()).unwrap();
        assert_eq!(parse_detect_csv(&text).len(), take.n_frames(), "{n}");
        assert_eq!(text, footplant::output::detection_csv(&take, &det), "{n}");
    }
    assert_eq!(files_in(&out).len(), picks.len());
}

/// A stretch under 1 s between two breaks: detected when the body entered it moved as one (the same body, the
/// sensor re-centred), masked when another body's skeleton fills it. The walk in place is 2 m to the side over
/// frames 100-119 (0.67 s), or another body there (the skeleton mirrored: each joint steps otherwise), and
/// another body from 120 on.
#[test]
fn a_short_stretch_of_the_same_body_is_detected_and_another_bodys_is_masked() {
    let (d, out) = workdir();
    let clean = walk_frames(210, 0.0, 43);
    let detect = |name: &str, frames: &[[[f64; 3]; 20]]| {
        let take = write(d.path(), name, v1_csv(frames));
        let o = run([
            OsStr::new("detect"),
            take.as_os_str(),
            OsStr::new("-o"),
            out.join(name).as_os_str(),
        ]);
        assert_ok(&o, name);
        let plants = std::fs::read_to_string(out.join(name)).unwrap();
        let labels: Vec<String> = plants
            .lines()
            .skip(1)
            .map(|l| l.split(',').skip(2).take(2).collect::<Vec<_>>().join(","))
            .collect();
        assert_eq!(labels.len(), 210, "{name}: one row per frame");
        (stderr(&o).trim_end().to_string(), take, labels)
    };
    let (_, _, want) = detect("clean.csv", &clean);
    let moved = |entry: fn(f64) -> f64, tail: fn(f64) -> f64| {
        let mut frames = clean.clone();
        for (f, p) in frames.iter_mut().enumerate().skip(100) {
            for q in p.iter_mut() {
                q[0] = if f < 120 { entry(q[0]) } else { tail(q[0]) };
            }
        }
        frames
    };
    let (warning, take, labels) = detect("same_body.csv", &moved(|x| x + 2.0, |x| -6.0 - x));
    assert_eq!(
        warning,
        format!(
            "footplant: warning: {}: track breaks at frames 100, 120",
            take.display()
        )
    );
    // Detected on its own data (the whole body's floor levels, noise and leg): the clean walk's labels.
    let same = (100..120).filter(|&f| labels[f] == want[f]).count();
    assert!(
        same >= 18,
        "{same} of 20 frames as the clean walk's: {:?} against {:?}",
        &labels[100..120],
        &want[100..120]
    );
    let (warning, take, _) = detect("other_body.csv", &moved(|x| 3.0 - x, |x| x - 6.0));
    assert_eq!(
        warning,
        format!(
            "footplant: warning: {}: 20 implausible frames masked (100-119); track break at frame 120",
            take.display()
        )
    );
}

/// Issue 18's recording: a walk with one scrambled frame (joints swapped, the body 4x its size) at 104 and the
/// whole body 2 m to the side from 105 on. `detect`, `lock` and `info` each answer with one warning line, one
/// row per frame; `info --json` lists what was found.
#[test]
fn glitches_get_an_answer_and_one_warning_line() {
    let (d, out) = workdir();
    let mut frames = walk_frames(210, 0.0, 41);
    let row = frames[104];
    let c = [0, 1, 2].map(|k| row.iter().map(|p| p[k]).sum::<f64>() / 20.0);
    for j in 0..20 {
        frames[104][j] = [0, 1, 2].map(|k| c[k] + 4.0 * (row[19 - j][k] - c[k]));
    }
    for p in frames.iter_mut().skip(105) {
        for q in p.iter_mut() {
            q[0] += 2.0;
        }
    }
    let take = write(d.path(), "take.csv", v1_csv(&frames));
    let want = format!(
        "footplant: warning: {}: 1 implausible frame masked (104); track break at frame 105",
        take.display()
    );
    let o = run([
        OsStr::new("detect"),
        take.as_os_str(),
        OsStr::new("-o"),
        out.join("plants.csv").as_os_str(),
    ]);
    assert_ok(&o, "detect");
    assert_eq!(stderr(&o).lines().collect::<Vec<_>>(), vec![want.as_str()]);
    let plants = std::fs::read_to_string(out.join("plants.csv")).unwrap();
    assert_eq!(plants.lines().count(), 211, "one row per frame");
    // The walk in place goes on on both sides of the break: plants on both sides, none across it.
    let left: Vec<bool> = plants
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2) == Some("1"))
        .collect();
    assert!(left[..100].iter().any(|v| *v) && left[110..].iter().any(|v| *v));
    let o = run([
        OsStr::new("lock"),
        take.as_os_str(),
        OsStr::new("-o"),
        out.join("locked.csv").as_os_str(),
    ]);
    assert_ok(&o, "lock");
    assert_eq!(stderr(&o).lines().collect::<Vec<_>>(), vec![want.as_str()]);
    let locked = std::fs::read_to_string(out.join("locked.csv")).unwrap();
    assert_eq!(locked.lines().count(), 211);
    let o = run([OsStr::new("info"), take.as_os_str(), OsStr::new("--json")]);
    assert_ok(&o, "info");
    assert_eq!(stderr(&o).lines().collect::<Vec<_>>(), vec![want.as_str()]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["glitches"]["masked_frames"], serde_json::json!([104]));
    assert_eq!(v["glitches"]["breaks"][0]["frame"], 105);
    assert_eq!(v["glitches"]["breaks"][0]["kind"], "jump");
    assert_eq!(v["stretches"].as_array().map(Vec::len), Some(2));

    // Whole runs of rows in other units (metres, then millimetres) are a break and are rescaled.
    let mut frames = walk_frames(180, 0.0, 42);
    for p in frames.iter_mut().skip(90) {
        for q in p.iter_mut() {
            for v in q.iter_mut() {
                *v *= 1000.0;
            }
        }
    }
    let take = write(d.path(), "units.csv", v1_csv(&frames));
    let o = run([
        OsStr::new("detect"),
        take.as_os_str(),
        OsStr::new("-o"),
        out.join("units_plants.csv").as_os_str(),
    ]);
    assert_ok(&o, "detect, mixed units");
    assert_eq!(
        stderr(&o).trim_end(),
        format!(
            "footplant: warning: {}: frames 90-179 in other units (x0.001), rescaled; track break at frame 90",
            take.display()
        )
    );
}

/// `text` as UTF-16LE with a byte-order mark (Excel's "Unicode Text", Windows PowerShell 5's `>`).
fn utf16le(text: &str) -> Vec<u8> {
    [0xFF, 0xFE]
        .into_iter()
        .chain(text.encode_utf16().flat_map(u16::to_le_bytes))
        .collect()
}

#[test]
fn lock_and_denoise_give_a_windows_file_back_in_its_own_dialect() {
    // A CSV as Windows tools write it comes back as they wrote it: the same encoding, line ends, delimiter,
    // decimal separator and Excel `sep=` line, with the same numbers as the plain comma file gets.
    let (d, out) = workdir();
    let plain = v1_csv(&walk_frames(90, 0.0, 8));
    let semi = |s: &str| {
        s.lines()
            .enumerate()
            .map(|(i, l)| {
                let l = l.replace(',', ";");
                (if i == 0 { l } else { l.replace('.', ",") }) + "\n"
            })
            .collect::<String>()
    };
    let crlf = |s: &str| s.replace('\n', "\r\n");
    let base = write(d.path(), "plain.csv", &plain);
    for verb in ["lock", "denoise"] {
        let o = run([
            OsStr::new(verb),
            base.as_os_str(),
            OsStr::new("-o"),
            out.join("plain_out.csv").as_os_str(),
        ]);
        assert_ok(&o, verb);
        let want = std::fs::read_to_string(out.join("plain_out.csv")).unwrap();
        assert_ne!(want, plain, "{verb} changed nothing to compare");
        let tabbed = |s: &str| s.replace(',', "\t");
        let copies: Vec<(&str, Vec<u8>, Vec<u8>)> = vec![
            ("CRLF", crlf(&plain).into_bytes(), crlf(&want).into_bytes()),
            (
                "sep=; CRLF, decimal comma",
                crlf(&format!("sep=;\n{}", semi(&plain))).into_bytes(),
                crlf(&format!("sep=;\n{}", semi(&want))).into_bytes(),
            ),
            (
                "UTF-16LE tab CRLF",
                utf16le(&crlf(&tabbed(&plain))),
                utf16le(&crlf(&tabbed(&want))),
            ),
        ];
        for (what, input, expect) in copies {
            let take = write(d.path(), "copy.csv", &input);
            let target = out.join("copy_out.csv");
            let o = run([
                OsStr::new(verb),
                take.as_os_str(),
                OsStr::new("-o"),
                target.as_os_str(),
            ]);
            assert_ok(&o, &format!("{verb} {what}"));
            let got = std::fs::read(&target).unwrap();
            assert!(
                got == expect,
                "{verb} {what}: the output is not the plain file's output in the input's dialect\n{}",
                String::from_utf8_lossy(&got[..got.len().min(400)])
            );
        }
    }
    // `info` says how the file was read.
    let take = write(d.path(), "unicode.txt", utf16le(&crlf(&semi(&plain))));
    let o = run([OsStr::new("info"), take.as_os_str()]);
    assert_ok(&o, "info");
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        text.contains(
            "layout     csv (kinect_v1 skeleton; ';' separated, decimal comma; UTF-16LE)"
        ),
        "{text}"
    );
}
