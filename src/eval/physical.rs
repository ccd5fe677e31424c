//! The *physical* evaluation track (issue 17): annotated and force-plate gait recordings (C3D, in
//! `../shared/data/gait`), made Kinect-like by the simulator, scored against physical contact (their gait events
//! refined by the force plates) per frame and by heel-strike / toe-off timing. The file layout of the copies
//! and the scoring rules are in `benches/PHYSICAL.md`, so that other detectors (gaitkit) are scored on the
//! same frames the same way.

use super::experiment::{seed_for, sim_options};
use super::{count, Counts, Truth};
use crate::detect::classify::Method;
use crate::detect::smooth::SmoothingKind;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::pipeline::{self, DetectOptions};
use crate::simulate::NoiseParams;
use crate::take::c3d::{self, EventKind};
use crate::take::{self, ReadOptions, Take};
use std::fmt::Write as _;
use std::path::Path;

/// Kinect-like copies per clip.
pub const COPIES: usize = 3;
/// Long trials (Fukuchi's 30 s treadmill walks, 14-19 m once the belt is removed) are cut into windows of
/// this length: a Kinect sees about 3.5 m of a walk toward it.
pub const WINDOW_S: f64 = 6.0;
/// A detected event counts for a truth event of the same foot and kind within this many seconds.
pub const MATCH_S: f64 = 0.3;

/// The recordings of the track: (path under the data folder, subject). Subjects from each file's SOURCE.txt;
/// `Gait.c3d` and `ADemo1` have no events and are not here.
pub const RECORDINGS: [(&str, &str); 8] = [
    ("gait/btk/PiG_Motion-FlatFoot-Full.c3d", "btk-BELT_C"),
    ("gait/btk/PiG_Motion-FlatFoot-Hole.c3d", "btk-BELT_C"),
    ("gait/btk/PiG_Motion-FlatFoot-One.c3d", "btk-BELT_C"),
    ("gait/btk/PlugInC3D.c3d", "c3dorg-plugin"),
    ("gait/btk/sub_labels.c3d", "c3dorg-matt"),
    ("gait/gaitalytics/test_small.c3d", "gaitalytics"),
    ("gait/fukuchi/fukuchi_WBDS19walkT01.c3d", "WBDS19"),
    ("gait/fukuchi/fukuchi_WBDS42walkT03.c3d", "WBDS42"),
];

/// A truth event on some clock: foot (0 left), kind, time in seconds, and the frame it falls on.
#[derive(Clone, Debug, PartialEq)]
pub struct TruthEvent {
    pub foot: usize,
    pub kind: EventKind,
    pub time: f64,
    pub frame: usize,
}

/// One clean clip: a recording or a window of one.
pub struct Clip {
    pub name: String,
    pub subject: String,
    pub source: String,
    pub take: Take,
    pub truth: Truth,
    pub events: Vec<TruthEvent>,
}

/// One Kinect-like copy with its carried truth.
pub struct Copy {
    pub name: String,
    pub subject: String,
    pub clip: String,
    pub source: String,
    pub seed: u64,
    pub take: Take,
    pub truth: Truth,
    pub events: Vec<TruthEvent>,
    /// The reference rule (`train::labels::reference_labels`, what the shipped SVM is trained to reproduce)
    /// applied to the clean clip and carried to this copy's frames as the truth is: scored as a row of its
    /// own, the ceiling of a detector that learned its training labels perfectly.
    pub reference: [Vec<bool>; 2],
}

/// The clips of the track, from the data folder (`../shared/data`). Recordings that are absent are skipped.
pub fn clips(data: &Path) -> Result<Vec<Clip>> {
    let mut out = Vec::new();
    for (rel, subject) in RECORDINGS {
        let p = data.join(rel);
        if !p.is_file() {
            continue;
        }
        let take = take::read(&p, &ReadOptions::default())?;
        let bytes = std::fs::read(&p).map_err(|e| Error::io(&p, e))?;
        let d = c3d::load(&bytes).map_err(|e| e.in_file(&p))?;
        let mut truth = c3d::event_truth(&d.events, take.n_frames());
        c3d::refine_with_plates(&mut truth, &d.contacts);
        let events: Vec<TruthEvent> = d
            .events
            .iter()
            .filter(|e| e.inside)
            .map(|e| TruthEvent {
                foot: e.foot,
                kind: e.kind,
                time: e.time,
                frame: e.frame,
            })
            .collect();
        let name = p
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let dur = take.times[take.n_frames() - 1];
        if dur <= WINDOW_S * 1.5 {
            out.push(Clip {
                name,
                subject: subject.into(),
                source: rel.into(),
                take,
                truth,
                events,
            });
            continue;
        }
        let n_win = (dur / WINDOW_S).floor() as usize;
        for w in 0..n_win {
            let (t0, t1) = (w as f64 * WINDOW_S, (w + 1) as f64 * WINDOW_S);
            let a = take.times.partition_point(|t| *t < t0);
            let b = take.times.partition_point(|t| *t < t1);
            let mut wt = take.slice(a, b);
            let base = wt.times[0];
            for t in wt.times.iter_mut() {
                *t -= base;
            }
            out.push(Clip {
                name: format!("{name}_w{w}"),
                subject: subject.into(),
                source: rel.into(),
                take: wt,
                truth: [truth[0][a..b].to_vec(), truth[1][a..b].to_vec()],
                events: events
                    .iter()
                    .filter(|e| e.frame >= a && e.frame < b)
                    .map(|e| TruthEvent {
                        time: e.time - base,
                        frame: e.frame - a,
                        ..e.clone()
                    })
                    .collect(),
            });
        }
    }
    Ok(out)
}

/// Truth carried to frames at `out_times` from the nearest clean frame.
fn carry(clean_times: &[f64], truth: &[Option<bool>], out_times: &[f64]) -> Vec<Option<bool>> {
    let n = clean_times.len().min(truth.len());
    out_times
        .iter()
        .map(|&t| {
            let i = clean_times[..n].partition_point(|&c| c < t);
            let k = if i == 0 {
                0
            } else if i >= n {
                n - 1
            } else if clean_times[i] - t < t - clean_times[i - 1] {
                i
            } else {
                i - 1
            };
            truth[k]
        })
        .collect()
}

/// The truth's events on a copy: those whose carried labels change inside the scored span (the frame before
/// and the frame of the change both labelled), on the frame of the change, at the event's own time.
fn carried_events(truth: &Truth, clean_events: &[TruthEvent], times: &[f64]) -> Vec<TruthEvent> {
    let mut out = Vec::new();
    for e in clean_events {
        let t = &truth[e.foot];
        let want = e.kind == EventKind::Strike;
        // The copy frame nearest the event where the carried label turns to the new state.
        let f = (1..t.len())
            .filter(|f| t[*f] == Some(want) && t[f - 1] == Some(!want))
            .min_by(|a, b| {
                (times[*a] - e.time)
                    .abs()
                    .total_cmp(&(times[*b] - e.time).abs())
            });
        if let Some(f) = f.filter(|f| (times[*f] - e.time).abs() <= MATCH_S) {
            out.push(TruthEvent {
                frame: f,
                ..e.clone()
            });
        }
    }
    out
}

/// The Kinect-like copies of every clip.
pub fn copies(clips: &[Clip], noise: &NoiseParams, n: usize) -> Result<Vec<Copy>> {
    let mut out = Vec::new();
    for c in clips {
        let reference = crate::train::labels::reference_labels(&c.take)
            .map_err(|e| e.in_file(Path::new(&c.source)))?
            .map(|l| l.into_iter().map(Some).collect::<Vec<_>>());
        for k in 0..n {
            let seed = seed_for(&c.name, k);
            let sim = crate::simulate::kinectify(&c.take, noise, seed, &sim_options(k))
                .map_err(|e| e.in_file(Path::new(&c.source)))?;
            let truth = [
                carry(&c.take.times, &c.truth[0], &sim.times),
                carry(&c.take.times, &c.truth[1], &sim.times),
            ];
            let events = carried_events(&truth, &c.events, &sim.times);
            let reference = [0, 1].map(|f| {
                carry(&c.take.times, &reference[f], &sim.times)
                    .into_iter()
                    .map(|v| v == Some(true))
                    .collect()
            });
            out.push(Copy {
                name: format!("{}_k{k}", c.name),
                subject: c.subject.clone(),
                clip: c.name.clone(),
                source: c.source.clone(),
                seed,
                take: sim,
                truth,
                events,
                reference,
            });
        }
    }
    Ok(out)
}

/// Write the copies in the layout of `benches/PHYSICAL.md`.
pub fn write_copies(copies: &[Copy], dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut manifest = String::from("copy,subject,clip,source,seed,frames,fps\n");
    for c in copies {
        let t = &c.take;
        let _ = writeln!(
            manifest,
            "{},{},{},{},{},{},{:.3}",
            c.name,
            c.subject,
            c.clip,
            c.source,
            c.seed,
            t.n_frames(),
            1.0 / t.median_dt()
        );
        crate::output::write_atomic(
            &dir.join(format!("{}.csv", c.name)),
            crate::output::named_csv(t, &t.positions).as_bytes(),
        )?;
        let mut l = String::from("frame,time,left,right\n");
        let cell = |v: Option<bool>| match v {
            Some(true) => "1",
            Some(false) => "0",
            None => "",
        };
        for f in 0..t.n_frames() {
            let _ = writeln!(
                l,
                "{f},{:.6},{},{}",
                t.times[f],
                cell(c.truth[0][f]),
                cell(c.truth[1][f])
            );
        }
        crate::output::write_atomic(&dir.join(format!("{}_labels.csv", c.name)), l.as_bytes())?;
        let mut e = String::from("foot,event,frame,time\n");
        for ev in &c.events {
            let _ = writeln!(
                e,
                "{},{},{},{:.6}",
                ["left", "right"][ev.foot],
                ev.kind.name(),
                ev.frame,
                ev.time
            );
        }
        crate::output::write_atomic(&dir.join(format!("{}_events.csv", c.name)), e.as_bytes())?;
    }
    crate::output::write_atomic(&dir.join("manifest.csv"), manifest.as_bytes())
}

/// One detector's results on the track.
#[derive(Clone, Debug, Default)]
pub struct MethodResult {
    pub label: String,
    pub counts: Counts,
    /// The frames whose truth equals both neighbours' (a frame off every plant edge): what is left when the
    /// +-1-frame uncertainty of where a 30 Hz plant starts or ends is taken out.
    pub away: Counts,
    pub by_subject: std::collections::BTreeMap<String, Counts>,
    /// |detected - true| per matched truth event, ms.
    pub strike_ms: Vec<f64>,
    pub off_ms: Vec<f64>,
    /// detected - true per matched truth event, ms (negative: detected early): the edges' bias.
    pub strike_signed_ms: Vec<f64>,
    pub off_signed_ms: Vec<f64>,
    /// Truth events with no detected event within [`MATCH_S`]: [heel strike, toe off].
    pub missed: [usize; 2],
    pub truth_events: [usize; 2],
}

/// Median and 90th percentile (nearest rank) of values, NaN when empty.
pub fn median_p90(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let q = |p: f64| s[((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
    (q(0.5), q(0.9))
}

/// Score detections (per frame labels and events `(foot, kind, time)`) of one copy into `r`.
pub fn score_copy(
    r: &mut MethodResult,
    subject: &str,
    truth: &Truth,
    events: &[TruthEvent],
    labels: &[Vec<bool>; 2],
    detected: &[(usize, EventKind, f64)],
) {
    let k = count(labels, truth);
    for kk in k.iter() {
        r.counts.add(kk);
        r.by_subject.entry(subject.to_string()).or_default().add(kk);
    }
    for (pred, t) in labels.iter().zip(truth.iter()) {
        let off_edges: Vec<Option<bool>> = (0..t.len())
            .map(|f| {
                let same = |g: Option<usize>| g.and_then(|g| t.get(g).copied().flatten()) == t[f];
                if t[f].is_some() && same(f.checked_sub(1)) && same(Some(f + 1)) {
                    t[f]
                } else {
                    None
                }
            })
            .collect();
        r.away.add(&super::count_one(pred, &off_edges));
    }
    for e in events {
        let i = (e.kind == EventKind::Off) as usize;
        r.truth_events[i] += 1;
        let best = detected
            .iter()
            .filter(|d| d.0 == e.foot && d.1 == e.kind)
            .map(|d| d.2 - e.time)
            .filter(|dt| dt.abs() <= MATCH_S)
            .min_by(|a, b| a.abs().total_cmp(&b.abs()));
        match best {
            Some(dt) if i == 0 => {
                r.strike_ms.push(dt.abs() * 1000.0);
                r.strike_signed_ms.push(dt * 1000.0);
            }
            Some(dt) => {
                r.off_ms.push(dt.abs() * 1000.0);
                r.off_signed_ms.push(dt * 1000.0);
            }
            None => r.missed[i] += 1,
        }
    }
}

/// The detectors the track compares: the model's classifier and every baseline.
pub const METHODS: [(&str, Method, SmoothingKind); 7] = [
    (
        "svm + pair decoder (shipped)",
        Method::Svm,
        SmoothingKind::Support,
    ),
    ("svm + hmm", Method::Svm, SmoothingKind::Hmm),
    (
        "svm, threshold at 0.5",
        Method::Svm,
        SmoothingKind::Threshold,
    ),
    ("height threshold", Method::Height, SmoothingKind::Threshold),
    (
        "velocity threshold",
        Method::Velocity,
        SmoothingKind::Threshold,
    ),
    ("height + velocity", Method::Dual, SmoothingKind::Threshold),
    ("knn", Method::Knn, SmoothingKind::Threshold),
];

/// Every method of [`METHODS`] on every copy.
pub fn evaluate(copies: &[Copy], model: &Model) -> Result<Vec<MethodResult>> {
    let mut out = Vec::new();
    for (label, method, smoothing) in METHODS {
        let mut r = MethodResult {
            label: label.into(),
            ..Default::default()
        };
        let opts = DetectOptions {
            method: Some(method),
            smoothing: Some(smoothing),
            threshold: (smoothing == SmoothingKind::Threshold).then_some(0.5),
            ..Default::default()
        };
        for c in copies {
            let det = pipeline::detect(&c.take, model, &opts)?;
            let ev = scored_events(pipeline::gait_events(&det, &c.take.times));
            score_copy(&mut r, &c.subject, &c.truth, &c.events, &det.labels, &ev);
        }
        out.push(r);
    }
    let mut r = MethodResult {
        label: REFERENCE_ROW.into(),
        ..Default::default()
    };
    for c in copies {
        let ev = scored_events(pipeline::gait_events_of_labels(&c.reference, &c.take.times));
        score_copy(&mut r, &c.subject, &c.truth, &c.events, &c.reference, &ev);
    }
    out.push(r);
    Ok(out)
}

/// Gait events as [`score_copy`] takes them: (foot, kind, time).
fn scored_events(events: Vec<pipeline::GaitEvent>) -> Vec<(usize, EventKind, f64)> {
    events
        .into_iter()
        .map(|e| {
            (
                (e.foot == "right") as usize,
                if e.event == EventKind::Strike.name() {
                    EventKind::Strike
                } else {
                    EventKind::Off
                },
                e.time,
            )
        })
        .collect()
}

/// The last row of [`evaluate`]: not a detector, the training labels' definition on the clean clips. The
/// shipped SVM is trained on CMU copies labelled by this rule, so this row is what it could reach by learning
/// its labels perfectly; gait events are contact, the rule is a foot at rest near its floor level.
pub const REFERENCE_ROW: &str =
    "reference rule on the clean clip (the SVM's training labels; not a detector)";

/// The track as a markdown section.
pub fn report(results: &[MethodResult], copies: &[Copy], command: &str) -> String {
    let mut s = String::new();
    let subjects: std::collections::BTreeSet<&str> =
        copies.iter().map(|c| c.subject.as_str()).collect();
    let frames: usize = copies.iter().map(|c| c.take.n_frames()).sum();
    let _ = writeln!(
        s,
        "### Physical track: Kinect-like copies of annotated gait recordings\n\n`{command}`\n\n{} copies ({COPIES} per clip) of {} clips from {} subjects, {frames} frames at 30 Hz; truth = gait events refined by force plates, scored only inside each foot's first-to-last event (`benches/PHYSICAL.md`). The model is the one evaluated (the embedded default is trained on CMU only, so every gait subject is held out). Timing: |detected - true| of matched events within {:.0} ms; bias: the median of detected - true (negative: detected early). *Off edges*: accuracy on the frames whose truth equals both neighbours' (the +-1-frame uncertainty of a 30 Hz plant edge left out), with the share of all pairs they are and the share of the errors that fall on the other, edge frames.\n",
        copies.len(),
        copies.len() / COPIES.max(1),
        subjects.len(),
        MATCH_S * 1000.0
    );
    let _ = write!(
        s,
        "| method | per frame % | frames x feet | off edges % (of pairs) | errors on edge frames |"
    );
    for sub in &subjects {
        let _ = write!(s, " {sub} |");
    }
    let _ = writeln!(
        s,
        " heel strike median / p90 ms (missed) | toe off median / p90 ms (missed) | bias HS / TO ms |"
    );
    let _ = write!(s, "|---|---|---|---|---|");
    for _ in &subjects {
        let _ = write!(s, "---|");
    }
    let _ = writeln!(s, "---|---|---|");
    for r in results {
        let (sm, s9) = median_p90(&r.strike_ms);
        let (om, o9) = median_p90(&r.off_ms);
        let errors = r.counts.total - r.counts.correct;
        let away_errors = r.away.total - r.away.correct;
        let _ = write!(
            s,
            "| {} | {:.2} | {} | {:.2} ({:.1} %) | {:.1} % |",
            r.label,
            100.0 * r.counts.accuracy(),
            r.counts.total,
            100.0 * r.away.accuracy(),
            100.0 * r.away.total as f64 / r.counts.total.max(1) as f64,
            100.0 * errors.saturating_sub(away_errors) as f64 / errors.max(1) as f64
        );
        for sub in &subjects {
            let c = r.by_subject.get(*sub).copied().unwrap_or_default();
            let _ = write!(s, " {:.2} |", 100.0 * c.accuracy());
        }
        let _ = writeln!(
            s,
            " {sm:.0} / {s9:.0} ({} of {}) | {om:.0} / {o9:.0} ({} of {}) | {:+.0} / {:+.0} |",
            r.missed[0],
            r.truth_events[0],
            r.missed[1],
            r.truth_events[1],
            median_p90(&r.strike_signed_ms).0,
            median_p90(&r.off_signed_ms).0
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_p90_by_nearest_rank() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(median_p90(&v), (5.0, 9.0));
        assert!(median_p90(&[]).0.is_nan());
    }

    #[test]
    fn carried_truth_takes_the_nearest_clean_frame() {
        let clean: Vec<f64> = (0..10).map(|i| i as f64 * 0.01).collect();
        let truth: Vec<Option<bool>> = (0..10).map(|i| (i >= 2).then_some(i >= 5)).collect();
        let out = carry(&clean, &truth, &[0.0, 0.031, 0.046, 0.09, 0.5]);
        assert_eq!(
            out,
            vec![None, Some(false), Some(true), Some(true), Some(true)]
        );
    }

    #[test]
    fn events_are_matched_by_foot_and_kind_within_the_window() {
        let truth: Truth = [vec![Some(true); 60], vec![None; 60]];
        let events = vec![
            TruthEvent {
                foot: 0,
                kind: EventKind::Strike,
                time: 0.5,
                frame: 15,
            },
            TruthEvent {
                foot: 0,
                kind: EventKind::Off,
                time: 1.0,
                frame: 30,
            },
        ];
        let mut r = MethodResult::default();
        let labels = [vec![true; 60], vec![false; 60]];
        // A right-foot strike at the same time does not count; the left one 40 ms late does; no toe off.
        score_copy(
            &mut r,
            "s",
            &truth,
            &events,
            &labels,
            &[
                (1, EventKind::Strike, 0.5),
                (0, EventKind::Strike, 0.54),
                (0, EventKind::Off, 1.4),
            ],
        );
        assert_eq!(r.counts.total, 60);
        assert_eq!(r.counts.correct, 60);
        assert_eq!(r.strike_ms.len(), 1);
        assert!((r.strike_ms[0] - 40.0).abs() < 1e-6);
        assert!((r.strike_signed_ms[0] - 40.0).abs() < 1e-6);
        assert_eq!(r.missed, [0, 1]);
    }

    #[test]
    fn off_edge_frames_leave_out_each_side_of_a_truth_edge_and_the_scored_ends() {
        // Left: scored 1..9, planted from 5; right: not scored.
        let truth: Truth = [
            (0..10).map(|i| (i >= 1).then_some(i >= 5)).collect(),
            vec![None; 10],
        ];
        // One frame late at the edge (frame 5) and wrong at frame 2.
        let left: Vec<bool> = (0..10).map(|i| i >= 6 || i == 2).collect();
        let mut r = MethodResult::default();
        score_copy(&mut r, "s", &truth, &[], &[left, vec![false; 10]], &[]);
        assert_eq!((r.counts.total, r.counts.correct), (9, 7));
        // Off edges: frames 2, 3, 6, 7, 8 (1 and 9 end the scored span, 4 and 5 touch the edge).
        assert_eq!((r.away.total, r.away.correct), (5, 4));
    }
}
