//! Per-frame plausibility and track breaks (issue 18).
//!
//! Real sensors and their loggers write frames no body could be in: a skeleton scrambled for one frame (joints
//! swapped, the body several times its size), a single joint flung metres away and back, whole runs of rows in
//! another unit, and the whole body jumping sideways from one frame on (the sensor switched body or re-centred).
//! Each frame is measured against the take's own body before anything is filtered:
//!
//! * **Bone lengths** against their medians over the take ([`BONES`]): a joint whose every bone is off by more
//!   than [`BONE_REL`] of its median (and [`BONE_ABS_M`]) is masked in that frame, and a frame where half the
//!   bones are off is masked whole.
//! * **Joint speeds**: a joint that leaves faster than [`SPIKE_SPEED_M_S`] and comes straight back (a spike, not
//!   a motion) is masked in that frame.
//! * **Left/right order**: both feet exchanging places within one frame, and back within [`SWAP_MAX_S`], is a
//!   swapped pair (Kinect's side confusion); those feet are masked while swapped.
//! * **Track breaks**: every detection joint moving more than [`BREAK_M`] between two frames (and faster than a
//!   body moves over that time) cuts the take into stretches; the pipeline and the lock run on each stretch on
//!   its own (`pipeline::detect`). A stretch under [`MIN_STRETCH_S`] is masked, unless it is the same body
//!   moved from a usable stretch and lasts [`SHORT_STRETCH_S`].
//!
//! Masked values become missing exactly as a frame without a body: rows are kept, later stages fill them from
//! their neighbours. Every threshold was set after measuring every real take in `../shared/data` (the worst
//! clean values are quoted beside each constant; `tests/glitches.rs` checks that no clean take fires).

use super::{Role, RoleMap, Tracking};
use crate::geom::{self, Vec3};
use serde::Serialize;

/// The bones whose lengths are checked, as role pairs: the joints detection and locking read.
pub const BONES: [(Role, Role); 9] = [
    (Role::Pelvis, Role::LeftHip),
    (Role::Pelvis, Role::RightHip),
    (Role::LeftHip, Role::RightHip),
    (Role::LeftHip, Role::LeftKnee),
    (Role::LeftKnee, Role::LeftAnkle),
    (Role::LeftAnkle, Role::LeftToe),
    (Role::RightHip, Role::RightKnee),
    (Role::RightKnee, Role::RightAnkle),
    (Role::RightAnkle, Role::RightToe),
];

/// A bone is off when its length differs from its median by more than this fraction of the median and by more
/// than [`BONE_ABS_M`]. Measured on the clean real takes: the worst excess is given in `docs/reliability.md`.
pub const BONE_REL: f64 = 1.5;
/// See [`BONE_REL`]: short bones (ankle-toe, 5-10 cm on Kinect) jitter by whole multiples of their length.
pub const BONE_ABS_M: f64 = 0.25;
/// A joint leaving and coming back faster than this (m/s) is a spike. Feet reach ~10 m/s in a kick.
pub const SPIKE_SPEED_M_S: f64 = 25.0;
/// Every detection joint moving more than this (metres) between two frames is a track break...
pub const BREAK_M: f64 = 0.5;
/// ... when that is also faster than a whole body moves over the time between them (m/s). The least-moving
/// detection joint is what is compared, and in walking and running one foot is nearly still most of the time;
/// at UTKinect's 5 rows a second this still finds a 2 m jump (allowed 0.8 m over 0.2 s).
pub const BODY_SPEED_M_S: f64 = 4.0;
/// A left/right swap of the feet lasting at most this long (seconds) is masked.
pub const SWAP_MAX_S: f64 = 0.5;
/// Feet closer than this cannot be told apart, so they are not tested for a swap.
pub const SWAP_MIN_SEPARATION_M: f64 = 0.2;
/// Stretches between breaks shorter than this (seconds) are too short to detect on and are masked, unless
/// [`SHORT_STRETCH_S`] keeps them.
pub const MIN_STRETCH_S: f64 = 1.0;
/// A stretch shorter than [`MIN_STRETCH_S`] but at least this long (seconds, both feet tracked) is detected on
/// when a jump between adjacent frames, where the body moved as one within [`SHORT_RIGID_SPREAD_M`], joins it
/// to a usable stretch (runs of rows in other units are left as they were): it is the same body moved (the sensor re-centred), and the pipeline measures what a
/// short stretch cannot (its floor levels, noise and leg length) on the whole body it belongs to
/// (`pipeline::pooled_body`). What a stretch of 0.5 s still holds is several of the detector's windows (the
/// features' +-0.1 s, the decoder's 0.15 s switch time). UCalgary subject5 Run3 with the glitch test's 2 m jump
/// injected 22 frames before its own body switch: the 0.67 s between was masked and filled, and 22 of 198
/// labels away from the jump lost the clean take's; kept, all 198 hold (`tests/glitches.rs`).
pub const SHORT_STRETCH_S: f64 = 0.5;
/// How far one detection joint's step across a break may lie from the median step for a short stretch to be
/// the same body ([`SHORT_STRETCH_S`]), in metres. Stricter than the pipeline's rigid test (0.5 m, with each
/// joint's own motion taken out), because a short stretch cannot be checked against the body's measures on
/// its own: one frame of a walker's own motion puts a swinging foot about 0.1 m from the body's step (5 m/s
/// against 1.5 m/s over 1/30 s). Measured: the jump injected into UCalgary subject5 Run3, 0.027 m; the one
/// short stretch of the real takes that meets [`SHORT_STRETCH_S`] with such a break, UCalgary subject11 Run1's
/// last 26 frames (another body, after a skeleton collapsed at the sensor), 0.284 m, which stays masked.
pub const SHORT_RIGID_SPREAD_M: f64 = 0.15;

/// Why a take is cut at a frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum BreakKind {
    /// Every detection joint moved `metres` (the least of them) in one step.
    Jump { metres: f64 },
    /// The rows from here to `last_frame` were in other units and were rescaled by `factor`.
    Units { factor: f64, last_frame: usize },
    /// The rows from here on are back in the take's own units.
    UnitsEnd,
}

/// A frame that starts a new stretch.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Break {
    pub frame: usize,
    #[serde(flatten)]
    pub kind: BreakKind,
}

/// What was found and done; empty for a clean take.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Glitches {
    /// Frames masked whole as implausible (their rows are kept), ascending.
    pub masked_frames: Vec<usize>,
    /// Frames where some joints (not all) were masked, ascending, and how many joint values in all.
    pub masked_joint_frames: Vec<usize>,
    pub masked_joints: usize,
    /// Joint values masked in each of `masked_joint_frames`.
    #[serde(skip)]
    pub masked_joint_counts: Vec<usize>,
    /// Interior frames with no body at all (every joint missing in the file), ascending.
    pub empty_frames: Vec<usize>,
    /// Frames that start a new stretch, ascending.
    pub breaks: Vec<Break>,
    /// Runs of rows that were in other units, rescaled into the take's: (first frame, last frame, factor).
    pub rescaled: Vec<(usize, usize, f64)>,
    /// Stretches (first and last frame) too short to detect on, masked (their frames are also in
    /// `masked_frames`).
    pub short_stretches: Vec<(usize, usize)>,
}

/// `104`, `7-9, 20`.
fn ranges(v: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut k = i;
        while k + 1 < v.len() && v[k + 1] == v[k] + 1 {
            k += 1;
        }
        out.push(if k == i {
            v[i].to_string()
        } else {
            format!("{}-{}", v[i], v[k])
        });
        i = k + 1;
    }
    if out.len() > 8 {
        let n = out.len();
        out.truncate(8);
        out.push(format!("... {} more", n - 8));
    }
    out.join(", ")
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

impl Glitches {
    pub fn is_empty(&self) -> bool {
        *self == Glitches::default()
    }
    /// Frames where each stretch starts (0 first).
    pub fn stretch_starts(&self) -> Vec<usize> {
        let mut v = vec![0];
        v.extend(self.breaks.iter().map(|b| b.frame));
        v
    }
    /// Stretches as half-open frame ranges covering `0..n_frames`.
    pub fn stretches(&self, n_frames: usize) -> Vec<std::ops::Range<usize>> {
        let s = self.stretch_starts();
        (0..s.len())
            .map(|i| s[i]..s.get(i + 1).copied().unwrap_or(n_frames))
            .collect()
    }
    /// The one warning line for the user (without the `footplant: warning: <take>: ` prefix), None when
    /// nothing was found.
    pub fn summary(&self) -> Option<String> {
        let mut parts = Vec::new();
        if !self.masked_frames.is_empty() {
            parts.push(format!(
                "{} masked ({})",
                plural(
                    self.masked_frames.len(),
                    "implausible frame",
                    "implausible frames"
                ),
                ranges(&self.masked_frames)
            ));
        }
        if self.masked_joints > 0 {
            parts.push(format!(
                "{} masked in {} ({})",
                plural(
                    self.masked_joints,
                    "implausible joint position",
                    "implausible joint positions"
                ),
                plural(self.masked_joint_frames.len(), "frame", "frames"),
                ranges(&self.masked_joint_frames)
            ));
        }
        if !self.empty_frames.is_empty() {
            parts.push(format!(
                "{} ({})",
                plural(
                    self.empty_frames.len(),
                    "frame without a body",
                    "frames without a body"
                ),
                ranges(&self.empty_frames)
            ));
        }
        for (a, b, factor) in &self.rescaled {
            parts.push(format!(
                "frames {a}-{b} in other units (x{factor}), rescaled"
            ));
        }
        if !self.breaks.is_empty() {
            let f: Vec<String> = self.breaks.iter().map(|b| b.frame.to_string()).collect();
            parts.push(if f.len() == 1 {
                format!("track break at frame {}", f[0])
            } else {
                format!("track breaks at frames {}", f.join(", "))
            });
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// The joints detection reads, as (role, joint) pairs present in `roles`.
fn present_roles(roles: &RoleMap) -> Vec<usize> {
    let mut v: Vec<usize> = Role::REQUIRED
        .iter()
        .chain([Role::Pelvis].iter())
        .filter_map(|r| roles.get(*r))
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

fn mask(positions: &mut [Vec3], tracking: &mut [Tracking], i: usize) {
    positions[i] = [f64::NAN; 3];
    tracking[i] = Tracking::Missing;
}

/// Interior frames (between frames with a body) where every joint is missing.
pub fn empty_frames(positions: &[Vec3], nj: usize) -> Vec<usize> {
    let nf = positions.len() / nj.max(1);
    let has = |f: usize| {
        positions[f * nj..(f + 1) * nj]
            .iter()
            .any(|p| geom::is_present(*p))
    };
    let (Some(first), Some(last)) = ((0..nf).find(|&f| has(f)), (0..nf).rev().find(|&f| has(f)))
    else {
        return Vec::new();
    };
    (first..last).filter(|&f| !has(f)).collect()
}

/// Masks implausible frames and joints in canonical positions (metres, +y up) and finds track breaks. `times`
/// are the frames' seconds (non-decreasing). Returns what it did; `glitches.breaks` holds only jumps (unit
/// breaks are found earlier, in file units, by [`unit_runs`]).
pub fn check(
    positions: &mut [Vec3],
    tracking: &mut [Tracking],
    nj: usize,
    times: &[f64],
    roles: &RoleMap,
    glitches: &mut Glitches,
) {
    let nf = times.len();
    if nf < 3 || nj == 0 {
        return;
    }
    let used = present_roles(roles);
    let mut joint_masked = vec![false; nf * nj];
    // Bones.
    let bones: Vec<(usize, usize)> = BONES
        .iter()
        .filter_map(|(a, b)| Some((roles.get(*a)?, roles.get(*b)?)))
        .filter(|(a, b)| a != b)
        .collect();
    let len = |f: usize, (a, b): (usize, usize)| {
        let (p, q) = (positions[f * nj + a], positions[f * nj + b]);
        (geom::is_present(p) && geom::is_present(q)).then(|| geom::dist(p, q))
    };
    let medians: Vec<Option<f64>> = bones
        .iter()
        .map(|&bone| {
            let mut v: Vec<f64> = (0..nf).filter_map(|f| len(f, bone)).collect();
            geom::median(&mut v)
        })
        .collect();
    let mut whole = vec![false; nf];
    for f in 0..nf {
        let mut measured = 0;
        let mut off = 0;
        // Per joint: (bones measured, bones off).
        let mut per_joint: Vec<(usize, usize, usize)> = Vec::new();
        for (k, &bone) in bones.iter().enumerate() {
            let (Some(l), Some(m)) = (len(f, bone), medians[k]) else {
                continue;
            };
            measured += 1;
            let bad = (l - m).abs() > (BONE_REL * m).max(BONE_ABS_M);
            off += usize::from(bad);
            for j in [bone.0, bone.1] {
                match per_joint.iter_mut().find(|e| e.0 == j) {
                    Some(e) => {
                        e.1 += 1;
                        e.2 += usize::from(bad);
                    }
                    None => per_joint.push((j, 1, usize::from(bad))),
                }
            }
        }
        if off == 0 {
            continue;
        }
        if 2 * off >= measured {
            whole[f] = true;
        } else {
            for (j, n, bad) in per_joint {
                if bad == n {
                    joint_masked[f * nj + j] = true;
                }
            }
        }
    }
    // Speed spikes, on what the bones left: the previous and next frames (at other times) where the joint is
    // present and not masked.
    for &j in &used {
        let ok = |f: usize| {
            !whole[f] && !joint_masked[f * nj + j] && geom::is_present(positions[f * nj + j])
        };
        let idx: Vec<usize> = (0..nf).filter(|&f| ok(f)).collect();
        let mut spikes = Vec::new();
        for w in idx.windows(3) {
            let (a, f, b) = (w[0], w[1], w[2]);
            let (ta, tf, tb) = (times[a], times[f], times[b]);
            if tf <= ta || tb <= tf {
                continue;
            }
            let (pa, pf, pb) = (
                positions[a * nj + j],
                positions[f * nj + j],
                positions[b * nj + j],
            );
            let (din, dout, dab) = (geom::dist(pa, pf), geom::dist(pf, pb), geom::dist(pa, pb));
            if din / (tf - ta) > SPIKE_SPEED_M_S
                && dout / (tb - tf) > SPIKE_SPEED_M_S
                && dab < 0.5 * din.min(dout)
            {
                spikes.push(f);
            }
        }
        for f in spikes {
            joint_masked[f * nj + j] = true;
        }
    }
    // Left/right swaps of the feet: both feet each land where the other was, and back within SWAP_MAX_S.
    let feet = [
        roles.get(Role::LeftToe).or(roles.get(Role::LeftAnkle)),
        roles.get(Role::RightToe).or(roles.get(Role::RightAnkle)),
    ];
    if let [Some(l), Some(r)] = feet {
        let ok = |f: usize, j: usize| {
            !whole[f] && !joint_masked[f * nj + j] && geom::is_present(positions[f * nj + j])
        };
        let idx: Vec<usize> = (0..nf).filter(|&f| ok(f, l) && ok(f, r)).collect();
        let swapped = |a: usize, b: usize| {
            let p = |f: usize, j: usize| positions[f * nj + j];
            let sep = geom::dist(p(a, l), p(a, r));
            let straight = geom::dist(p(a, l), p(b, l)) + geom::dist(p(a, r), p(b, r));
            let crossed = geom::dist(p(a, l), p(b, r)) + geom::dist(p(a, r), p(b, l));
            sep > SWAP_MIN_SEPARATION_M && crossed < 0.25 * straight
        };
        let mut k = 0;
        while k + 1 < idx.len() {
            if swapped(idx[k], idx[k + 1]) {
                // Find the swap back within SWAP_MAX_S.
                let start = idx[k + 1];
                let mut back = None;
                for m in k + 1..idx.len() - 1 {
                    if times[idx[m + 1]] - times[start] > SWAP_MAX_S {
                        break;
                    }
                    if swapped(idx[m], idx[m + 1]) {
                        back = Some(m + 1);
                        break;
                    }
                }
                if let Some(m) = back {
                    for &f in &idx[k + 1..m] {
                        for leg in [
                            [Role::LeftKnee, Role::LeftAnkle, Role::LeftToe],
                            [Role::RightKnee, Role::RightAnkle, Role::RightToe],
                        ] {
                            for j in leg.iter().filter_map(|r| roles.get(*r)) {
                                joint_masked[f * nj + j] = true;
                            }
                        }
                    }
                    k = m;
                    continue;
                }
            }
            k += 1;
        }
    }
    // Apply the masks.
    for f in 0..nf {
        if whole[f] {
            if (0..nj).any(|j| geom::is_present(positions[f * nj + j])) {
                glitches.masked_frames.push(f);
            }
            for j in 0..nj {
                mask(positions, tracking, f * nj + j);
            }
            continue;
        }
        let mut n = 0;
        for j in 0..nj {
            if joint_masked[f * nj + j] && geom::is_present(positions[f * nj + j]) {
                mask(positions, tracking, f * nj + j);
                n += 1;
            }
        }
        if n > 0 {
            glitches.masked_joint_frames.push(f);
            glitches.masked_joint_counts.push(n);
            glitches.masked_joints += n;
        }
    }
    // Breaks: every detection joint present in both frames moved more than BREAK_M, and faster than a body.
    let mut prev: Option<usize> = None;
    for f in 0..nf {
        let here: Vec<usize> = used
            .iter()
            .copied()
            .filter(|&j| geom::is_present(positions[f * nj + j]))
            .collect();
        if here.len() < 3 {
            continue;
        }
        if let Some(p) = prev {
            let common: Vec<f64> = here
                .iter()
                .filter(|&&j| geom::is_present(positions[p * nj + j]))
                .map(|&j| geom::dist(positions[p * nj + j], positions[f * nj + j]))
                .collect();
            let least = common.iter().copied().fold(f64::INFINITY, f64::min);
            let allowed = BREAK_M.max(BODY_SPEED_M_S * (times[f] - times[p]));
            if common.len() >= 3 && least > allowed {
                glitches.breaks.push(Break {
                    frame: f,
                    kind: BreakKind::Jump { metres: least },
                });
            }
        }
        prev = Some(f);
    }
}

/// Whether the body moved as one from frame `f - 1` to frame `f` (both holding at least three of the detection
/// joints `used`): every joint's step within [`SHORT_RIGID_SPREAD_M`] of the per-axis median step. Only
/// adjacent frames: across frames without the body each joint's step carries its own motion over the gap.
fn same_body_at(positions: &[Vec3], nj: usize, used: &[usize], f: usize) -> bool {
    if f == 0 {
        return false;
    }
    let steps: Vec<Vec3> = used
        .iter()
        .filter(|&&j| {
            geom::is_present(positions[(f - 1) * nj + j]) && geom::is_present(positions[f * nj + j])
        })
        .map(|&j| geom::sub(positions[f * nj + j], positions[(f - 1) * nj + j]))
        .collect();
    if steps.len() < 3 {
        return false;
    }
    let median = geom::median_point(&steps);
    steps
        .iter()
        .all(|s| geom::dist(*s, median) <= SHORT_RIGID_SPREAD_M)
}

/// Leg length of frame `f` (hip-knee-ankle, the mean of the sides present), file units.
fn frame_leg(positions: &[Vec3], nj: usize, f: usize, roles: &RoleMap) -> Option<f64> {
    let p = |r: Role| {
        roles
            .get(r)
            .map(|j| positions[f * nj + j])
            .filter(|v| geom::is_present(*v))
    };
    let mut sum = 0.0;
    let mut n = 0.0;
    for (h, k, a) in [
        (Role::LeftHip, Role::LeftKnee, Role::LeftAnkle),
        (Role::RightHip, Role::RightKnee, Role::RightAnkle),
    ] {
        if let (Some(h), Some(k), Some(a)) = (p(h), p(k), p(a)) {
            sum += geom::dist(h, k) + geom::dist(k, a);
            n += 1.0;
        }
    }
    (n > 0.0).then(|| sum / n)
}

/// How far a frame's leg may be from the take's before the frame is taken to be in other units (a leg bends
/// and Kinect's inferred joints wander, but hip-knee-ankle stays within tens of percent of its median; rows in
/// mm beside rows in m are x1000 off).
pub const MAX_LEG_RATIO: f64 = 5.0;

/// Runs of frames whose body is a unit factor off the take's (file units, before conversion). The take's
/// own size is the leg length shared by the most frames (within a factor 2), so a take half in metres and half
/// in millimetres is read in the units of its first half, not of a median between them. A run whose size is
/// a ratio of two `allowed` units (within 15 %) is rescaled into the take's and bounded by breaks; frames that
/// are off by anything else are masked as implausible (a scrambled or scaled skeleton).
pub fn unit_runs(
    positions: &mut [Vec3],
    tracking: &mut [Tracking],
    nj: usize,
    roles: &RoleMap,
    allowed: &[super::Units],
    glitches: &mut Glitches,
) {
    let nf = positions.len() / nj.max(1);
    let legs: Vec<Option<f64>> = (0..nf)
        .map(|f| frame_leg(positions, nj, f, roles).filter(|l| *l > 0.0))
        .collect();
    let mut logs: Vec<f64> = legs.iter().flatten().map(|l| l.ln()).collect();
    if logs.is_empty() {
        return;
    }
    logs.sort_by(f64::total_cmp);
    // The densest window of width ln 4 (a factor 2 either side), its median as the take's leg.
    let (mut best, mut best_n, mut k) = (0, 0, 0);
    for i in 0..logs.len() {
        while logs[i] - logs[k] > 4f64.ln() {
            k += 1;
        }
        if i + 1 - k > best_n {
            best_n = i + 1 - k;
            best = k;
        }
    }
    let reference = logs[best + best_n / 2].exp();
    let odd = |l: f64| l > MAX_LEG_RATIO * reference || l * MAX_LEG_RATIO < reference;
    let mut f = 0;
    let mut out_of_units: Vec<(usize, usize, f64)> = Vec::new();
    while f < nf {
        let Some(l) = legs[f].filter(|l| odd(*l)) else {
            f += 1;
            continue;
        };
        // The run: consecutive frames that are odd or unmeasured, ending at the last odd one.
        let start = f;
        let mut end = f;
        let mut ratios = vec![l / reference];
        let mut g = f + 1;
        while g < nf {
            match legs[g] {
                Some(l) if odd(l) => {
                    ratios.push(l / reference);
                    end = g;
                }
                Some(_) => break,
                None => {}
            }
            g += 1;
        }
        let ratio = geom::median(&mut ratios).unwrap_or(1.0);
        // Unit pairs: file rows in unit a where the take is in unit b are x (b/a)... x metres(b)/metres(a).
        let factor = allowed
            .iter()
            .flat_map(|a| allowed.iter().map(move |b| a.metres() / b.metres()))
            .filter(|r| (*r - 1.0).abs() > 0.5)
            .find(|r| (ratio / r - 1.0).abs() < 0.15);
        match factor {
            Some(r) if end > start => out_of_units.push((start, end, r)),
            _ => {
                for h in start..=end {
                    if legs[h].is_some_and(odd) {
                        glitches.masked_frames.push(h);
                        for j in 0..nj {
                            mask(positions, tracking, h * nj + j);
                        }
                    }
                }
            }
        }
        f = end + 1;
    }
    for (start, end, r) in out_of_units {
        for p in &mut positions[start * nj..(end + 1) * nj] {
            if geom::is_present(*p) {
                *p = geom::scale(*p, 1.0 / r);
            }
        }
        // Round the shown factor: x0.001, x25.4.
        let shown = (1.0 / r * 1e6).round() / 1e6;
        glitches.rescaled.push((start, end, shown));
        glitches.breaks.push(Break {
            frame: start,
            kind: BreakKind::Units {
                factor: shown,
                last_frame: end,
            },
        });
        if end + 1 < nf {
            glitches.breaks.push(Break {
                frame: end + 1,
                kind: BreakKind::UnitsEnd,
            });
        }
    }
    // A run at frame 0 starts the take: no break there (the stretch starts anyway).
    glitches.breaks.retain(|b| b.frame > 0);
}

/// Merge breaks found by [`unit_runs`] and [`check`], then mask stretches shorter than [`MIN_STRETCH_S`] or
/// without both feet (except the same body's short stretches that [`SHORT_STRETCH_S`] keeps), merging each into
/// a neighbour. Returns Err(message) when no stretch is usable.
pub fn settle_stretches(
    positions: &mut [Vec3],
    tracking: &mut [Tracking],
    nj: usize,
    times: &[f64],
    roles: &RoleMap,
    glitches: &mut Glitches,
) -> std::result::Result<(), String> {
    glitches.breaks.sort_by_key(|b| b.frame);
    glitches.breaks.dedup_by_key(|b| b.frame);
    if glitches.breaks.is_empty() {
        return Ok(());
    }
    let nf = times.len();
    let feet = [
        [Role::LeftToe, Role::LeftAnkle],
        [Role::RightToe, Role::RightAnkle],
    ];
    let dt = {
        let mut d: Vec<f64> = times
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect();
        geom::median(&mut d).unwrap_or(1.0 / super::DEFAULT_FPS)
    };
    let lasts = |r: &std::ops::Range<usize>, positions: &[Vec3], least_s: f64| {
        let with_feet: Vec<usize> = r
            .clone()
            .filter(|&f| {
                feet.iter().all(|side| {
                    side.iter()
                        .filter_map(|ro| roles.get(*ro))
                        .any(|j| geom::is_present(positions[f * nj + j]))
                })
            })
            .collect();
        match (with_feet.first(), with_feet.last()) {
            (Some(&a), Some(&b)) => times[b] - times[a] + dt >= least_s - 1e-9,
            _ => false,
        }
    };
    let stretches = glitches.stretches(nf);
    let long: Vec<bool> = stretches
        .iter()
        .map(|r| lasts(r, positions, MIN_STRETCH_S))
        .collect();
    // A short stretch joined to a long one by the same body moved (SHORT_STRETCH_S). Only a jump: a run of rows
    // in other units is bounded by breaks where nothing moved once it is rescaled, and a short one stays masked
    // as before.
    let used = present_roles(roles);
    let moved_at = |f: usize| {
        glitches
            .breaks
            .iter()
            .any(|b| b.frame == f && matches!(b.kind, BreakKind::Jump { .. }))
            && same_body_at(positions, nj, &used, f)
    };
    let ok: Vec<bool> = (0..stretches.len())
        .map(|i| {
            long[i]
                || (lasts(&stretches[i], positions, SHORT_STRETCH_S)
                    && ((i > 0 && long[i - 1] && moved_at(stretches[i].start))
                        || (i + 1 < stretches.len()
                            && long[i + 1]
                            && moved_at(stretches[i + 1].start))))
        })
        .collect();
    if !ok.iter().any(|v| *v) {
        let longest = stretches
            .iter()
            .map(|r| times[r.end - 1] - times[r.start] + dt)
            .fold(0.0, f64::max);
        let at: Vec<String> = glitches
            .breaks
            .iter()
            .map(|b| b.frame.to_string())
            .collect();
        let breaks = if at.len() == 1 {
            format!("a track break at frame {}", at[0])
        } else {
            format!("track breaks at frames {}", at.join(", "))
        };
        return Err(format!(
            "nothing usable is left: the take has {breaks} and no stretch between breaks lasts {MIN_STRETCH_S} s with both feet tracked (longest {longest:.2} s)"
        ));
    }
    // Mask unusable stretches; each joins the usable stretch before it (leading ones the first usable one), so
    // the breaks left are the starts of the usable stretches after the first.
    for (i, r) in stretches.iter().enumerate() {
        if ok[i] {
            continue;
        }
        glitches
            .short_stretches
            .push((r.start, r.end.saturating_sub(1)));
        for f in r.clone() {
            if (0..nj).any(|j| geom::is_present(positions[f * nj + j])) {
                glitches.masked_frames.push(f);
            }
            if let Some(k) = glitches.masked_joint_frames.iter().position(|g| *g == f) {
                glitches.masked_joint_frames.remove(k);
                glitches.masked_joints -= glitches.masked_joint_counts.remove(k);
            }
            for j in 0..nj {
                mask(positions, tracking, f * nj + j);
            }
        }
    }
    glitches.masked_frames.sort_unstable();
    glitches.masked_frames.dedup();

    let first_ok = ok.iter().position(|v| *v).unwrap_or(0);
    let keep: Vec<usize> = (first_ok + 1..stretches.len())
        .filter(|&i| ok[i])
        .map(|i| stretches[i].start)
        .collect();
    glitches.breaks.retain(|b| keep.contains(&b.frame));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_summary() {
        assert_eq!(ranges(&[104]), "104");
        assert_eq!(ranges(&[7, 8, 9, 20]), "7-9, 20");
        let g = Glitches {
            masked_frames: vec![104],
            breaks: vec![Break {
                frame: 105,
                kind: BreakKind::Jump { metres: 2.0 },
            }],
            ..Default::default()
        };
        assert_eq!(
            g.summary().unwrap(),
            "1 implausible frame masked (104); track break at frame 105"
        );
        assert_eq!(g.stretches(200), vec![0..105, 105..200]);
        assert!(Glitches::default().summary().is_none());
    }
}
