//! Every input the fuzzers (fuzz/, docs/reliability.md) found crashing, hanging or breaking a contract, replayed
//! through the same checks as the fuzz targets, in process. Inputs live in `tests/fuzz_regressions/<target>/`,
//! where the folder names the fuzz target and so how the bytes are read (`checks::target_file_name`, which the
//! targets read through too: `take_csv` as `fuzz.csv`, `take_text` as `fuzz.txt` with each text layout also
//! forced, `take_ntu` as `fuzz.skeleton`, ...),
//! `model` as a model file used on a small fixed take.

use footplant::model::Model;
use footplant::take::{self, ReadOptions};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The fuzzers' -timeout is 10 s for an optimised build; a debug build gets a wider margin.
const SLOW: Duration = Duration::from_secs(60);

// The fuzz targets' own checks, compiled into this test too.
#[path = "../fuzz/src/checks.rs"]
mod checks;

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
    let all = inputs();
    assert!(!all.is_empty(), "no regression inputs found");
    for (target, path) in &all {
        let data = std::fs::read(path).unwrap();
        let what = format!("{target}/{}", path.file_name().unwrap().to_string_lossy());
        let t0 = Instant::now();
        match (target.as_str(), checks::target_file_name(target)) {
            ("model", _) => checks::model_bytes(&data, &what),
            (_, Some(name)) => checks::take_bytes(&data, name, &what),
            (other, None) => panic!("unknown fuzz target folder tests/fuzz_regressions/{other}"),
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
                    let name = checks::target_file_name(t)
                        .unwrap_or_else(|| panic!("unknown fuzz target folder fuzz/seeds/{t}"));
                    take::read_bytes(&data, Path::new(name), &ReadOptions::default())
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
