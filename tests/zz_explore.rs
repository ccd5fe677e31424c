use footplant::model::Model;
use footplant::pipeline::{self, DetectOptions};
use footplant::sampling::Samples;
use footplant::take::{self, Role, Tracking};
use std::path::{Path, PathBuf};

fn walk(d: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(d).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            walk(&p, out)
        } else {
            out.push(p)
        }
    }
}

#[test]
fn explore() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
    let mut files = Vec::new();
    walk(&root, &mut files);
    files.sort();
    let model = Model::embedded();
    for p in files {
        let s = p.to_string_lossy().to_string();
        let keep = (s.contains("kinder_gator") && s.ends_with(".csv"))
            || (s.contains("utkinect/joints_"))
            || (s.contains("GeometricPositions"))
            || (s.contains("khokhlova") && s.ends_with(".txt"))
            || (s.contains("/mocap/") && s.ends_with(".bvh"));
        if !keep {
            continue;
        }
        let t0 = std::time::Instant::now();
        let take = match take::read(&p, &Default::default()) {
            Ok(t) => t,
            Err(e) => {
                println!("ERR {s}: {e}");
                continue;
            }
        };
        let det = pipeline::detect(&take, &model, &DetectOptions::default());
        let det = match det {
            Ok(d) => d,
            Err(e) => {
                println!("DETERR {s}: {e}");
                continue;
            }
        };
        let sm = Samples::from_take(&take);
        let nj = take.n_joints();
        let missing_rows = (0..take.n_frames())
            .filter(|f| (0..nj).all(|j| take.state(*f, j) == Tracking::Missing))
            .count();
        let inferred = take
            .tracking
            .iter()
            .filter(|t| **t == Tracking::Inferred)
            .count();
        // leg length
        let mut legs = vec![];
        for f in 0..take.n_frames() {
            let g = |r| take.pos(f, take.joint(r).unwrap());
            let (h, k, a) = (g(Role::LeftHip), g(Role::LeftKnee), g(Role::LeftAnkle));
            let d = |a: [f64; 3], b: [f64; 3]| {
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            };
            let l = d(h, k) + d(k, a);
            if l.is_finite() {
                legs.push(l)
            }
        }
        legs.sort_by(f64::total_cmp);
        let leg = legs.get(legs.len() / 2).copied().unwrap_or(f64::NAN);
        // toe 5th pct height above ground
        let an = &det.analysis;
        let mut hs = vec![];
        for f in 0..take.n_frames() {
            for r in [Role::LeftToe, Role::RightToe] {
                let p = take.pos(f, take.joint(r).unwrap());
                if p[0].is_finite() {
                    hs.push(an.ground.plane.height(p));
                }
            }
        }
        hs.sort_by(f64::total_cmp);
        let p5 = hs.get(hs.len() / 20).copied().unwrap_or(f64::NAN);
        println!("{} nf={} nj={} sk={:?} units={:?} up={:?} ts={:?} mdt={:.4} rep_t={} rep_p={} missrows={} inf={} leg={:.3} resid={:.4} src={:?} toe_p5={:.4} planted={:.2}/{:.2} {:.0}ms",
            p.strip_prefix(&root).unwrap().display(), take.n_frames(), nj, take.skeleton, take.units, take.up, take.time_source, take.median_dt(), sm.repeated_times, sm.repeated_poses, missing_rows, inferred, leg, an.ground.residual_m, an.ground.source, p5,
            det.labels[0].iter().filter(|b| **b).count() as f64 / take.n_frames() as f64,
            det.labels[1].iter().filter(|b| **b).count() as f64 / take.n_frames() as f64,
            t0.elapsed().as_secs_f64()*1e3);
    }
}
