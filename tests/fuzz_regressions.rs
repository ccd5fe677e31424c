//! Every input the fuzzers (fuzz/, docs/reliability.md) found crashing, hanging or breaking a contract, replayed
//! through the same checks as the fuzz targets, in process. Inputs live in `tests/fuzz_regressions/<target>/`,
//! where the folder names the fuzz target and so how the bytes are read: `take_csv` as `x.csv`, `take_text` as
//! `x.txt` (also with each text layout forced), `take_bvh` as `x.bvh`, `take_azure` as `x.json`, `model` as a
//! model file used on a small fixed take.

use footplant::error::Error;
use footplant::model::Model;
use footplant::pipeline::{self, DetectOptions};
use footplant::take::{self, Format, ReadOptions, Take};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The fuzzers' -timeout is 10 s for an optimised build; a debug build gets a wider margin.
const SLOW: Duration = Duration::from_secs(60);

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

fn detect_and_lock(t: &Take, model: &Model, original: &[u8], what: &str) {
    let det = match pipeline::detect(t, model, &DetectOptions::default()) {
        Ok(d) => d,
        Err(e) => return check_error(&e, what),
    };
    for foot in 0..2 {
        assert_eq!(det.labels[foot].len(), t.n_frames(), "{what}");
        assert!(
            det.probs[foot].iter().all(|p| (0.0..=1.0).contains(p)),
            "{what}: probability outside [0, 1] or NaN"
        );
    }
    let csv = footplant::output::detection_csv(t, &det);
    assert_eq!(csv.lines().count(), t.n_frames() + 1, "{what}");
    let _ = footplant::output::segments_json(t, &det);
    let settings = footplant::lock::LockSettings::for_fps(1.0 / t.median_dt());
    match footplant::lock::lock(
        t,
        &det.ground.plane,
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

fn take_bytes(data: &[u8], name: &str, model: &Model, what: &str) {
    let mut formats = vec![None];
    if name.ends_with(".txt") {
        formats.extend([Some(Format::UtKinect), Some(Format::KinectV2Stream)]);
    }
    for format in formats {
        let opts = ReadOptions {
            format,
            ..Default::default()
        };
        match take::read_bytes(data, Path::new(name), &opts) {
            Ok(t) => {
                check_take(&t, what);
                detect_and_lock(&t, model, data, what);
            }
            Err(e) => check_error(&e, what),
        }
    }
}

/// The first second of the committed CMU walk (the model target's fixed take).
fn fixed_take() -> Take {
    let bvh = include_str!("../data/sample/cmu_02_01_walk.bvh");
    let motion = bvh.find("MOTION").unwrap();
    let mut lines = bvh[motion..].lines();
    let mut s = bvh[..motion].to_string();
    s.push_str(lines.next().unwrap());
    s.push('\n');
    lines.next();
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
    .unwrap()
}

fn model_bytes(data: &[u8], t: &Take, what: &str) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let m = match Model::from_json(text, "fuzz_model.json") {
        Ok(m) => m,
        Err(e) => return check_error(&e, what),
    };
    use footplant::classify::Method;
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
    assert!(
        Model::from_json(&m.to_json(), "round_trip.json").is_ok(),
        "{what}: an accepted model does not load back"
    );
}

fn inputs() -> Vec<(String, PathBuf)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut v = Vec::new();
    for d in std::fs::read_dir(&root).unwrap().flatten() {
        // README.md sits beside the target folders.
        if !d.path().is_dir() {
            continue;
        }
        let target = d.file_name().to_string_lossy().into_owned();
        for f in std::fs::read_dir(d.path()).unwrap().flatten() {
            v.push((target.clone(), f.path()));
        }
    }
    v.sort();
    v
}

#[test]
fn fuzz_findings_stay_fixed() {
    let model = Model::embedded().unwrap();
    let fixed = fixed_take();
    let all = inputs();
    assert!(!all.is_empty(), "no regression inputs found");
    for (target, path) in &all {
        let data = std::fs::read(path).unwrap();
        let what = format!("{target}/{}", path.file_name().unwrap().to_string_lossy());
        let t0 = Instant::now();
        match target.as_str() {
            "take_csv" => take_bytes(&data, "x.csv", &model, &what),
            "take_text" => take_bytes(&data, "x.txt", &model, &what),
            "take_bvh" => take_bytes(&data, "x.bvh", &model, &what),
            "take_azure" => take_bytes(&data, "x.json", &model, &what),
            "model" => model_bytes(&data, &fixed, &what),
            other => panic!("unknown fuzz target folder tests/fuzz_regressions/{other}"),
        }
        assert!(t0.elapsed() < SLOW, "{what}: took {:?}", t0.elapsed());
    }
    eprintln!("{} regression inputs replayed", all.len());
}

/// The committed fuzz seeds (fuzz/seeds/<target>/) must be inputs this build accepts: a seed refused at once
/// (e.g. a model seed of older feature definitions after the default model was retrained) leaves its fuzzer
/// starting from the error path only. `python3 fuzz/make_seeds.py` rewrites them.
#[test]
fn fuzz_seeds_are_accepted_by_this_build() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    let mut n = 0;
    for d in std::fs::read_dir(&root).unwrap().flatten() {
        let target = d.file_name().to_string_lossy().into_owned();
        for f in std::fs::read_dir(d.path()).unwrap().flatten() {
            let data = std::fs::read(f.path()).unwrap();
            let what = format!("fuzz/seeds/{target}/{}", f.file_name().to_string_lossy());
            let ok = match target.as_str() {
                "model" => Model::from_json(std::str::from_utf8(&data).unwrap(), &what)
                    .map(|_| ())
                    .map_err(|e| e.to_string()),
                t => {
                    let ext = match t {
                        "take_csv" => "csv",
                        "take_text" => "txt",
                        "take_bvh" => "bvh",
                        "take_azure" => "json",
                        other => panic!("unknown fuzz target folder fuzz/seeds/{other}"),
                    };
                    take::read_bytes(
                        &data,
                        Path::new(&format!("seed.{ext}")),
                        &ReadOptions::default(),
                    )
                    .map(|_| ())
                    .map_err(|e| e.to_string())
                }
            };
            assert!(
                ok.is_ok(),
                "{what} is refused by this build: {}",
                ok.unwrap_err()
            );
            n += 1;
        }
    }
    assert!(n >= 10, "only {n} seeds found under {}", root.display());
}
