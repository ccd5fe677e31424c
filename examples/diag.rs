//! Quick ablation harness for issue 3 (not the product's evaluation): the shipped recipe's SVM only, CMU by
//! held-out subject folds, Bandai and real Kinect with an all-CMU model, over a grid of decision settings.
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
    let c = eval::count(&d.labels, truth);
    acc[0].add(&c[0]);
    acc[1].add(&c[1]);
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
    let cfg = experiment::default_recipe();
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
    for fold in 0..experiment::FOLDS {
        let (m, _) = footplant::train::train(&tt(&|s| fold_of(s) != fold), &cfg)?;
        for clip in pd.cmu.iter().filter(|c| fold_of(&c.subject) == fold) {
            for (t, l) in &clip.copies {
                for (gi, (_, sm)) in grid.iter().enumerate() {
                    score(&m, sm, t, &eval::full_truth(l), &mut cmu[gi]);
                }
            }
        }
    }
    let (m, _) = footplant::train::train(&tt(&|_| true), &cfg)?;
    for (gi, (name, sm)) in grid.iter().enumerate() {
        let mut b = [eval::Counts::default(); 2];
        let mut r = [eval::Counts::default(); 2];
        for et in &pd.bandai {
            score(&m, sm, &et.take, &et.truth, &mut b);
        }
        for et in &pd.real {
            score(&m, sm, &et.take, &et.truth, &mut r);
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
