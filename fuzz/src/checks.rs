//! The checks every fuzz target runs, and `tests/fuzz_regressions.rs` replays its inputs through (it includes
//! this file with `#[path]`, so the two can never drift apart).
//!
//! A target passes bytes in; a panic, abort, stack overflow, timeout (libFuzzer's
//! `-timeout`) or memory blow-up (`-rss_limit_mb`) is a finding. Beyond "no crash", the contracts the CLI
//! relies on are asserted, so a violation is a finding too:
//! * an error is one line (the CLI prints it as one line on stderr);
//! * an accepted take has consistent lengths, finite times in order and in-range coordinates;
//! * detection gives one label and one probability in [0, 1] per frame;
//! * the detect CSV has a header and one row per frame; locking returns one position per joint and frame.

use footplant::error::Error;
use footplant::model::Model;
use footplant::pipeline::{self, DetectOptions};
use footplant::take::{self, Format, ReadOptions, Take};
use std::path::Path;
use std::sync::OnceLock;

fn check_error(e: &Error, what: &str) {
    let s = e.to_string();
    assert!(
        !s.contains('\n') && !s.contains('\r'),
        "{what}: error message is not one line: {s:?}"
    );
}

fn check_take(t: &Take, what: &str) {
    let (nf, nj) = (t.n_frames(), t.n_joints());
    assert!(nf >= 2 && nj > 0, "{what}");
    assert_eq!(t.positions.len(), nf * nj, "{what}");
    assert_eq!(t.tracking.len(), nf * nj, "{what}");
    assert!(t.times.iter().all(|v| v.is_finite()), "{what}");
    assert!(t.times.windows(2).all(|w| w[0] <= w[1]), "{what}");
    for p in &t.positions {
        assert!(
            p.iter().all(|v| v.is_nan()) || p.iter().all(|v| v.abs() <= take::MAX_ABS_COORD_M),
            "{what}: {p:?}"
        );
    }
}

/// The embedded default model, parsed once.
fn default_model() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| Model::embedded().expect("the embedded model loads"))
}

/// Detect, write both outputs and lock. Returns without checking further when detection refuses the take (a
/// refusal is fine, a panic is not).
fn detect_and_lock(t: &Take, model: &Model, original: &[u8], what: &str) {
    let det = match pipeline::detect(t, model, &DetectOptions::default()) {
        Ok(d) => d,
        Err(e) => return check_error(&e, what),
    };
    let nf = t.n_frames();
    for foot in 0..2 {
        assert_eq!(det.labels[foot].len(), nf, "{what}");
        assert_eq!(det.probs[foot].len(), nf, "{what}");
        assert!(
            det.probs[foot].iter().all(|p| (0.0..=1.0).contains(p)),
            "{what}: probability outside [0, 1] or NaN"
        );
    }
    let csv = footplant::output::detection_csv(t, &det);
    assert_eq!(csv.lines().count(), nf + 1, "{what}");
    // Stretches between track breaks tile the take, in order, none empty.
    let mut at = 0;
    for s in &det.stretches {
        assert!(
            s.start == at && s.end > s.start,
            "{what}: stretches do not tile the take"
        );
        at = s.end;
    }
    assert_eq!(at, nf, "{what}: stretches do not cover the take");
    let _ = footplant::output::segments_json(t, &det);
    let settings = footplant::lock::LockSettings::for_fps(1.0 / t.median_dt());
    // The CLI's lock: per stretch between track breaks, each with its floor (issue 18).
    match pipeline::lock(
        t,
        &det.stretches,
        [&det.labels[0], &det.labels[1]],
        &settings,
    ) {
        Ok(res) => {
            assert_eq!(res.positions.len(), t.positions.len(), "{what}");
            if let Err(e) = footplant::output::positions_csv(t, original, &res.positions) {
                check_error(&e, what);
            }
        }
        Err(e) => check_error(&e, what),
    }
}

/// The file name each take target reads its bytes as (the name picks the reader and the forced layouts of
/// [`take_bytes`]): the fuzz targets read their inputs through it (`take_target` in lib.rs) and
/// `tests/fuzz_regressions.rs` replays a target's folder under the same name, so a finding replays as found.
pub fn target_file_name(target: &str) -> Option<&'static str> {
    Some(match target {
        "take_csv" => "fuzz.csv",
        "take_text" => "fuzz.txt",
        "take_bvh" => "fuzz.bvh",
        "take_azure" => "fuzz.json",
        "take_ntu" => "fuzz.skeleton",
        "take_msr_action3d" => "fuzz_skeleton3D.txt",
        "take_msrc12" => "fuzz_msrc12.csv",
        "take_kinect_v2_csv" => "fuzz_kinectreader.csv",
        _ => return None,
    })
}

/// Read `data` as a file called `name` (the extension picks the reader, as in the CLI), then detect and lock.
/// Text takes are also read with each text layout forced, since sniffing alone turns most mutants away
/// before the parser sees them; likewise the headerless CSV layouts for names that say which
/// ([`target_file_name`]). Multi-body files are also read following another body.
/// `what` labels every assertion message (the regression test's file name).
pub fn take_bytes(data: &[u8], name: &str, what: &str) {
    let path = Path::new(name);
    let mut formats = vec![None];
    if name.ends_with(".txt") {
        formats.push(Some(Format::UtKinect));
        formats.push(Some(Format::KinectV2Stream));
        formats.push(Some(Format::MsrAction3d));
    }
    if name.contains("msrc12") {
        formats.push(Some(Format::Msrc12));
    }
    if name.contains("kinectreader") {
        formats.push(Some(Format::KinectV2Csv));
    }
    let mut runs: Vec<ReadOptions> = formats
        .into_iter()
        .map(|format| ReadOptions {
            format,
            ..Default::default()
        })
        .collect();
    if name.ends_with(".skeleton") || name.ends_with(".json") {
        // The second body of the NTU seed, and Azure's usual ids.
        for body in [72057594037931187, 1, 2] {
            runs.push(ReadOptions {
                body: Some(body),
                ..Default::default()
            });
        }
    }
    for opts in runs {
        match take::read_bytes(data, path, &opts) {
            Ok(t) => {
                check_take(&t, what);
                detect_and_lock(&t, default_model(), data, what);
            }
            Err(e) => check_error(&e, what),
        }
    }
}

/// A fixed, small take for the model target: the first second of the committed CMU walk.
fn fixed_take() -> &'static Take {
    static T: OnceLock<Take> = OnceLock::new();
    T.get_or_init(|| {
        let bvh = include_str!("../../data/sample/cmu_02_01_walk.bvh");
        let motion = bvh.find("MOTION").expect("MOTION");
        let mut lines = bvh[motion..].lines();
        let mut s = bvh[..motion].to_string();
        s.push_str(lines.next().unwrap_or(""));
        s.push('\n');
        lines.next(); // Frames:
        s.push_str("Frames: 120\n");
        for l in lines.take(121) {
            s.push_str(l);
            s.push('\n');
        }
        take::read_bytes(
            s.as_bytes(),
            Path::new("fixed.bvh"),
            &ReadOptions::default(),
        )
        .expect("the fixed take reads")
    })
}

/// Parse `data` as model JSON; an accepted model must detect on the fixed take with each of its methods
/// without panicking (refusing is fine).
pub fn model_bytes(data: &[u8], what: &str) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let m = match Model::from_json(text, "fuzz_model.json") {
        Ok(m) => m,
        Err(e) => return check_error(&e, what),
    };
    let t = fixed_take();
    use footplant::detect::classify::Method;
    for method in [
        None,
        Some(Method::Svm),
        Some(Method::Knn),
        Some(Method::Dual),
    ] {
        let opts = DetectOptions {
            method,
            ..Default::default()
        };
        match pipeline::detect(t, &m, &opts) {
            Ok(det) => {
                for foot in 0..2 {
                    assert_eq!(det.labels[foot].len(), t.n_frames(), "{what}");
                    assert!(
                        det.probs[foot].iter().all(|p| (0.0..=1.0).contains(p)),
                        "{what}: probability outside [0, 1] or NaN"
                    );
                }
            }
            Err(e) => check_error(&e, what),
        }
    }
    // An accepted model writes back to JSON that loads again.
    let again = Model::from_json(&m.to_json(), "round_trip.json");
    assert!(
        again.is_ok(),
        "{what}: an accepted model does not load back: {:?}",
        again.err()
    );
}
