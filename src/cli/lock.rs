//! `footplant lock`: the feet pinned to the floor during plants; the corrected take as CSV, and a report.

use super::{load_model, read_options, ReadArgs};
use clap::{Args, ValueEnum};
use footplant::error::{Error, Result};
use footplant::pipeline::{self, DetectOptions};
use footplant::take;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct LockArgs {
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
pub(crate) enum BlendArg {
    Anchor,
    Offset,
}

pub(crate) fn cmd_lock(a: LockArgs) -> Result<()> {
    use footplant::lock::{self, LockSettings};
    let ro = read_options(&a.read)?;
    let bytes = std::fs::read(&a.take).map_err(|e| Error::io(&a.take, e))?;
    let take = take::read_bytes(&bytes, &a.take, &ro)?;
    super::warn_glitches(&a.take, &take);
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
    let (plants, stretches, source) = match &a.plants {
        Some(p) => {
            let labels = footplant::train::labels::read_labels(p, take.n_frames())?;
            let st = pipeline::stretch_grounds(
                &take,
                &footplant::signal::denoise::FilterSettings::default(),
            )
            .map_err(|e| e.in_file(&a.take))?;
            (labels, st, format!("labels file {}", p.display()))
        }
        None => {
            let model = load_model(&a.model)?;
            let det = pipeline::detect(&take, &model, &DetectOptions::default())
                .map_err(|e| e.in_file(&a.take))?;
            let src = match &a.model {
                Some(m) => format!("detected with model {}", m.display()),
                None => "detected with the embedded default model".to_string(),
            };
            (det.labels, det.stretches, src)
        }
    };
    let ground = stretches
        .iter()
        .max_by_key(|s| s.end - s.start)
        .map(|s| s.ground.plane);
    let res = pipeline::lock(&take, &stretches, [&plants[0], &plants[1]], &settings)
        .map_err(|e| e.in_file(&a.take))?;
    let out = footplant::output::positions_csv(&take, &bytes, &res.positions)
        .map_err(|e| e.in_file(&a.take))?;
    footplant::output::write_atomic(&a.output, &footplant::output::encoded_like(&take, &out))?;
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
        let mut v = v;
        if stretches.len() > 1 {
            v["stretches"] = serde_json::to_value(&stretches).unwrap_or_default();
        }
        let text = serde_json::to_string_pretty(&v)
            .map_err(|e| Error::InvalidArgument(format!("writing the report: {e}")))?;
        footplant::output::write_atomic(rp, (text + "\n").as_bytes())?;
    }
    Ok(())
}
