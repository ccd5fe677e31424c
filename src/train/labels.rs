//! Labels: reading label files (the `detect` CSV contract) and the reference contact definition for clean
//! mocap.
//!
//! Reference definition (issue 3, used for training on clean mocap and for evaluation): a foot is planted on a
//! frame where its toe joint or its ankle joint is within 4 cm of that joint's own floor level (the 5th
//! percentile of its height over the take) and moves slower than 0.5 m/s, after dropping plants shorter than
//! 0.1 s and filling gaps up to 0.05 s. Heights are along the fitted ground normal; positions are unfiltered.

use crate::detect::segments::{self, SegmentSettings};
use crate::error::{Error, Location, Result};
use crate::pipeline;
use crate::signal::denoise::{FilterKind, FilterSettings};
use crate::take::Take;
use std::path::Path;

pub const REF_HEIGHT_M: f64 = 0.04;
pub const REF_SPEED_MPS: f64 = 0.5;
/// The reference rule's segment clean-up: plants under 0.1 s dropped, then gaps up to 0.05 s filled.
pub const REF_SEGMENTS: SegmentSettings = SegmentSettings {
    min_plant_s: 0.1,
    max_gap_s: 0.05,
};

/// Reference labels per input frame, [left, right].
pub fn reference_labels(take: &Take) -> Result<[Vec<bool>; 2]> {
    reference_labels_with(take, REF_HEIGHT_M, REF_SPEED_MPS)
}

/// Issue 17's strict and loose versions of the reference rule (ruling 3): a frame whose label is the same under
/// both is beyond doubt.
pub const STRICT_HEIGHT_M: f64 = 0.025;
pub const STRICT_SPEED_MPS: f64 = 0.25;
pub const LOOSE_HEIGHT_M: f64 = 0.06;
pub const LOOSE_SPEED_MPS: f64 = 0.8;

/// The reference rule with other height (metres) and speed (m/s) limits.
pub fn reference_labels_with(take: &Take, height_m: f64, speed_mps: f64) -> Result<[Vec<bool>; 2]> {
    let (raw, a) = reference_raw_samples(take, height_m, speed_mps)?;
    let ends = a.samples.end_times(&take.times);
    Ok(raw.map(|r| {
        let c = segments::clean_spans(&r, &a.samples.times, &ends, &REF_SEGMENTS);
        a.samples.expand(&c)
    }))
}

/// [`reference_labels_with`] before its segment clean-up (no plant dropped for its length, no gap filled), per
/// input frame: what the height and speed limits alone say of each frame.
pub fn reference_raw_with(take: &Take, height_m: f64, speed_mps: f64) -> Result<[Vec<bool>; 2]> {
    let (raw, a) = reference_raw_samples(take, height_m, speed_mps)?;
    Ok(raw.map(|r| a.samples.expand(&r)))
}

/// The reference rule's per-sample decisions before clean-up, and the unfiltered analysis they come from.
fn reference_raw_samples(
    take: &Take,
    height_m: f64,
    speed_mps: f64,
) -> Result<([Vec<bool>; 2], pipeline::Analysis)> {
    let a = pipeline::analyse(
        take,
        &FilterSettings {
            kind: FilterKind::None,
            ..Default::default()
        },
    )?;
    let f = &a.features;
    let raw = [0, 1].map(|foot| {
        let col = |n: &str| f.column(foot, n).unwrap_or_default();
        let (th, ah, ts, as_) = (
            col("toe_height_rel"),
            col("ankle_height_rel"),
            col("f9_toe_speed"),
            col("f10_ankle_speed"),
        );
        (0..f.n)
            .map(|i| {
                (th[i] < height_m && ts[i] < speed_mps) || (ah[i] < height_m && as_[i] < speed_mps)
            })
            .collect::<Vec<bool>>()
    });
    Ok((raw, a))
}

/// Per frame and foot: Some(planted) where known, None where the labels leave the frame out.
pub type Truth = [Vec<Option<bool>>; 2];

/// `--labels events`: the truth comes from the take's own file (a C3D's gait events and force plates).
pub const FROM_EVENTS: &str = "events";

/// `--labels contact`: contact labels computed from the clean take itself (`train::contact_labels`: the
/// reference rule, plus the support rule on clips without flight).
pub const FROM_CONTACT: &str = "contact";

/// Whether a `--labels` argument asks for the take's own events (`events`, or a `.c3d` file).
pub fn is_event_source(labels: &Path) -> bool {
    labels.as_os_str() == FROM_EVENTS
        || labels
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("c3d"))
}

/// Contact truth from a C3D file's gait events (Foot Strike to Foot Off planted, Foot Off to Foot Strike
/// lifted, nothing outside the span the events cover), refined by its force plates where a plate carries a
/// foot (see `take::c3d`). `n_frames` is the take's; the file must be the take's own recording.
pub fn c3d_truth(path: &Path, n_frames: usize) -> Result<Truth> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let d = crate::take::c3d::load(&bytes).map_err(|e| e.in_file(path))?;
    let at = || Location {
        path: Some(path.into()),
        ..Default::default()
    };
    if d.raw.n_frames() != n_frames {
        return Err(Error::Labels {
            at: at(),
            message: format!(
                "the C3D has {} frames, the take {n_frames}",
                d.raw.n_frames()
            ),
        });
    }
    let mut t = crate::take::c3d::event_truth(&d.events, n_frames);
    crate::take::c3d::refine_with_plates(&mut t, &d.contacts);
    if t.iter().all(|v| v.iter().all(Option::is_none)) {
        return Err(Error::Labels {
            at: at(),
            message: "no Foot Strike / Foot Off events and no force plate under a foot: nothing to label from"
                .into(),
        });
    }
    Ok(t)
}

/// Truth for a take from `--labels`: a C3D's events (see [`is_event_source`]; `events` reads the take's own
/// file `take_path`), or a labels CSV whose `left` / `right` cells hold 0 or 1, or are empty (or `-`) for a
/// frame left out of scoring.
pub fn read_truth(labels: &Path, take_path: &Path, n_frames: usize) -> Result<Truth> {
    if is_event_source(labels) {
        let src = if labels.as_os_str() == FROM_EVENTS {
            take_path
        } else {
            labels
        };
        return c3d_truth(src, n_frames);
    }
    read_labels_with(labels, n_frames, true)
}

/// Read a labels CSV with at least `left` and `right` columns (0/1), one row per frame of the take.
pub fn read_labels(path: &Path, n_frames: usize) -> Result<[Vec<bool>; 2]> {
    let t = read_labels_with(path, n_frames, false)?;
    Ok(t.map(|v| v.into_iter().map(|b| b.unwrap_or(false)).collect()))
}

fn read_labels_with(path: &Path, n_frames: usize, allow_unknown: bool) -> Result<Truth> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let (bytes, _) = crate::take::encoding::to_utf8(&bytes).map_err(|e| e.in_file(path))?;
    let recs = crate::take::csv::records(&bytes).map_err(|e| e.in_file(path))?;
    let at = |line: usize| Location {
        path: Some(path.into()),
        line: Some(line),
        ..Default::default()
    };
    let Some((hl, header)) = recs.first() else {
        return Err(Error::Labels {
            at: at(1),
            message: "empty labels file".into(),
        });
    };
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.trim().eq_ignore_ascii_case(name))
    };
    let (Some(l), Some(r)) = (col("left"), col("right")) else {
        return Err(Error::Labels {
            at: at(*hl),
            message: "labels need 'left' and 'right' columns (the detect CSV layout)".into(),
        });
    };
    let mut out: Truth = Default::default();
    for (line, row) in recs.iter().skip(1) {
        for (k, c) in [l, r].into_iter().enumerate() {
            let v = row.get(c).map(|s| s.trim()).unwrap_or("");
            out[k].push(match v {
                "1" | "1.0" | "true" => Some(true),
                "0" | "0.0" | "false" => Some(false),
                "" | "-" if allow_unknown => None,
                _ => {
                    return Err(Error::Labels {
                        at: at(*line),
                        message: format!(
                            "label '{}' is not 0 or 1{}",
                            crate::error::shown(v),
                            if allow_unknown {
                                " (or empty for a frame not scored)"
                            } else {
                                ""
                            }
                        ),
                    })
                }
            });
        }
    }
    if out[0].len() != n_frames {
        return Err(Error::Labels {
            at: Location {
                path: Some(path.into()),
                ..Default::default()
            },
            message: format!(
                "{} label rows for a take of {n_frames} frames",
                out[0].len()
            ),
        });
    }
    Ok(out)
}

/// The frames [a, b) from the first on which both feet are labelled to the last: where a partly labelled take
/// (C3D events) can be trained on. Inside it, a frame one foot leaves unlabelled (two events of one kind in a
/// row) takes that foot's previous label.
pub fn labelled_span(t: &Truth) -> Option<(usize, usize, [Vec<bool>; 2])> {
    let n = t[0].len().min(t[1].len());
    let both = |f: usize| t[0][f].is_some() && t[1][f].is_some();
    let a = (0..n).find(|f| both(*f))?;
    let b = (0..n).rev().find(|f| both(*f))? + 1;
    let mut out: [Vec<bool>; 2] = Default::default();
    for k in 0..2 {
        let mut last = false;
        for v in &t[k][a..b] {
            last = v.unwrap_or(last);
            out[k].push(last);
        }
    }
    Some((a, b, out))
}

/// Full truth from labels (every frame counted).
pub fn full_truth(labels: &[Vec<bool>; 2]) -> Truth {
    [
        labels[0].iter().map(|b| Some(*b)).collect(),
        labels[1].iter().map(|b| Some(*b)).collect(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_labels_are_the_raw_rule_after_its_clean_up() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample/cmu_02_01_walk.bvh");
        let t = crate::take::read(&p, &Default::default()).unwrap();
        let raw = reference_raw_with(&t, REF_HEIGHT_M, REF_SPEED_MPS).unwrap();
        let lab = reference_labels(&t).unwrap();
        let s = REF_SEGMENTS;
        for foot in 0..2 {
            assert_eq!(raw[foot].len(), t.n_frames());
            // A walk: the limits alone plant and lift each foot.
            assert!(raw[foot].iter().any(|b| *b) && raw[foot].iter().any(|b| !*b));
            assert_eq!(segments::clean(&raw[foot], &t.times, &s), lab[foot]);
        }
        // Stricter limits plant a subset of the frames the looser ones plant, frame by frame.
        let strict = reference_raw_with(&t, STRICT_HEIGHT_M, STRICT_SPEED_MPS).unwrap();
        let loose = reference_raw_with(&t, LOOSE_HEIGHT_M, LOOSE_SPEED_MPS).unwrap();
        for foot in 0..2 {
            assert!(strict[foot].iter().zip(&loose[foot]).all(|(s, l)| !s || *l));
            assert!(strict[foot].iter().zip(&loose[foot]).any(|(s, l)| !s && *l));
        }
    }
}
