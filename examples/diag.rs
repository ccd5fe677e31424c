//! Quick ablation harness for issue 3 (not the product's evaluation): the shipped recipe's SVM only, CMU by
//! held-out subject folds, Bandai and real Kinect with an all-CMU model, over a grid of decision settings.
//!
//! Environment (all optional; unset = the shipped recipe):
//! * `GRID`: decision settings, e.g. `t0.5,h0.15@0.45` (threshold at 0.5; HMM with a 0.15 s switch time and
//!   threshold 0.45).
//! * `FP_CAP`: training-sample cap; `FP_NU`, `FP_GAMMA`: the nu / gamma-scale grid, `:`-separated (one value
//!   each fixes the cell).
//! * `FP_INSAMPLE`: score CMU with the all-CMU model, i.e. on its own training takes (an optimistic ceiling).
//! * `FP_EDGES`: append to /tmp/footplant_edges.txt, per fully labelled take and setting, the errors within 3
//!   frames of a truth transition by kind (early onset, late onset, early end, late end), the rest, and the
//!   pairs / errors at least 2 and 3 frames from every transition.
//! * `FP_DUMP`: print every error on the real Kinect takes with its main features.
//! * `FP_CLIP=<CMU clip>`: print every frame of that clip's first Kinect-like copy, truth, decision, and the
//!   noisy and clean foot heights and speeds side by side.
use footplant::classify::Method;
use footplant::eval;
use footplant::experiment;
use footplant::model::Model;
use footplant::pipeline::{self, DetectOptions};
use footplant::smooth::{Smoothing, SmoothingKind};
use std::path::Path;

fn settings() -> Vec<(String, Smoothing)> {
    let mut v = Vec::new();
    let spec = std::env::var("GRID").unwrap_or("t0.5,h0.3@0.5".into());
    for s in spec.split(',') {
        let (kind, rest) = s.split_at(1);
        let (sw, thr) = rest.split_once('@').unwrap_or((rest, "0.5"));
        let sm = if kind == "t" {
            Smoothing {
                kind: SmoothingKind::Threshold,
                switch_time_s: 0.3,
                threshold: sw.parse().unwrap(),
            }
        } else {
            Smoothing {
                kind: SmoothingKind::Hmm,
                switch_time_s: sw.parse().unwrap(),
                threshold: thr.parse().unwrap(),
            }
        };
        v.push((s.to_string(), sm));
    }
    v
}

fn score(
    model: &Model,
    sm: &Smoothing,
    take: &footplant::take::Take,
    truth: &eval::Truth,
    acc: &mut [eval::Counts; 2],
) {
    let mut m = model.clone();
    m.smoothing = *sm;
    let opts = DetectOptions {
        method: Some(Method::Svm),
        ..Default::default()
    };
    let d = pipeline::detect(take, &m, &opts).unwrap();
    if std::env::var("FP_EDGES").is_ok() && truth[0].iter().all(|v| v.is_some()) {
        let hist = edge_histogram(&d.labels, truth);
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .create(true)
            .open("/tmp/footplant_edges.txt")
            .unwrap();
        let phase = std::env::var("FP_PHASE").unwrap_or_default();
        writeln!(f, "{phase} {} {hist:?}", sm.threshold).unwrap();
    }
    let c = eval::count(&d.labels, truth);
    acc[0].add(&c[0]);
    acc[1].add(&c[1]);
}

/// For a fully labelled take: errors within 3 frames of a truth transition by kind [early onset, late onset,
/// early end, late end], the other errors, then pairs / errors at least 2 and at least 3 frames from every
/// transition. A frame's distance to the transition between frames e - 1 and e is i - e + 1 for i >= e and
/// e - i for i < e (the frames either side are at distance 1).
fn edge_histogram(pred: &[Vec<bool>; 2], truth: &eval::Truth) -> [usize; 9] {
    let mut hist = [0usize; 9];
    for f in 0..2 {
        let t: Vec<bool> = truth[f].iter().map(|v| v.unwrap_or(false)).collect();
        let n = t.len();
        let edges: Vec<usize> = (1..n).filter(|&i| t[i] != t[i - 1]).collect();
        let dist = |i: usize, e: usize| if i >= e { i - e + 1 } else { e - i };
        for i in 0..n {
            let nearest = edges.iter().copied().min_by_key(|&e| dist(i, e));
            let d = nearest.map(|e| dist(i, e)).unwrap_or(usize::MAX);
            let wrong = pred[f][i] != t[i];
            if d >= 2 {
                hist[5] += 1;
                hist[6] += wrong as usize;
            }
            if d >= 3 {
                hist[7] += 1;
                hist[8] += wrong as usize;
            }
            if !wrong {
                continue;
            }
            let kind = match nearest {
                Some(e) if d <= 3 => match (t[e], i < e) {
                    (true, true) => 0,
                    (true, false) => 1,
                    (false, true) => 2,
                    (false, false) => 3,
                },
                _ => 4,
            };
            hist[kind] += 1;
        }
    }
    hist
}

fn line(name: &str, c: &[eval::Counts; 2]) -> String {
    let mut o = c[0];
    o.add(&c[1]);
    let planted = o.tp + o.fn_;
    format!(
        "{name}: {:.2} (planted {:.1} / not {:.1})",
        100.0 * o.accuracy(),
        100.0 * o.tp as f64 / planted as f64,
        100.0 * (o.total - planted - o.fp) as f64 / (o.total - planted) as f64
    )
}

fn main() -> footplant::error::Result<()> {
    let data = Path::new("../shared/data");
    let noise = footplant::simulate::NoiseParams::embedded()?;
    let pd = experiment::load(data, &noise, 3, &mut |s| eprintln!("{s}"))?;
    let mut cfg = experiment::default_recipe();
    // Experiment knobs (unset: the shipped recipe): FP_CAP training-sample cap, FP_NU / FP_GAMMA one grid cell.
    if let Some(svm) = cfg.svm.as_mut() {
        if let Ok(v) = std::env::var("FP_CAP") {
            svm.subsample = footplant::svm::Subsample::Cap(v.parse().unwrap());
        }
        if let Ok(v) = std::env::var("FP_NU") {
            svm.nu_grid = v.split(':').map(|x| x.parse().unwrap()).collect();
        }
        if let Ok(v) = std::env::var("FP_GAMMA") {
            svm.gamma_scale_grid = v.split(':').map(|x| x.parse().unwrap()).collect();
        }
    }
    let mut subjects: Vec<String> = pd.cmu.iter().map(|c| c.subject.clone()).collect();
    subjects.sort();
    subjects.dedup();
    let grid = settings();
    let fold_of = |s: &str| subjects.iter().position(|x| x == s).unwrap() % experiment::FOLDS;
    let tt = |keep: &dyn Fn(&str) -> bool| {
        let mut takes = Vec::new();
        for clip in &pd.cmu {
            if !keep(&clip.subject) {
                continue;
            }
            for (t, l) in &clip.copies {
                takes.push(footplant::train::TrainingTake {
                    take: t.clone(),
                    labels: l.clone(),
                    group: subjects.iter().position(|s| *s == clip.subject).unwrap() as u32,
                });
            }
        }
        takes
    };
    let mut cmu = vec![[eval::Counts::default(); 2]; grid.len()];
    std::env::set_var("FP_PHASE", "cmu");
    for fold in 0..experiment::FOLDS {
        let (m, rep) = footplant::train::train(&tt(&|s| fold_of(s) != fold), &cfg)?;
        if let Some(r) = &rep.svm {
            println!(
                "fold {fold}: nu {} gamma {:.4} n_sv {} cv {:.4} ({:.1} s)",
                r.best_nu, r.best_gamma, r.n_sv, r.best_accuracy, rep.seconds
            );
        }
        for clip in pd.cmu.iter().filter(|c| fold_of(&c.subject) == fold) {
            if std::env::var("FP_CLIP").ok().as_deref() == Some(clip.name.as_str()) {
                let clean = footplant::take::read(
                    &data.join(format!("mocap/cmu/{}.bvh", clip.name)),
                    &Default::default(),
                )?;
                let ca = pipeline::analyse(
                    &clean,
                    &footplant::denoise::FilterSettings {
                        kind: footplant::denoise::FilterKind::None,
                        ..Default::default()
                    },
                )?;
                let (t, l) = &clip.copies[0];
                let mut mm = m.clone();
                mm.smoothing = grid[0].1;
                let d = pipeline::detect(
                    t,
                    &mm,
                    &DetectOptions {
                        method: Some(Method::Svm),
                        ..Default::default()
                    },
                )
                .unwrap();
                let cols = [
                    "toe_height_rel",
                    "ankle_height_rel",
                    "f9_toe_speed",
                    "f10_ankle_speed",
                ];
                // Frame by frame on purpose: truth, decision and both feature sets side by side.
                #[allow(clippy::needless_range_loop)]
                for f in 0..2 {
                    let nc: Vec<Vec<f64>> = cols
                        .iter()
                        .map(|n| d.analysis.features.column(f, n).unwrap())
                        .collect();
                    let cc: Vec<Vec<f64>> = cols
                        .iter()
                        .map(|n| ca.features.column(f, n).unwrap())
                        .collect();
                    for i in 0..t.n_frames() {
                        let si = d.analysis.samples.frame_to_sample[i];
                        // The nearest clean frame at or after this one's time.
                        let tt = t.times[i];
                        let ci = clean
                            .times
                            .partition_point(|x| *x < tt)
                            .min(clean.n_frames() - 1);
                        let cs = ca.samples.frame_to_sample[ci];
                        println!("CLIP f{f} i{i} truth={} pred={} p={:.2} noisy toe={:.3} ank={:.3} vt={:.2} va={:.2} | clean toe={:.3} ank={:.3} vt={:.2} va={:.2}",
                            l[f][i] as u8, d.labels[f][i] as u8, d.probs[f][i], nc[0][si], nc[1][si], nc[2][si], nc[3][si], cc[0][cs], cc[1][cs], cc[2][cs], cc[3][cs]);
                    }
                }
            }
            for (t, l) in &clip.copies {
                for (gi, (_, sm)) in grid.iter().enumerate() {
                    score(&m, sm, t, &eval::full_truth(l), &mut cmu[gi]);
                }
            }
        }
    }
    let (m, rep) = footplant::train::train(&tt(&|_| true), &cfg)?;
    if let Some(r) = &rep.svm {
        println!(
            "all-CMU model: nu {} gamma {:.4} n_sv {} cv {:.4} ({:.1} s)",
            r.best_nu, r.best_gamma, r.n_sv, r.best_accuracy, rep.seconds
        );
    }
    // FP_INSAMPLE: score CMU with the all-CMU model (training data: an optimistic ceiling of the features).
    if std::env::var("FP_INSAMPLE").is_ok() {
        cmu = vec![[eval::Counts::default(); 2]; grid.len()];
        for clip in &pd.cmu {
            for (t, l) in &clip.copies {
                for (gi, (_, sm)) in grid.iter().enumerate() {
                    score(&m, sm, t, &eval::full_truth(l), &mut cmu[gi]);
                }
            }
        }
    }
    for (gi, (name, sm)) in grid.iter().enumerate() {
        let mut b = [eval::Counts::default(); 2];
        let mut r = [eval::Counts::default(); 2];
        std::env::set_var("FP_PHASE", "bandai");
        for et in &pd.bandai {
            score(&m, sm, &et.take, &et.truth, &mut b);
        }
        // Real takes with every frame labelled (standing ones) are written to the edges file as "real".
        std::env::set_var("FP_PHASE", "real");
        for et in &pd.real {
            score(&m, sm, &et.take, &et.truth, &mut r);
            if std::env::var("FP_DUMP").is_ok() {
                let mut mm = m.clone();
                mm.smoothing = *sm;
                let opts = DetectOptions {
                    method: Some(Method::Svm),
                    ..Default::default()
                };
                let d = pipeline::detect(&et.take, &mm, &opts).unwrap();
                let a = &d.analysis;
                let cols = [
                    "toe_height_rel",
                    "ankle_height_rel",
                    "f9_toe_speed",
                    "f10_ankle_speed",
                    "other_toe_height_rel",
                ];
                for f in 0..2 {
                    let c: Vec<Vec<f64>> = cols
                        .iter()
                        .map(|n| a.features.column(f, n).unwrap())
                        .collect();
                    for (i, t) in et.truth[f].iter().enumerate() {
                        if let Some(t) = t {
                            if *t != d.labels[f][i] {
                                let si = a.samples.frame_to_sample[i];
                                println!("ERR {} foot{} frame{} truth={} p={:.2} toe={:.3} ank={:.3} vt={:.2} va={:.2} other={:.3}",
                                    et.name, f, i, t, d.probs[f][i], c[0][si], c[1][si], c[2][si], c[3][si], c[4][si]);
                            }
                        }
                    }
                }
            }
        }
        println!(
            "{name:12} | {} | {} | {}",
            line("CMU", &cmu[gi]),
            line("Bandai", &b),
            line("real", &r)
        );
    }
    Ok(())
}
