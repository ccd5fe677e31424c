//! The whole detection: take -> samples -> filter -> fill gaps -> ground -> features -> classifier ->
//! clean-up -> per-frame labels, probabilities and segments.
//!
//! **Track breaks** (issue 18, `take::plausible`): where the whole body jumps between two frames (the sensor
//! switched body or re-centred, or rows change units), the take is cut into stretches and every stage runs on
//! each stretch as on a take of its own ([`detect`], [`lock`]), then the rows are stitched back in order. Doing
//! it here rather than inside each stage keeps the filter, the speeds, the floor fit, the per-joint floor
//! levels, the decoder and the segment clean-up free of break logic (they never see a frame of another
//! stretch, so none can reach across), and leaves them untouched for the clean takes, which have one stretch
//! and run exactly the code they always ran. Each stretch gets its own floor plane, the floor fitted once on
//! the take with every stretch moved back by its jump and moved with each stretch (`stretch_planes`): a
//! re-centred sensor moves the floor with the body. Each stretch is filtered once (`relevel`): the take the
//! floor is fitted on is made of the stretches' own filtered joints, and detection reuses them. What the
//! stretches of one body share across a rigid jump is measured there too and handed in: their per-joint floor
//! levels, the filter's per-joint noise levels and the leg length (`pooled_body`).

use crate::detect::classify::{self, Method};
use crate::detect::segments::{self, SegmentSettings, Span};
use crate::error::{Error, Location, Result};
use crate::geom::Vec3;
use crate::model::Model;
use crate::signal::denoise::{self, FilterKind, FilterSettings};
use crate::signal::features::{self, FeatureSet, Features};
use crate::signal::ground::{self, Ground, GroundInput};
use crate::signal::sampling::{self, Samples};
use crate::take::{Role, Take};
use serde::Serialize;

/// Everything computed from a take before classification.
#[derive(Clone, Debug)]
pub struct Analysis {
    pub samples: Samples,
    /// Filtered positions, sample-major, with missing values filled by interpolation.
    pub filtered: Vec<Vec3>,
    /// How many joint values were filled.
    pub filled: usize,
    pub ground: Ground,
    /// Extended features (the paper's F1-F10 are its first ten columns).
    pub features: Features,
}

pub fn analyse(take: &Take, filter: &FilterSettings) -> Result<Analysis> {
    analyse_with(take, filter, None, None)
}

/// [`analyse`] of one stretch, with what its body shares from `pooled` ([`pooled_body`]): the filter's
/// per-joint noise levels, the leg length, and the foot joints' floor levels where they fit the stretch
/// ([`features::compute_with`]).
fn analyse_with(
    take: &Take,
    filter: &FilterSettings,
    pooled: Option<&Pooled>,
    prepared: Option<Prepared>,
) -> Result<Analysis> {
    let (samples, filtered, filled, ground) = match prepared {
        // Filtered by [`relevel`] with the same filter and noise levels ([`Relevelled::prepared`]).
        Some(Prepared {
            samples,
            filtered,
            filled,
        }) => {
            let ground = fit_ground(take, &samples, &filtered)?;
            (samples, filtered, filled, ground)
        }
        None => prepare_with(take, filter, pooled.map(|p| p.noise.as_slice()))?,
    };
    let features = features::compute_with(
        FeatureSet::All,
        &samples.times,
        &filtered,
        samples.n_joints,
        &take.roles,
        &ground.plane,
        pooled.map(|p| &p.levels),
        pooled.map(|p| p.leg_m),
        Some(&samples.tracking),
    );
    Ok(Analysis {
        samples,
        filtered,
        filled,
        ground,
        features,
    })
}

/// [`analyse`] up to the floor: samples, filtered and filled joints, fill count, ground. The floor of a take
/// with track breaks ([`stretch_planes`], [`stretch_grounds`]) needs no features, and computing them for the
/// whole re-levelled take was a third of what a break added to `detect` (docs/benchmarks.md).
fn prepare(take: &Take, filter: &FilterSettings) -> Result<(Samples, Vec<Vec3>, usize, Ground)> {
    prepare_with(take, filter, None)
}

/// [`prepare`], with the filter's per-joint noise levels from `noise` where it holds one.
fn prepare_with(
    take: &Take,
    filter: &FilterSettings,
    noise: Option<&[Option<f64>]>,
) -> Result<(Samples, Vec<Vec3>, usize, Ground)> {
    let samples = Samples::from_take(take);
    let used = filtered_joints(take);
    let mut filtered = denoise::denoise_joints_with(&samples, filter, Some(&used), noise);
    let filled = sampling::fill_missing(&samples.times, &mut filtered, samples.n_joints);
    let ground = fit_ground(take, &samples, &filtered)?;
    Ok((samples, filtered, filled, ground))
}

/// The floor of `filtered` (the file's when the take has one), fitted where the feet were seen ([`seen_feet`]).
fn fit_ground(take: &Take, samples: &Samples, filtered: &[Vec3]) -> Result<Ground> {
    let seen = seen_feet(take, samples, filtered);
    Ok(ground::ground(
        &ground_input(take, seen.as_deref().unwrap_or(filtered), samples.n_joints)?,
        take.floor,
    ))
}

/// `filtered` with the foot joints' inferred samples left out (missing), for the floor fit, where a joint keeps
/// enough seen ones ([`features::seen_samples`]); `None` (fit on `filtered` itself) where no foot joint has
/// any to leave out. The fit takes the lower toe of every sample and Kinect's guesses for an unseen toe lie
/// decimetres off: on the physical track's copies that simulate tracking states the floor came out under the
/// seen stances and the height gate held planted feet lifted (docs/evaluation.md, "The floor where the feet
/// were seen").
fn seen_feet(take: &Take, samples: &Samples, filtered: &[Vec3]) -> Option<Vec<Vec3>> {
    let nj = samples.n_joints;
    let mut out: Option<Vec<Vec3>> = None;
    for r in [
        Role::LeftToe,
        Role::RightToe,
        Role::LeftAnkle,
        Role::RightAnkle,
    ] {
        let Some(j) = take.joint(r) else { continue };
        let Some(seen) = features::seen_samples(Some(&samples.tracking), nj, j) else {
            continue;
        };
        let o = out.get_or_insert_with(|| filtered.to_vec());
        for (i, s) in seen.iter().enumerate() {
            if !s {
                o[i * nj + j] = [f64::NAN; 3];
            }
        }
    }
    out
}

/// The floor fit's input from a take's filtered, filled samples.
fn ground_input<'a>(take: &Take, filtered: &'a [Vec3], n_joints: usize) -> Result<GroundInput<'a>> {
    GroundInput::from_roles(filtered, n_joints, &take.roles).ok_or_else(|| {
        Error::content(
            Location {
                path: take.path.clone(),
                ..Default::default()
            },
            "the take lacks foot roles",
        )
    })
}

/// The joints detection reads, which are the only ones it filters (the `denoise` command filters all of them).
fn filtered_joints(take: &Take) -> Vec<usize> {
    Role::REQUIRED
        .iter()
        .chain([Role::Pelvis].iter())
        .filter_map(|r| take.joint(*r))
        .collect()
}

#[derive(Clone, Debug, Default)]
pub struct DetectOptions {
    pub method: Option<Method>,
    pub filter: Option<FilterKind>,
    pub segments: Option<SegmentSettings>,
    pub smoothing: Option<crate::detect::smooth::SmoothingKind>,
    /// Decision threshold on the probability (default: the model's `smoothing.threshold`).
    pub threshold: Option<f64>,
    /// The pair decoder's settings (default: the model's `smoothing.support`).
    pub support: Option<crate::detect::support::SupportSettings>,
}

#[derive(Clone, Debug, Serialize)]
pub struct Segment {
    /// Input rows, inclusive.
    pub start_frame: usize,
    pub end_frame: usize,
    pub start_time: f64,
    pub end_time: f64,
}

#[derive(Clone, Debug)]
pub struct Detection {
    pub method: Method,
    pub filter: FilterSettings,
    pub segment_settings: SegmentSettings,
    /// Per input frame, [left, right].
    pub labels: [Vec<bool>; 2],
    pub probs: [Vec<f64>; 2],
    pub segments: [Vec<Segment>; 2],
    pub ground: Ground,
    pub analysis: Analysis,
    /// The take's stretches between track breaks (one for a take without breaks), each with its floor.
    pub stretches: Vec<Stretch>,
}

/// Frames `start..end` of a take between track breaks, and the floor measured on them.
#[derive(Clone, Debug, Serialize)]
pub struct Stretch {
    pub start: usize,
    pub end: usize,
    pub ground: Ground,
}

fn frame_segments(labels: &[bool], times: &[f64]) -> Vec<Segment> {
    segments::spans(labels)
        .into_iter()
        .map(|Span { start, end }| Segment {
            start_frame: start,
            end_frame: end,
            start_time: times[start],
            end_time: times[end],
        })
        .collect()
}

/// Per-sample probabilities of one method for both feet.
pub fn sample_scores(
    method: Method,
    model: &Model,
    features: &Features,
    times: &[f64],
) -> Result<[Vec<f64>; 2]> {
    match method {
        Method::Height | Method::Velocity | Method::Dual => {
            let s = |foot| {
                let (h, v) = classify::baseline_inputs(features, foot);
                classify::threshold_scores(method, &model.thresholds, &h, &v)
            };
            Ok([s(0), s(1)])
        }
        Method::Knn if model.knn.is_some() => {
            let knn = model.knn.as_ref().ok_or_else(|| Error::InvalidArgument("no KNN".into()))?;
            let p = |foot| knn.predict(&crate::detect::knn::vectors(features, times, foot));
            Ok([p(0)?, p(1)?])
        }
        Method::Svm if model.svm.is_some() => match &model.svm {
            Some(svm) => svm.predict_feet(model.feature_set, features),
            None => Err(Error::InvalidArgument("no SVM".into())),
        },
        Method::Svm | Method::Knn => Err(Error::Model {
            at: Location::default(),
            message: format!(
                "method '{}' needs a trained classifier, which this model does not contain; train one with `footplant train`, or use --method height, velocity or dual",
                method.name()
            ),
        }),
    }
}

/// Per-sample evidence of flight for the pair decoder (`crate::detect::support::flight_evidence`): the feet's toe and
/// ankle heights over their floor levels from the features, the pelvis height over the fitted floor from the
/// filtered positions (no pelvis role: no ballistic evidence). The evidence of a seat
/// (`crate::detect::support::seated_evidence`) counts as flight's does: neither foot need carry a seated body.
pub fn flight_evidence(
    analysis: &Analysis,
    take: &Take,
    settings: &crate::detect::support::SupportSettings,
) -> Vec<f64> {
    let f = &analysis.features;
    let col = |foot: usize, n: &str| f.column(foot, n).unwrap_or_else(|| vec![f64::NAN; f.n]);
    let (t0, t1, a0, a1) = (
        col(0, "toe_height_rel"),
        col(1, "toe_height_rel"),
        col(0, "ankle_height_rel"),
        col(1, "ankle_height_rel"),
    );
    let nj = analysis.samples.n_joints;
    let pelvis_joint = take.joint(Role::Pelvis);
    let pelvis: Vec<f64> = match pelvis_joint {
        Some(j) => (0..f.n)
            .map(|i| analysis.ground.plane.height(analysis.filtered[i * nj + j]))
            .collect(),
        None => Vec::new(),
    };
    let mut ev = crate::detect::support::flight_evidence(
        [&t0, &t1],
        [&a0, &a1],
        &pelvis,
        &analysis.samples.times,
        settings,
    );
    // A fall read where the pelvis was not seen is the gap filling's, not the body's (see
    // `clear_where_unseen`).
    if let Some(j) = pelvis_joint {
        let seen: Vec<bool> = (0..f.n.min(analysis.samples.times.len()))
            .map(|i| crate::geom::is_present(analysis.samples.positions[i * nj + j]))
            .collect();
        crate::detect::support::clear_where_unseen(
            &mut ev,
            &seen,
            &analysis.samples.times,
            settings.ballistic_h_s,
        );
    }
    if settings.seated_lift_m > 0.0 {
        if let Some(j) = pelvis_joint {
            let plane = &analysis.ground.plane;
            // Two coordinates along the floor: the pelvis with its height along the normal taken out, on two
            // axes of the plane.
            let (u, w) = crate::geom::plane_axes(plane.normal);
            let along: Vec<[f64; 2]> = (0..f.n)
                .map(|i| {
                    let p = analysis.filtered[i * nj + j];
                    [crate::geom::dot(p, u), crate::geom::dot(p, w)]
                })
                .collect();
            let low = |t: &[f64], a: &[f64]| -> Vec<f64> {
                t.iter().zip(a).map(|(x, y)| x.min(*y)).collect()
            };
            let (l0, l1) = (low(&t0, &a0), low(&t1, &a1));
            let seated = crate::detect::support::seated_evidence(
                [&l0, &l1],
                &pelvis,
                &along,
                f.leg_m,
                &analysis.samples.times,
                settings,
            );
            for (e, s) in ev.iter_mut().zip(seated) {
                *e = e.max(s);
            }
        }
    }
    ev
}

/// Both feet's per-sample decisions from the pair decoder, after the segment clean-up (see
/// `crate::detect::support::keep_support`).
fn support_decisions(
    analysis: &Analysis,
    take: &Take,
    scores: &[Vec<f64>; 2],
    smoothing: &crate::detect::smooth::Smoothing,
    ends: &[f64],
    seg: &SegmentSettings,
) -> [Vec<bool>; 2] {
    let times = &analysis.samples.times;
    let evidence = flight_evidence(analysis, take, &smoothing.support);
    let in_context = crate::detect::support::flight_context(&evidence, times, &smoothing.support);
    let costs =
        crate::detect::support::unsupported_costs_in(&evidence, &in_context, &smoothing.support);
    let f = &analysis.features;
    let col = |foot: usize, n: &str| f.column(foot, n).unwrap_or_else(|| vec![f64::NAN; f.n]);
    let lift = [0, 1].map(|foot| {
        let mut c = crate::detect::support::foot_lift_costs(
            &col(foot, "toe_height_rel"),
            &col(foot, "ankle_height_rel"),
            &smoothing.support,
        );
        let fast = crate::detect::support::fast_foot_costs(
            &evidence,
            &in_context,
            &col(foot, "f9_toe_speed"),
            &col(foot, "f10_ankle_speed"),
            &smoothing.support,
        );
        for (c, f) in c.iter_mut().zip(fast) {
            *c += f;
        }
        c
    });
    let raw = crate::detect::support::decode_pair(
        [&scores[0], &scores[1]],
        times,
        &costs,
        [&lift[0], &lift[1]],
        smoothing.switch_time_s,
        smoothing.threshold,
    );
    let mut cleaned = [0, 1].map(|foot| segments::clean_spans(&raw[foot], times, ends, seg));
    crate::detect::support::keep_support(&mut cleaned, &raw, &evidence);
    cleaned
}

/// Detect on a take: on each stretch between its track breaks (module docs), stitched back together.
pub fn detect(take: &Take, model: &Model, opts: &DetectOptions) -> Result<Detection> {
    if take.glitches.breaks.is_empty() {
        return detect_stretch(take, model, opts, None, None);
    }
    let mut filter = model.filter;
    if let Some(k) = opts.filter {
        filter.kind = k;
    }
    let mut whole = relevel(take, &filter)?;
    let stretches = cut_stretches(take, &mut whole);
    let pooled = pooled_body(take, &whole, &stretches);
    let prepared = std::mem::take(&mut whole.prepared);
    let parts = stretches
        .into_iter()
        .zip(&pooled)
        .zip(prepared)
        .map(|(((r, sub), lv), pre)| {
            detect_stretch(&sub, model, opts, lv.as_ref(), pre).map(|d| (r, d))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(stitch(take, parts))
}

/// Per stretch, the floor levels of the foot joints measured on every stretch the same body is followed
/// through: stretches joined by rigid jumps ([`stretch_offsets`]), read from the re-levelled take
/// ([`relevel`], `None` for a stretch alone, and with a floor from the file, where no stretch is moved).
/// Measured per stretch, a stretch of 1-2 s may hold no stance of a foot, and its 5th-percentile level then
/// reads a lifted foot as down (or the other way round); over the whole body's frames it is the level the take
/// would have had without the break. A stretch none of whose own levels is near them keeps its own
/// ([`features::POOLED_LEVEL_MATCH_M`]).
///
/// The filter's per-joint noise levels and the leg length are the body's too, measured over the same frames
/// (the noise on the re-levelled raw samples). Measured per stretch, a few seconds of Kinect jitter give
/// another noise level than the whole take's, the bilateral filter then smooths the stretch differently, and
/// the probabilities move everywhere in it, far from the break. Measured with a 2 m jump injected at mid-take
/// into each of the 150 real Kinect takes (tests/glitches.rs): docs/reliability.md.
fn pooled_body(
    take: &Take,
    whole: &Relevelled,
    stretches: &[(std::ops::Range<usize>, Take)],
) -> Vec<Option<Pooled>> {
    let mut out = Vec::with_capacity(stretches.len());
    let nj = take.n_joints();
    for g in bodies(&whole.rigid, stretches.len()) {
        // Stretches g are one body. Heights in the re-levelled take's floor are each stretch's heights in its
        // own (d_k = d - n.o_k), so its levels are theirs.
        let levels = match &whole.filtered {
            Some((samples, filtered)) if g.len() > 1 => {
                let (a, b) = (stretches[g.start].0.start, stretches[g.end - 1].0.end);
                let (sa, sb) = (
                    samples.frame_to_sample[a],
                    samples.frame_to_sample[b - 1] + 1,
                );
                Some(Pooled {
                    levels: features::floor_levels(
                        &samples.times[sa..sb],
                        &filtered[sa * nj..sb * nj],
                        nj,
                        &take.roles,
                        &whole.plane,
                        Some(&samples.tracking[sa * nj..sb * nj]),
                    ),
                    noise: whole.noise[g.start]
                        .clone()
                        .unwrap_or_else(|| vec![None; nj]),
                    leg_m: features::leg_length(&filtered[sa * nj..sb * nj], nj, &take.roles),
                })
            }
            _ => None,
        };
        out.extend(std::iter::repeat_n(levels, g.len()));
    }
    out
}

/// Each stretch between `take`'s track breaks as a take of its own, carrying its floor
/// ([`stretch_planes`]), with the frames it covers in `take`: what every per-stretch stage runs on.
pub fn stretch_takes(
    take: &Take,
    filter: &FilterSettings,
) -> Result<Vec<(std::ops::Range<usize>, Take)>> {
    Ok(cut_stretches(take, &mut relevel(take, filter)?))
}

/// [`stretch_takes`] from the re-levelled take.
fn cut_stretches(take: &Take, whole: &mut Relevelled) -> Vec<(std::ops::Range<usize>, Take)> {
    let planes = stretch_planes(take, whole);
    std::mem::take(&mut whole.subs)
        .into_iter()
        .zip(planes)
        .map(|((r, mut sub), plane)| {
            sub.floor = Some(plane);
            (r, sub)
        })
        .collect()
}

/// How far the whole body moved at each stretch's start, summed from the take's start, and per break whether
/// the body moved as one there (a rigid jump). The step across a break is measured per detection joint from
/// the last frame before it with them present to the first after, less, when those frames are adjacent, the
/// joint's own motion (from both sides' velocities where the frames around allow, [`central_step`]; else its
/// velocity over the frame before); the jump is the per-axis median over the joints.
/// A plain mean of the raw steps carried a walker's stride and a kicking leg's swing into the jump: on a
/// Kinder-Gator kick it put the re-levelled floor 5 cm off. Across masked frames the velocity is not
/// extrapolated: UCalgary sub5 Run6's last frame before its masked glitch already rises 7 cm, and four frames
/// of that put the jump 0.29 m too low and its second stretch's floor where no foot was. The body moved as one
/// when no joint's step lies more than [`RIGID_JUMP_SPREAD_M`] from that median; bone lengths cannot tell
/// (Kinect's legs of one body differ up to 2x between the 10 frames either side of an injected jump, in jumps
/// and lunges). Only a break between adjacent frames can be rigid: across a gap, the joints' own motion over
/// it is in the steps.
fn stretch_offsets(take: &Take) -> (Vec<Vec3>, Vec<bool>) {
    let nj = take.n_joints();
    let used: Vec<usize> = Role::REQUIRED
        .iter()
        .chain([Role::Pelvis].iter())
        .filter_map(|r| take.joint(*r))
        .collect();
    let present = |f: usize, j: usize| crate::geom::is_present(take.positions[f * nj + j]);
    let pos = |f: usize, j: usize| take.positions[f * nj + j];
    let mut acc = [0.0; 3];
    let mut out = vec![acc];
    let mut rigid = Vec::with_capacity(take.glitches.breaks.len());
    for b in &take.glitches.breaks {
        let after = (b.frame..take.n_frames())
            .find(|&f| used.iter().filter(|&&j| present(f, j)).count() >= 3);
        let before = (0..b.frame)
            .rev()
            .find(|&f| used.iter().filter(|&&j| present(f, j)).count() >= 3);
        let mut moved_as_one = false;
        if let (Some(a), Some(p), crate::take::BreakKind::Jump { .. }) = (after, before, &b.kind) {
            let joints: Vec<usize> = used
                .iter()
                .copied()
                .filter(|&j| present(a, j) && present(p, j))
                .collect();
            let raw: Vec<Vec3> = joints
                .iter()
                .map(|&j| crate::geom::sub(pos(a, j), pos(p, j)))
                .collect();
            // The frame before `p` to compensate from, when `p` and `a` are adjacent frames.
            let dt0 = if p > 0 && a == p + 1 {
                take.times[p] - take.times[p - 1]
            } else {
                0.0
            };
            let gap = if dt0 > 0.0 {
                (take.times[a] - take.times[p]) / dt0
            } else {
                0.0
            };
            let own: Vec<Vec3> = joints
                .iter()
                .zip(&raw)
                .map(|(&j, &step)| {
                    if let Some(s) = central_step(take, p, a, j) {
                        return s;
                    }
                    if dt0 > 0.0 && present(p - 1, j) {
                        let v = crate::geom::sub(pos(p, j), pos(p - 1, j));
                        crate::geom::sub(step, crate::geom::scale(v, gap))
                    } else {
                        step
                    }
                })
                .collect();
            if !joints.is_empty() {
                let jump = crate::geom::median_point(&own);
                // Across frames without the body (masked, missing, or a short stretch masked between two
                // breaks) the raw steps carry each joint's own motion over the gap, a stride or a swing, so
                // the spread cannot tell one body moving as one from a switch to another: only a step between
                // adjacent frames is judged rigid. UCalgary sub5 Run3 switches body across two empty frames
                // (spread 1.06 m); with a 2 m jump injected 22 frames before that switch, the short stretch
                // between was masked, the step over its 23 frames read as rigid (spread under 0.5 m), and the
                // two bodies pooled what one body shares (pooled_body: noise levels, leg length, floor levels
                // where they fit): 143 of 198 labels away from the jump kept the clean copy's, 176 with this
                // rule (tests/glitches.rs; docs/reliability.md).
                moved_as_one = a == p + 1
                    && own
                        .iter()
                        .all(|s| crate::geom::dist(*s, jump) <= RIGID_JUMP_SPREAD_M);
                // Where the body did not move as one there is no one jump to measure, and the mean of the
                // raw steps, the estimate before the rigid test, stays: the floor and the real-Kinect truth
                // of the genuine body switches do not move (UTKinect s03_e01's truth lost 59 of its 410
                // unambiguous pairs with the median).
                let n = joints.len() as f64;
                let mean = [0, 1, 2].map(|k| raw.iter().map(|s| s[k]).sum::<f64>() / n);
                let step = if moved_as_one { jump } else { mean };
                for k in 0..3 {
                    acc[k] += step[k];
                }
            }
        }
        rigid.push(moved_as_one);
        out.push(acc);
    }
    (out, rigid)
}

/// How far one joint's step across a track break may lie from the body's (m) for the body to have moved as
/// one ([`stretch_offsets`]). With a 2 m jump injected at mid-take into the 150 real Kinect takes, the
/// farthest joint lay at most 0.31 m off (a Kinect v2 walk; a kick's swinging foot 0.23 m). The genuine
/// breaks: UTKinect s03_e01's switch to another body 0.56 m, UCalgary sub5 Run3's 1.06 m; sub5 Run6's 0.29 m
/// passes (the same walker, the sensor re-centred), and its second stretch, whose every floor level lies
/// 0.10-0.14 m from the pooled ones, keeps its own ([`features::POOLED_LEVEL_MATCH_M`]).
const RIGID_JUMP_SPREAD_M: f64 = 0.5;

/// Frames either side of a break that [`central_step`] averages, and the most time they may span (s).
const JUMP_SIDE_FRAMES: usize = 2;
const JUMP_SIDE_MAX_S: f64 = 0.1;

/// Joint `j`'s step from frame `p` to the adjacent frame `a` less its own motion, from the
/// [`JUMP_SIDE_FRAMES`] + 1 frames either side: the difference of the two sides' mean positions less the mean
/// of the two sides' velocities over the time between those means. The velocity over the frame before alone
/// misses the body's acceleration: a jumping child's pelvis, at up to 1 g, moves about 1 cm off its line in a
/// 1/30 s frame, and that estimate came out 0.9 cm low on Kinder-Gator p474_21, which moved its refitted
/// floor 2.2 cm; the central estimate put 4 of the 9 takes that the injected 2 m jump left under 95 % over it
/// (docs/reliability.md). None when a side lacks the joint on one of its frames or spans more than
/// [`JUMP_SIDE_MAX_S`]: at UTKinect's 5-7 rows a second three frames hold 0.4 s of motion, and the estimate
/// put s03_e01's jump 2.7 cm off vertically (the frame before's: 0.06 cm).
fn central_step(take: &Take, p: usize, a: usize, j: usize) -> Option<Vec3> {
    let k = JUMP_SIDE_FRAMES;
    if a != p + 1 || p < k || a + k >= take.n_frames() {
        return None;
    }
    let t = &take.times;
    // A file's clock may repeat a time (the rows stay); a side without elapsed time has no velocity.
    let spans = [t[p] - t[p - k], t[a + k] - t[a]];
    if !spans.iter().all(|s| *s > 0.0 && *s <= JUMP_SIDE_MAX_S) {
        return None;
    }
    let nj = take.n_joints();
    let pos = |f: usize| take.positions[f * nj + j];
    if !(p - k..=a + k).all(|f| crate::geom::is_present(pos(f))) {
        return None;
    }
    // Mean position, mean time and velocity of frames f0..=f1.
    let side = |f0: usize, f1: usize| -> (Vec3, f64, Vec3) {
        let n = (f1 - f0 + 1) as f64;
        let sum = (f0..=f1).fold([0.0; 3], |acc, f| crate::geom::add(acc, pos(f)));
        let mean_t = (f0..=f1).map(|f| t[f]).sum::<f64>() / n;
        let v = crate::geom::scale(crate::geom::sub(pos(f1), pos(f0)), 1.0 / (t[f1] - t[f0]));
        (crate::geom::scale(sum, 1.0 / n), mean_t, v)
    };
    let (pb, tb, vb) = side(p - k, p);
    let (pa, ta, va) = side(a, a + k);
    let v = crate::geom::scale(crate::geom::add(vb, va), 0.5);
    Some(crate::geom::sub(
        crate::geom::sub(pa, pb),
        crate::geom::scale(v, ta - tb),
    ))
}

/// What the stretches of one body share ([`pooled_body`]).
#[derive(Clone, Debug)]
struct Pooled {
    levels: features::FloorLevels,
    /// The filter's noise level per joint (`denoise::noise_sigma` over the body's samples), by joint index.
    noise: Vec<Option<f64>>,
    /// The leg length the scale-free features divide by ([`features::leg_length`]).
    leg_m: f64,
}

/// A take with track breaks, measured once as one: each stretch's jump ([`stretch_offsets`]), the breaks the
/// body moved as one across, each stretch filtered, and, without a floor from the file, the whole take with
/// every stretch moved back by its jump (re-levelled), its filtered joints and the floor fitted on them.
struct Relevelled {
    offsets: Vec<Vec3>,
    rigid: Vec<bool>,
    /// The re-levelled take's floor (stretch 0's), or the file's.
    plane: crate::take::Plane,
    /// The re-levelled take's samples and filtered, filled joints; `None` with a floor from the file.
    filtered: Option<(Samples, Vec<Vec3>)>,
    /// Per stretch, the filter's per-joint noise levels of the body it belongs to, measured over the body's
    /// re-levelled raw samples, where a rigid jump joins it to another stretch ([`pooled_body`]).
    noise: Vec<Option<Vec<Option<f64>>>>,
    /// Per stretch, its samples and filtered, filled joints, as [`prepare_with`] makes them with `noise`;
    /// `None` with a floor from the file.
    prepared: Vec<Option<Prepared>>,
    /// Each stretch as a take of its own, with the frames it covers (its floor set by [`cut_stretches`],
    /// which takes them).
    subs: Vec<(std::ops::Range<usize>, Take)>,
}

/// One stretch's samples and filtered joints with their gaps filled, and how many values were filled.
#[derive(Clone, Debug)]
struct Prepared {
    samples: Samples,
    filtered: Vec<Vec3>,
    filled: usize,
}

/// The stretches joined by rigid jumps into one body, as ranges of stretch indices.
fn bodies(rigid: &[bool], n_stretches: usize) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut first = 0;
    for k in 0..n_stretches {
        if k + 1 < n_stretches && rigid.get(k).copied().unwrap_or(false) {
            continue;
        }
        out.push(first..k + 1);
        first = k + 1;
    }
    out
}

fn relevel(take: &Take, filter: &FilterSettings) -> Result<Relevelled> {
    let (offsets, rigid) = stretch_offsets(take);
    let n = offsets.len();
    let ranges = take.glitches.stretches(take.n_frames());
    let subs: Vec<(std::ops::Range<usize>, Take)> = ranges
        .iter()
        .map(|r| (r.clone(), take.frames(r.clone())))
        .collect();
    if let Some(plane) = take.floor {
        return Ok(Relevelled {
            offsets,
            rigid,
            plane,
            filtered: None,
            noise: vec![None; n],
            prepared: vec![None; n],
            subs,
        });
    }
    let nj = take.n_joints();
    let mut level = take.frames(0..take.n_frames());
    for (r, o) in ranges.iter().zip(&offsets) {
        for p in &mut level.positions[r.start * nj..r.end * nj] {
            if crate::geom::is_present(*p) {
                *p = crate::geom::sub(*p, *o);
            }
        }
    }
    let samples = Samples::from_take(&level);
    let used = filtered_joints(take);
    let mut noise = vec![None; n];
    for g in bodies(&rigid, n) {
        if g.len() < 2 {
            continue;
        }
        let (a, b) = (ranges[g.start].start, ranges[g.end - 1].end);
        let (sa, sb) = (
            samples.frame_to_sample[a],
            samples.frame_to_sample[b - 1] + 1,
        );
        let mut nz = vec![None; nj];
        for &j in &used {
            nz[j] = denoise::noise_sigma_in(&samples, j, sa..sb);
        }
        for k in g {
            noise[k] = Some(nz.clone());
        }
    }
    // Each stretch is filtered once, on its own as detection filters it (the filter never reaches across a
    // break), and the re-levelled take the floor is fitted on is those stretches moved back by their jumps,
    // its gaps filled across the breaks. Filtering the re-levelled take a second time, across its breaks, was
    // an eighth of `detect`'s instructions on a take with a break (docs/benchmarks.md). Unfiltered
    // (`FilterKind::None`, the evaluation's truth) the re-levelled take is its raw samples, as it always was.
    let mut whole = samples.positions.clone();
    let mut prepared = Vec::with_capacity(n);
    for (k, (r, sub)) in subs.iter().enumerate() {
        let s = Samples::from_take(sub);
        let mut filtered =
            denoise::denoise_joints_with(&s, filter, Some(&used), noise[k].as_deref());
        if filter.kind != FilterKind::None {
            moved_back(
                &samples,
                &s,
                r.clone(),
                &filtered,
                &used,
                offsets[k],
                &mut whole,
            );
        }
        let filled = sampling::fill_missing(&s.times, &mut filtered, nj);
        prepared.push(Some(Prepared {
            samples: s,
            filtered,
            filled,
        }));
    }
    sampling::fill_missing(&samples.times, &mut whole, nj);
    // take.floor is None here (a file's floor returned above).
    let ground = fit_ground(take, &samples, &whole)?;
    Ok(Relevelled {
        offsets,
        rigid,
        plane: ground.plane,
        filtered: Some((samples, whole)),
        noise,
        prepared,
        subs,
    })
}

/// Writes a stretch's filtered joints `used`, moved back by its jump `o`, into the re-levelled take's samples
/// `out`, sample for sample. A re-levelled sample made of other rows than the stretch's sample (rows merged
/// across the break, by time or by pose) keeps its raw value.
fn moved_back(
    whole: &Samples,
    s: &Samples,
    r: std::ops::Range<usize>,
    filtered: &[Vec3],
    used: &[usize],
    o: Vec3,
    out: &mut [Vec3],
) {
    let (wf, sf) = (&whole.frame_to_sample, &s.frame_to_sample);
    let nj = whole.n_joints;
    let mut f = r.start;
    while f < r.end {
        let ws = wf[f];
        let mut e = f + 1;
        while e < wf.len() && wf[e] == ws {
            e += 1;
        }
        let ss = sf[f - r.start];
        let own = (f == 0 || wf[f - 1] != ws)
            && e <= r.end
            && (f == r.start || sf[f - r.start - 1] != ss)
            && sf[e - 1 - r.start] == ss
            && (e == r.end || sf[e - r.start] != ss);
        if own {
            for &j in used {
                out[ws * nj + j] = crate::geom::sub(filtered[ss * nj + j], o);
            }
        }
        f = e;
    }
}

/// The floor plane of each stretch. Measured once, on the re-levelled take ([`relevel`]), then moved with each
/// stretch: a stretch of 1-2 s alone covers too little floor to fit a tilt (the fit then leans on the
/// skeleton's up direction, and heights drift along the walk), and the robust fit still down-weights a stretch
/// whose floor differs. A floor from the file is used as it is. Measured on the 150 real Kinect takes with a
/// 2 m jump at mid-take (tests/glitches.rs): per-stretch fits kept 96.31 % of the labels away from the jump,
/// worst take 67 %; the re-levelled fit keeps the numbers in docs/reliability.md.
fn stretch_planes(take: &Take, whole: &Relevelled) -> Vec<crate::take::Plane> {
    let plane = whole.plane;
    if take.floor.is_some() {
        return vec![plane; whole.offsets.len()];
    }
    // Heights in stretch k: n.(p - o_k) + d, so d_k = d - n.o_k.
    whole
        .offsets
        .iter()
        .map(|o| crate::take::Plane {
            normal: plane.normal,
            d: plane.d - crate::geom::dot(plane.normal, *o),
        })
        .collect()
}

/// One detection from the detections of consecutive stretches: rows in order, segments per stretch (a plant
/// never spans a break), the analysis concatenated, the longest stretch's floor as the take's.
fn stitch(take: &Take, parts: Vec<(std::ops::Range<usize>, Detection)>) -> Detection {
    let longest = (0..parts.len())
        .max_by_key(|&i| (parts[i].0.len(), std::cmp::Reverse(i)))
        .unwrap_or(0);
    let first = &parts[longest].1;
    let mut labels: [Vec<bool>; 2] = Default::default();
    let mut probs: [Vec<f64>; 2] = Default::default();
    let mut segs: [Vec<Segment>; 2] = Default::default();
    let a0 = &first.analysis;
    let mut samples = Samples {
        n_joints: a0.samples.n_joints,
        times: Vec::new(),
        positions: Vec::new(),
        tracking: Vec::new(),
        frame_to_sample: Vec::new(),
        repeated_times: 0,
        repeated_poses: 0,
    };
    let mut filtered = Vec::new();
    let mut filled = 0;
    let mut features = Features {
        set: a0.features.set,
        n: 0,
        k: a0.features.k,
        leg_m: a0.features.leg_m,
        levels: a0.features.levels,
        feet: [Vec::new(), Vec::new()],
    };
    let mut stretches = Vec::new();
    for (r, d) in &parts {
        for foot in 0..2 {
            labels[foot].extend_from_slice(&d.labels[foot]);
            probs[foot].extend_from_slice(&d.probs[foot]);
            segs[foot].extend(d.segments[foot].iter().map(|s| Segment {
                start_frame: s.start_frame + r.start,
                end_frame: s.end_frame + r.start,
                start_time: take.times[s.start_frame + r.start],
                end_time: take.times[s.end_frame + r.start],
            }));
            features.feet[foot].extend_from_slice(&d.analysis.features.feet[foot]);
        }
        let a = &d.analysis;
        let offset = samples.times.len();
        samples.times.extend_from_slice(&a.samples.times);
        samples.positions.extend_from_slice(&a.samples.positions);
        samples.tracking.extend_from_slice(&a.samples.tracking);
        samples
            .frame_to_sample
            .extend(a.samples.frame_to_sample.iter().map(|i| i + offset));
        samples.repeated_times += a.samples.repeated_times;
        samples.repeated_poses += a.samples.repeated_poses;
        filtered.extend_from_slice(&a.filtered);
        filled += a.filled;
        features.n += a.features.n;
        stretches.push(Stretch {
            start: r.start,
            end: r.end,
            ground: d.ground,
        });
    }
    Detection {
        method: first.method,
        filter: first.filter,
        segment_settings: first.segment_settings,
        labels,
        probs,
        segments: segs,
        ground: first.ground,
        analysis: Analysis {
            samples,
            filtered,
            filled,
            ground: first.ground,
            features,
        },
        stretches,
    }
}

/// The floor of each stretch of `take` ([`prepare`] per stretch), for callers that bring their own plants
/// (`lock --plants`).
pub fn stretch_grounds(take: &Take, filter: &FilterSettings) -> Result<Vec<Stretch>> {
    if take.glitches.breaks.is_empty() {
        return Ok(vec![Stretch {
            start: 0,
            end: take.n_frames(),
            ground: prepare(take, filter)?.3,
        }]);
    }
    stretch_takes(take, filter)?
        .into_iter()
        .map(|(r, sub)| {
            Ok(Stretch {
                start: r.start,
                end: r.end,
                ground: prepare(&sub, filter)?.3,
            })
        })
        .collect()
}

/// Lock the feet ([`crate::lock::lock`]) on each stretch between track breaks with that stretch's floor,
/// stitched back together: an anchor never holds a foot across a break, and the blend beside a plant stops at
/// the stretch's edge.
pub fn lock(
    take: &Take,
    stretches: &[Stretch],
    plants: [&[bool]; 2],
    settings: &crate::lock::LockSettings,
) -> Result<crate::lock::LockResult> {
    use crate::lock::{self as lk, LockResult};
    if stretches.len() <= 1 || take.glitches.breaks.is_empty() {
        let g = stretches
            .first()
            .map(|s| s.ground.plane)
            .ok_or_else(|| Error::InvalidArgument("lock: no floor given".into()))?;
        return lk::lock(take, &g, plants, settings);
    }
    let nf = take.n_frames();
    for (s, p) in plants.iter().enumerate() {
        if p.len() != nf {
            return Err(Error::InvalidArgument(format!(
                "lock: {} {} plant labels for a take of {nf} frames",
                p.len(),
                ["left", "right"][s]
            )));
        }
    }
    let mut out: Option<LockResult> = None;
    for st in stretches {
        let r = st.start..st.end;
        let sub = take.frames(r.clone());
        let mut res = lk::lock(
            &sub,
            &st.ground.plane,
            [&plants[0][r.clone()], &plants[1][r.clone()]],
            settings,
        )?;
        for foot in &mut res.feet {
            for a in &mut foot.anchors {
                a.start_frame += r.start;
                a.end_frame += r.start;
                if let Some(p) = a.pivot_frame.as_mut() {
                    *p += r.start;
                }
            }
        }
        match out.as_mut() {
            None => out = Some(res),
            Some(o) => {
                o.positions.extend_from_slice(&res.positions);
                for foot in 0..2 {
                    let (a, b) = (&mut o.feet[foot], res.feet[foot].clone());
                    a.influence.extend_from_slice(&b.influence);
                    a.target.extend_from_slice(&b.target);
                    a.toe_target.extend_from_slice(&b.toe_target);
                    a.anchors.extend(b.anchors);
                    a.plants_without_anchor += b.plants_without_anchor;
                    let (x, y) = (&mut o.report.feet[foot], &res.report.feet[foot]);
                    x.plants += y.plants;
                    x.plants_without_anchor += y.plants_without_anchor;
                    x.lifted_anchors += y.lifted_anchors;
                    x.pivots += y.pivots;
                    x.locked_frames += y.locked_frames;
                    x.blend_frames += y.blend_frames;
                    x.solved_frames += y.solved_frames;
                    x.skipped_missing_frames += y.skipped_missing_frames;
                    x.reach_pivot_frames += y.reach_pivot_frames;
                    x.reach_limited_frames += y.reach_limited_frames;
                    x.max_shortfall_m = x.max_shortfall_m.max(y.max_shortfall_m);
                }
            }
        }
    }
    out.ok_or_else(|| Error::InvalidArgument("lock: no stretch".into()))
}

/// Detect on one stretch (or a whole take without breaks).
fn detect_stretch(
    take: &Take,
    model: &Model,
    opts: &DetectOptions,
    pooled: Option<&Pooled>,
    prepared: Option<Prepared>,
) -> Result<Detection> {
    let method = opts.method.unwrap_or(model.default_method);
    let mut filter = model.filter;
    if let Some(k) = opts.filter {
        filter.kind = k;
    }
    let seg = opts.segments.unwrap_or(model.segments);
    if !(seg.min_plant_s.is_finite()
        && seg.min_plant_s >= 0.0
        && seg.max_gap_s.is_finite()
        && seg.max_gap_s >= 0.0)
    {
        return Err(Error::InvalidArgument(
            "minimum plant and maximum gap must be non-negative seconds".into(),
        ));
    }
    let mut smoothing = model.smoothing;
    if let Some(k) = opts.smoothing {
        smoothing.kind = k;
    }
    // The model's threshold was chosen for its SVM; the other methods decide at 0.5.
    if method != Method::Svm {
        smoothing.threshold = 0.5;
    }
    if let Some(t) = opts.threshold {
        smoothing.threshold = t;
    }
    if let Some(s) = opts.support {
        smoothing.support = s;
    }
    let analysis = analyse_with(take, &filter, pooled, prepared)?;
    let mut scores = sample_scores(method, model, &analysis.features, &analysis.samples.times)?;
    if let (Some(gate), Method::Svm | Method::Knn) = (model.height_gate_m, method) {
        for (foot, sc) in scores.iter_mut().enumerate() {
            let f = &analysis.features;
            let (t, a) = (
                f.column(foot, "toe_height_rel").unwrap_or_default(),
                f.column(foot, "ankle_height_rel").unwrap_or_default(),
            );
            for (i, p) in sc.iter_mut().enumerate() {
                if t[i].min(a[i]) > gate {
                    *p = p.min(0.01);
                }
            }
        }
    }
    let s = &analysis.samples;
    let mut labels: [Vec<bool>; 2] = Default::default();
    let mut probs: [Vec<f64>; 2] = Default::default();
    let ends = s.end_times(&take.times);
    let decided: [Vec<bool>; 2] = if smoothing.kind == crate::detect::smooth::SmoothingKind::Support
    {
        support_decisions(&analysis, take, &scores, &smoothing, &ends, &seg)
    } else {
        [0, 1].map(|foot| {
            let raw = crate::detect::smooth::decide(&scores[foot], &s.times, &smoothing);
            segments::clean_spans(&raw, &s.times, &ends, &seg)
        })
    };
    for foot in 0..2 {
        labels[foot] = s.expand(&decided[foot]);
        probs[foot] = s
            .expand(&scores[foot])
            .into_iter()
            .map(|p| p.clamp(0.0, 1.0))
            .collect();
    }
    let segments = [
        frame_segments(&labels[0], &take.times),
        frame_segments(&labels[1], &take.times),
    ];
    Ok(Detection {
        method,
        filter,
        segment_settings: seg,
        labels,
        probs,
        segments,
        ground: analysis.ground,
        stretches: vec![Stretch {
            start: 0,
            end: take.n_frames(),
            ground: analysis.ground,
        }],
        analysis,
    })
}

/// One gait event of a detection: a plant's start (heel strike) or end (toe off).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GaitEvent {
    /// "left" or "right".
    pub foot: &'static str,
    /// "heel_strike" or "toe_off".
    pub event: &'static str,
    pub frame: usize,
    pub time: f64,
}

/// Gait events from a detection's final plants: heel strike at a plant's first frame, toe off at the first
/// frame after it (the frame the foot is off, as in a C3D's Foot Off). A plant already under way at the
/// take's first frame has no heel strike, one still going at the last frame no toe off: the edge is not in
/// the take. In time order, left before right on a tie.
pub fn gait_events(det: &Detection, times: &[f64]) -> Vec<GaitEvent> {
    plant_events(
        det.segments
            .each_ref()
            .map(|v| v.iter().map(|s| (s.start_frame, s.end_frame)).collect()),
        times,
    )
}

/// [`gait_events`] of per-frame labels (a plant is a run of `true`), for labels that are not a detection's:
/// the physical track's reference-rule row.
pub fn gait_events_of_labels(labels: &[Vec<bool>; 2], times: &[f64]) -> Vec<GaitEvent> {
    plant_events(
        labels.each_ref().map(|l| {
            segments::spans(l)
                .into_iter()
                .map(|s| (s.start, s.end))
                .collect()
        }),
        times,
    )
}

/// Gait events of plants given per foot as inclusive (first, last) frames.
fn plant_events(plants: [Vec<(usize, usize)>; 2], times: &[f64]) -> Vec<GaitEvent> {
    let n = times.len();
    let mut out = Vec::new();
    for (k, foot) in ["left", "right"].into_iter().enumerate() {
        for &(start, end) in &plants[k] {
            if start > 0 && start < n {
                out.push(GaitEvent {
                    foot,
                    event: crate::take::c3d::EventKind::Strike.name(),
                    frame: start,
                    time: times[start],
                });
            }
            let off = end + 1;
            if off < n {
                out.push(GaitEvent {
                    foot,
                    event: crate::take::c3d::EventKind::Off.name(),
                    frame: off,
                    time: times[off],
                });
            }
        }
    }
    out.sort_by(|a, b| a.frame.cmp(&b.frame).then(a.foot.cmp(b.foot)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::take::{Break, BreakKind, Tracking};

    fn sample() -> Take {
        let p =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sample/cmu_02_01_walk.bvh");
        crate::take::read(&p, &Default::default()).unwrap()
    }

    /// Kinect's guesses for an unseen foot joint (`Inferred`) lie centimetres to decimetres off. Marked as
    /// guesses they move neither the floor nor the joint's floor level; the same positions marked `Tracked`
    /// pull both down, and every stance then reads high.
    #[test]
    fn the_floor_and_the_levels_are_measured_where_the_feet_were_seen() {
        let clean = sample();
        let (nf, nj) = (clean.n_frames(), clean.n_joints());
        let filter = FilterSettings::default();
        let base = analyse(&clean, &filter).unwrap();
        let up = base.ground.plane.normal;
        let toes = [Role::LeftToe, Role::RightToe].map(|r| clean.joint(r).unwrap());
        // A third of each toe's frames, in runs of 10, guessed 15 cm under where the toe was.
        let guessed_frame = |f: usize| (f / 10).is_multiple_of(3);
        let mut guessed = clean.clone();
        for f in (0..nf).filter(|f| guessed_frame(*f)) {
            for &j in &toes {
                let p = guessed.positions[f * nj + j];
                guessed.positions[f * nj + j] = crate::geom::sub(p, crate::geom::scale(up, 0.15));
                guessed.tracking[f * nj + j] = Tracking::Inferred;
            }
        }
        let mut blind = guessed.clone();
        for t in &mut blind.tracking {
            *t = Tracking::Tracked;
        }
        let seen = analyse(&guessed, &filter).unwrap();
        let unseen = analyse(&blind, &filter).unwrap();
        // Toe heights over the toe's level on the frames not guessed (nor beside a guess, where the filter and
        // the running median mix the two): as the clean take's where the guesses are known, centimetres
        // higher where they are taken for seen positions.
        let keep: Vec<usize> = (0..nf)
            .filter(|f| (f.saturating_sub(3)..(f + 4).min(nf)).all(|g| !guessed_frame(g)))
            .collect();
        assert!(keep.len() > nf / 4);
        for foot in 0..2 {
            let col = |a: &Analysis| a.features.column(foot, "toe_height_rel").unwrap();
            let (b, s, u) = (col(&base), col(&seen), col(&unseen));
            let gap = |x: &[f64]| {
                let mut d: Vec<f64> = keep.iter().map(|&f| x[f] - b[f]).collect();
                crate::geom::median(&mut d).unwrap()
            };
            let (gs, gu) = (gap(&s), gap(&u));
            assert!(
                gs.abs() < 0.01,
                "foot {foot}: seen toe heights moved {gs} m"
            );
            assert!(
                gu > 0.05,
                "foot {foot}: guesses taken for seen moved the toe heights only {gu} m"
            );
        }
    }

    /// The sample with every joint from mid-take on moved by `f(frame, joint position, pelvis position)`,
    /// and a track break there.
    fn with_break(f: impl Fn(Vec3, Vec3) -> Vec3) -> Take {
        let mut t = sample();
        let (nf, nj) = (t.n_frames(), t.n_joints());
        let pelvis = t.joint(Role::Pelvis).unwrap();
        for fr in nf / 2..nf {
            let c = t.positions[fr * nj + pelvis];
            for j in 0..nj {
                t.positions[fr * nj + j] = f(t.positions[fr * nj + j], c);
            }
        }
        t.glitches.breaks = vec![Break {
            frame: nf / 2,
            kind: BreakKind::Jump { metres: 2.0 },
        }];
        t
    }

    #[test]
    fn each_stretch_is_filtered_once_and_never_across_its_break() {
        let t = with_break(|p, _| [p[0] + 2.0, p[1], p[2]]);
        let filter = FilterSettings::default();
        let mut whole = relevel(&t, &filter).unwrap();
        let stretches = cut_stretches(&t, &mut whole);
        let pooled = pooled_body(&t, &whole, &stretches);
        let nj = t.n_joints();
        let used = filtered_joints(&t);
        let (samples, moved) = whole.filtered.as_ref().unwrap();
        for (k, ((r, sub), lv)) in stretches.iter().zip(&pooled).enumerate() {
            // What relevel filtered is what the stretch's own detection would filter: the same noise levels,
            // the same bits.
            let (own_samples, own, own_filled, _) =
                prepare_with(sub, &filter, lv.as_ref().map(|p| p.noise.as_slice())).unwrap();
            let pre = whole.prepared[k].as_ref().unwrap();
            assert_eq!(pre.samples.times, own_samples.times);
            assert_eq!(pre.filled, own_filled);
            assert!(pre
                .filtered
                .iter()
                .zip(&own)
                .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
            // The re-levelled take holds those joints moved back by the jump, up to the break's own frames
            // (a filter across the break would have moved the samples beside it).
            let o = whole.offsets[k];
            for f in r.clone() {
                let (ws, ss) = (
                    samples.frame_to_sample[f],
                    pre.samples.frame_to_sample[f - r.start],
                );
                for &j in &used {
                    let want = crate::geom::sub(pre.filtered[ss * nj + j], o);
                    assert_eq!(moved[ws * nj + j], want, "stretch {k} frame {f} joint {j}");
                }
            }
        }
        // Detection on a stretch with what relevel prepared is detection that filters it again.
        let model = Model::embedded().unwrap();
        let opts = DetectOptions::default();
        let pre = std::mem::take(&mut whole.prepared);
        for (((_, sub), lv), pre) in stretches.iter().zip(&pooled).zip(pre) {
            let a = detect_stretch(sub, &model, &opts, lv.as_ref(), pre).unwrap();
            let b = detect_stretch(sub, &model, &opts, lv.as_ref(), None).unwrap();
            assert_eq!(a.labels, b.labels);
            assert_eq!(a.probs, b.probs);
        }
        // Unfiltered (the evaluation's truth), the re-levelled take is its raw samples moved back.
        let none = FilterSettings {
            kind: FilterKind::None,
            ..filter
        };
        let raw = relevel(&t, &none).unwrap();
        let (rs, rf) = raw.filtered.as_ref().unwrap();
        let mut want = rs.positions.clone();
        sampling::fill_missing(&rs.times, &mut want, nj);
        assert!(rf
            .iter()
            .zip(&want)
            .all(|(a, b)| a.map(f64::to_bits) == b.map(f64::to_bits)));
    }

    #[test]
    fn a_rigid_jump_is_undone_and_lends_each_stretch_the_whole_bodys_floor_levels() {
        let clean = analyse(&sample(), &FilterSettings::default()).unwrap();
        let t = with_break(|p, _| [p[0] + 2.0, p[1], p[2]]);
        let (offsets, rigid) = stretch_offsets(&t);
        assert_eq!(rigid, vec![true]);
        // The jump less the walker's own motion over one frame: within 1 cm of the 2 m put in.
        let o = offsets[1];
        assert!(
            (o[0] - 2.0).abs() < 0.01 && o[1].abs() < 0.01 && o[2].abs() < 0.01,
            "{o:?}"
        );
        let filter = FilterSettings::default();
        let mut whole = relevel(&t, &filter).unwrap();
        let stretches = cut_stretches(&t, &mut whole);
        let pooled = pooled_body(&t, &whole, &stretches);
        assert_eq!(pooled.len(), 2);
        let c = clean.features.levels;
        let clean_samples = Samples::from_take(&sample());
        for body in &pooled {
            let body = body.as_ref().expect("one body: pooled");
            // The filter's noise and the leg length are the whole take's too, not each stretch's own (the noise
            // within 2 %: the mocap sample's is half a millimetre, and the triples across the break carry the
            // jump estimate's error).
            for j in filtered_joints(&t) {
                let (got, want) = (
                    body.noise[j].unwrap(),
                    denoise::noise_sigma(&clean_samples, j).unwrap(),
                );
                assert!(
                    (got - want).abs() <= 0.02 * want,
                    "joint {j}: {got} vs {want}"
                );
            }
            assert!(body.noise.iter().flatten().count() == filtered_joints(&t).len());
            assert!(
                (body.leg_m - clean.features.leg_m).abs() < 0.001,
                "{} vs {}",
                body.leg_m,
                clean.features.leg_m
            );
            let lv = body.levels;
            for k in 0..2 {
                // The take's own levels, up to the 1 cm jump estimate and the filter's edge at the break.
                assert!((lv.toe[k] - c.toe[k]).abs() < 0.001, "{lv:?} vs {c:?}");
                assert!((lv.ankle[k] - c.ankle[k]).abs() < 0.001, "{lv:?} vs {c:?}");
            }
        }
    }

    #[test]
    fn a_jump_in_mid_flight_is_measured_from_both_sides() {
        // The sample re-timed to 30 Hz and falling at 1 g the whole take (a jumping body between take-off and
        // landing), 2 m to the side from mid-take on. The frame before's velocity misses the fall's g dt^2
        // (1.1 cm at 30 Hz); both sides' velocities do not.
        let mut t = with_break(|p, _| [p[0] + 2.0, p[1], p[2]]);
        let (nf, nj) = (t.n_frames(), t.n_joints());
        let mid = (nf / 2) as f64 / 30.0;
        for fr in 0..nf {
            t.times[fr] = fr as f64 / 30.0;
            let fall = 0.5 * crate::detect::support::G * (t.times[fr] - mid).powi(2);
            for j in 0..nj {
                t.positions[fr * nj + j][1] -= fall;
            }
        }
        let (offsets, rigid) = stretch_offsets(&t);
        assert_eq!(rigid, vec![true]);
        let o = offsets[1];
        assert!(
            (o[0] - 2.0).abs() < 0.01 && o[1].abs() < 0.002 && o[2].abs() < 0.01,
            "{o:?}"
        );
        // What the frame before's velocity gives for the same break: the pelvis's vertical step, 1 cm off.
        let (p, a) = (nf / 2 - 1, nf / 2);
        let j = t.joint(Role::Pelvis).unwrap();
        let y = |f: usize| t.positions[f * nj + j][1];
        let frame_before = (y(a) - y(p)) - (y(p) - y(p - 1));
        let own = central_step(&t, p, a, j).unwrap()[1];
        assert!(
            frame_before.abs() > 0.009 && own.abs() < 0.002,
            "{frame_before} {own}"
        );
        // A clock that repeats a time leaves that side without a velocity: no central estimate, and the jump
        // stays finite.
        let mut r = t.clone();
        r.times[p - 1] = r.times[p - 2];
        r.times[p] = r.times[p - 2];
        assert!(central_step(&r, p, a, j).is_none());
        assert!(stretch_offsets(&r).0[1].iter().all(|v| v.is_finite()));
    }

    #[test]
    fn a_jump_across_frames_without_the_body_is_not_judged_rigid() {
        // The same rigid 2 m jump with the 12 frames before it empty (masked, or a short stretch masked between
        // two breaks): each joint's step over the gap carries the walker's own motion over 0.1 s, which cannot
        // be told from another body's pose, so the stretches keep their own levels.
        let mut t = with_break(|p, _| [p[0] + 2.0, p[1], p[2]]);
        let (nf, nj) = (t.n_frames(), t.n_joints());
        for p in &mut t.positions[(nf / 2 - 12) * nj..(nf / 2) * nj] {
            *p = [f64::NAN; 3];
        }
        let (offsets, rigid) = stretch_offsets(&t);
        assert_eq!(rigid, vec![false]);
        assert!((offsets[1][0] - 2.0).abs() < 0.2, "{:?}", offsets[1]);
        let filter = FilterSettings::default();
        let mut whole = relevel(&t, &filter).unwrap();
        let stretches = cut_stretches(&t, &mut whole);
        assert!(pooled_body(&t, &whole, &stretches)
            .iter()
            .all(Option::is_none));
        // The same jump between adjacent frames stays one body's.
        let adjacent = with_break(|p, _| [p[0] + 2.0, p[1], p[2]]);
        assert_eq!(stretch_offsets(&adjacent).1, vec![true]);
    }

    #[test]
    fn a_switch_to_another_body_keeps_each_stretchs_own_levels_and_the_mean_step() {
        // Another body from mid-take on, 2 m away: 1.6x the size (a child's take followed by an adult's) and
        // turned 180 degrees about the vertical through its pelvis. One joint lies 0.54 m off the median step,
        // past RIGID_JUMP_SPREAD_M, so there is no one jump. (1.2x and turned lies 0.44 m off and passes as one
        // body: the floor-level check of features::POOLED_LEVEL_MATCH_M is the guard there.)
        let t = with_break(|p, c| {
            let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            [
                c[0] - 1.6 * d[0] + 2.0,
                c[1] + 1.6 * d[1],
                c[2] - 1.6 * d[2],
            ]
        });
        let (offsets, rigid) = stretch_offsets(&t);
        assert_eq!(rigid, vec![false]);
        let nj = t.n_joints();
        let (a, p) = (t.n_frames() / 2, t.n_frames() / 2 - 1);
        let used: Vec<usize> = Role::REQUIRED
            .iter()
            .chain([Role::Pelvis].iter())
            .filter_map(|r| t.joint(*r))
            .collect();
        let mean_x = used
            .iter()
            .map(|&j| t.positions[a * nj + j][0] - t.positions[p * nj + j][0])
            .sum::<f64>()
            / used.len() as f64;
        assert!((offsets[1][0] - mean_x).abs() < 1e-12);
        let filter = FilterSettings::default();
        let mut whole = relevel(&t, &filter).unwrap();
        let stretches = cut_stretches(&t, &mut whole);
        assert!(pooled_body(&t, &whole, &stretches)
            .iter()
            .all(Option::is_none));
    }
}
