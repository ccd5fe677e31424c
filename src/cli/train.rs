//! `footplant train`: a model from labelled takes, or from clean mocap with reference labels (optionally made
//! Kinect-like by the noise simulator).

use super::{
    filter, for_each_take, labels_for, load_noise, method, read_options, stem, subject_of,
    FilterArg, MethodArg, ReadArgs,
};
use clap::{Args, ValueEnum};
use footplant::detect::classify::Method;
use footplant::error::{Error, Result};
use footplant::take;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct TrainArgs {
    /// Training takes.
    #[arg(required = true)]
    takes: Vec<PathBuf>,
    /// Output model file.
    #[arg(short, long)]
    output: PathBuf,
    /// Label files, one per take in the same order, or a folder holding <stem>_labels.csv / <stem>_plants.csv /
    /// <stem>.csv for each take. A label file is CSV with `left` and `right` columns (0/1) and one row per
    /// frame of its take (other columns such as `frame`, `time` are ignored), e.g. a `detect` output edited by
    /// hand. `--labels events` (or a .c3d file per take): contact from the C3D's gait events and force
    /// plates, each take cut to the span its events label on both feet. `--labels contact` (clean mocap):
    /// contact labels, the reference definition plus the support rule on takes without flight (while one foot
    /// is clearly up, more than 10 cm, the other, within 5 cm of its floor level, bears the weight and is
    /// planted whatever its speed). Without it, labels come from the reference definition for clean mocap
    /// (toe or ankle within 4 cm of its floor level and slower than 0.5 m/s, plants >= 0.1 s, gaps <= 0.05 s
    /// filled).
    #[arg(long, num_args = 1..)]
    labels: Vec<PathBuf>,
    /// Train on this many Kinect-like copies of each take made by the noise simulator (labels carried over)
    /// instead of the takes themselves. 0: the takes as they are.
    #[arg(long, default_value_t = 0)]
    simulate: usize,
    /// With --simulate: add the simulator's stance slips to each copy (a supporting foot slid along the
    /// floor for a few frames, as real Kinect v2 walks show), its labels kept planted.
    #[arg(long)]
    slips: bool,
    /// Noise simulator parameters (default: the calibrated ones embedded in the binary).
    #[arg(long)]
    noise: Option<PathBuf>,
    /// Filter used for the features.
    #[arg(long, value_enum, default_value = "abf")]
    filter: FilterArg,
    /// SVM feature set.
    #[arg(long, value_enum, default_value = "extended")]
    features: FeaturesArg,
    /// Train the SVM on at most this many samples (every m-th sample of each take, m as small as the cap
    /// allows: adjacent frames are near copies). SMO time grows about quadratically with it.
    #[arg(long, default_value_t = footplant::detect::svm::DEFAULT_MAX_SAMPLES as u64, value_parser = clap::value_parser!(u64).range(2..))]
    max_samples: u64,
    /// Skip the SVM (thresholds and KNN only).
    #[arg(long)]
    no_svm: bool,
    /// The method the model defaults to (default: svm, or dual with --no-svm).
    #[arg(long, value_enum)]
    default_method: Option<MethodArg>,
    /// Licence note recorded in the model's provenance (repeatable).
    #[arg(long)]
    licence: Vec<String>,
    #[arg(short, long)]
    quiet: bool,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum FeaturesArg {
    Paper,
    Extended,
}

pub(crate) fn cmd_train(a: TrainArgs) -> Result<()> {
    let ro = read_options(&a.read)?;
    if a.slips && a.simulate == 0 {
        return Err(Error::InvalidArgument(
            "--slips adds stance slips to the Kinect-like copies: it needs --simulate N".into(),
        ));
    }
    let slips = footplant::simulate::slips::SlipParams::default();
    let noise = if a.simulate > 0 {
        Some(load_noise(&a.noise)?)
    } else {
        None
    };
    let mut subjects: Vec<String> = a.takes.iter().map(|p| subject_of(p)).collect();
    subjects.sort();
    subjects.dedup();
    let mut training = Vec::new();
    let mut sources = Vec::new();
    let takes = a.takes.clone();
    let mut idx = 0usize;
    for_each_take(&a.takes, a.quiet, |p| {
        let i = idx;
        idx += 1;
        let take = take::read(p, &ro)?;
        let n_frames = take.n_frames();
        let (take, labels) = labels_for(&a.labels, &takes, i, take)?;
        let group = subjects
            .iter()
            .position(|s| *s == subject_of(p))
            .unwrap_or(0) as u32;
        match &noise {
            None => training.push(footplant::train::TrainingTake {
                take,
                labels,
                group,
            }),
            Some(np) => {
                let mut copies = footplant::train::recipe::kinect_like_with(
                    &take,
                    &labels,
                    &stem(p),
                    a.simulate,
                    np,
                )
                .map_err(|e| e.in_file(p))?;
                if a.slips {
                    copies = footplant::train::recipe::with_slips(copies, &stem(p), &slips);
                }
                for (t, l) in copies {
                    training.push(footplant::train::TrainingTake {
                        take: t,
                        labels: l,
                        group,
                    });
                }
            }
        }
        sources.push(p.display().to_string());
        Ok(format!("{} frames", n_frames))
    })?;
    let mut cfg = footplant::train::recipe::default_recipe();
    cfg.filter.kind = filter(a.filter);
    cfg.feature_set = match a.features {
        FeaturesArg::Paper => footplant::signal::features::FeatureSet::Paper,
        FeaturesArg::Extended => footplant::signal::features::FeatureSet::Extended,
    };
    if a.no_svm {
        cfg.svm = None;
    }
    if let Some(svm) = cfg.svm.as_mut() {
        svm.subsample = footplant::detect::svm::Subsample::Cap(a.max_samples as usize);
    }
    cfg.default_method = match a.default_method {
        Some(m) => method(m),
        None if a.no_svm => Method::Dual,
        None => Method::Svm,
    };
    if cfg.default_method == Method::Svm && cfg.svm.is_none() {
        return Err(Error::InvalidArgument(
            "--default-method svm needs the SVM (drop --no-svm)".into(),
        ));
    }
    let (mut model, rep) = footplant::train::train(&training, &cfg)?;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let pm = &mut model.provenance;
    pm.command = format!("footplant {}", args.join(" "));
    pm.data = sources;
    if a.simulate > 0 {
        pm.data.push(format!(
            "each take turned into {} Kinect-like copies by the noise simulator (seeds from the file names; noise parameters: {})",
            a.simulate,
            a.noise.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "embedded models/kinect_noise.json, summary statistics calibrated on real Kinect recordings".into())
        ));
        if a.slips {
            pm.data.push(format!(
                "with stance slips on single-support frames (src/simulate/slips.rs: rate {} per frame, {} m offsets), labels kept planted",
                slips.rate, slips.size_m
            ));
        }
    }
    pm.licences = a.licence.clone();
    pm.metrics
        .insert("train_samples".into(), rep.samples as f64);
    pm.metrics
        .insert("train_planted_share".into(), rep.planted_share);
    pm.metrics
        .insert("train_accuracy_height".into(), rep.threshold_accuracy[0]);
    pm.metrics
        .insert("train_accuracy_velocity".into(), rep.threshold_accuracy[1]);
    pm.metrics
        .insert("train_accuracy_dual".into(), rep.threshold_accuracy[2]);
    if let Some(svm) = &rep.svm {
        pm.metrics
            .insert("svm_grouped_cv_accuracy".into(), svm.best_accuracy);
        pm.metrics
            .insert("svm_support_vectors".into(), svm.n_sv as f64);
    }
    pm.metrics.insert("train_seconds".into(), rep.seconds);
    pm.how_measured = format!(
        "threshold accuracies: per-sample, per-foot, on the training samples themselves (not held out); svm_grouped_cv_accuracy: the chosen (nu, gamma) cell's out-of-fold accuracy with folds grouped by subject (file stem up to its first '_'); labels: {}. Held-out results: docs/evaluation.md.",
        if a.labels.is_empty() {
            "the reference clean-mocap definition (src/train/labels.rs)"
        } else if a.labels.len() == 1 && a.labels[0].as_os_str() == footplant::train::labels::FROM_CONTACT {
            "contact labels, the reference clean-mocap definition plus the support rule on takes without flight (src/train/contact_labels.rs)"
        } else {
            "the given label files"
        }
    );
    pm.footplant_version = env!("CARGO_PKG_VERSION").into();
    if !a.quiet {
        eprintln!(
            "trained on {} samples ({:.0}% planted) in {:.1} s; thresholds: height {:.3} m, speed {:.3} m/s, dual {:.3} m & {:.3} m/s{}",
            rep.samples,
            100.0 * rep.planted_share,
            rep.seconds,
            model.thresholds.height_m,
            model.thresholds.speed_mps,
            model.thresholds.dual_height_m,
            model.thresholds.dual_speed_mps,
            model.svm.as_ref().map(|m| format!("; svm nu {} gamma {:.4}, {} support vectors, predicted in {}", m.nu(), m.gamma(), m.n_support(), m.precision().name())).unwrap_or_default()
        );
    }
    footplant::output::write_atomic(&a.output, model.to_json().as_bytes())
}
