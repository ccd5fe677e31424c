//! Per-foot, per-sample features.
//!
//! `paper` is F1-F10 exactly as Luo & Liu define them (METHOD.md section 2): toe and ankle heights above the
//! ground plane, knee angle (thigh vs shank), thigh vs the pelvis-plane normal (HipCenter, HipLeft, HipRight;
//! normal = (HipL - HipC) x (HipR - HipC)), shank vs foot, raw toe x/y/z, toe and ankle speeds. Angles are in
//! degrees; speeds use the real time step to the previous sample (`sampling`), the first sample the next one.
//!
//! `extended` adds features meant not to depend on where the actor stood, how tall they are, or the sensor tilt
//! (issue 3 measures each):
//! * `toe_height_rel`, `ankle_height_rel`: heights minus that joint's own floor level (5th percentile over
//!   the take of the height after a +-67 ms running median), so a plane through the physical floor and one through the toe joints give the same value.
//!   Clamped at [`SINK_CLAMP_M`] below that level (since FEATURE_VERSION 4), as is every column built from them.
//! * `toe_fwd`, `toe_lat`, `toe_up`: the toe relative to the pelvis in a body frame (up = plane normal, lateral
//!   = hip-to-hip axis on the floor, forward = up x lateral), in leg lengths, replacing camera x/y/z.
//! * `toe_vspeed`, `toe_hspeed`, `ankle_vspeed`, `ankle_hspeed`: speed split along / across the floor normal,
//!   in leg lengths per second.
//! * `toe_height_min`: the lowest `toe_height_rel` within 0.1 s either side (temporal context).
//! * `toe_speed_med`: the median toe speed within 0.067 s either side (robust to single-frame jitter spikes).
//! * `toe_speed_wide`, `ankle_speed_wide`: displacement between the samples nearest 0.067 s before and after,
//!   over their time difference, in leg lengths per second: a longer baseline than F9/F10, so white jitter
//!   weighs less. Windows are in seconds, not samples, so a 7.5 Hz UTKinect take and a 30 Hz one see the same
//!   span of time.
//! * `other_toe_height_rel`: the other foot's `toe_height_rel` (one foot up usually means the other is down).
//!
//! When the pelvis joint coincides with the mid-hip point (a derived pelvis), the pelvis-plane normal is
//! undefined; F4 then uses the forward direction (hip axis x floor normal) instead, which is the same plane's
//! normal for a real pelvis joint sitting above the hips.

use crate::geom::{self, Vec3};
use crate::take::{Plane, Role, RoleMap, Tracking};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FeatureSet {
    /// F1-F10 exactly as the paper defines them.
    Paper,
    /// What the shipped SVM uses: F1-F5, F9, F10 and the extended features. F6-F8 (raw camera x, y, z of the
    /// toe) are left out on purpose: they make the classifier depend on where the actor stood (measured:
    /// docs/evaluation.md).
    #[default]
    Extended,
    /// Every column computed (the feature matrix's layout; not a classifier input set).
    All,
}

/// Bumped whenever a feature's definition changes: a model trained on other definitions is refused.
/// v4: relative heights clamped at [`SINK_CLAMP_M`].
pub const FEATURE_VERSION: u32 = 4;

/// How far below its floor level a toe or ankle's relative height may read (m). Real Kinect feet sink through
/// the floor (a UTKinect foot read 25-47 cm under it, slow, the other foot up, and the unclamped SVM called it
/// not planted for 12 frames: docs/evaluation.md, "Where the remaining errors are"), while the simulated training copies
/// never go there, so the SVM's answer below the floor was an extrapolation. Any depth past a few centimetres
/// says the same thing, "at or under the floor"; 5 cm was set before measuring. Held out, against no clamp:
/// CMU +0.08, Bandai +0.69, real Kinect +0.22 points (3 and 10 cm measured too: docs/evaluation.md, "Sink
/// clamp").
pub const SINK_CLAMP_M: f64 = 0.05;

pub const PAPER_NAMES: [&str; 10] = [
    "f1_toe_height",
    "f2_ankle_height",
    "f3_knee_angle",
    "f4_thigh_pelvis_angle",
    "f5_ankle_angle",
    "f6_toe_x",
    "f7_toe_y",
    "f8_toe_z",
    "f9_toe_speed",
    "f10_ankle_speed",
];

pub const EXTENDED_NAMES: [&str; 22] = [
    "toe_height_rel",
    "ankle_height_rel",
    "toe_fwd",
    "toe_lat",
    "toe_up",
    "toe_vspeed",
    "toe_hspeed",
    "ankle_vspeed",
    "ankle_hspeed",
    "toe_height_min",
    "toe_speed_med",
    "other_toe_height_rel",
    "toe_speed_wide",
    "ankle_speed_wide",
    "ankle_height_min",
    "toe_height_med",
    "ankle_height_med",
    "toe_speed_wide2",
    "ankle_speed_wide2",
    "ankle_speed_med",
    "toe_height_max",
    "ankle_height_max",
];

/// The shipped SVM's inputs: heights and speeds of the foot joints only, each relative to the take itself.
/// Joint angles (F3-F5) and body-frame positions depend on how a skeleton places its knee, hip and toe joints,
/// which differs between mocap marker skeletons and Kinect's depth-image joints; camera coordinates (F6-F8)
/// depend on where the actor stood. The evaluation (docs/evaluation.md) measures the paper's set against this one.
pub const EXTENDED_SVM: [&str; 21] = [
    "toe_height_rel",
    "ankle_height_rel",
    "f9_toe_speed",
    "f10_ankle_speed",
    "toe_vspeed",
    "toe_hspeed",
    "ankle_vspeed",
    "ankle_hspeed",
    "toe_height_min",
    "toe_speed_med",
    "other_toe_height_rel",
    "toe_speed_wide",
    "ankle_speed_wide",
    "ankle_height_min",
    "toe_height_med",
    "ankle_height_med",
    "toe_speed_wide2",
    "ankle_speed_wide2",
    "ankle_speed_med",
    "toe_height_max",
    "ankle_height_max",
];

impl FeatureSet {
    pub fn name(self) -> &'static str {
        match self {
            FeatureSet::Paper => "paper",
            FeatureSet::Extended => "extended",
            FeatureSet::All => "all",
        }
    }
    pub fn from_name(s: &str) -> Option<FeatureSet> {
        [FeatureSet::Paper, FeatureSet::Extended]
            .into_iter()
            .find(|f| f.name() == s)
    }
    pub fn names(self) -> Vec<&'static str> {
        match self {
            FeatureSet::Paper => PAPER_NAMES.to_vec(),
            FeatureSet::Extended => EXTENDED_SVM.to_vec(),
            FeatureSet::All => PAPER_NAMES
                .iter()
                .chain(EXTENDED_NAMES.iter())
                .copied()
                .collect(),
        }
    }
    pub fn n_features(self) -> usize {
        self.names().len()
    }
}

/// Features of one take: per foot a row-major `n x k` matrix.
#[derive(Clone, Debug)]
pub struct Features {
    pub set: FeatureSet,
    pub n: usize,
    pub k: usize,
    /// The take's leg length (hip-knee-ankle, median; metres) that scale-free features divide by.
    pub leg_m: f64,
    /// The floor levels the relative heights were measured from.
    pub levels: FloorLevels,
    /// [left, right]
    pub feet: [Vec<f64>; 2],
}

/// Each foot joint's floor level (metres above the floor plane, [left, right]): what `toe_height_rel` and
/// `ankle_height_rel` subtract.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FloorLevels {
    pub toe: [f64; 2],
    pub ankle: [f64; 2],
}

impl FloorLevels {
    /// The smallest distance between a joint's level here and in `other` (m).
    pub fn nearest(&self, other: &FloorLevels) -> f64 {
        (0..2)
            .flat_map(|k| {
                [
                    (self.toe[k] - other.toe[k]).abs(),
                    (self.ankle[k] - other.ankle[k]).abs(),
                ]
            })
            .fold(f64::INFINITY, f64::min)
    }
}

/// How near one of a take's own floor levels must lie to the levels given to [`compute_with`] for those to be
/// used instead, all four (m). A stretch between track breaks is measured against the levels of the whole body
/// it belongs to (`pipeline::pooled_body`). Of one body, one foot may be lifted through a whole 1-2 s
/// stretch and read a level far up, which the pooled levels put right; the other foot still stands, and its
/// level matches. When no joint's matches, the floor did not move with the body at the break, and the stretch
/// keeps its own: UCalgary sub5 Run6's second stretch, the same walker after a re-centred sensor, sits
/// 0.10-0.14 m off on every joint; with the 2 m jumps tests/glitches.rs injects into the 150 real Kinect takes
/// the nearest lies at most 0.033 m off. Measured against other values: docs/reliability.md.
pub const POOLED_LEVEL_MATCH_M: f64 = 0.05;

impl Features {
    pub fn row(&self, foot: usize, i: usize) -> &[f64] {
        &self.feet[foot][i * self.k..(i + 1) * self.k]
    }
    /// Rows of the columns `set` names, row-major `n x set.n_features()`, for one foot.
    pub fn select(&self, foot: usize, set: FeatureSet) -> Option<Vec<f64>> {
        let have = self.set.names();
        let cols: Vec<usize> = set
            .names()
            .iter()
            .map(|w| have.iter().position(|h| h == w))
            .collect::<Option<_>>()?;
        let mut x = Vec::with_capacity(self.n * cols.len());
        for i in 0..self.n {
            let row = self.row(foot, i);
            x.extend(cols.iter().map(|c| row[*c]));
        }
        Some(x)
    }
    pub fn column(&self, foot: usize, name: &str) -> Option<Vec<f64>> {
        let c = self.set.names().iter().position(|n| *n == name)?;
        Some(
            (0..self.n)
                .map(|i| self.feet[foot][i * self.k + c])
                .collect(),
        )
    }
}

struct Foot {
    hip: usize,
    knee: usize,
    ankle: usize,
    toe: usize,
}

fn speeds(times: &[f64], p: &[Vec3]) -> Vec<Vec3> {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = if i == 0 {
                (0, 1.min(n - 1))
            } else {
                (i - 1, i)
            };
            let dt = times[b] - times[a];
            if dt > 0.0 {
                geom::scale(geom::sub(p[b], p[a]), 1.0 / dt)
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

/// For each sample i, the range lo..hi of the samples within `half` seconds either side (inclusive, with 1e-9 s
/// of slack; at least i's own sample): the same bounds as `partition_point(t < t_i - half - 1e-9)` and
/// `partition_point(t <= t_i + half + 1e-9).max(lo + 1)` on each sample, found by two pointers since both only
/// move forward as i does (`times` is non-decreasing).
pub fn windows(times: &[f64], half: f64) -> Vec<(usize, usize)> {
    let n = times.len();
    let (mut lo, mut hi) = (0, 0);
    (0..n)
        .map(|i| {
            let (a, b) = (times[i] - half - 1e-9, times[i] + half + 1e-9);
            while lo < n && times[lo] < a {
                lo += 1;
            }
            while hi < n && times[hi] <= b {
                hi += 1;
            }
            (lo, hi.max(lo + 1))
        })
        .collect()
}

/// A joint's floor level: the 5th percentile of its height after a running median over +-0.067 s (`w067`, the
/// sample windows of [`windows`]). Without the median, single-frame downward jitter and Kinect's foot-joint
/// snaps set the level, and every height of a noisy take reads a few centimetres too high (measured in
/// docs/evaluation.md).
fn floor_level(
    v: &[f64],
    seen: Option<&[bool]>,
    w067: &[(usize, usize)],
    buf: &mut Vec<f64>,
) -> f64 {
    // With a seen mask, only the samples where the sensor saw the joint, each the median of the seen samples of
    // its window.
    let seen = seen.filter(|k| k.len() == v.len());
    let mut m: Vec<f64> = (0..v.len())
        .filter(|&i| seen.is_none_or(|k| k[i]))
        .map(|i| {
            let (a, b) = w067[i];
            buf.clear();
            match seen {
                Some(k) => buf.extend((a..b).filter(|&j| k[j]).map(|j| v[j])),
                None => buf.extend_from_slice(&v[a..b]),
            }
            geom::median(buf).unwrap_or(v[i])
        })
        .collect();
    geom::quantile(&mut m, 0.05).unwrap_or(0.0)
}

/// The share of a foot joint's samples that must be seen (not `Inferred`) for its floor level and the floor
/// fit to leave its inferred samples out. Kinect marks a joint `Inferred` where it cannot see it and puts it
/// where its body model guesses; for the feet that guess lies off by centimetres to decimetres (the
/// simulator's calibration on real Kinect takes: the toe's inferred runs sit sigma 10 cm off vertically, and at
/// 1.25-1.75 m from the sensor 75-92 % of toe samples are inferred). A 5th-percentile level and a floor fitted
/// on the lower toe take the guesses that lie low, and every seen stance then reads centimetres up
/// (docs/evaluation.md, "The floor where the feet were seen"). Below this share the guesses are most of what
/// there is, and every sample counts as before.
pub const SEEN_SHARE_MIN: f64 = 0.5;

/// Per sample, whether the sensor saw joint `j` (its state is not `Inferred`; missing samples, filled from
/// their neighbours, count as before), or `None` when every sample counts: no states, no inferred sample, or
/// fewer than [`SEEN_SHARE_MIN`] of them seen.
pub fn seen_samples(tracking: Option<&[Tracking]>, n_joints: usize, j: usize) -> Option<Vec<bool>> {
    let t = tracking?;
    let n = t.len() / n_joints.max(1);
    let seen: Vec<bool> = (0..n)
        .map(|i| t[i * n_joints + j] != Tracking::Inferred)
        .collect();
    let k = seen.iter().filter(|b| **b).count();
    (k < n && k as f64 >= SEEN_SHARE_MIN * n as f64).then_some(seen)
}

/// The foot joints' own floor levels, as [`compute_with`] measures them, without the features (inputs as there;
/// `tracking` the samples' states, sample-major like `positions`).
pub fn floor_levels(
    times: &[f64],
    positions: &[Vec3],
    n_joints: usize,
    roles: &RoleMap,
    plane: &Plane,
    tracking: Option<&[Tracking]>,
) -> FloorLevels {
    let n = times.len();
    let w067 = windows(times, 0.067);
    let mut buf = Vec::new();
    let mut level = |j: Option<usize>| {
        let j = j.unwrap_or(0);
        let h: Vec<f64> = (0..n)
            .map(|i| plane.height(positions[i * n_joints + j]))
            .collect();
        let seen = seen_samples(tracking, n_joints, j);
        floor_level(&h, seen.as_deref(), &w067, &mut buf)
    };
    FloorLevels {
        toe: [
            level(roles.get(Role::LeftToe)),
            level(roles.get(Role::RightToe)),
        ],
        ankle: [
            level(roles.get(Role::LeftAnkle)),
            level(roles.get(Role::RightAnkle)),
        ],
    }
}

/// Compute features. `positions` are sample-major with missing values already filled (see
/// `sampling::fill_missing`); `times` strictly increasing.
pub fn compute(
    set: FeatureSet,
    times: &[f64],
    positions: &[Vec3],
    n_joints: usize,
    roles: &RoleMap,
    plane: &Plane,
) -> Features {
    compute_with(
        set, times, positions, n_joints, roles, plane, None, None, None,
    )
}

/// The take's leg length (hip-knee plus knee-ankle, the median over samples and both legs; 0.8 when the roles
/// give no leg): what the scale-free features divide by.
pub fn leg_length(positions: &[Vec3], n_joints: usize, roles: &RoleMap) -> f64 {
    let get = |r: Role| roles.get(r).unwrap_or(0);
    let n = positions.len() / n_joints.max(1);
    let p = |i: usize, j: usize| positions[i * n_joints + j];
    let mut legs: Vec<f64> = Vec::with_capacity(2 * n);
    for (hip, knee, ankle) in [
        (Role::LeftHip, Role::LeftKnee, Role::LeftAnkle),
        (Role::RightHip, Role::RightKnee, Role::RightAnkle),
    ] {
        let (h, k, a) = (get(hip), get(knee), get(ankle));
        for i in 0..n {
            legs.push(geom::dist(p(i, h), p(i, k)) + geom::dist(p(i, k), p(i, a)));
        }
    }
    geom::median(&mut legs).filter(|l| *l > 1e-3).unwrap_or(0.8)
}

/// [`compute`], with the foot joints' floor levels taken from `pooled` when one of the take's own lies within
/// [`POOLED_LEVEL_MATCH_M`] of it, and the leg length from `leg` when given. With `tracking` (the samples'
/// states, sample-major like `positions`), a foot joint's own level leaves its inferred samples out
/// ([`seen_samples`]).
#[allow(clippy::too_many_arguments)]
pub fn compute_with(
    set: FeatureSet,
    times: &[f64],
    positions: &[Vec3],
    n_joints: usize,
    roles: &RoleMap,
    plane: &Plane,
    pooled: Option<&FloorLevels>,
    leg: Option<f64>,
    tracking: Option<&[Tracking]>,
) -> Features {
    let n = times.len();
    let get = |r: Role| roles.get(r).unwrap_or(0);
    let feet = [
        Foot {
            hip: get(Role::LeftHip),
            knee: get(Role::LeftKnee),
            ankle: get(Role::LeftAnkle),
            toe: get(Role::LeftToe),
        },
        Foot {
            hip: get(Role::RightHip),
            knee: get(Role::RightKnee),
            ankle: get(Role::RightAnkle),
            toe: get(Role::RightToe),
        },
    ];
    let pelvis = get(Role::Pelvis);
    let p = |i: usize, j: usize| positions[i * n_joints + j];
    let up = plane.normal;
    let traj = |j: usize| -> Vec<Vec3> { (0..n).map(|i| p(i, j)).collect() };

    let leg = leg.unwrap_or_else(|| leg_length(&positions[..n * n_joints], n_joints, roles));

    let toe_h: Vec<Vec<f64>> = feet
        .iter()
        .map(|f| (0..n).map(|i| plane.height(p(i, f.toe))).collect())
        .collect();
    let ank_h: Vec<Vec<f64>> = feet
        .iter()
        .map(|f| (0..n).map(|i| plane.height(p(i, f.ankle))).collect())
        .collect();
    // Samples within +-0.067 s and +-0.1 s of each one (inclusive, 1e-9 s slack), as index ranges: the
    // bounds only move forward with i (times increase), so two pointers find them for the whole take in one
    // pass, where a binary search per sample and window was a tenth of the features' time.
    let w067 = windows(times, 0.067);
    let w100 = windows(times, 0.1);
    let w133 = windows(times, 0.133);
    let w200 = windows(times, 0.2);
    let mut buf: Vec<f64> = Vec::new();
    let mut level = |v: &Vec<f64>, j: usize| {
        let seen = seen_samples(tracking, n_joints, j);
        floor_level(v, seen.as_deref(), &w067, &mut buf)
    };
    let mut own = FloorLevels::default();
    for fi in 0..2 {
        own.toe[fi] = level(&toe_h[fi], feet[fi].toe);
        own.ankle[fi] = level(&ank_h[fi], feet[fi].ankle);
    }
    let levels = match pooled {
        Some(p) if own.nearest(p) <= POOLED_LEVEL_MATCH_M => *p,
        _ => own,
    };
    let rel = |v: &Vec<f64>, l: f64| -> Vec<f64> {
        v.iter().map(|h| (h - l).max(-SINK_CLAMP_M)).collect()
    };
    let toe_rel: Vec<Vec<f64>> = (0..2).map(|fi| rel(&toe_h[fi], levels.toe[fi])).collect();
    let ank_rel: Vec<Vec<f64>> = (0..2).map(|fi| rel(&ank_h[fi], levels.ankle[fi])).collect();

    // The matrix holds the paper's ten columns, or every column (a classifier then picks its set by name).
    let set = if set == FeatureSet::Paper {
        FeatureSet::Paper
    } else {
        FeatureSet::All
    };
    let k = set.n_features();
    // One foot's matrix. The feet are independent: long takes compute the right one on a second thread.
    let foot_rows = |fi: usize| -> Vec<f64> {
        let f = &feet[fi];
        let mut out = vec![0.0; n * k];
        let mut buf: Vec<f64> = Vec::new();
        let toe_v = speeds(times, &traj(f.toe));
        let ank_v = speeds(times, &traj(f.ankle));
        let toe_speed: Vec<f64> = toe_v.iter().map(|v| geom::norm(*v)).collect();
        let ank_speed: Vec<f64> = ank_v.iter().map(|v| geom::norm(*v)).collect();
        for i in 0..n {
            let (hip, knee, ankle, toe) = (p(i, f.hip), p(i, f.knee), p(i, f.ankle), p(i, f.toe));
            let thigh = geom::sub(knee, hip);
            let shank = geom::sub(ankle, knee);
            let foot = geom::sub(toe, ankle);
            let hc = p(i, pelvis);
            let (hl, hr) = (p(i, feet[0].hip), p(i, feet[1].hip));
            let mut pn = geom::cross(geom::sub(hl, hc), geom::sub(hr, hc));
            let hip_axis = geom::sub(hr, hl);
            if geom::norm(pn) < 1e-6 * geom::dot(hip_axis, hip_axis).max(1e-12) {
                pn = geom::cross(hip_axis, up);
            }
            let row = &mut out[i * k..(i + 1) * k];
            row[0] = toe_h[fi][i];
            row[1] = ank_h[fi][i];
            row[2] = geom::angle(thigh, shank).to_degrees();
            row[3] = geom::angle(thigh, pn).to_degrees();
            row[4] = geom::angle(shank, foot).to_degrees();
            row[5] = toe[0];
            row[6] = toe[1];
            row[7] = toe[2];
            row[8] = toe_speed[i];
            row[9] = geom::norm(ank_v[i]);
            if set != FeatureSet::Paper {
                // Body frame: lateral along the hip axis projected on the floor.
                let lat = geom::normalize(geom::sub(
                    hip_axis,
                    geom::scale(up, geom::dot(hip_axis, up)),
                ));
                let fwd = geom::cross(up, lat);
                let rel = geom::sub(toe, hc);
                let split = |v: Vec3| {
                    let vv = geom::dot(v, up);
                    (
                        vv / leg,
                        geom::norm(geom::sub(v, geom::scale(up, vv))) / leg,
                    )
                };
                let (tv, th) = split(toe_v[i]);
                let (av, ah) = split(ank_v[i]);
                let min_h = toe_rel[fi][w100[i].0..w100[i].1]
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                let (lo, hi) = w067[i];
                buf.clear();
                buf.extend_from_slice(&toe_speed[lo..hi]);
                let med_v = geom::median(&mut buf).unwrap_or(toe_speed[i]);
                let (a, b) = (lo, hi - 1);
                let wide = |j: usize| {
                    let dt = times[b] - times[a];
                    if dt > 0.0 {
                        geom::dist(p(b, j), p(a, j)) / dt / leg
                    } else {
                        0.0
                    }
                };
                let fold =
                    |v: &[f64], init: f64, f: fn(f64, f64) -> f64| v.iter().copied().fold(init, f);
                let med = |v: &[f64]| {
                    let mut w = v.to_vec();
                    geom::median(&mut w).unwrap_or(0.0)
                };
                let window = |w: &[(usize, usize)]| w[i].0..w[i].1;
                let (a2, b2) = (w133[i].0, w133[i].1 - 1);
                let wide2 = |j: usize| {
                    let dt = times[b2] - times[a2];
                    if dt > 0.0 {
                        geom::dist(p(b2, j), p(a2, j)) / dt / leg
                    } else {
                        0.0
                    }
                };
                let e = &mut row[10..];
                e[14] = fold(&ank_rel[fi][window(&w100)], f64::INFINITY, f64::min);
                e[15] = med(&toe_rel[fi][window(&w100)]);
                e[16] = med(&ank_rel[fi][window(&w100)]);
                e[17] = wide2(f.toe);
                e[18] = wide2(f.ankle);
                e[19] = med(&ank_speed[window(&w067)]);
                e[20] = fold(&toe_rel[fi][window(&w200)], f64::NEG_INFINITY, f64::max);
                e[21] = fold(&ank_rel[fi][window(&w200)], f64::NEG_INFINITY, f64::max);
                e[0] = toe_rel[fi][i];
                e[1] = ank_rel[fi][i];
                e[2] = geom::dot(rel, fwd) / leg;
                e[3] = geom::dot(rel, lat) / leg;
                e[4] = geom::dot(rel, up) / leg;
                e[5] = tv;
                e[6] = th;
                e[7] = av;
                e[8] = ah;
                e[9] = min_h;
                e[10] = med_v;
                e[11] = toe_rel[1 - fi][i];
                e[12] = wide(f.toe);
                e[13] = wide(f.ankle);
            }
            for v in row.iter_mut() {
                // A degenerate bone (two joints at one point) gives NaN angles; 0 keeps the classifier defined.
                if !v.is_finite() {
                    *v = 0.0;
                }
            }
        }
        out
    };
    let out = if n < 2000 || !crate::par::parallel() {
        [foot_rows(0), foot_rows(1)]
    } else {
        std::thread::scope(|sc| {
            let h = sc.spawn(|| foot_rows(1));
            let left = foot_rows(0);
            // A panic on the helper would be a bug; compute its foot here instead.
            let right = h.join().unwrap_or_else(|_| foot_rows(1));
            [left, right]
        })
    };
    Features {
        set,
        n,
        k,
        leg_m: leg,
        levels,
        feet: out,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_pointer_windows_equal_binary_search() {
        // Irregular steps (3 ms to 0.2 s, some equal to the window), as joined and dropped-frame takes have.
        let mut t = vec![0.0];
        let mut state = 7u64;
        for _ in 0..3000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let step = [0.003, 0.0333, 0.067, 0.1, 0.2, 0.032, 0.0335][(state >> 33) as usize % 7];
            t.push(t[t.len() - 1] + step);
        }
        for half in [0.067, 0.1] {
            let w = windows(&t, half);
            for (i, &(lo, hi)) in w.iter().enumerate() {
                let l = t.partition_point(|x| *x < t[i] - half - 1e-9);
                let h = t.partition_point(|x| *x <= t[i] + half + 1e-9).max(l + 1);
                assert_eq!((lo, hi), (l, h), "sample {i}, half {half}");
            }
        }
        assert!(windows(&[], 0.1).is_empty());
    }

    #[test]
    fn paper_features_on_a_known_pose() {
        // Joints: 0 pelvis, 1 hipL, 2 kneeL, 3 ankleL, 4 toeL, 5 hipR, 6 kneeR, 7 ankleR, 8 toeR.
        let pose = |dz: f64| -> Vec<Vec3> {
            vec![
                [0.0, 1.0, dz],
                [-0.1, 0.9, dz],
                [-0.1, 0.5, dz],
                [-0.1, 0.1, dz],
                [-0.1, 0.02, dz + 0.15],
                [0.1, 0.9, dz],
                [0.1, 0.5, dz + 0.2],
                [0.1, 0.1, dz],
                [0.1, 0.02, dz + 0.15],
            ]
        };
        let mut pos = pose(0.0);
        pos.extend(pose(0.1));
        let mut rm = RoleMap::default();
        for (r, j) in [
            (Role::Pelvis, 0),
            (Role::LeftHip, 1),
            (Role::LeftKnee, 2),
            (Role::LeftAnkle, 3),
            (Role::LeftToe, 4),
            (Role::RightHip, 5),
            (Role::RightKnee, 6),
            (Role::RightAnkle, 7),
            (Role::RightToe, 8),
        ] {
            rm.set(r, j);
        }
        let plane = Plane {
            normal: [0.0, 1.0, 0.0],
            d: 0.0,
        };
        let f = compute(FeatureSet::Extended, &[0.0, 0.5], &pos, 9, &rm, &plane);
        let l = f.row(0, 1);
        assert!((l[0] - 0.02).abs() < 1e-12); // F1
        assert!((l[1] - 0.1).abs() < 1e-12); // F2
        assert!(l[2].abs() < 1e-9); // straight left leg
        assert!((l[3] - 90.0).abs() < 1e-9); // thigh straight down, pelvis normal horizontal
        let expect_f5 = geom::angle([0.0, -0.4, 0.0], [0.0, -0.08, 0.15]).to_degrees();
        assert!((l[4] - expect_f5).abs() < 1e-9);
        assert_eq!(&l[5..8], &[-0.1, 0.02, 0.25]);
        assert!((l[8] - 0.2).abs() < 1e-12); // 0.1 m in 0.5 s
        let r = f.row(1, 1);
        let expect_f3 = geom::angle([0.0, -0.4, 0.2], [0.0, -0.4, -0.2]).to_degrees();
        assert!((r[2] - expect_f3).abs() < 1e-9);
        assert_eq!(f.k, 32);
    }
}
