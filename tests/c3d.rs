//! C3D reading on the gait recordings in ../shared/data/gait (issue 17): markers to joints, the up axis
//! measured, the gait events as contact truth, the force plates cross-checked against the events, the treadmill
//! belt removed. Skips cleanly when the data is absent.

use footplant::take::c3d::{self, EventKind};
use footplant::take::{self, Axis, ReadOptions, Role};
use std::path::{Path, PathBuf};

fn gait(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/gait")
        .join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipping: {} not present", p.display());
        None
    }
}

fn load(rel: &str) -> Option<c3d::C3dData> {
    let p = gait(rel)?;
    let bytes = std::fs::read(&p).unwrap();
    Some(c3d::load(&bytes).unwrap_or_else(|e| panic!("{rel}: {e}")))
}

const ALL: [&str; 11] = [
    "btk/PiG_Motion-FlatFoot-Full.c3d",
    "btk/PiG_Motion-FlatFoot-Hole.c3d",
    "btk/PiG_Motion-FlatFoot-One.c3d",
    "btk/PlugInC3D.c3d",
    "btk/sub_labels.c3d",
    "btk/Gait.c3d",
    "btk/ADemo1_rewrite_c3d_pc_float.c3d",
    "fukuchi/fukuchi_WBDS19walkT01.c3d",
    "fukuchi/fukuchi_WBDS42walkT03.c3d",
    "gaitalytics/test_small.c3d",
    "btk/PiG_Motion-FlatFoot-Full.c3d",
];

#[test]
fn every_gait_file_reads_with_its_rate_and_up_axis() {
    for rel in ALL {
        let Some(p) = gait(rel) else { return };
        let t = take::read(&p, &ReadOptions::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let d = load(rel).unwrap();
        eprintln!(
            "{rel}: {} frames at {} Hz, up {}, {} events, {} plates ({} usable), {} contacts, belt {:?}",
            t.n_frames(),
            d.rate,
            t.up.name(),
            d.events.len(),
            d.plates,
            d.plates_usable,
            d.contacts.len(),
            d.belt
        );
        for c in &d.contacts {
            eprintln!(
                "   plate {} foot {:?} frames {}..{} peak {:.0} N",
                c.plate, c.foot, c.start, c.end, c.peak_n
            );
        }
        for (c, s, o) in c3d::plate_event_agreement(&d) {
            eprintln!(
                "   agree plate {} foot {:?}: strike {:?} off {:?}",
                c.plate,
                c.foot,
                s.map(|v| v * 1000.0),
                o.map(|v| v * 1000.0)
            );
        }
        for r in Role::REQUIRED {
            assert!(t.joint(r).is_some(), "{rel}: no {}", r.name());
        }
        let expect_up = if rel.starts_with("fukuchi") {
            Axis::PosY
        } else {
            Axis::PosZ
        };
        assert_eq!(t.up, expect_up, "{rel}");
    }
}

#[test]
fn plates_agree_with_the_events_within_a_few_frames() {
    let mut strike = Vec::new();
    let mut off = Vec::new();
    let mut assigned = 0;
    for rel in [
        "btk/PiG_Motion-FlatFoot-Full.c3d",
        "btk/PiG_Motion-FlatFoot-Hole.c3d",
        "btk/PiG_Motion-FlatFoot-One.c3d",
        "btk/PlugInC3D.c3d",
        "btk/sub_labels.c3d",
        "gaitalytics/test_small.c3d",
    ] {
        let Some(d) = load(rel) else { return };
        // Every loaded stretch of these files is one foot's stance (SOURCE.txt: one per plate, 3 on gaitalytics).
        assert!(
            d.contacts.iter().all(|c| c.foot.is_some()),
            "{rel}: {:?}",
            d.contacts
        );
        assigned += d.contacts.len();
        for (c, s, o) in c3d::plate_event_agreement(&d) {
            let s = s.unwrap_or_else(|| panic!("{rel}: no strike near plate {}", c.plate));
            let o = o.unwrap_or_else(|| panic!("{rel}: no off near plate {}", c.plate));
            strike.push((s * 1000.0).abs());
            off.push((o * 1000.0).abs());
        }
    }
    assert_eq!(assigned, 13);
    strike.sort_by(f64::total_cmp);
    off.sort_by(f64::total_cmp);
    let med = |v: &[f64]| v[v.len() / 2];
    eprintln!("plate vs events over 13 stances: |strike| median {:.1} ms max {:.1}; |off| median {:.1} ms max {:.1}", med(&strike), strike[12], med(&off), off[12]);
    // Within one frame at 100 Hz for the median; sub_labels' hand-set events are 50 ms off.
    assert!(med(&strike) <= 10.5 && med(&off) <= 10.5);
    // The one outlier is PiG-Hole's right strike, 90 ms after the plate loads (ezc3d finds the same, SOURCE.txt).
    assert!(strike[12] <= 95.0 && off[12] <= 51.0);
}

#[test]
fn events_become_truth_only_over_the_span_they_cover() {
    let Some(d) = load("btk/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let n = d.raw.n_frames();
    let truth = c3d::event_truth(&d.events, n);
    for (foot, t) in truth.iter().enumerate() {
        let ev: Vec<_> = d.events.iter().filter(|e| e.foot == foot).collect();
        let (first, last) = (ev[0].frame, ev[ev.len() - 1].frame);
        assert!(
            t[..first].iter().all(|v| v.is_none()),
            "foot {foot} labelled before its first event"
        );
        assert!(
            t[last..].iter().all(|v| v.is_none()),
            "foot {foot} labelled after its last event"
        );
        for e in &ev[..ev.len() - 1] {
            assert_eq!(
                t[e.frame],
                Some(e.kind == EventKind::Strike),
                "foot {foot} at {}",
                e.frame
            );
        }
    }
    // Walking: whenever both feet are labelled, at least one is planted.
    let both = (0..n).filter(|f| truth[0][*f].is_some() && truth[1][*f].is_some());
    assert!(both.clone().count() > 100);
    assert!(both
        .into_iter()
        .all(|f| truth[0][f] == Some(true) || truth[1][f] == Some(true)));
    // The plates change at most a frame or two at each stance edge.
    let mut refined = truth.clone();
    c3d::refine_with_plates(&mut refined, &d.contacts);
    let changed: usize = (0..2)
        .map(|k| (0..n).filter(|f| refined[k][*f] != truth[k][*f]).count())
        .sum();
    assert!(
        changed > 0 && changed <= 8,
        "{changed} frames changed by the plates"
    );
}

#[test]
fn treadmill_belt_is_removed_from_fukuchi() {
    for (rel, speed) in [
        ("fukuchi/fukuchi_WBDS19walkT01.c3d", 0.48),
        ("fukuchi/fukuchi_WBDS42walkT03.c3d", 0.62),
    ] {
        let Some(d) = load(rel) else { return };
        let b = d.belt.unwrap_or_else(|| panic!("{rel}: no belt found"));
        let v = (b[0] * b[0] + b[2] * b[2]).sqrt();
        assert!((v - speed).abs() < 0.02, "{rel}: belt {v:.3} m/s");
        assert_eq!(b[1], 0.0, "{rel}: the belt has no vertical motion");
        // After removal the pelvis travels at the belt speed (floor walking), 30 s long.
        let t = take::read(&gait(rel).unwrap(), &ReadOptions::default()).unwrap();
        let p = t.joint(Role::Pelvis).unwrap();
        let (a, z) = (t.pos(0, p), t.pos(t.n_frames() - 1, p));
        let travel =
            ((z[0] - a[0]).powi(2) + (z[2] - a[2]).powi(2)).sqrt() / t.times[t.n_frames() - 1];
        assert!(
            (travel - v).abs() < 0.1 * v,
            "{rel}: pelvis {travel:.3} m/s vs belt {v:.3}"
        );
    }
    // Overground walks are left alone.
    let Some(d) = load("gaitalytics/test_small.c3d") else {
        return;
    };
    assert!(d.belt.is_none());
}

#[test]
fn marker_sets_map_to_joints() {
    // Plug-in-Gait model outputs win over skin markers; prefixed labels; Fukuchi's anatomical names.
    let Some(d) = load("btk/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let src = |j: &str| {
        d.sources
            .iter()
            .find(|(n, _)| n == j)
            .map(|(_, s)| s.clone())
            .unwrap_or_default()
    };
    assert_eq!(src("left_knee"), "LFEO");
    assert_eq!(src("left_ankle"), "LTIO");
    assert_eq!(src("left_hip"), "LFEP");
    assert_eq!(src("pelvis"), "LASI+RASI+LPSI+RPSI");
    let Some(d) = load("btk/sub_labels.c3d") else {
        return;
    };
    let src = |j: &str| {
        d.sources
            .iter()
            .find(|(n, _)| n == j)
            .map(|(_, s)| s.clone())
            .unwrap_or_default()
    };
    assert_eq!(src("right_toe"), "Matt:RTOE");
    assert_eq!(src("left_knee"), "Matt:LFEO");
    let Some(d) = load("fukuchi/fukuchi_WBDS19walkT01.c3d") else {
        return;
    };
    let src = |j: &str| {
        d.sources
            .iter()
            .find(|(n, _)| n == j)
            .map(|(_, s)| s.clone())
            .unwrap_or_default()
    };
    assert_eq!(src("left_toe"), "L.MT1+L.MT5");
    assert_eq!(src("left_heel"), "L.Heel");
    assert!(src("left_hip").starts_with("Harrington"));
    // The regressed hip sits where a hip is: 0.35-0.55 m above the knee's floor, thigh 0.3-0.5 m.
    let t = take::read(
        &gait("fukuchi/fukuchi_WBDS19walkT01.c3d").unwrap(),
        &ReadOptions::default(),
    )
    .unwrap();
    let (h, k) = (
        t.joint(Role::LeftHip).unwrap(),
        t.joint(Role::LeftKnee).unwrap(),
    );
    let mut thigh: Vec<f64> = (0..t.n_frames())
        .map(|f| {
            let (a, b) = (t.pos(f, h), t.pos(f, k));
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .collect();
    thigh.sort_by(f64::total_cmp);
    let m = thigh[thigh.len() / 2];
    assert!((0.3..0.5).contains(&m), "thigh {m:.3} m");
}

#[test]
fn marker_gaps_are_missing() {
    let Some(d) = load("btk/sub_labels.c3d") else {
        return;
    };
    // Its heel markers are gaps on every frame (zeros, negative residual): the heels are missing throughout.
    let nj = d.raw.n_joints();
    let h = d
        .raw
        .joint_names
        .iter()
        .position(|n| n == "left_heel")
        .unwrap();
    assert!((0..d.raw.n_frames()).all(|f| d.raw.positions[f * nj + h].iter().all(|v| v.is_nan())));
}

#[test]
fn corrupt_c3d_is_an_error_not_a_panic() {
    let Some(p) = gait("gaitalytics/test_small.c3d") else {
        return;
    };
    let bytes = std::fs::read(&p).unwrap();
    for cut in [0, 100, 511, 512, 600, 3000, 20000, bytes.len() / 2] {
        let r = take::read_bytes(&bytes[..cut], Path::new("x.c3d"), &ReadOptions::default());
        assert!(r.is_err(), "cut at {cut} read");
    }
    let mut b = bytes.clone();
    for i in (512..4096).step_by(7) {
        b[i] = b[i].wrapping_mul(31).wrapping_add(7);
    }
    assert!(take::read_bytes(&b, Path::new("x.c3d"), &ReadOptions::default()).is_err());
    // Sniffed from content without the extension.
    let t = take::read_bytes(&bytes, Path::new("x.bin"), &ReadOptions::default()).unwrap();
    assert_eq!(t.format, take::Format::C3d);
}

#[test]
fn labels_csv_may_leave_frames_out_and_events_label_a_c3d() {
    use footplant::train::labels;
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("l.csv");
    std::fs::write(&p, "frame,left,right\n0,1,\n1,-,0\n2,0,1\n").unwrap();
    let t = labels::read_truth(&p, Path::new("take.csv"), 3).unwrap();
    assert_eq!(t[0], vec![Some(true), None, Some(false)]);
    assert_eq!(t[1], vec![None, Some(false), Some(true)]);
    // The strict reader (lock --plants, train) still refuses an empty cell.
    assert!(labels::read_labels(&p, 3).is_err());
    let Some(c) = gait("gaitalytics/test_small.c3d") else {
        return;
    };
    let n = take::read(&c, &ReadOptions::default()).unwrap().n_frames();
    let ev = labels::read_truth(Path::new(labels::FROM_EVENTS), &c, n).unwrap();
    let same = labels::read_truth(&c, Path::new("other.csv"), n).unwrap();
    assert_eq!(ev, same);
    let known = ev
        .iter()
        .map(|v| v.iter().filter(|x| x.is_some()).count())
        .sum::<usize>();
    // SOURCE.txt: the 13 events cover 74-94 % of the frames.
    assert!(
        known > n * 2 * 70 / 100 && known < n * 2 * 95 / 100,
        "{known} of {}",
        2 * n
    );
    let (a, b, l) = labels::labelled_span(&ev).unwrap();
    assert!(a > 0 && b < n && l[0].len() == b - a);
    assert!(labels::read_truth(&c, &c, n + 1).is_err());
}

#[test]
fn detect_writes_gait_events_from_its_plants() {
    let Some(p) = gait("btk/PiG_Motion-FlatFoot-Full.c3d") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (csv, ev) = (dir.path().join("d.csv"), dir.path().join("e.csv"));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_footplant"))
        .args(["detect", "-q"])
        .arg(&p)
        .arg("-o")
        .arg(&csv)
        .arg("--events")
        .arg(&ev)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let labels = footplant::train::labels::read_labels(&csv, 315).unwrap();
    let text = std::fs::read_to_string(&ev).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("foot,event,frame,time"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() >= 8, "{text}");
    for r in &rows {
        let k = if r[0] == "left" { 0 } else { 1 };
        let f: usize = r[2].parse().unwrap();
        let t: f64 = r[3].parse().unwrap();
        assert!((t - f as f64 / 100.0).abs() < 1e-6);
        // A heel strike is a plant's first frame, a toe off the first frame after a plant.
        match r[1] {
            "heel_strike" => assert!(labels[k][f] && !labels[k][f - 1], "{r:?}"),
            "toe_off" => assert!(!labels[k][f] && labels[k][f - 1], "{r:?}"),
            e => panic!("event {e}"),
        }
    }
    // Every edge of the plants is an event.
    let edges: usize = (0..2)
        .map(|k| {
            (1..315)
                .filter(|f| labels[k][*f] != labels[k][f - 1])
                .count()
        })
        .sum();
    assert_eq!(edges, rows.len());
}

/// `n` Kinect-like copies of the physical track's clips named `names` (each must be there), or None with a
/// message when `needs` (a recording under gait/) is absent.
fn physical_copies(
    needs: &str,
    names: &[&str],
    n: usize,
) -> Option<Vec<footplant::eval::physical::Copy>> {
    use footplant::eval::physical;
    gait(needs)?;
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let clips: Vec<_> = physical::clips(&data)
        .unwrap()
        .into_iter()
        .filter(|c| names.contains(&c.name.as_str()))
        .collect();
    assert_eq!(clips.len(), names.len());
    let noise = footplant::simulate::NoiseParams::embedded().unwrap();
    Some(physical::copies(&clips, &noise, n).unwrap())
}

#[test]
fn physical_track_copies_carry_truth_and_write_the_agreed_layout() {
    use footplant::eval::physical;
    let Some(copies) = physical_copies(
        "gaitalytics/test_small.c3d",
        &["test_small", "fukuchi_WBDS19walkT01_w1"],
        1,
    ) else {
        return;
    };
    for c in &copies {
        let n = c.take.n_frames();
        assert!((1.0 / c.take.median_dt() - 30.0).abs() < 0.5);
        let known = c.truth[0].iter().filter(|v| v.is_some()).count();
        assert!(known > n / 2, "{}: {known} of {n} labelled", c.name);
        // The reference rule of the clean clip, carried like the truth: one label per frame, and mostly the
        // truth's (the physical track scores it as its last row: 95.24 % over all copies on 2026-12-24).
        let (mut same, mut scored) = (0, 0);
        for f in 0..2 {
            assert_eq!(c.reference[f].len(), n);
            for (r, t) in c.reference[f].iter().zip(&c.truth[f]) {
                if let Some(t) = t {
                    scored += 1;
                    same += usize::from(r == t);
                }
            }
        }
        assert!(same * 10 > scored * 9, "{}: {same} of {scored}", c.name);
        // Every carried truth event sits on a change of the carried labels, near its own time.
        assert!(c.events.len() >= 4, "{}", c.name);
        for e in &c.events {
            let want = e.kind == EventKind::Strike;
            assert_eq!(c.truth[e.foot][e.frame], Some(want));
            assert_eq!(c.truth[e.foot][e.frame - 1], Some(!want));
            assert!((c.take.times[e.frame] - e.time).abs() < 0.05, "{e:?}");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    physical::write_copies(&copies, dir.path()).unwrap();
    let manifest = std::fs::read_to_string(dir.path().join("manifest.csv")).unwrap();
    assert!(manifest.starts_with("copy,subject,clip,source,seed,frames,fps\n"));
    assert_eq!(manifest.lines().count(), 3);
    for c in &copies {
        let t = take::read(
            &dir.path().join(format!("{}.csv", c.name)),
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!(t.n_frames(), c.take.n_frames());
        let l = footplant::train::labels::read_truth(
            &dir.path().join(format!("{}_labels.csv", c.name)),
            Path::new("x.csv"),
            t.n_frames(),
        )
        .unwrap();
        assert_eq!(l, c.truth);
        let ev =
            std::fs::read_to_string(dir.path().join(format!("{}_events.csv", c.name))).unwrap();
        assert_eq!(ev.lines().count(), c.events.len() + 1);
    }
    // Scoring the truth itself: every frame right, every event found within half a frame.
    let mut r = physical::MethodResult::default();
    for c in &copies {
        let labels = c
            .truth
            .clone()
            .map(|v| v.into_iter().map(|b| b == Some(true)).collect());
        let det: Vec<_> = c
            .events
            .iter()
            .map(|e| (e.foot, e.kind, c.take.times[e.frame]))
            .collect();
        physical::score_copy(&mut r, &c.subject, &c.truth, &c.events, &labels, &det);
    }
    assert_eq!(r.counts.correct, r.counts.total);
    assert_eq!(r.missed, [0, 0]);
    assert!(physical::median_p90(&r.strike_ms).1 <= 1000.0 / 30.0);
}

#[test]
fn the_shipped_decoder_keeps_its_accuracy_on_the_force_plate_walks() {
    // The physical track with the embedded model and its own decoder, as `footplant eval --physical` scores
    // its first row: 96.77 % per frame on 2026-12-24 since the floor and the foot levels are measured where the
    // feet were seen (95.84 % before it, 94.70 % before the floor fit's annealed start; docs/evaluation.md,
    // "Physical track"). The lifted-foot cost shipped before, 8 over 5-10 cm, charged
    // standing feet the copies read 5-8 cm up.
    use footplant::eval::physical;
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    if gait("gaitalytics/test_small.c3d").is_none() {
        return;
    }
    let clips = physical::clips(&data).unwrap();
    let noise = footplant::simulate::NoiseParams::embedded().unwrap();
    let copies = physical::copies(&clips, &noise, physical::COPIES).unwrap();
    let model = footplant::model::Model::embedded().unwrap();
    let score = |support: Option<footplant::detect::support::SupportSettings>| {
        let mut r = physical::MethodResult::default();
        let opts = footplant::pipeline::DetectOptions {
            support,
            ..Default::default()
        };
        for c in &copies {
            let det = footplant::pipeline::detect(&c.take, &model, &opts).unwrap();
            physical::score_copy(&mut r, &c.subject, &c.truth, &c.events, &det.labels, &[]);
        }
        r.counts.accuracy()
    };
    let shipped = score(None);
    assert!(shipped >= 0.965, "{shipped}");
    let before = score(Some(footplant::detect::support::SupportSettings {
        foot_lift_cost: 8.0,
        foot_lift_lo_m: 0.05,
        foot_lift_hi_m: 0.10,
        ..model.smoothing.support
    }));
    eprintln!("physical per frame: shipped {shipped:.4}, the lifted-foot cost before {before:.4}");
    assert!(before < shipped - 0.005, "{before} {shipped}");
}

/// The floor of a long walk toward the sensor is fitted end to end (`signal::ground`, step 5). On the third
/// Kinect-like copy of the first 6 s of Fukuchi's WBDS19 walk (2.7 m toward the sensor, the skeleton's up 3.3
/// degrees off the floor), the fit from the skeleton's up alone locked onto the far half: 80 % of the candidates
/// kept, 6.5 cm RMS, the toes reading 14 cm over the plane at the near end, and 104 of its 313 scored frame-feet
/// wrong on the physical track. Annealed, it fits the whole walk.
#[test]
fn a_long_walk_copy_gets_its_floor_fitted_end_to_end() {
    let Some(copies) = physical_copies(
        "fukuchi/fukuchi_WBDS19walkT01.c3d",
        &["fukuchi_WBDS19walkT01_w0"],
        footplant::eval::physical::COPIES,
    ) else {
        return;
    };
    let c = &copies[2];
    assert_eq!(c.name, "fukuchi_WBDS19walkT01_w0_k2");
    let a = footplant::pipeline::analyse(&c.take, &Default::default()).unwrap();
    let g = a.ground;
    eprintln!("{}: {g:?}", c.name);
    assert!(g.residual_m < 0.02, "{g:?}");
    assert!(g.inlier_fraction > 0.85, "{g:?}");
    // The lower toe stands on the plane at both ends of the walk (the median over each end's first/last second).
    let (lt, rt) = (
        c.take.joint(Role::LeftToe).unwrap(),
        c.take.joint(Role::RightToe).unwrap(),
    );
    let nj = c.take.n_joints();
    let lower: Vec<f64> = (0..c.take.n_frames())
        .filter_map(|f| {
            let (p, q) = (c.take.positions[f * nj + lt], c.take.positions[f * nj + rt]);
            (p[0].is_finite() && q[0].is_finite()).then(|| g.plane.height(p).min(g.plane.height(q)))
        })
        .collect();
    let med = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let n = lower.len();
    let (first, last) = (med(&lower[..30]), med(&lower[n - 30..]));
    assert!(
        first.abs() < 0.04 && last.abs() < 0.04,
        "lower toe over the floor: {first} m in the first second, {last} m in the last"
    );
}
