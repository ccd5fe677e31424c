//! The command-line verbs, one file each (or per group): the arguments clap parses and the function that runs
//! them over the engine. This file holds what the verbs share: the `Cli` and its dispatch, the read options,
//! the method and filter arguments, and how takes, models, labels and noise parameters are found.

use clap::{Args, Parser, Subcommand, ValueEnum};
use footplant::detect::classify::Method;
use footplant::error::{Error, Result};
use footplant::model::Model;
use footplant::signal::denoise::FilterKind;
use footplant::take::{Axis, Format, ReadOptions, Skeleton, Take, Units};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod denoise;
mod detect;
mod eval;
mod info;
mod lock;
mod simulate;
mod train;

use denoise::DenoiseArgs;
use detect::DetectArgs;
use eval::EvalArgs;
use info::InfoArgs;
use lock::LockArgs;
use simulate::{CalibrateArgs, SimulateArgs};
use train::TrainArgs;

#[derive(Parser)]
#[command(name = "footplant", version, about = "Detect foot plants in Kinect and mocap takes", long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
pub(crate) enum Cmd {
    /// Label every frame planted / not planted per foot; writes the detect CSV (frame,time,left,right,left_p,right_p).
    Detect(DetectArgs),
    /// Describe a take: layout, joints and roles, units, frame rate and sampling, floor, noise, tracking.
    Info(InfoArgs),
    /// Write the filtered take as CSV in the input's own layout.
    Denoise(DenoiseArgs),
    /// Train a model (nu-SVM, KNN and threshold baselines) on labelled takes, or on clean mocap with reference
    /// labels, optionally turned into Kinect-like takes by the noise simulator.
    Train(TrainArgs),
    /// Measure accuracy of every method on labelled takes, or run the whole evaluation protocol (--protocol).
    Eval(EvalArgs),
    /// Turn a clean take (e.g. CMU BVH) into a Kinect-like take with calibrated sensor noise; writes CSV.
    Simulate(SimulateArgs),
    /// Calibrate the Kinect noise simulator on the real recordings in a data folder.
    CalibrateNoise(CalibrateArgs),
    /// Lock the feet to the floor during plants (two-bone leg IK, bone lengths kept); writes the corrected take
    /// as CSV in the input's own layout.
    Lock(LockArgs),
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum FormatArg {
    Auto,
    Csv,
    Utkinect,
    KinectV2Stream,
    Bvh,
    AzureJson,
    #[value(name = "ntu-skeleton")]
    NtuSkeleton,
    #[value(name = "msr-action3d")]
    MsrAction3d,
    #[value(name = "msrc12")]
    Msrc12,
    #[value(name = "kinect-v2-csv")]
    KinectV2Csv,
    C3d,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum MethodArg {
    Svm,
    Height,
    Velocity,
    Dual,
    Knn,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum FilterArg {
    None,
    AbfPaper,
    Abf,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum UnitsArg {
    M,
    Cm,
    Mm,
    In,
    Cmu,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum PresetArg {
    Auto,
    KinectV1,
    KinectV2,
    Azure,
    Cmu,
    Bandai,
    Mixamo,
    Generic,
}

#[derive(Args, Clone)]
pub(crate) struct ReadArgs {
    /// Input layout (default: from the extension and content).
    #[arg(long, value_enum, default_value = "auto")]
    format: FormatArg,
    /// Frame rate for files without a clock (default 30), or to override the file's clock.
    #[arg(long)]
    fps: Option<f64>,
    /// Length units of the file (default: detected from the skeleton's leg length).
    #[arg(long, value_enum)]
    units: Option<UnitsArg>,
    /// The file's up axis: +x, -x, +y, -y, +z, -z (default: detected from the skeleton).
    #[arg(long, allow_hyphen_values = true)]
    up: Option<String>,
    /// Joint-role preset (default: recognised from the joint names).
    #[arg(long, value_enum, default_value = "auto")]
    preset: PresetArg,
    /// JSON file mapping roles to joint names, e.g. {"left_toe": "L_Toe"}; overrides the preset.
    #[arg(long)]
    joint_map: Option<PathBuf>,
    /// Body ID to follow in files with several bodies (NTU .skeleton, Azure JSON; `info` lists them).
    /// Default: the body seen in the most frames.
    #[arg(long, value_name = "ID")]
    body: Option<u64>,
}

/// A path argument that may be empty (`--segments` without a value).
pub(crate) fn any_path(s: &str) -> std::result::Result<PathBuf, std::convert::Infallible> {
    Ok(PathBuf::from(s))
}

pub(crate) fn method(m: MethodArg) -> Method {
    match m {
        MethodArg::Svm => Method::Svm,
        MethodArg::Height => Method::Height,
        MethodArg::Velocity => Method::Velocity,
        MethodArg::Dual => Method::Dual,
        MethodArg::Knn => Method::Knn,
    }
}

pub(crate) fn filter(f: FilterArg) -> FilterKind {
    match f {
        FilterArg::None => FilterKind::None,
        FilterArg::AbfPaper => FilterKind::AbfPaper,
        FilterArg::Abf => FilterKind::Abf,
    }
}

pub(crate) fn read_options(a: &ReadArgs) -> Result<ReadOptions> {
    let up = match &a.up {
        None => None,
        Some(s) => Some(Axis::from_name(s).ok_or_else(|| {
            Error::InvalidArgument(format!("--up must be one of +x -x +y -y +z -z, got '{s}'"))
        })?),
    };
    let joint_map = match &a.joint_map {
        None => None,
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| Error::io(p, e))?;
            let m: BTreeMap<String, String> =
                serde_json::from_str(&text).map_err(|e| Error::TakeFormat {
                    at: footplant::error::Location {
                        path: Some(p.clone()),
                        line: Some(e.line()),
                        ..Default::default()
                    },
                    message: format!("joint map must be a JSON object of role -> joint name: {e}"),
                })?;
            Some(m)
        }
    };
    if let Some(f) = a.fps {
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::InvalidArgument(format!(
                "--fps must be a positive number, got {f}"
            )));
        }
    }
    Ok(ReadOptions {
        format: match a.format {
            FormatArg::Auto => None,
            FormatArg::Csv => Some(Format::Csv),
            FormatArg::Utkinect => Some(Format::UtKinect),
            FormatArg::KinectV2Stream => Some(Format::KinectV2Stream),
            FormatArg::Bvh => Some(Format::Bvh),
            FormatArg::AzureJson => Some(Format::AzureJson),
            FormatArg::NtuSkeleton => Some(Format::NtuSkeleton),
            FormatArg::MsrAction3d => Some(Format::MsrAction3d),
            FormatArg::Msrc12 => Some(Format::Msrc12),
            FormatArg::KinectV2Csv => Some(Format::KinectV2Csv),
            FormatArg::C3d => Some(Format::C3d),
        },
        units: a.units.map(|u| match u {
            UnitsArg::M => Units::M,
            UnitsArg::Cm => Units::Cm,
            UnitsArg::Mm => Units::Mm,
            UnitsArg::In => Units::Inch,
            UnitsArg::Cmu => Units::Cmu,
        }),
        up,
        fps: a.fps,
        preset: match a.preset {
            PresetArg::Auto => None,
            PresetArg::KinectV1 => Some(Skeleton::KinectV1),
            PresetArg::KinectV2 => Some(Skeleton::KinectV2),
            PresetArg::Azure => Some(Skeleton::Azure),
            PresetArg::Cmu => Some(Skeleton::Cmu),
            PresetArg::Bandai => Some(Skeleton::Bandai),
            PresetArg::Mixamo => Some(Skeleton::Mixamo),
            PresetArg::Generic => Some(Skeleton::Generic),
        },
        joint_map,
        body: a.body,
    })
}

pub(crate) fn load_model(p: &Option<PathBuf>) -> Result<Model> {
    match p {
        Some(p) => Model::load(p),
        None => Model::embedded(),
    }
}

pub(crate) fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "take".into())
}

/// Run `f` over many inputs: progress lines for more than one, every input tried, the first error returned.
/// The one warning line per take (issue 18): implausible frames masked, frames without a body, track breaks.
pub(crate) fn warn_glitches(p: &std::path::Path, take: &footplant::take::Take) {
    if let Some(s) = take.glitches.summary() {
        eprintln!("footplant: warning: {}: {s}", p.display());
    }
}

pub(crate) fn for_each_take<F: FnMut(&Path) -> Result<String>>(
    takes: &[PathBuf],
    quiet: bool,
    mut f: F,
) -> Result<()> {
    let n = takes.len();
    let mut failed = 0usize;
    let mut first: Option<Error> = None;
    for (i, p) in takes.iter().enumerate() {
        let t0 = Instant::now();
        match f(p) {
            Ok(msg) => {
                if n > 1 && !quiet {
                    eprintln!(
                        "[{}/{n}] {}: {msg} ({:.0} ms)",
                        i + 1,
                        p.display(),
                        t0.elapsed().as_secs_f64() * 1e3
                    );
                }
            }
            Err(e) => {
                failed += 1;
                if n > 1 {
                    eprintln!("[{}/{n}] error: {e}", i + 1);
                }
                first.get_or_insert(e);
            }
        }
    }
    match first {
        None => Ok(()),
        Some(e) if n == 1 => Err(e),
        Some(_) => Err(Error::InvalidArgument(format!(
            "{failed} of {n} takes failed (see above)"
        ))),
    }
}

pub(crate) fn find_labels(dir: &Path, take: &Path) -> Option<PathBuf> {
    let s = stem(take);
    [
        format!("{s}_labels.csv"),
        format!("{s}_plants.csv"),
        format!("{s}.csv"),
    ]
    .into_iter()
    .map(|n| dir.join(n))
    .find(|p| p.is_file())
}

/// The labels file of take `i` from `--labels` (files, a folder, or `events` for every take's own C3D events).
fn label_path(labels: &[PathBuf], takes: &[PathBuf], i: usize) -> Result<PathBuf> {
    let p = &takes[i];
    if labels.len() == 1 && labels[0].as_os_str() == footplant::train::labels::FROM_EVENTS {
        return Ok(labels[0].clone());
    }
    if labels.len() == 1 && labels[0].is_dir() {
        return find_labels(&labels[0], p).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "no labels for {} in {}",
                p.display(),
                labels[0].display()
            ))
        });
    }
    if labels.len() != takes.len() {
        return Err(Error::InvalidArgument(format!(
            "{} label files for {} takes",
            labels.len(),
            takes.len()
        )));
    }
    Ok(labels[i].clone())
}

/// Truth of take `i` from `--labels` (frames a labels file or a C3D's events leave out are None), or the
/// reference definition when none given.
pub(crate) fn truth_for(
    labels: &[PathBuf],
    takes: &[PathBuf],
    i: usize,
    take: &Take,
) -> Result<footplant::train::labels::Truth> {
    if labels.is_empty() {
        return footplant::train::labels::reference_labels(take)
            .map(|l| footplant::train::labels::full_truth(&l))
            .map_err(|e| e.in_file(&takes[i]));
    }
    if labels.len() == 1 && labels[0].as_os_str() == footplant::train::labels::FROM_CONTACT {
        return footplant::train::contact_labels::contact_labels(take)
            .map(|l| footplant::train::labels::full_truth(&l))
            .map_err(|e| e.in_file(&takes[i]));
    }
    let lp = label_path(labels, takes, i)?;
    footplant::train::labels::read_truth(&lp, &takes[i], take.n_frames())
}

/// Labels of take `i` for training: a partly labelled take (C3D events) is cut to the span labelled on both
/// feet (`labels::labelled_span`).
pub(crate) fn labels_for(
    labels: &[PathBuf],
    takes: &[PathBuf],
    i: usize,
    take: Take,
) -> Result<(Take, [Vec<bool>; 2])> {
    let t = truth_for(labels, takes, i, &take)?;
    if t.iter().all(|v| v.iter().all(Option::is_some)) {
        let l = t.map(|v| v.into_iter().map(|b| b == Some(true)).collect());
        return Ok((take, l));
    }
    let (a, b, l) = footplant::train::labels::labelled_span(&t).ok_or_else(|| {
        Error::InvalidArgument(format!(
            "{}: no frame has labels for both feet",
            takes[i].display()
        ))
    })?;
    Ok((take.slice(a, b), l))
}

pub(crate) fn load_noise(p: &Option<PathBuf>) -> Result<footplant::simulate::NoiseParams> {
    match p {
        Some(p) => footplant::simulate::NoiseParams::load(p),
        None => footplant::simulate::NoiseParams::embedded(),
    }
}

/// Subject of a take for grouped cross-validation: the file stem up to its first '_' (CMU `02_01` -> `02`,
/// Kinder-Gator `POSE-p565_17-...` -> `POSE-p565`, UCalgary `subject1_Seq_...` -> `subject1`).
pub(crate) fn subject_of(p: &Path) -> String {
    stem(p).split('_').next().unwrap_or("").to_string()
}

/// Parse the command line and run its verb.
pub(crate) fn run() -> Result<()> {
    match Cli::parse().cmd {
        Cmd::Detect(a) => detect::cmd_detect(a),
        Cmd::Info(a) => info::cmd_info(a),
        Cmd::Denoise(a) => denoise::cmd_denoise(a),
        Cmd::Train(a) => train::cmd_train(a),
        Cmd::Eval(a) => eval::cmd_eval(a),
        Cmd::Simulate(a) => simulate::cmd_simulate(a),
        Cmd::CalibrateNoise(a) => simulate::cmd_calibrate(a),
        Cmd::Lock(a) => lock::cmd_lock(a),
    }
}
