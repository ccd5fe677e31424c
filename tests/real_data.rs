//! Integration tests over every real take in `../shared/data` (Kinder-Gator, UTKinect, UCalgary, Khokhlova,
//! CMU, Bandai-Namco). That folder only exists inside the workplace; elsewhere every test prints why it skips
//! and passes.
//!
//! Every expected count (frames, joints, repeated ids, rows without a body, inferred joints, times) is derived
//! here from the file's own text, independently of the readers under test. The numeric bounds on the ground
//! estimate and leg lengths were set after measuring the real values (quoted next to each bound) with margin.

mod common;
use common::{data_dir, data_file};
use footplant::model::Model;
use footplant::output;
use footplant::pipeline::{self, DetectOptions, Detection};
use footplant::signal::sampling::Samples;
use footplant::take::{self, Role, Skeleton, Take, TimeSource, Tracking, Units};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------------------------------------
// Helpers

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let rd = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for e in rd {
        let p = e.expect("directory entry").path();
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// Every file under `root/rel` whose name satisfies `keep`, sorted. Panics when there is none: the data folder
/// exists, so an empty selection means the layout changed and the test would pass vacuously.
fn files(root: &Path, rel: &str, keep: impl Fn(&str) -> bool) -> Vec<PathBuf> {
    let dir = root.join(rel);
    assert!(dir.is_dir(), "{} is missing", dir.display());
    let mut all = Vec::new();
    walk(&dir, &mut all);
    let mut v: Vec<PathBuf> = all
        .into_iter()
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(&keep))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no take files found in {}", dir.display());
    v
}

fn name(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}

/// The file's lines that hold anything but whitespace (trimmed).
fn nonblank_lines(p: &Path) -> Vec<String> {
    let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    String::from_utf8_lossy(&bytes)
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect()
}

/// The integer after "Frames:" in a BVH's MOTION section.
fn bvh_frames(p: &Path) -> usize {
    nonblank_lines(p)
        .iter()
        .skip_while(|l| !l.eq_ignore_ascii_case("MOTION"))
        .find_map(|l| l.strip_prefix("Frames:").map(|v| v.trim().parse().unwrap()))
        .unwrap_or_else(|| panic!("{}: no Frames: line", p.display()))
}

/// Joints a BVH declares: ROOT, JOINT and End Site entries of its hierarchy (the reader keeps end sites).
fn bvh_declared_joints(p: &Path) -> usize {
    nonblank_lines(p)
        .iter()
        .take_while(|l| !l.eq_ignore_ascii_case("MOTION"))
        .filter(|l| {
            let first = l.split_whitespace().next().unwrap_or("");
            first == "ROOT" || first == "JOINT" || first == "End"
        })
        .count()
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn median(v: &mut [f64]) -> f64 {
    percentile(v, 0.5)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Median over frames and both legs of hip-knee + knee-ankle (metres), using the take's roles.
fn leg_length(take: &Take) -> f64 {
    let mut legs = Vec::new();
    for f in 0..take.n_frames() {
        for (h, k, a) in [
            (Role::LeftHip, Role::LeftKnee, Role::LeftAnkle),
            (Role::RightHip, Role::RightKnee, Role::RightAnkle),
        ] {
            let p = |r: Role| take.pos(f, take.joint(r).expect("leg role"));
            let l = dist(p(h), p(k)) + dist(p(k), p(a));
            if l.is_finite() {
                legs.push(l);
            }
        }
    }
    assert!(!legs.is_empty(), "{}: no complete leg", take.name());
    median(&mut legs)
}

/// Run `f` over the files on every core, largest file first (the CMU set alone is seconds of debug-build
/// work per long clip); results in the order of `files`.
fn par_map<T: Send>(files: &[PathBuf], f: impl Fn(&Path) -> T + Sync) -> Vec<T> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut order: Vec<usize> = (0..files.len()).collect();
    order.sort_by_key(|i| std::cmp::Reverse(std::fs::metadata(&files[*i]).map_or(0, |m| m.len())));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<T>>> = Mutex::new((0..files.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads.min(files.len()))
            .map(|_| {
                s.spawn(|| loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = order.get(k) else { break };
                    let r = f(&files[i]);
                    results.lock().unwrap_or_else(|e| e.into_inner())[i] = Some(r);
                })
            })
            .collect();
        for w in workers {
            if let Err(e) = w.join() {
                std::panic::resume_unwind(e);
            }
        }
    });
    results
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .map(|r| r.expect("every file was processed"))
        .collect()
}

struct Checked {
    take: Take,
    det: Detection,
}

/// The checks every real file must pass: it reads, has the frame count the file states, a clock starting at 0
/// that never goes back, consistent array shapes, and a detection with the embedded model whose labels,
/// probabilities, segments and CSV agree with the take.
fn check_common(path: &Path, expected_frames: usize) -> Checked {
    let n = name(path);
    let take =
        take::read(path, &Default::default()).unwrap_or_else(|e| panic!("{n}: read failed: {e}"));
    let nf = take.n_frames();
    let nj = take.n_joints();
    assert_eq!(nf, expected_frames, "{n}: frame count");
    assert_eq!(take.positions.len(), nf * nj, "{n}: positions shape");
    assert_eq!(take.tracking.len(), nf * nj, "{n}: tracking shape");
    assert_eq!(take.times[0], 0.0, "{n}: clock must start at 0");
    assert!(take.times.iter().all(|t| t.is_finite()), "{n}: times");
    for (f, w) in take.times.windows(2).enumerate() {
        assert!(w[1] >= w[0], "{n}: time goes back at frame {}", f + 1);
    }
    assert!(*take.times.last().unwrap() > 0.0, "{n}: zero duration");
    // Present joints are finite metres of a plausible size; missing ones are NaN and flagged.
    for (i, (p, t)) in take.positions.iter().zip(&take.tracking).enumerate() {
        if *t == Tracking::Missing {
            assert!(
                p.iter().all(|v| v.is_nan()),
                "{n}: missing joint {i} not NaN"
            );
        } else {
            assert!(
                p.iter().all(|v| v.is_finite() && v.abs() < 100.0),
                "{n}: joint value {i} {p:?}"
            );
        }
    }

    let model = Model::embedded().expect("embedded model loads");
    let det = pipeline::detect(&take, &model, &DetectOptions::default())
        .unwrap_or_else(|e| panic!("{n}: detect failed: {e}"));
    for foot in 0..2 {
        assert_eq!(det.labels[foot].len(), nf, "{n}: labels length");
        assert_eq!(det.probs[foot].len(), nf, "{n}: probs length");
        assert!(
            det.probs[foot]
                .iter()
                .all(|p| p.is_finite() && (0.0..=1.0).contains(p)),
            "{n}: a probability outside [0, 1]"
        );
        // Segments are exactly the runs of planted frames.
        let mut from_segments = vec![false; nf];
        for s in &det.segments[foot] {
            assert!(
                s.start_frame <= s.end_frame && s.end_frame < nf,
                "{n}: segment range"
            );
            assert_eq!(s.start_time, take.times[s.start_frame]);
            assert_eq!(s.end_time, take.times[s.end_frame]);
            from_segments[s.start_frame..=s.end_frame].fill(true);
        }
        assert_eq!(from_segments, det.labels[foot], "{n}: segments vs labels");
    }
    assert!(det.ground.residual_m.is_finite(), "{n}: ground residual");

    let csv = output::detection_csv(&take, &det);
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "frame,time,left,right,left_p,right_p", "{n}");
    assert_eq!(lines.len(), nf + 1, "{n}: CSV rows");
    for (f, l) in lines[1..].iter().enumerate() {
        let c: Vec<&str> = l.split(',').collect();
        assert_eq!(c.len(), 6, "{n}: row {f}");
        assert_eq!(c[0].parse::<usize>().unwrap(), f);
        assert_eq!(c[2], if det.labels[0][f] { "1" } else { "0" });
        assert_eq!(c[3], if det.labels[1][f] { "1" } else { "0" });
    }
    Checked { take, det }
}

/// Fraction of frames labelled planted, both feet pooled.
fn planted_fraction(det: &Detection) -> f64 {
    let n = det.labels[0].len() + det.labels[1].len();
    det.labels.iter().flatten().filter(|b| **b).count() as f64 / n as f64
}

// ---------------------------------------------------------------------------------------------------------
// Kinect v1

#[test]
fn kinder_gator_every_csv() {
    let Some(root) = data_dir() else { return };
    let paths = files(&root, "kinect_v1/kinder_gator", |n| n.ends_with(".csv"));
    let raise = par_map(&paths, |p| {
        let n = name(p);
        let lines = nonblank_lines(p);
        let c = check_common(p, lines.len() - 1);
        let t = &c.take;
        assert_eq!(t.n_joints(), 20, "{n}");
        assert_eq!(t.skeleton, Skeleton::KinectV1, "{n}");
        assert_eq!(t.units, Units::M, "{n}");
        assert_eq!(t.time_source, TimeSource::File, "{n}");
        // ~30 fps sensor clock; measured median steps 32-33 ms.
        let dt = t.median_dt();
        assert!((0.025..0.040).contains(&dt), "{n}: median step {dt}");
        // The clock is the Timestamp column (ms) from the first row.
        let ts: Vec<f64> = lines[1..]
            .iter()
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        for f in 0..t.n_frames() {
            let want = (ts[f] - ts[0]) / 1000.0;
            assert!((t.times[f] - want).abs() < 1e-9, "{n}: time of frame {f}");
        }
        // Metres were detected from the skeleton: adults' and children's legs (measured 0.47-0.86 m).
        let leg = leg_length(t);
        assert!((0.4..1.0).contains(&leg), "{n}: leg {leg} m");
        n.contains("Raise-your-hand")
            .then(|| planted_fraction(&c.det))
    });
    // "Raise your hand" is the both-feet-planted control. Measured planted fractions 0.74-1.00 per take;
    // the bound leaves room for model changes but catches a detector that stops seeing still feet.
    let raise: Vec<f64> = raise.into_iter().flatten().collect();
    assert!(!raise.is_empty());
    let mean = raise.iter().sum::<f64>() / raise.len() as f64;
    eprintln!("kinder-gator raise-your-hand planted fractions {raise:.2?}");
    assert!(
        mean > 0.6,
        "standing control planted only {mean:.2} of frames"
    );
}

#[test]
fn utkinect_every_file() {
    let Some(root) = data_dir() else { return };
    let paths = files(&root, "kinect_v1/utkinect", |n| {
        n.starts_with("joints_") && n.ends_with(".txt")
    });
    par_map(&paths, |p| {
        let n = name(p);
        let lines = nonblank_lines(p);
        let c = check_common(p, lines.len());
        let t = &c.take;
        assert_eq!(t.n_joints(), 20, "{n}");
        assert_eq!(t.skeleton, Skeleton::KinectV1, "{n}");
        assert_eq!(t.units, Units::M, "{n}");
        assert_eq!(
            t.time_source,
            TimeSource::FrameIds { fps: 30.0 },
            "{n}: frame ids over the default 30 fps"
        );
        let ids: Vec<f64> = lines
            .iter()
            .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
            .collect();
        for f in 0..t.n_frames() {
            let want = (ids[f] - ids[0]) / 30.0;
            assert!((t.times[f] - want).abs() < 1e-9, "{n}: time of frame {f}");
        }
        // Repeated ids (two rows, one time) are merged into one sample each.
        let repeats = ids.windows(2).filter(|w| w[0] == w[1]).count();
        assert!(repeats > 0, "{n}: the UTKinect files all repeat some ids");
        let s = Samples::from_take(t);
        assert_eq!(s.repeated_times, repeats, "{n}");
        assert_eq!(s.len(), t.n_frames() - repeats - s.repeated_poses, "{n}");
        let leg = leg_length(t);
        assert!(
            (0.6..1.0).contains(&leg),
            "{n}: leg {leg} m (measured 0.76-0.89)"
        );
    });
}

// ---------------------------------------------------------------------------------------------------------
// Kinect v2

#[test]
fn ucalgary_every_geometric_positions_csv() {
    let Some(root) = data_dir() else { return };
    let paths = files(&root, "kinect_v2/ucalgary", |n| {
        n.contains("GeometricPositions") && n.ends_with(".csv")
    });
    let residuals = par_map(&paths, |p| {
        let n = name(p);
        let lines = nonblank_lines(p);
        let c = check_common(p, lines.len() - 1);
        let t = &c.take;
        assert_eq!(
            t.n_frames(),
            120,
            "{n}: every UCalgary run is 4 s at 30 fps"
        );
        assert_eq!(t.n_joints(), 18, "{n}");
        assert_eq!(t.skeleton, Skeleton::KinectV2, "{n}");
        assert_eq!(t.units, Units::M, "{n}");
        assert_eq!(
            t.time_source,
            TimeSource::Fps { fps: 30.0 },
            "{n}: no clock"
        );
        assert!((t.median_dt() - 1.0 / 30.0).abs() < 1e-12, "{n}");
        // No tracking-state column: everything present is tracked.
        assert!(
            t.tracking.iter().all(|s| *s != Tracking::Inferred),
            "{n}: no inferred state without a state column"
        );
        c.det.ground.residual_m
    });
    // Measured over the 52 runs: median 1.4 cm, 45 of 52 under 3 cm, worst 15 cm. The outliers are real: as
    // the walker nears the sensor the feet leave its view and Kinect v2 extrapolates them (sub6/Run2 feet drop
    // from y = -0.2 m to -0.84 m and jump back to -0.3 m within the take), so there is no single floor plane.
    let mut r = residuals.clone();
    let med = median(&mut r);
    let under = residuals.iter().filter(|v| **v < 0.03).count();
    eprintln!(
        "ucalgary ground residual: median {med:.4} m, {under} of {} under 3 cm",
        residuals.len()
    );
    assert!(med < 0.02, "median residual {med}");
    assert!(
        under as f64 >= 0.75 * residuals.len() as f64,
        "only {under} of {} runs have a ground residual under 3 cm",
        residuals.len()
    );
    assert!(residuals.iter().all(|v| *v < 0.25), "{residuals:?}");
}

#[test]
fn khokhlova_body_stream() {
    let Some(root) = data_dir() else { return };
    let paths = files(&root, "kinect_v2/khokhlova", |n| {
        n.starts_with("JointsInfo") && n.ends_with(".txt")
    });
    par_map(&paths, |p| {
        let n = name(p);
        let lines = nonblank_lines(p);
        // Lines without a body are kept as frames, so every non-empty line is one.
        let c = check_common(p, lines.len());
        let t = &c.take;
        assert_eq!(t.n_joints(), 25, "{n}");
        assert_eq!(t.skeleton, Skeleton::KinectV2, "{n}");
        assert_eq!(t.units, Units::M, "{n}");
        assert_eq!(t.time_source, TimeSource::File, "{n}");
        let toks: Vec<Vec<f64>> = lines
            .iter()
            .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect();
        for f in 0..t.n_frames() {
            let want = (toks[f][1] - toks[0][1]) / 1000.0;
            assert!((t.times[f] - want).abs() < 1e-9, "{n}: time of frame {f}");
        }
        let mut bodiless = 0;
        let mut inferred_in_file = 0;
        for (f, row) in toks.iter().enumerate() {
            let all_missing = (0..25).all(|j| t.state(f, j) == Tracking::Missing);
            if row.len() != 202 {
                bodiless += 1;
                assert!(all_missing, "{n}: line {} has no body", t.lines[f]);
                continue;
            }
            for j in 0..25 {
                let b = 2 + 8 * j;
                let zero = row[b + 1] == 0.0 && row[b + 2] == 0.0 && row[b + 3] == 0.0;
                let want = match row[b] as i64 {
                    _ if zero => Tracking::Missing,
                    0 => Tracking::Missing,
                    1 => Tracking::Inferred,
                    _ => Tracking::Tracked,
                };
                assert_eq!(t.state(f, j), want, "{n}: frame {f} joint {j}");
                inferred_in_file += usize::from(want == Tracking::Inferred);
            }
        }
        assert!(bodiless > 0, "{n}: the file has frames without a body");
        assert!(inferred_in_file > 0, "{n}: the file has inferred joints");
        assert_eq!(
            t.metadata.get("frames_without_body"),
            Some(&bodiless.to_string()),
            "{n}"
        );
        let missing_rows = (0..t.n_frames())
            .filter(|f| (0..25).all(|j| t.state(*f, j) == Tracking::Missing))
            .count();
        assert!(missing_rows >= bodiless, "{n}");
        // The feet are tracked on enough frames for a floor.
        assert!(
            c.det.ground.residual_m < 0.1,
            "{n}: {}",
            c.det.ground.residual_m
        );
    });
}

// ---------------------------------------------------------------------------------------------------------
// Mocap

#[test]
fn cmu_every_bvh() {
    let Some(root) = data_dir() else { return };
    let paths = files(&root, "mocap/cmu", |n| n.ends_with(".bvh"));
    let walk_residual = par_map(&paths, |p| {
        let n = name(p);
        let c = check_common(p, bvh_frames(p));
        let t = &c.take;
        assert_eq!(t.n_joints(), bvh_declared_joints(p), "{n}");
        assert_eq!(t.skeleton, Skeleton::Cmu, "{n}");
        assert_eq!(t.units, Units::Cmu, "{n}");
        assert_eq!(t.time_source, TimeSource::File, "{n}");
        let fps = 1.0 / t.median_dt();
        assert!((fps - 120.0).abs() < 0.01, "{n}: {fps} fps");
        // Measured 0.79-0.86 m over the clips.
        let leg = leg_length(t);
        assert!((0.7..1.0).contains(&leg), "{n}: leg {leg} m");
        (n == "02_01.bvh").then_some(c.det.ground.residual_m)
    });
    // 02_01 is a plain walk on a flat floor: measured residual 4.3 mm.
    match walk_residual.into_iter().flatten().next() {
        Some(r) => assert!(r.is_finite() && r < 0.015, "02_01 ground residual {r}"),
        None => panic!("mocap/cmu/02_01.bvh is missing"),
    }
}

#[test]
fn bandai_every_bvh() {
    let Some(root) = data_dir() else { return };
    let paths = files(&root, "mocap/bandai", |n| n.ends_with(".bvh"));
    par_map(&paths, |p| {
        let n = name(p);
        let c = check_common(p, bvh_frames(p));
        let t = &c.take;
        assert_eq!(t.n_joints(), bvh_declared_joints(p), "{n}");
        assert_eq!(t.skeleton, Skeleton::Bandai, "{n}");
        assert_eq!(t.units, Units::Cm, "{n}");
        let fps = 1.0 / t.median_dt();
        assert!((fps - 30.0).abs() < 0.01, "{n}: {fps} fps");
        let leg = leg_length(t);
        assert!(
            (0.7..1.0).contains(&leg),
            "{n}: leg {leg} m (measured 0.80)"
        );
        // The floor is flat (y = 0 in the capture): the fitted plane is near horizontal. Locomotion covers
        // metres of floor, which pins the tilt down (measured 0.1-1.9 deg). The in-place kick does not: the
        // ridge pulls the normal toward the skeleton's up direction, which leans with the kicker (measured
        // 5.2 deg, 0.5 deg from the skeleton's up).
        let g = &c.det.ground;
        let tilt = g.plane.normal[1].clamp(-1.0, 1.0).acos().to_degrees();
        let max_tilt = if n.contains("_kick") { 8.0 } else { 3.0 };
        assert!(tilt < max_tilt, "{n}: floor tilted {tilt} deg: {g:?}");
        // Toe joints rest on the estimated ground: their 5th-percentile height is near 0.
        let mut h: Vec<f64> = (0..t.n_frames())
            .flat_map(|f| {
                [Role::LeftToe, Role::RightToe]
                    .map(|r| g.plane.height(t.pos(f, t.joint(r).unwrap())))
            })
            .collect();
        let p5 = percentile(&mut h, 0.05);
        // Walking (long stance phases): measured |p5| 0.2-0.9 cm. Running and dashing: measured up to 5.1 cm
        // (dash_active): with flight phases the robust fit through the lower toe settles between stance and
        // flight heights instead of on the stance level; see the report that came with these tests.
        let bound = if n.contains("_walk") { 0.015 } else { 0.06 };
        assert!(p5.abs() < bound, "{n}: toe 5th-percentile height {p5} m");
    });
}

/// The real-Kinect truth of a take with a body switch is judged per stretch, with the floor detection gives
/// each (issue 18): UTKinect s03_e01 switches at frame 506 to a body 1.2 m to the side, standing. Judged on the
/// whole take with the first body's floor levels, 251 of that stretch's 257 frames went into the truth as a
/// lifted left foot, and the shipped detector's "planted" counted as errors.
#[test]
fn real_truth_after_a_body_switch_uses_the_stretch_floor() {
    let Some(p) = data_file("kinect_v1/utkinect/joints_s03_e01.txt") else {
        return;
    };
    let t = take::read(&p, &Default::default()).unwrap();
    let b = t.glitches.breaks.first().map(|b| b.frame);
    assert_eq!(b, Some(506), "the body switch this test is about");
    let truth = footplant::eval::real_kinect_truth(
        &t,
        footplant::eval::RealProtocol::for_name("joints_s03_e01"),
    )
    .unwrap();
    let after = &truth[0][506..];
    let lifted = after.iter().filter(|v| **v == Some(false)).count();
    let planted = after.iter().filter(|v| **v == Some(true)).count();
    eprintln!(
        "s03_e01 after the switch: left lifted {lifted}, planted {planted} of {}",
        after.len()
    );
    assert!(
        lifted * 10 < after.len(),
        "{lifted} of {} frames lifted",
        after.len()
    );
    // The stretch before the switch still has truth to score.
    assert!(truth[0][..506].iter().filter(|v| v.is_some()).count() > 100);
}

/// UCalgary subject4 Run6 starts the way Kinect v2 starts to track: its first four frames hold the feet 15-45 cm
/// up, then the whole skeleton snaps down (the pelvis 4.6 cm lower from frame 3 to frame 4, flat before and
/// after). Read as a fall, that step opened a flight context and left the walker with no foot planted through
/// frame 12; a fall is evidence of flight only after the pelvis rose (`SupportSettings::ballistic_rise_s`), so
/// the left foot, on the floor from frame 4 (the support rule's truth there), carries the walker.
#[test]
fn a_skeleton_that_snaps_down_as_tracking_starts_leaves_the_walker_supported() {
    let Some(p) =
        data_file("kinect_v2/ucalgary/sub4/Run6/subject4_Seq_6_Gen_M_GeometricPositions_AL.csv")
    else {
        return;
    };
    let t = take::read(&p, &Default::default()).unwrap();
    // The snap this test is about, measured on the file's own pelvis (SpineBase) heights along the skeleton's up.
    let pel = t.joint(Role::Pelvis).unwrap();
    let nj = t.joint_names.len();
    let h = |f: usize| t.positions[f * nj + pel][1];
    assert!(h(3) - h(4) > 0.03 && (h(2) - h(3)).abs() < 0.01 && (h(4) - h(5)).abs() < 0.01);
    let model = Model::embedded().unwrap();
    let det = pipeline::detect(&t, &model, &DetectOptions::default()).unwrap();
    let truth =
        footplant::eval::real_kinect_truth(&t, footplant::eval::RealProtocol::for_name("subject4"))
            .unwrap();
    for (f, left_truth) in truth[0].iter().enumerate().take(13).skip(4) {
        assert!(
            det.labels[0][f] || det.labels[1][f],
            "frame {f}: no foot planted"
        );
        if *left_truth == Some(true) {
            assert!(
                det.labels[0][f],
                "frame {f}: the truth's supporting left foot is not planted"
            );
        }
    }
    // Without the rise gate the same take is left unsupported there: the test measures the gate, not the take.
    // The snap's fall also shows as a lone sample of evidence (`context_alone_s`), which alone opens no flight
    // context either, so the gate is measured with that rule off too: each of the two holds the walker.
    let mut old = model.clone();
    old.smoothing.support.ballistic_rise_s = 0.0;
    old.smoothing.support.context_alone_s = 0.0;
    let det = pipeline::detect(&t, &old, &DetectOptions::default()).unwrap();
    assert!((4..=12).any(|f| !det.labels[0][f] && !det.labels[1][f]));
    let mut gate_off = model.clone();
    gate_off.smoothing.support.ballistic_rise_s = 0.0;
    let det = pipeline::detect(&t, &gate_off, &DetectOptions::default()).unwrap();
    assert!((4..=12).all(|f| det.labels[0][f] || det.labels[1][f]));
}

#[test]
fn a_sitter_on_a_high_stool_is_held_by_the_seat_not_by_a_foot() {
    let Some(p) = data_file("mocap/cmu/14_27.bvh") else {
        return;
    };
    let t = take::read(&p, &Default::default()).unwrap();
    // CMU 14_27, "sit on high stool, stand up": frames where the reference rule has both feet lifted for at
    // least a second (the sitter's feet off the floor), measured on the clean clip itself.
    let truth = footplant::train::labels::reference_labels(&t).unwrap();
    let n = t.n_frames();
    let both_up: Vec<bool> = (0..n).map(|f| !truth[0][f] && !truth[1][f]).collect();
    let fps = 120;
    let seated: Vec<usize> = (fps / 2..n.saturating_sub(fps / 2))
        .filter(|&f| both_up[f - fps / 2..f + fps / 2].iter().all(|b| *b))
        .collect();
    assert!(
        seated.len() > 600,
        "{} seated frames: the clip holds a long sit",
        seated.len()
    );
    let model = Model::embedded().unwrap();
    let unplanted = |d: &Detection| {
        seated
            .iter()
            .filter(|&&f| !d.labels[0][f] && !d.labels[1][f])
            .count() as f64
            / seated.len() as f64
    };
    let det = pipeline::detect(&t, &model, &DetectOptions::default()).unwrap();
    let mut off = model.clone();
    off.smoothing.support.seated_lift_m = 0.0;
    let det_off = pipeline::detect(&t, &off, &DetectOptions::default()).unwrap();
    eprintln!(
        "{} seated frames, neither foot planted on {:.4} (without the seated evidence {:.4})",
        seated.len(),
        unplanted(&det),
        unplanted(&det_off)
    );
    // Measured on the clean clip (2026-12-24): 1,271 seated frames, neither foot planted on 0.8938 of them,
    // 0.8718 without the seated evidence (the lower foot kept down for the body). The Kinect-like copies,
    // whose feet read higher, gain more: docs/evaluation.md, "A seated body".
    assert!(unplanted(&det) > 0.88, "{}", unplanted(&det));
    assert!(unplanted(&det_off) + 0.01 < unplanted(&det));
}

#[test]
fn a_hoppers_moving_foot_is_not_held_planted_through_the_hop() {
    let (Some(hop), Some(kick)) = (
        data_file("mocap/cmu/49_02.bvh"),
        data_file(
            "kinect_v1/kinder_gator/Children/POSE-p106_52-Kick-a-ball-as-far-as-you-can-with-the-other-leg-1455361746534.csv",
        ),
    ) else {
        return;
    };
    let model = Model::embedded().unwrap();
    let mut off = model.clone();
    off.smoothing.support.fast_foot_cost = 0.0;
    // CMU 49_02, "hop on one foot + jumps": frames where the reference rule on the clean clip has both feet
    // lifted (the hops' flights), and of them those detected with neither foot planted.
    let t = take::read(&hop, &Default::default()).unwrap();
    let truth = footplant::train::labels::reference_labels(&t).unwrap();
    let det = pipeline::detect(&t, &model, &DetectOptions::default()).unwrap();
    let det_off = pipeline::detect(&t, &off, &DetectOptions::default()).unwrap();
    let n = t.n_frames();
    let flights: Vec<usize> = (0..n).filter(|&f| !truth[0][f] && !truth[1][f]).collect();
    let kept = |d: &Detection| {
        flights
            .iter()
            .filter(|&&f| !d.labels[0][f] && !d.labels[1][f])
            .count()
    };
    let changed: Vec<usize> = (0..n)
        .filter(|&f| (0..2).any(|k| det.labels[k][f] != det_off.labels[k][f]))
        .collect();
    eprintln!(
        "{} flight frames, kept {} (without the moving foot's cost {}); {} frames change",
        flights.len(),
        kept(&det),
        kept(&det_off),
        changed.len()
    );
    assert!(kept(&det) > kept(&det_off));
    // The cost only ever takes a plant away.
    for &f in &changed {
        for k in 0..2 {
            assert!(!det.labels[k][f] || det_off.labels[k][f], "frame {f}");
        }
    }
    // A kicker's standing foot under a pelvis that jolts (Kinder-Gator p106_52, frames 62-63: the standing
    // foot at 0.26-0.35 m/s inside a flight context) is slower than the gate, and keeps its plant.
    let t = take::read(&kick, &Default::default()).unwrap();
    let det = pipeline::detect(&t, &model, &DetectOptions::default()).unwrap();
    let det_off = pipeline::detect(&t, &off, &DetectOptions::default()).unwrap();
    assert_eq!(det.labels, det_off.labels);
    assert!((62..=63).all(|f| det.labels[0][f] || det.labels[1][f]));
    // Without the speed gate (every foot charged inside the context) it loses it.
    let mut ungated = model.clone();
    ungated.smoothing.support.fast_foot_mps = 0.0;
    let det = pipeline::detect(&t, &ungated, &DetectOptions::default()).unwrap();
    assert!((62..=63).any(|f| !det.labels[0][f] && !det.labels[1][f]));
}
