//! The SVM's tests: against libsvm's decision values, the AVX2 kernels against the portable loops, training,
//! the model file, degenerate inputs and subsampling.

use super::model::{
    max_abs_coef, Precision, SvmModel, SvmModelFile, DECISION_DOC, DECISION_TOLERANCE,
    MAX_DUAL_COEF, SVM_FORMAT_VERSION,
};
use super::scaler::Scaler;
use super::subsample::{subsample, Subsample};
use super::train::{
    default_names, feasible_nu, fit_rows, grouped_folds, libsvm_decision, libsvm_fit_standardised,
    nu_param, train, CvReport, SvmTrainOptions,
};
use crate::error::Result;
use crate::geom::{exp_neg, exp_neg64};
use crate::signal::features::{FeatureSet, Features};
use crate::testdata::{cmu_takes, synthetic, take_samples, Rng};
use std::time::Instant;

fn small_opts() -> SvmTrainOptions {
    SvmTrainOptions {
        nu_grid: vec![0.1, 0.3],
        gamma_scale_grid: vec![1.0],
        subsample: Subsample::Cap(900),
        ..Default::default()
    }
}

/// serde_json (without its `float_roundtrip` feature) may parse an f64 1 ulp off, so a reloaded model is
/// compared number by number with a relative tolerance.
fn assert_same_model(a: &SvmModel, b: &SvmModel) {
    assert_eq!(a.features(), b.features());
    assert_eq!(a.support_vectors(), b.support_vectors());
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-14 * (1.0 + x.abs());
    let (sa, sb) = (a.scaler(), b.scaler());
    let pairs = a
        .dual_coef()
        .iter()
        .zip(b.dual_coef())
        .chain(sa.mean.iter().zip(&sb.mean))
        .chain(sa.std.iter().zip(&sb.std));
    for (x, y) in pairs {
        assert!(close(*x, *y), "{x} vs {y}");
    }
    for (x, y) in [
        (a.bias(), b.bias()),
        (a.gamma(), b.gamma()),
        (a.nu(), b.nu()),
        (a.platt().0, b.platt().0),
        (a.platt().1, b.platt().1),
    ] {
        assert!(close(x, y), "{x} vs {y}");
    }
}

fn rows(x: &[f64], k: usize, idx: &[usize]) -> Vec<f64> {
    idx.iter()
        .flat_map(|&i| x[i * k..(i + 1) * k].iter().copied())
        .collect()
}

/// Our decision values against libsvm-rs's on the libsvm model we were built from.
fn check_against_libsvm(x: &[f64], k: usize, y: &[bool], queries: &[f64], nu: f64) -> (usize, f64) {
    let all: Vec<usize> = (0..y.len()).collect();
    let sc = Scaler::fit(x, k, &all).unwrap();
    let xs = sc.transform(x).unwrap();
    let gamma = 1.0 / k as f64;
    let lm = libsvm_fit_standardised(&xs, k, y, nu, gamma).unwrap();
    let names = (0..k).map(|c| format!("x{c}")).collect();
    let ours = SvmModel::from_libsvm(&lm, sc.clone(), names, (-1.0, 0.0)).unwrap();
    let qs = sc.transform(queries).unwrap();
    let h = ours.decision(&qs).unwrap();
    let mut worst = 0.0f64;
    let (mut w64, mut wdir) = (0.0f64, 0.0f64);
    for (row, hv) in qs.chunks_exact(k).zip(&h) {
        let want = libsvm_decision(&lm, row);
        let m = ours.n_support();
        let (mut h64, mut hdir) = (ours.bias(), ours.bias());
        for i in 0..m {
            let s = &ours.support_vectors()[i * k..(i + 1) * k];
            let d2: f64 = row.iter().zip(s).map(|(a, b)| (a - b).powi(2)).sum();
            h64 += ours.dual_coef()[i] * (-ours.gamma() * d2).exp();
            let xf: Vec<f32> = row.iter().map(|v| *v as f32).collect();
            let d2f: f32 = xf
                .iter()
                .zip(s)
                .map(|(a, b)| (a - *b as f32) * (a - *b as f32))
                .sum();
            hdir += (ours.dual_coef()[i] as f32 * exp_neg(-(ours.gamma() as f32) * d2f)) as f64;
        }
        w64 = w64.max((h64 - want).abs() / (1.0 + want.abs()));
        wdir = wdir.max((hdir - want).abs() / (1.0 + want.abs()));
        let err = (hv - want).abs() / (1.0 + want.abs());
        worst = worst.max(err);
    }
    eprintln!(
        "coefficients up to {:.2}, predicted in {}: rounding-only (f64) {w64:.2e}, f32 direct differences {wdir:.2e}, ours {worst:.2e}",
        max_abs_coef(&ours),
        ours.precision().name()
    );
    // Raw-feature path gives the same values as standardise-then-decision (up to f32 rounding of z).
    let hr = ours.decision_raw(queries, h.len()).unwrap();
    for (a, b) in h.iter().zip(&hr) {
        assert!((a - b).abs() <= DECISION_TOLERANCE * (1.0 + b.abs()));
    }
    (ours.n_support(), worst)
}

#[test]
fn dense_decision_matches_libsvm_synthetic() {
    let (x, y, _) = synthetic(4, 300, 10, 7);
    // Queries: other takes plus far-away and all-zero rows.
    let (mut q, _, _) = synthetic(2, 400, 10, 8);
    q.extend(vec![0.0; 10]);
    q.extend((0..10).map(|c| 50.0 * (c as f64 - 4.5)));
    let (nsv, worst) = check_against_libsvm(&x, 10, &y, &q, 0.2);
    assert!(nsv > 50, "{nsv} support vectors");
    assert!(
        worst <= DECISION_TOLERANCE,
        "worst relative difference {worst:e}"
    );
    eprintln!("synthetic: {nsv} SVs, worst |diff| / (1 + |h|) = {worst:.2e}");
}

#[test]
fn dense_decision_matches_libsvm_real_takes() {
    let Some(paths) = cmu_takes() else {
        eprintln!(
            "skipped: ../shared/data/mocap/cmu is absent (real-data check of the dense predictor)"
        );
        return;
    };
    let (x, y, g, k) = take_samples(&paths[..paths.len().min(6)], FeatureSet::Extended).unwrap();
    let n = y.len();
    assert!(n > 500, "only {n} samples from the CMU takes");
    let keep = subsample(&y, &g, Subsample::Cap(1200)).unwrap();
    let (xt, yt) = (
        rows(&x, k, &keep),
        keep.iter().map(|&i| y[i]).collect::<Vec<_>>(),
    );
    // Queries: every 3rd sample of the same takes (training and unseen frames alike).
    let qi: Vec<usize> = (0..n).step_by(3).take(4000).collect();
    // nu 0.1 gives coefficients of about 5 on this sample; the smaller nus push them toward and past
    // MAX_DUAL_COEF (about 20, 63, 105 and 646), where f32 is at its worst and then f64 takes over.
    for nu in [0.1, 0.07, 0.05, 0.04, 0.02] {
        let (nsv, worst) = check_against_libsvm(&xt, k, &yt, &rows(&x, k, &qi), nu);
        assert!(
            worst <= DECISION_TOLERANCE,
            "nu {nu}: worst relative difference {worst:e}"
        );
        eprintln!("real CMU features ({k}), nu {nu}: {nsv} SVs, {} queries, worst |diff| / (1 + |h|) = {worst:.2e}", qi.len());
    }
}

/// The explicit f32 AVX2 kernel must give the generic loop's bits exactly (detection output is compared
/// byte for byte across versions): random models of 1..600 support vectors (so partial chunks and padding),
/// 1..64 query rows (partial groups of four), 1..24 features, wide and narrow gamma. Every fourth model has
/// coefficients past MAX_DUAL_COEF, so it takes the f64 kernels, whose AVX2 one fuses multiply-adds: there
/// the two may differ by f64 rounding of the terms only.
#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_kernels_match_the_generic_loops() {
    if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
        eprintln!("no AVX2 + FMA on this CPU: the AVX2 kernel is not used here");
        return;
    }
    let mut rng = Rng::new(99);
    for case in 0..60 {
        let d = 1 + case % 24;
        let n_sv = 1 + (rng.next_u64() % 600) as usize;
        let file = SvmModelFile {
            format_version: SVM_FORMAT_VERSION,
            decision: DECISION_DOC.into(),
            features: (0..d).map(|i| format!("f{i}")).collect(),
            scaler: Scaler {
                mean: vec![0.0; d],
                std: vec![1.0; d],
            },
            nu: 0.1,
            gamma: [0.01, 0.1, 1.0, 30.0][case % 4],
            n_sv,
            dims: d,
            support_vectors: (0..n_sv * d).map(|_| rng.normal()).collect(),
            dual_coef: (0..n_sv)
                .map(|_| rng.normal() * if case % 4 == 1 { 1000.0 } else { 1.0 })
                .collect(),
            bias: rng.normal(),
            platt_a: -1.0,
            platt_b: 0.0,
        };
        let m = SvmModel::from_file(file).unwrap();
        assert_eq!(m.wide.is_some(), case % 4 == 1, "case {case}");
        for rows in [1, 2, 3, 4, 5, 7, 33, 64] {
            let x64: Vec<f64> = (0..rows * d).map(|_| 1.5 * rng.normal()).collect();
            let xq: Vec<f32> = x64.iter().map(|v| *v as f32).collect();
            let (mut a, mut b) = (vec![0.0; rows], vec![0.0; rows]);
            if let Some(w) = &m.wide {
                m.decision_block64_impl(w, &x64, rows, &mut a);
                // SAFETY: AVX2 and FMA checked above.
                unsafe { m.decision_block64_avx2(w, &x64, rows, &mut b) };
            } else {
                m.decision_block_impl(&xq, rows, &mut a);
                // SAFETY: AVX2 and FMA checked above.
                unsafe { m.decision_block_avx2(&xq, rows, &mut b) };
            }
            let scale: f64 = m.dual_coef().iter().map(|c| c.abs()).sum();
            for (x, y) in a.iter().zip(&b) {
                if m.wide.is_some() {
                    assert!(
                        (x - y).abs() <= 1e-13 * (1.0 + scale),
                        "case {case}, {rows} rows: {x} vs {y}"
                    );
                } else {
                    assert_eq!(
                        x.to_bits(),
                        y.to_bits(),
                        "case {case}, {rows} rows: {x} vs {y}"
                    );
                }
            }
        }
    }
}

#[test]
fn exp_neg_is_accurate() {
    let mut worst = 0.0f64;
    let mut x = -87.0f32;
    while x <= 0.0 {
        let want = (x as f64).exp();
        let got = exp_neg(x) as f64;
        worst = worst.max((got - want).abs() / want);
        x += 0.0137;
    }
    assert!(worst < 5e-7, "relative error {worst:e}");
    assert_eq!(exp_neg(0.0), 1.0);
    assert!(exp_neg(-1000.0) >= 0.0 && exp_neg(-1000.0) < 1e-37);
}

#[test]
fn exp_neg64_is_accurate() {
    let mut worst = 0.0f64;
    let mut x = -700.0f64;
    while x <= 0.0 {
        let want = x.exp();
        worst = worst.max((exp_neg64(x) - want).abs() / want);
        x += 0.00731;
    }
    assert!(worst < 1e-14, "relative error {worst:e}");
    assert_eq!(exp_neg64(0.0), 1.0);
    assert!(exp_neg64(-1e6) > 0.0 && exp_neg64(-1e6) < 1e-300);
}

#[test]
fn models_whose_coefficients_blow_up_are_predicted_in_f64() {
    // A quarter of the labels flipped at random: a nu far below that error rate drives libsvm's r toward 0
    // and the coefficients (up to 1 / r) past MAX_DUAL_COEF. Cross-validation may still choose that cell
    // (nothing ranks it down); the model is then predicted in f64 and must match libsvm within the stated
    // tolerance, including after a round trip through JSON (its support vectors are stored unrounded).
    let (x, mut y, g) = synthetic(6, 400, 10, 3);
    let mut r = Rng::new(17);
    for v in y.iter_mut() {
        if r.uniform() < 0.25 {
            *v = !*v;
        }
    }
    let opts = SvmTrainOptions {
        nu_grid: vec![0.01],
        gamma_scale_grid: vec![4.0],
        subsample: Subsample::Cap(900),
        ..Default::default()
    };
    let (m, rep) = train(&x, y.len(), 10, &y, &g, &opts).unwrap();
    assert!(
        rep.cells[0].max_dual_coef > MAX_DUAL_COEF,
        "{:?}",
        rep.cells[0]
    );
    assert!(max_abs_coef(&m) > MAX_DUAL_COEF, "{}", max_abs_coef(&m));
    assert_eq!(m.precision(), Precision::F64);
    let reloaded: SvmModel = serde_json::from_str(&serde_json::to_string(&m).unwrap()).unwrap();
    assert_eq!(reloaded.precision(), Precision::F64);
    assert_same_model(&m, &reloaded);
    // The same model through libsvm: refit on the same standardised rows with the same parameters.
    let xs = m.scaler().transform(&x).unwrap();
    let lm = libsvm_fit_standardised(&xs, 10, &y, m.nu(), m.gamma()).unwrap();
    let direct =
        SvmModel::from_libsvm(&lm, m.scaler().clone(), m.features().to_vec(), (-1.0, 0.0)).unwrap();
    assert_eq!(direct.precision(), Precision::F64);
    let big = max_abs_coef(&direct);
    let h = direct.decision(&xs).unwrap();
    let mut worst = 0.0f64;
    for (row, hv) in xs.chunks_exact(10).zip(&h) {
        let want = libsvm_decision(&lm, row);
        worst = worst.max((hv - want).abs() / (1.0 + want.abs()));
    }
    assert!(
        worst <= DECISION_TOLERANCE,
        "coefficients up to {big:.0}: worst relative difference {worst:e}"
    );
    eprintln!("coefficients up to {big:.0}, f64 predictor: worst |diff| / (1 + |h|) = {worst:.2e}");
}

#[test]
fn train_on_synthetic_groups() {
    let (x, y, g) = synthetic(6, 400, 10, 1);
    let (m, rep) = train(&x, y.len(), 10, &y, &g, &small_opts()).unwrap();
    assert_eq!(rep.cells.len(), 2);
    assert_eq!(rep.folds, 3);
    assert!(rep.n_used <= 900 && rep.n_used > 700, "{}", rep.n_used);
    assert!(rep.best_accuracy > 0.9, "CV accuracy {}", rep.best_accuracy);
    assert!(
        rep.platt_a < 0.0,
        "Platt A {} should be negative (h > 0 = planted)",
        rep.platt_a
    );
    assert_eq!(m.features()[0], "f1_toe_height");
    // Unseen takes.
    let (xq, yq, _) = synthetic(2, 400, 10, 99);
    let p = m.predict_proba(&xq, yq.len()).unwrap();
    assert!(p.iter().all(|v| (0.0..=1.0).contains(v)));
    let acc = p
        .iter()
        .zip(&yq)
        .filter(|(p, y)| (**p > 0.5) == **y)
        .count() as f64
        / yq.len() as f64;
    assert!(acc > 0.9, "held-out accuracy {acc}");
    // Decision sign and probability agree around 0.5 for a calibrated sigmoid with B near 0.
    let h = m.decision_raw(&xq, yq.len()).unwrap();
    let agree = h
        .iter()
        .zip(&p)
        .filter(|(h, p)| (**h > 0.0) == (**p > 0.5))
        .count();
    assert!(agree as f64 > 0.95 * h.len() as f64);
    // JSON round trip, and size: ~7 significant digits a support-vector value.
    let j = serde_json::to_string(&m).unwrap();
    let back: SvmModel = serde_json::from_str(&j).unwrap();
    assert_same_model(&back, &m);
    assert!(
        j.len() < m.n_support() * m.dims() * 14 + 4000,
        "{} bytes",
        j.len()
    );
    let pb = back.predict_proba(&xq, yq.len()).unwrap();
    assert!(pb.iter().zip(&p).all(|(a, b)| (a - b).abs() < 1e-9));
}

#[test]
fn model_file_carries_the_svm() {
    let (x, y, g) = synthetic(4, 200, 10, 3);
    let opts = SvmTrainOptions {
        nu_grid: vec![0.2],
        gamma_scale_grid: vec![1.0],
        ..Default::default()
    };
    let (svm, _) = train(&x, y.len(), 10, &y, &g, &opts).unwrap();
    let model = crate::model::Model {
        feature_set: FeatureSet::Paper,
        svm: Some(svm.clone()),
        ..Default::default()
    };
    let back = crate::model::Model::from_json(&model.to_json(), "x").unwrap();
    let Some(back_svm) = back.svm.as_ref() else {
        panic!("SVM lost in the model file")
    };
    assert_same_model(back_svm, &svm);
    // Through the pipeline: extended features (22 columns), the paper SVM reads the first 10.
    let n = 50;
    let mut feet = [Vec::new(), Vec::new()];
    for foot in 0..2 {
        for i in 0..n {
            let mut row = x[(foot * n + i) * 10..(foot * n + i + 1) * 10].to_vec();
            row.extend(
                (0..crate::signal::features::EXTENDED_NAMES.len()).map(|c| 1000.0 + c as f64),
            );
            feet[foot].extend(row);
        }
    }
    let f = Features {
        set: FeatureSet::All,
        n,
        k: FeatureSet::All.n_features(),
        leg_m: 0.85,
        levels: Default::default(),
        feet,
    };
    let times: Vec<f64> = (0..n).map(|i| i as f64 / 30.0).collect();
    let s = crate::pipeline::sample_scores(crate::detect::classify::Method::Svm, &back, &f, &times)
        .unwrap();
    let direct = back_svm.predict_proba(&x[..n * 10], n).unwrap();
    assert_eq!(s[0], direct);
    // An SVM whose names do not match the declared feature set is refused with a message.
    let wrong = crate::model::Model {
        feature_set: FeatureSet::Extended,
        ..back.clone()
    };
    let e =
        crate::pipeline::sample_scores(crate::detect::classify::Method::Svm, &wrong, &f, &times)
            .unwrap_err();
    assert!(e.to_string().contains("feature set 'extended'"), "{e}");
    // Without an SVM: the clear refusal stays.
    let none = crate::model::Model::default();
    let e = crate::pipeline::sample_scores(crate::detect::classify::Method::Svm, &none, &f, &times)
        .unwrap_err();
    assert!(e.to_string().contains("needs a trained classifier"), "{e}");
}

#[test]
fn corrupt_svm_json_is_an_error() {
    let (x, y, _) = synthetic(2, 150, 10, 5);
    let all: Vec<usize> = (0..y.len()).collect();
    let sc = Scaler::fit(&x, 10, &all).unwrap();
    let lm = libsvm_fit_standardised(&sc.transform(&x).unwrap(), 10, &y, 0.3, 0.1).unwrap();
    let q = sc.transform(&x).unwrap();
    let m = SvmModel::from_libsvm(&lm, sc, default_names(10), (-2.0, 0.1)).unwrap();
    let mut v = serde_json::to_value(&m).unwrap();
    v["n_sv"] = serde_json::json!(m.n_support() + 1);
    let e = serde_json::from_value::<SvmModel>(v)
        .unwrap_err()
        .to_string();
    assert!(e.contains("support vectors"), "{e}");
    let mut v = serde_json::to_value(&m).unwrap();
    v["gamma"] = serde_json::json!(-1.0);
    assert!(serde_json::from_value::<SvmModel>(v).is_err());
    let mut v = serde_json::to_value(&m).unwrap();
    v["features"] = serde_json::json!(["a"]);
    assert!(serde_json::from_value::<SvmModel>(v).is_err());
    // Layout versions: 1 (6-digit f32 support vectors) still loads and predicts the same; a newer one is
    // refused, naming the versions.
    let mut v = serde_json::to_value(&m).unwrap();
    v["format_version"] = serde_json::json!(1);
    let old: SvmModel = serde_json::from_value(v).unwrap();
    assert_eq!(old.decision(&q).unwrap(), m.decision(&q).unwrap());
    let mut v = serde_json::to_value(&m).unwrap();
    v["format_version"] = serde_json::json!(SVM_FORMAT_VERSION + 1);
    let e = serde_json::from_value::<SvmModel>(v)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("layout version 3") && e.contains("versions 1 to 2"),
        "{e}"
    );
    // Wrong query shapes are errors, not panics.
    assert!(m.decision(&[0.0; 7]).is_err());
    assert!(m.predict_proba(&[0.0; 20], 3).is_err());
    assert!(m.predict_proba(&[f64::NAN; 10], 1).is_err());
    assert!(m.decision(&[]).unwrap().is_empty());
}

#[test]
fn degenerate_training_inputs_are_errors() {
    let (x, y, g) = synthetic(3, 100, 10, 11);
    let n = y.len();
    let o = small_opts();
    let msg = |r: Result<(SvmModel, CvReport)>| r.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(msg(train(&x, n, 10, &vec![true; n], &g, &o)).contains("all planted"));
    assert!(msg(train(&x, n, 10, &vec![false; n], &g, &o)).contains("all not planted"));
    assert!(msg(train(&x, n, 10, &y, &vec![0; n], &o)).contains("at least 2 groups"));
    assert!(msg(train(&vec![1.5; n * 10], n, 10, &y, &g, &o)).contains("constant"));
    assert!(msg(train(&x[1..], n, 10, &y, &g, &o)).contains("expected"));
    assert!(msg(train(&x, n, 10, &y[1..], &g, &o)).contains("labels"));
    let mut xn = x.clone();
    xn[17] = f64::NAN;
    assert!(msg(train(&xn, n, 10, &y, &g, &o)).contains("not finite"));
    assert!(msg(train(
        &x,
        n,
        10,
        &y,
        &g,
        &SvmTrainOptions {
            folds: 1,
            ..o.clone()
        }
    ))
    .contains("2 folds"));
    assert!(msg(train(
        &x,
        n,
        10,
        &y,
        &g,
        &SvmTrainOptions {
            nu_grid: vec![1.5],
            ..o.clone()
        }
    ))
    .contains("nu"));
    assert!(msg(train(&[], 0, 10, &[], &[], &o)).contains("all"));
    // Each group of a single class: the folds that train on one class only are left out of the
    // cross-validation, the others still score the cells.
    let yg: Vec<bool> = g.iter().map(|v| *v == 0).collect();
    assert!(train(&x, n, 10, &yg, &g, &o).is_ok());
    // Two groups, one class each: no fold can train at all.
    let g2: Vec<u32> = (0..n as u32).map(|i| i % 2).collect();
    let y2: Vec<bool> = g2.iter().map(|v| *v == 0).collect();
    assert!(msg(train(&x, n, 10, &y2, &g2, &o)).contains("one class only"));
    // More groups than the cap: one sample each.
    let many: Vec<u32> = (0..n as u32).collect();
    assert_eq!(subsample(&y, &many, Subsample::Cap(10)).unwrap().len(), n);
    // Fewer groups than folds: the folds shrink to the groups.
    let (m, rep) = train(
        &x,
        n,
        10,
        &y,
        &g,
        &SvmTrainOptions {
            folds: 5,
            ..o.clone()
        },
    )
    .unwrap();
    assert_eq!(rep.folds, 3);
    assert!(m.n_support() > 0);
    // A nu too large for the minority class (10 % here, so nu <= 0.2): trained with the largest
    // feasible nu instead of failing, so every cell has an accuracy.
    let few: Vec<bool> = (0..n).map(|i| i % 10 == 0).collect();
    let (m_few, rep) = train(
        &x,
        n,
        10,
        &few,
        &g,
        &SvmTrainOptions {
            nu_grid: vec![0.1, 0.9],
            ..o.clone()
        },
    )
    .unwrap();
    assert!(
        rep.cells.iter().all(|c| c.accuracy.is_some()),
        "{:?}",
        rep.cells
    );
    assert!(m_few.n_support() > 0);
    assert!((feasible_nu(0.9, &few, &(0..n).collect::<Vec<_>>()) - 0.19).abs() < 1e-9);
    // One constant column among informative ones is fine (it standardises to 0).
    let mut xc = x.clone();
    for i in 0..n {
        xc[i * 10 + 4] = 3.0;
    }
    let (m, _) = train(&xc, n, 10, &y, &g, &o).unwrap();
    assert_eq!(m.scaler().std[4], Scaler::STD_FLOOR);
}

#[test]
fn subsample_modes() {
    let mut r = Rng::new(4);
    let n = 1000;
    let g: Vec<u32> = (0..n).map(|i| (i / 300) as u32).collect();
    let y: Vec<bool> = (0..n).map(|_| r.uniform() < 0.2).collect();
    assert_eq!(subsample(&y, &g, Subsample::All).unwrap().len(), n);
    let e = subsample(&y, &g, Subsample::Every(10)).unwrap();
    // Groups of 300, 300, 300, 100: 30 + 30 + 30 + 10, each starting at its first sample.
    assert_eq!(e.len(), 100);
    assert!(e.contains(&0) && e.contains(&300) && e.contains(&900) && e.contains(&990));
    let c = subsample(&y, &g, Subsample::Cap(333)).unwrap();
    // Stride 4 (stride 3 would keep 334): 75 + 75 + 75 + 25.
    assert_eq!(c.len(), 250);
    assert!(c.windows(2).all(|w| w[0] < w[1]));
    let b = subsample(&y, &g, Subsample::BalancedCap(200)).unwrap();
    let pos = b.iter().filter(|&&i| y[i]).count();
    assert_eq!(b.len(), 200);
    assert_eq!(pos, 100);
    // Fewer positives than half the cap: all of them, the rest negatives.
    let b = subsample(&y, &g, Subsample::BalancedCap(900)).unwrap();
    let pos_all = y.iter().filter(|v| **v).count();
    assert_eq!(b.iter().filter(|&&i| y[i]).count(), pos_all);
    assert_eq!(b.len(), 900);
    assert!(subsample(&y, &g, Subsample::Every(0)).is_err());
    assert!(subsample(&y, &g[1..], Subsample::All).is_err());
    assert!(subsample(&[], &[], Subsample::Cap(10)).unwrap().is_empty());
}

/// Measurement for docs/svm.md: the whole `train` with default options on every CMU take.
/// `cargo test --release --lib svm::tests::measure_full_training -- --ignored --nocapture`.
#[test]
#[ignore]
fn measure_full_training() {
    let Some(paths) = cmu_takes() else {
        eprintln!("skipped: ../shared/data/mocap/cmu is absent");
        return;
    };
    for set in [FeatureSet::Paper, FeatureSet::Extended] {
        let (x, y, g, k) = take_samples(&paths, set).unwrap();
        let t = Instant::now();
        let (m, rep) = train(&x, y.len(), k, &y, &g, &SvmTrainOptions::default()).unwrap();
        eprintln!(
            "{}: {} samples -> {} used, {} groups, {} folds; CV {:.2} s + final {:.2} s = {:.2} s total; best nu {} gamma {:.4} (accuracy {:.4}); {} SVs; Platt A {:.3} B {:.3}; JSON {} bytes",
            set.name(), rep.n_input, rep.n_used, rep.n_groups, rep.folds, rep.cv_seconds, rep.final_train_seconds,
            t.elapsed().as_secs_f64(), rep.best_nu, rep.best_gamma, rep.best_accuracy, rep.n_sv, rep.platt_a, rep.platt_b,
            serde_json::to_string_pretty(&m).unwrap().len()
        );
        for c in &rep.cells {
            eprintln!(
                "   nu {:<5} gamma {:.4}: accuracy {:?}  mean SVs {:.0}  {:.2} s",
                c.nu,
                c.gamma,
                c.accuracy.map(|a| (a * 1e4).round() / 1e4),
                c.mean_sv,
                c.seconds
            );
        }
    }
}

/// Measurement for docs/svm.md (release build, real CMU features):
/// `cargo test --release --lib svm::tests::measure_subsampling -- --ignored --nocapture`.
/// One grid cell (nu 0.1, gamma 1/k), 3 grouped folds; each fold is trained on the subsampled training part
/// and scored on *all* samples of its held-out takes, so the rows are comparable.
#[test]
#[ignore]
fn measure_subsampling() {
    let Some(paths) = cmu_takes() else {
        eprintln!("skipped: ../shared/data/mocap/cmu is absent");
        return;
    };
    for set in [FeatureSet::Paper, FeatureSet::Extended] {
        let (x, y, g, k) = take_samples(&paths, set).unwrap();
        let n = y.len();
        let folds = grouped_folds(&g, 3);
        eprintln!(
            "{} features: {n} samples from {} takes",
            set.name(),
            paths.len()
        );
        for how in [
            Subsample::Every(20),
            Subsample::Cap(4000),
            Subsample::BalancedCap(4000),
            Subsample::Every(4),
            Subsample::All,
        ] {
            let t = Instant::now();
            let mut correct = 0usize;
            let mut used = 0usize;
            let mut svs = 0usize;
            for f in 0..3 {
                let tr: Vec<usize> = (0..n).filter(|&i| folds[i] != f).collect();
                let te: Vec<usize> = (0..n).filter(|&i| folds[i] == f).collect();
                let ytr: Vec<bool> = tr.iter().map(|&i| y[i]).collect();
                let gtr: Vec<u32> = tr.iter().map(|&i| g[i]).collect();
                let keep: Vec<usize> = subsample(&ytr, &gtr, how)
                    .unwrap()
                    .into_iter()
                    .map(|p| tr[p])
                    .collect();
                used += keep.len();
                let m = fit_rows(
                    &x,
                    k,
                    &y,
                    &keep,
                    &nu_param(0.1, 1.0 / k as f64, &SvmTrainOptions::default()),
                    &default_names(k),
                )
                .unwrap();
                svs += m.n_support();
                let h = m.decision_raw(&rows(&x, k, &te), te.len()).unwrap();
                correct += te
                    .iter()
                    .zip(&h)
                    .filter(|(&i, &hv)| (hv > 0.0) == y[i])
                    .count();
            }
            eprintln!(
                "  {:<55} train samples/fold {:>6}  SVs/fold {:>6}  time {:>7.2} s  grouped-CV accuracy {:.4}",
                how.describe(),
                used / 3,
                svs / 3,
                t.elapsed().as_secs_f64(),
                correct as f64 / n as f64
            );
        }
    }
}
