//! `footplant`: the command-line tool, a thin layer over the engine.
//!
//! Every error is one line on stderr naming the file and the line or frame, and exit status 2; no output file
//! is left behind (outputs are written to a temporary name and renamed when complete).

// Two feet indexed in parallel arrays; see the note in lib.rs.
#![allow(clippy::needless_range_loop)]

use clap::{Args, Parser, Subcommand, ValueEnum};
use footplant::classify::Method;
use footplant::denoise::FilterKind;
use footplant::error::{Error, Result};
use footplant::model::Model;
use footplant::pipeline::{self, DetectOptions};
use footplant::take::{self, Axis, Format, ReadOptions, Skeleton, Take, Units};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "footplant", version, about = "Detect foot plants in Kinect and mocap takes", long_about = None)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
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

#[derive(Args)]
struct LockArgs {
    /// Take file (.csv, .txt, .bvh, .json).
    take: PathBuf,
    /// Output CSV: the input's own columns for a CSV take, else frame,time,<Joint>X,Y,Z in metres, y up.
    #[arg(short, long)]
    output: PathBuf,
    /// Plants per frame: a labels CSV with `left` and `right` columns (0/1), one row per frame (e.g. a
    /// `detect` output, edited). Without it plants are detected with the model.
    #[arg(long)]
    plants: Option<PathBuf>,
    /// Model for detecting plants (default: the model embedded in the binary). Not used with --plants.
    #[arg(long, conflicts_with = "plants")]
    model: Option<PathBuf>,
    /// Frames of fade-in before and fade-out after each plant (default: 0.13 s at the take's frame rate, i.e.
    /// 4 at 30 fps, 16 at 120 fps).
    #[arg(long)]
    blend_frames: Option<usize>,
    /// What the blend frames beside a plant move toward: the anchor (the foot settles smoothly into the plant
    /// and plant edges a detector missed are still held), or the plant's boundary correction (Kovar et al.;
    /// the foot keeps its own motion beside the plant). docs/locking.md compares them.
    #[arg(long, value_enum, default_value = "anchor")]
    blend: BlendArg,
    /// Pivot the foot about the toe at the end of plants (the heel rises, the toe stays).
    #[arg(long)]
    toe_pivot: bool,
    /// Share of the leg's reach over which the reach is softened near full extension (0 to 0.5).
    #[arg(long, default_value_t = 0.02)]
    knee_damping: f64,
    /// Also write what was done as JSON: settings, per-foot counts, anchors.
    #[arg(long)]
    report: Option<PathBuf>,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum FormatArg {
    Auto,
    Csv,
    Utkinect,
    KinectV2Stream,
    Bvh,
    AzureJson,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Svm,
    Height,
    Velocity,
    Dual,
    Knn,
}

#[derive(Clone, Copy, ValueEnum)]
enum FilterArg {
    None,
    AbfPaper,
    Abf,
}

#[derive(Clone, Copy, ValueEnum)]
enum UnitsArg {
    M,
    Cm,
    Mm,
    In,
    Cmu,
}

#[derive(Clone, Copy, ValueEnum)]
enum PresetArg {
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
struct ReadArgs {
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
}

#[derive(Args)]
struct DetectArgs {
    /// Take files (.csv, .txt, .bvh, .json).
    #[arg(required = true)]
    takes: Vec<PathBuf>,
    /// Output CSV (one take only). Without -o and --out-dir the CSV goes to standard output.
    #[arg(short, long, conflicts_with = "out_dir")]
    output: Option<PathBuf>,
    /// Write <stem>_plants.csv (and <stem>_segments.json with --segments) per take into this folder.
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// Model file (default: the model embedded in the binary).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Classifier (default: the model's default method).
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Denoising filter (default: the model's).
    #[arg(long, value_enum)]
    filter: Option<FilterArg>,
    /// Drop plants shorter than this many seconds (default: the model's, 0.1).
    #[arg(long)]
    min_plant: Option<f64>,
    /// Fill gaps between plants up to this many seconds (default: the model's, 0.05).
    #[arg(long)]
    max_gap: Option<f64>,
    /// Also write plant segments as JSON: to this path for one take, or beside each CSV with --out-dir.
    // clap's PathBuf parser rejects the empty value that stands for "no path given", hence `any_path`.
    #[arg(long, num_args = 0..=1, default_missing_value = "", value_parser = any_path)]
    segments: Option<PathBuf>,
    /// How per-frame probabilities become decisions: threshold at 0.5, or an HMM (Viterbi) pass (default: the
    /// model's).
    #[arg(long, value_enum)]
    smoothing: Option<SmoothingArg>,
    /// No progress lines on stderr.
    #[arg(short, long)]
    quiet: bool,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Clone, Copy, ValueEnum)]
enum BlendArg {
    Anchor,
    Offset,
}

#[derive(Clone, Copy, ValueEnum)]
enum SmoothingArg {
    Threshold,
    Hmm,
}

#[derive(Args)]
struct InfoArgs {
    #[arg(required = true)]
    takes: Vec<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Args)]
struct DenoiseArgs {
    take: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
    #[arg(long, value_enum, default_value = "abf")]
    filter: FilterArg,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Args)]
struct TrainArgs {
    /// Training takes.
    #[arg(required = true)]
    takes: Vec<PathBuf>,
    /// Output model file.
    #[arg(short, long)]
    output: PathBuf,
    /// Label files, one per take in the same order, or a folder holding <stem>_labels.csv / <stem>_plants.csv /
    /// <stem>.csv for each take. A label file is CSV with `left` and `right` columns (0/1) and one row per
    /// frame of its take (other columns such as `frame`, `time` are ignored), e.g. a `detect` output edited by
    /// hand. Without it, labels come from the reference definition for clean mocap (toe or ankle within 4 cm
    /// of its floor level and slower than 0.5 m/s, plants >= 0.1 s, gaps <= 0.05 s filled).
    #[arg(long, num_args = 1..)]
    labels: Vec<PathBuf>,
    /// Train on this many Kinect-like copies of each take made by the noise simulator (labels carried over)
    /// instead of the takes themselves. 0: the takes as they are.
    #[arg(long, default_value_t = 0)]
    simulate: usize,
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
    #[arg(long, default_value_t = footplant::svm::DEFAULT_MAX_SAMPLES as u64, value_parser = clap::value_parser!(u64).range(2..))]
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
enum FeaturesArg {
    Paper,
    Extended,
}

#[derive(Args)]
struct EvalArgs {
    /// Labelled takes (with --labels); not used with --protocol.
    takes: Vec<PathBuf>,
    /// Label files, one per take, or a folder (as for `train`).
    #[arg(long, num_args = 1..)]
    labels: Vec<PathBuf>,
    /// Model to evaluate (default: embedded).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Run the whole protocol of docs/evaluation.md on this data folder (../shared/data): trains per fold,
    /// evaluates held-out subjects, Bandai and real Kinect takes.
    #[arg(long)]
    protocol: Option<PathBuf>,
    /// Kinect-like copies per CMU clip in the protocol.
    #[arg(long, default_value_t = footplant::experiment::DEFAULT_SEEDS)]
    seeds: usize,
    /// Noise simulator parameters (default: embedded).
    #[arg(long)]
    noise: Option<PathBuf>,
    /// Write the Markdown report here (protocol mode; default: stdout).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Write one PNG per evaluated take into this folder.
    #[arg(long)]
    figures: Option<PathBuf>,
    /// Run the foot-locking evaluation of docs/locking.md on this data folder (../shared/data): CMU and Bandai
    /// Kinect-like takes, plants detected, slide and costs measured over the true plants.
    #[arg(long, conflicts_with = "protocol")]
    lock: Option<PathBuf>,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Args)]
struct SimulateArgs {
    /// Clean take (e.g. CMU BVH).
    take: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
    /// Random seed (noise draw, distance and tilt).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Noise simulator parameters (default: embedded).
    #[arg(long)]
    noise: Option<PathBuf>,
    /// Also write the clean take's reference labels carried over to the simulated frames (train/eval layout).
    #[arg(long)]
    labels: Option<PathBuf>,
    #[command(flatten)]
    read: ReadArgs,
}

#[derive(Args)]
struct CalibrateArgs {
    /// Data folder with kinect_v1/kinder_gator, kinect_v2/ucalgary, kinect_v2/khokhlova.
    data: PathBuf,
    #[arg(short, long)]
    output: PathBuf,
}

/// A path argument that may be empty (`--segments` without a value).
fn any_path(s: &str) -> std::result::Result<PathBuf, std::convert::Infallible> {
    Ok(PathBuf::from(s))
}

fn method(m: MethodArg) -> Method {
    match m {
        MethodArg::Svm => Method::Svm,
        MethodArg::Height => Method::Height,
        MethodArg::Velocity => Method::Velocity,
        MethodArg::Dual => Method::Dual,
        MethodArg::Knn => Method::Knn,
    }
}

fn filter(f: FilterArg) -> FilterKind {
    match f {
        FilterArg::None => FilterKind::None,
        FilterArg::AbfPaper => FilterKind::AbfPaper,
        FilterArg::Abf => FilterKind::Abf,
    }
}

fn read_options(a: &ReadArgs) -> Result<ReadOptions> {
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
    })
}

fn load_model(p: &Option<PathBuf>) -> Result<Model> {
    match p {
        Some(p) => Model::load(p),
        None => Model::embedded(),
    }
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "take".into())
}

/// Run `f` over many inputs: progress lines for more than one, every input tried, the first error returned.
fn for_each_take<F: FnMut(&Path) -> Result<String>>(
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

fn cmd_detect(a: DetectArgs) -> Result<()> {
    if a.takes.len() > 1 && a.output.is_some() {
        return Err(Error::InvalidArgument(
            "-o takes one input; use --out-dir for several".into(),
        ));
    }
    if a.takes.len() > 1 && a.out_dir.is_none() {
        return Err(Error::InvalidArgument(
            "several takes need --out-dir DIR".into(),
        ));
    }
    if let (Some(s), None, None) = (&a.segments, &a.out_dir, &a.output) {
        if s.as_os_str().is_empty() {
            return Err(Error::InvalidArgument(
                "--segments needs a path unless --out-dir or -o is given".into(),
            ));
        }
    }
    let ro = read_options(&a.read)?;
    // The model is parsed while the first take is read (they are independent, and parsing the embedded
    // model's JSON is a few percent of `detect` on a long take). A model error is still the one reported.
    // Without --model and --method knn, the embedded model's KNN reference set is never read: it is skipped
    // unparsed (most of the model's JSON), and parsed after all if the model's own default method is KNN.
    let wanted = a.method.map(method);
    let load = || match (&a.model, wanted) {
        (None, m) if m != Some(Method::Knn) => Model::embedded_without_knn().and_then(|m| {
            if m.default_method == Method::Knn && wanted.is_none() {
                Model::embedded()
            } else {
                Ok(m)
            }
        }),
        _ => load_model(&a.model),
    };
    let (model, first) = if footplant::par::parallel() {
        std::thread::scope(|sc| {
            let h = sc.spawn(load);
            let first = a.takes.first().map(|p| take::read(p, &ro));
            (h.join().unwrap_or_else(|_| load()), first)
        })
    } else {
        (load(), None)
    };
    let model = model?;
    let mut first = first;
    let mut seg = model.segments;
    if let Some(v) = a.min_plant {
        seg.min_plant_s = v;
    }
    if let Some(v) = a.max_gap {
        seg.max_gap_s = v;
    }
    let opts = DetectOptions {
        method: a.method.map(method),
        filter: a.filter.map(filter),
        segments: Some(seg),
        smoothing: a.smoothing.map(|k| match k {
            SmoothingArg::Threshold => footplant::smooth::SmoothingKind::Threshold,
            SmoothingArg::Hmm => footplant::smooth::SmoothingKind::Hmm,
        }),
        threshold: None,
    };
    if let Some(d) = &a.out_dir {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    for_each_take(&a.takes, a.quiet, |p| {
        let take = match first.take() {
            Some(t) => t?,
            None => take::read(p, &ro)?,
        };
        let det = pipeline::detect(&take, &model, &opts).map_err(|e| e.in_file(p))?;
        let csv = footplant::output::detection_csv(&take, &det);
        let seg_path = match (&a.segments, &a.out_dir, &a.output) {
            (None, ..) => None,
            (Some(s), _, _) if !s.as_os_str().is_empty() && a.out_dir.is_none() => Some(s.clone()),
            (Some(_), Some(d), _) => Some(d.join(format!("{}_segments.json", stem(p)))),
            (Some(_), None, Some(o)) => Some(o.with_extension("segments.json")),
            (Some(s), None, None) => Some(s.clone()),
        };
        match (&a.out_dir, &a.output) {
            (Some(d), _) => footplant::output::write_atomic(
                &d.join(format!("{}_plants.csv", stem(p))),
                csv.as_bytes(),
            )?,
            (None, Some(o)) => footplant::output::write_atomic(o, csv.as_bytes())?,
            (None, None) => {
                use std::io::Write;
                std::io::stdout()
                    .write_all(csv.as_bytes())
                    .map_err(|e| Error::io("<stdout>", e))?;
            }
        }
        if let Some(sp) = seg_path {
            footplant::output::write_atomic(
                &sp,
                footplant::output::segments_json(&take, &det).as_bytes(),
            )?;
        }
        let pct = |k: usize| {
            100.0 * det.labels[k].iter().filter(|b| **b).count() as f64 / take.n_frames() as f64
        };
        Ok(format!(
            "{} frames, {} left / {} right plants, {:.0}% / {:.0}% planted",
            take.n_frames(),
            det.segments[0].len(),
            det.segments[1].len(),
            pct(0),
            pct(1)
        ))
    })
}

fn info_json(take: &Take) -> Result<serde_json::Value> {
    let a = pipeline::analyse(take, &footplant::denoise::FilterSettings::default())?;
    let s = &a.samples;
    let nj = take.n_joints();
    let dts: Vec<f64> = s.times.windows(2).map(|w| w[1] - w[0]).collect();
    let mdt = s.median_dt();
    let irregular = dts
        .iter()
        .filter(|d| (**d - mdt).abs() > 0.25 * mdt)
        .count();
    let mut joints = Vec::new();
    for j in 0..nj {
        let count = |st: take::Tracking| {
            (0..take.n_frames())
                .filter(|f| take.state(*f, j) == st)
                .count()
        };
        joints.push(serde_json::json!({
            "name": take.joint_names[j],
            "role": take.roles.role_of(j).map(|r| r.name()),
            "tracked": count(take::Tracking::Tracked),
            "inferred": count(take::Tracking::Inferred),
            "missing": count(take::Tracking::Missing),
        }));
    }
    let noise = |r: take::Role| {
        take.joint(r)
            .and_then(|j| footplant::denoise::noise_sigma(s, j))
    };
    Ok(serde_json::json!({
        "path": take.path.as_ref().map(|p| p.display().to_string()),
        "format": take.format.name(),
        "skeleton": take.skeleton.name(),
        "frames": take.n_frames(),
        "samples": s.len(),
        "duration_s": take.times.last().copied().unwrap_or(0.0),
        "units": take.units.name(),
        "up_axis": take.up.name(),
        "time_source": take.time_source,
        "sampling": {
            "median_dt_s": mdt,
            "fps": 1.0 / mdt,
            "min_dt_s": dts.iter().copied().fold(f64::INFINITY, f64::min),
            "max_dt_s": dts.iter().copied().fold(0.0, f64::max),
            "irregular_steps": irregular,
            "repeated_times": s.repeated_times,
            "repeated_poses": s.repeated_poses,
        },
        "floor": {
            "source": a.ground.source,
            "normal": a.ground.plane.normal,
            "offset_m": a.ground.plane.d,
            "residual_m": a.ground.residual_m,
            "inlier_fraction": a.ground.inlier_fraction,
            "tilt_from_skeleton_deg": a.ground.tilt_from_skeleton_deg,
        },
        "noise_m": {
            "left_toe": noise(take::Role::LeftToe),
            "right_toe": noise(take::Role::RightToe),
            "left_ankle": noise(take::Role::LeftAnkle),
            "right_ankle": noise(take::Role::RightAnkle),
            "pelvis": noise(take::Role::Pelvis),
        },
        "filled_values": a.filled,
        "metadata": take.metadata,
        "joints": joints,
    }))
}

fn info_text(v: &serde_json::Value) -> String {
    let g = |p: &str| v.pointer(p).cloned().unwrap_or(serde_json::Value::Null);
    let f = |p: &str| g(p).as_f64().unwrap_or(f64::NAN);
    let mut s = String::new();
    use std::fmt::Write;
    let _ = writeln!(s, "{}", g("/path").as_str().unwrap_or("<take>"));
    let _ = writeln!(
        s,
        "  layout     {} ({} skeleton)",
        g("/format").as_str().unwrap_or(""),
        g("/skeleton").as_str().unwrap_or("")
    );
    let _ = writeln!(
        s,
        "  units      {} (up axis {})",
        g("/units").as_str().unwrap_or(""),
        g("/up_axis").as_str().unwrap_or("")
    );
    let _ = writeln!(
        s,
        "  frames     {} rows, {} distinct samples, {:.2} s",
        g("/frames"),
        g("/samples"),
        f("/duration_s")
    );
    let _ = writeln!(
        s,
        "  sampling   {:.2} fps median (dt {:.1} ms, min {:.1}, max {:.1}); {} irregular steps, {} repeated times, {} repeated poses; clock {}",
        f("/sampling/fps"),
        1e3 * f("/sampling/median_dt_s"),
        1e3 * f("/sampling/min_dt_s"),
        1e3 * f("/sampling/max_dt_s"),
        g("/sampling/irregular_steps"),
        g("/sampling/repeated_times"),
        g("/sampling/repeated_poses"),
        g("/time_source")
    );
    let n = g("/floor/normal");
    let _ = writeln!(
        s,
        "  floor      {} normal [{:.3}, {:.3}, {:.3}] offset {:.3} m, residual {:.1} mm, {:.0}% inliers, {:.1} deg from skeleton up",
        g("/floor/source").as_str().unwrap_or(""),
        n[0].as_f64().unwrap_or(f64::NAN),
        n[1].as_f64().unwrap_or(f64::NAN),
        n[2].as_f64().unwrap_or(f64::NAN),
        f("/floor/offset_m"),
        1e3 * f("/floor/residual_m"),
        100.0 * f("/floor/inlier_fraction"),
        f("/floor/tilt_from_skeleton_deg")
    );
    let _ = writeln!(
        s,
        "  noise      toes {:.1} / {:.1} mm, ankles {:.1} / {:.1} mm, pelvis {:.1} mm (3D, MAD of second differences)",
        1e3 * f("/noise_m/left_toe"),
        1e3 * f("/noise_m/right_toe"),
        1e3 * f("/noise_m/left_ankle"),
        1e3 * f("/noise_m/right_ankle"),
        1e3 * f("/noise_m/pelvis")
    );
    let _ = writeln!(
        s,
        "  joints     name (role): tracked / inferred / missing frames"
    );
    for j in g("/joints").as_array().into_iter().flatten() {
        let role = j["role"]
            .as_str()
            .map(|r| format!(" ({r})"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "    {}{}: {} / {} / {}",
            j["name"].as_str().unwrap_or(""),
            role,
            j["tracked"],
            j["inferred"],
            j["missing"]
        );
    }
    s
}

fn cmd_info(a: InfoArgs) -> Result<()> {
    let ro = read_options(&a.read)?;
    let mut all = Vec::new();
    for_each_take(&a.takes, true, |p| {
        let take = take::read(p, &ro)?;
        let v = info_json(&take).map_err(|e| e.in_file(p))?;
        if !a.json {
            print!("{}", info_text(&v));
        }
        all.push(v);
        Ok(String::new())
    })?;
    if a.json {
        let v = if all.len() == 1 {
            all.remove(0)
        } else {
            serde_json::Value::Array(all)
        };
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    }
    Ok(())
}

fn cmd_denoise(a: DenoiseArgs) -> Result<()> {
    let ro = read_options(&a.read)?;
    let bytes = std::fs::read(&a.take).map_err(|e| Error::io(&a.take, e))?;
    let take = take::read_bytes(&bytes, &a.take, &ro)?;
    let settings = footplant::denoise::FilterSettings {
        kind: filter(a.filter),
        ..Default::default()
    };
    let s = footplant::sampling::Samples::from_take(&take);
    let filtered = footplant::denoise::denoise(&s, &settings);
    let nj = take.n_joints();
    let mut per_frame = Vec::with_capacity(take.n_frames() * nj);
    for f in 0..take.n_frames() {
        let i = s.frame_to_sample[f];
        per_frame.extend_from_slice(&filtered[i * nj..(i + 1) * nj]);
    }
    let out = footplant::output::positions_csv(&take, &bytes, &per_frame)
        .map_err(|e| e.in_file(&a.take))?;
    footplant::output::write_atomic(&a.output, out.as_bytes())
}

fn find_labels(dir: &Path, take: &Path) -> Option<PathBuf> {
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

/// Labels of take `i` from `--labels` (files or a folder), or the reference definition when none given.
fn labels_for(
    labels: &[PathBuf],
    takes: &[PathBuf],
    i: usize,
    take: &Take,
) -> Result<[Vec<bool>; 2]> {
    let p = &takes[i];
    if labels.is_empty() {
        return footplant::labels::reference_labels(take).map_err(|e| e.in_file(p));
    }
    if labels.len() == 1 && labels[0].is_dir() {
        let lp = find_labels(&labels[0], p).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "no labels for {} in {}",
                p.display(),
                labels[0].display()
            ))
        })?;
        return footplant::labels::read_labels(&lp, take.n_frames());
    }
    if labels.len() != takes.len() {
        return Err(Error::InvalidArgument(format!(
            "{} label files for {} takes",
            labels.len(),
            takes.len()
        )));
    }
    footplant::labels::read_labels(&labels[i], take.n_frames())
}

fn load_noise(p: &Option<PathBuf>) -> Result<footplant::simulate::NoiseParams> {
    match p {
        Some(p) => footplant::simulate::NoiseParams::load(p),
        None => footplant::simulate::NoiseParams::embedded(),
    }
}

/// Subject of a take for grouped cross-validation: the file stem up to its first '_' (CMU `02_01` -> `02`,
/// Kinder-Gator `POSE-p565_17-...` -> `POSE-p565`, UCalgary `subject1_Seq_...` -> `subject1`).
fn subject_of(p: &Path) -> String {
    stem(p).split('_').next().unwrap_or("").to_string()
}

fn cmd_train(a: TrainArgs) -> Result<()> {
    let ro = read_options(&a.read)?;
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
        let labels = labels_for(&a.labels, &takes, i, &take)?;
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
                for (t, l) in footplant::experiment::kinect_like_with(
                    &take,
                    &labels,
                    &stem(p),
                    a.simulate,
                    np,
                )
                .map_err(|e| e.in_file(p))?
                {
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
    let mut cfg = footplant::experiment::default_recipe();
    cfg.filter.kind = filter(a.filter);
    cfg.feature_set = match a.features {
        FeaturesArg::Paper => footplant::features::FeatureSet::Paper,
        FeaturesArg::Extended => footplant::features::FeatureSet::Extended,
    };
    if a.no_svm {
        cfg.svm = None;
    }
    if let Some(svm) = cfg.svm.as_mut() {
        svm.subsample = footplant::svm::Subsample::Cap(a.max_samples as usize);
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
        if a.labels.is_empty() { "the reference clean-mocap definition (src/labels.rs)" } else { "the given label files" }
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

fn cmd_eval(a: EvalArgs) -> Result<()> {
    use footplant::experiment;
    if let Some(data) = &a.lock {
        let noise = load_noise(&a.noise)?;
        let mut log = |m: &str| eprintln!("eval: {m}");
        let ld = footplant::lockeval::load(data, &noise, a.seeds, &mut log)?;
        let res = footplant::lockeval::run(&ld, a.seeds, &mut log)?;
        let args: Vec<String> = std::env::args().skip(1).collect();
        let md = footplant::lockeval::report(&res, &format!("footplant {}", args.join(" ")));
        return match &a.report {
            Some(p) => footplant::output::write_atomic(p, md.as_bytes()),
            None => {
                print!("{md}");
                Ok(())
            }
        };
    }
    if let Some(data) = &a.protocol {
        let noise = load_noise(&a.noise)?;
        let mut log = |m: &str| eprintln!("eval: {m}");
        let pd = experiment::load(data, &noise, a.seeds, &mut log)?;
        if let Some(d) = &a.figures {
            std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
        }
        let res = experiment::run(&pd, a.figures.as_deref(), &mut log)?;
        let args: Vec<String> = std::env::args().skip(1).collect();
        let md = experiment::report(&res, &format!("footplant {}", args.join(" ")));
        return match &a.report {
            Some(p) => footplant::output::write_atomic(p, md.as_bytes()),
            None => {
                print!("{md}");
                Ok(())
            }
        };
    }
    if a.takes.is_empty() {
        return Err(Error::InvalidArgument(
            "give labelled takes (with --labels) or --protocol DATA_DIR".into(),
        ));
    }
    let ro = read_options(&a.read)?;
    let model = load_model(&a.model)?;
    let mut tallies = vec![experiment::Tally::default(); experiment::ROWS.len()];
    let takes = a.takes.clone();
    let mut idx = 0usize;
    for_each_take(&a.takes, true, |p| {
        let i = idx;
        idx += 1;
        let take = take::read(p, &ro)?;
        let labels = labels_for(&a.labels, &takes, i, &take)?;
        let et = experiment::EvalTake {
            name: stem(p),
            subject: subject_of(p),
            motion: stem(p),
            truth: footplant::eval::full_truth(&labels),
            take,
            full: true,
        };
        for (ri, row) in experiment::ROWS.iter().enumerate() {
            if row.variant != experiment::TrainVariant::Base {
                continue;
            }
            if let Ok(pred) = experiment::score_take(&model, row, &et, &mut tallies[ri]) {
                if ri == 0 {
                    if let Some(d) = &a.figures {
                        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
                        footplant::plot::plant_figure(
                            &d.join(format!("{}.png", stem(p))),
                            &et,
                            &pred,
                            &stem(p),
                        )?;
                    }
                }
            }
        }
        Ok(String::new())
    })?;
    println!("| method | accuracy | left | right | frames x feet | onset R / P | end R / P |");
    println!("|---|---|---|---|---|---|---|");
    for (row, t) in experiment::ROWS.iter().zip(&tallies) {
        let o = t.overall();
        if o.total == 0 {
            continue;
        }
        let pc = |c: &footplant::eval::Counts| format!("{:.2}", 100.0 * c.accuracy());
        println!(
            "| {} | {} | {} | {} | {} | {:.1} / {:.1} | {:.1} / {:.1} |",
            row.label,
            pc(&o),
            pc(&t.feet[0]),
            pc(&t.feet[1]),
            o.total,
            100.0 * t.onsets.recall(),
            100.0 * t.onsets.precision(),
            100.0 * t.ends.recall(),
            100.0 * t.ends.precision()
        );
    }
    Ok(())
}

fn cmd_simulate(a: SimulateArgs) -> Result<()> {
    let ro = read_options(&a.read)?;
    let noise = load_noise(&a.noise)?;
    let clean = take::read(&a.take, &ro)?;
    let sim = footplant::simulate::kinectify(&clean, &noise, a.seed, &Default::default())
        .map_err(|e| e.in_file(&a.take))?;
    let out = footplant::output::named_csv(&sim, &sim.positions);
    if let Some(lp) = &a.labels {
        let l = footplant::labels::reference_labels(&clean).map_err(|e| e.in_file(&a.take))?;
        let mut s = String::from("frame,time,left,right\n");
        let ll = footplant::simulate::resample_labels(&clean.times, &l[0], &sim.times);
        let rr = footplant::simulate::resample_labels(&clean.times, &l[1], &sim.times);
        for f in 0..sim.n_frames() {
            s.push_str(&format!(
                "{f},{:.6},{},{}\n",
                sim.times[f], ll[f] as u8, rr[f] as u8
            ));
        }
        footplant::output::write_atomic(lp, s.as_bytes())?;
    }
    footplant::output::write_atomic(&a.output, out.as_bytes())
}

fn cmd_lock(a: LockArgs) -> Result<()> {
    use footplant::lock::{self, LockSettings};
    let ro = read_options(&a.read)?;
    let bytes = std::fs::read(&a.take).map_err(|e| Error::io(&a.take, e))?;
    let take = take::read_bytes(&bytes, &a.take, &ro)?;
    let mut settings = LockSettings::for_fps(1.0 / take.median_dt());
    if let Some(n) = a.blend_frames {
        settings.blend_frames = n;
    }
    settings.toe_pivot = a.toe_pivot;
    settings.blend = match a.blend {
        BlendArg::Anchor => lock::Blend::Anchor,
        BlendArg::Offset => lock::Blend::Offset,
    };
    settings.knee_damping = a.knee_damping;
    settings.validate()?;
    let (plants, ground, source) = match &a.plants {
        Some(p) => {
            let labels = footplant::labels::read_labels(p, take.n_frames())?;
            let an = pipeline::analyse(&take, &footplant::denoise::FilterSettings::default())
                .map_err(|e| e.in_file(&a.take))?;
            (
                labels,
                an.ground.plane,
                format!("labels file {}", p.display()),
            )
        }
        None => {
            let model = load_model(&a.model)?;
            let det = pipeline::detect(&take, &model, &DetectOptions::default())
                .map_err(|e| e.in_file(&a.take))?;
            let src = match &a.model {
                Some(m) => format!("detected with model {}", m.display()),
                None => "detected with the embedded default model".to_string(),
            };
            (det.labels, det.ground.plane, src)
        }
    };
    let res = lock::lock(&take, &ground, [&plants[0], &plants[1]], &settings)
        .map_err(|e| e.in_file(&a.take))?;
    let out = footplant::output::positions_csv(&take, &bytes, &res.positions)
        .map_err(|e| e.in_file(&a.take))?;
    footplant::output::write_atomic(&a.output, out.as_bytes())?;
    if let Some(rp) = &a.report {
        let v = serde_json::json!({
            "take": a.take.display().to_string(),
            "frames": take.n_frames(),
            "plants": source,
            "floor": ground,
            "settings": settings,
            "left": { "report": res.report.feet[0], "anchors": res.feet[0].anchors },
            "right": { "report": res.report.feet[1], "anchors": res.feet[1].anchors },
        });
        let text = serde_json::to_string_pretty(&v)
            .map_err(|e| Error::InvalidArgument(format!("writing the report: {e}")))?;
        footplant::output::write_atomic(rp, (text + "\n").as_bytes())?;
    }
    Ok(())
}

fn cmd_calibrate(a: CalibrateArgs) -> Result<()> {
    let (params, report) = footplant::simulate::calibrate_from_data_dir(&a.data)?;
    eprintln!("{}", report.summary());
    footplant::output::write_atomic(&a.output, params.to_json().as_bytes())
}

/// glibc serves every allocation of 128 KB or more with a fresh `mmap`, whose zeroed pages then fault in one by
/// one and are unmapped again on free: `detect` on an 11,000-frame take allocates ~35 MB that way (the file,
/// the take, samples, filtered positions, features), and page faults were a sixth of its time
/// (docs/benchmarks.md). Serving them from the heap instead, and keeping freed heap memory, lets later buffers
/// reuse the pages of earlier ones. A tuning only: on failure (or another libc) allocation works as before.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_large_allocations_on_the_heap() {
    extern "C" {
        fn mallopt(param: i32, value: i32) -> i32;
    }
    const M_TRIM_THRESHOLD: i32 = -1;
    const M_MMAP_THRESHOLD: i32 = -3;
    // SAFETY: mallopt only changes allocator parameters; it is called before any other thread exists. 32 MB
    // is glibc's largest mmap threshold on 64-bit targets (larger blocks are still mapped, and returned).
    unsafe {
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_large_allocations_on_the_heap() {}

fn main() -> ExitCode {
    keep_large_allocations_on_the_heap();
    let cli = Cli::parse();
    let res = match cli.cmd {
        Cmd::Detect(a) => cmd_detect(a),
        Cmd::Info(a) => cmd_info(a),
        Cmd::Denoise(a) => cmd_denoise(a),
        Cmd::Train(a) => cmd_train(a),
        Cmd::Eval(a) => cmd_eval(a),
        Cmd::Simulate(a) => cmd_simulate(a),
        Cmd::CalibrateNoise(a) => cmd_calibrate(a),
        Cmd::Lock(a) => cmd_lock(a),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line whatever the message holds (the contract of every verb).
            eprintln!(
                "footplant: error: {}",
                footplant::error::one_line(&e.to_string())
            );
            ExitCode::from(2)
        }
    }
}
