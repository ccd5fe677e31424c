//! The adaptive bilateral filter of Luo & Liu 2016 (METHOD.md section 1), a robust variant, and none.
//!
//! Each joint's trajectory is filtered on its own over a window of R = 3 samples each side:
//!
//! ```text
//! bf(i) = sum_t w_t G_st(dt(t,i)) G_sd(|p_t - p_i|) p_t / sum_t w_t G_st(dt(t,i)) G_sd(|p_t - p_i|)
//! ```
//!
//! `dt(t,i)` is the time between the samples in units of the take's median step (so an irregular take is
//! weighed by real time, see `sampling`), `w_t` is 1 for tracked, [`FilterSettings::inferred_weight`] for
//! inferred and 0 for missing neighbours: missing joints never feed their neighbours, inferred ones only a
//! little, and a missing centre stays missing. The Gaussians' 1/(2 pi s^2) factors cancel in the ratio.
//!
//! ## `abf-paper`: the paper, read literally where it is defined
//! * sigma_n = the smallest per-joint whole-take standard deviation (3D); sigma_d = 2 sigma_n.
//! * sigma_u, which the paper leaves undefined ("a local statistic of the coordinate differences", after Chen
//!   2005), is read as the local mean step length |p(t) - p(t-1)| of the joint over the window. That makes U a
//!   similarity relative to how fast the joint is moving right there.
//! * U(i,j,r) = mean over t in {i-r, i+r} of exp(-|p_t - p_i|^2 / (2 sigma_u^2)), r = 1..3;
//!   sigma_s^2 = variance of {U(i,j,r)} over all joints and r at frame i; sigma_t = 2 sigma_s, in frames.
//!   As METHOD.md warns, sigma_t is then below one frame, and 0 where the window is smooth: the filter does
//!   least where the data is smoothest. We keep that behaviour on purpose in this mode (floored at 1e-6 to
//!   avoid 0/0) so it can be measured against the robust mode.
//!
//! ## `abf`: robust
//! * Per-joint 3D noise from the median absolute deviation of second differences (1.4826 MAD / sqrt 6 per
//!   axis, combined in quadrature; floored at 1 mm): motion has smooth second differences, noise does not, so
//!   walking no longer inflates the estimate as a whole-take standard deviation does.
//! * sigma_d = 2 sigma_n,j, per joint (feet are noisier than hips).
//! * sigma_t is remapped instead of collapsing: s = mean_r U(i,j,r) with sigma_u = 2 sigma_n,j is near 1 when
//!   the joint only jitters and near 0 when it really moves, and sigma_t = 0.5 + (R - 0.5) s frames. Still feet
//!   get the widest window, fast ones a narrow one, so foot strikes keep their edges.

use crate::geom::{self, Vec3};
use crate::signal::sampling::Samples;
use crate::take::Tracking;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FilterKind {
    None,
    AbfPaper,
    #[default]
    Abf,
}

impl FilterKind {
    pub fn name(self) -> &'static str {
        match self {
            FilterKind::None => "none",
            FilterKind::AbfPaper => "abf-paper",
            FilterKind::Abf => "abf",
        }
    }
    pub fn from_name(s: &str) -> Option<FilterKind> {
        [FilterKind::None, FilterKind::AbfPaper, FilterKind::Abf]
            .into_iter()
            .find(|k| k.name() == s)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterSettings {
    pub kind: FilterKind,
    /// Window radius in samples (the paper's R = 3).
    pub radius: usize,
    /// Weight of an inferred neighbour relative to a tracked one.
    pub inferred_weight: f64,
}

impl Default for FilterSettings {
    fn default() -> Self {
        FilterSettings {
            kind: FilterKind::Abf,
            radius: 3,
            inferred_weight: 0.3,
        }
    }
}

/// One bilateral average: `neighbours` are (time distance in frames, position, weight) and include the centre.
pub fn bilateral(
    center: Vec3,
    neighbours: &[(f64, Vec3, f64)],
    sigma_t: f64,
    sigma_d: f64,
) -> Vec3 {
    // Accumulate offsets from the centre: a constant trajectory comes back bit for bit, and large world
    // coordinates lose no precision.
    let mut acc = [0.0; 3];
    let mut wsum = 0.0;
    for &(dt, p, w) in neighbours {
        let d = geom::sub(p, center);
        // One exp per neighbour (the two Gaussians multiply into one), in f32: a weight needs no more than
        // ~1e-7 relative precision, and libm's f64 exp was a tenth of `detect` (docs/benchmarks.md).
        let e =
            -(dt * dt) / (2.0 * sigma_t * sigma_t) - geom::dot(d, d) / (2.0 * sigma_d * sigma_d);
        let g = w * geom::exp_neg(e as f32) as f64;
        acc = geom::add(acc, geom::scale(d, g));
        wsum += g;
    }
    if wsum > 0.0 && wsum.is_finite() {
        geom::add(center, geom::scale(acc, 1.0 / wsum))
    } else {
        center
    }
}

/// Robust per-joint 3D noise level (metres): per axis 1.4826 MAD of second differences / sqrt(6), combined as
/// sqrt(sum of squares) so it compares directly with 3D distances (Kinect noise is mostly along depth, so a
/// per-axis average would understate it).
/// Uses consecutive samples where the joint is present; None with fewer than 5 such triples.
pub fn noise_sigma(s: &Samples, j: usize) -> Option<f64> {
    noise_sigma_in(s, j, 0..s.len())
}

/// [`noise_sigma`] over the samples `range` only.
pub fn noise_sigma_in(s: &Samples, j: usize, range: std::ops::Range<usize>) -> Option<f64> {
    let mut per_axis = [Vec::new(), Vec::new(), Vec::new()];
    let end = range.end.min(s.len());
    for i in range.start + 1..end.saturating_sub(1) {
        let (a, b, c) = (s.pos(i - 1, j), s.pos(i, j), s.pos(i + 1, j));
        if geom::is_present(a) && geom::is_present(b) && geom::is_present(c) {
            for k in 0..3 {
                per_axis[k].push(a[k] - 2.0 * b[k] + c[k]);
            }
        }
    }
    if per_axis[0].len() < 5 {
        return None;
    }
    let mut ss = 0.0;
    for v in &per_axis {
        let m = geom::mad_sigma(v)? / 6f64.sqrt();
        ss += m * m;
    }
    Some(ss.sqrt())
}

/// Whole-take 3D standard deviation of a joint (sqrt of the covariance trace), the paper's block statistic.
fn whole_take_std(s: &Samples, j: usize) -> Option<f64> {
    let pts: Vec<Vec3> = (0..s.len())
        .map(|i| s.pos(i, j))
        .filter(|p| geom::is_present(*p))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mean = geom::scale(pts.iter().fold([0.0; 3], |a, p| geom::add(a, *p)), 1.0 / n);
    let var = pts.iter().map(|p| geom::dist2(*p, mean)).sum::<f64>() / (n - 1.0);
    Some(var.sqrt())
}

fn weight(st: Tracking, inferred: f64) -> f64 {
    match st {
        Tracking::Tracked => 1.0,
        Tracking::Inferred => inferred,
        Tracking::Missing => 0.0,
    }
}

/// Filter every joint of the samples. Output has the same shape; missing stays missing (NaN).
pub fn denoise(s: &Samples, settings: &FilterSettings) -> Vec<Vec3> {
    denoise_joints(s, settings, None)
}

/// [`denoise`] for the joints in `only` (others are copied unfiltered). Detection needs 9 of a Kinect
/// skeleton's 20-32 joints; the abf-paper mode still computes its per-frame sigma_t from every joint, as the
/// paper defines it.
pub fn denoise_joints(s: &Samples, settings: &FilterSettings, only: Option<&[usize]>) -> Vec<Vec3> {
    denoise_joints_with(s, settings, only, None)
}

/// [`denoise_joints`], with the robust mode's per-joint noise levels taken from `noise` where it holds one
/// (indexed by joint): a stretch between track breaks filters with the noise measured over every stretch of
/// its body (`pipeline::pooled_body`).
pub fn denoise_joints_with(
    s: &Samples,
    settings: &FilterSettings,
    only: Option<&[usize]>,
    noise: Option<&[Option<f64>]>,
) -> Vec<Vec3> {
    let nj = s.n_joints;
    let n = s.len();
    let mut out = s.positions.clone();
    if settings.kind == FilterKind::None || n < 2 {
        return out;
    }
    let r = settings.radius.max(1);
    let mdt = s.median_dt().max(1e-9);
    let present =
        |i: usize, j: usize| s.state(i, j) != Tracking::Missing && geom::is_present(s.pos(i, j));

    let joints: Vec<usize> = match only {
        Some(js) => js.iter().copied().filter(|j| *j < nj).collect(),
        None => (0..nj).collect(),
    };

    // sigma_d per joint, and the paper's per-frame sigma_t (shared by all joints). The robust mode's per-joint
    // noise (a median and a MAD of every second difference, the filter's costliest statistic) is computed in
    // `filter_joint`, so on long takes it runs on the two threads with the joints it is for.
    let paper_sigma: Option<f64> = match settings.kind {
        FilterKind::AbfPaper => {
            let sn = (0..nj)
                .filter_map(|j| whole_take_std(s, j))
                .filter(|v| *v > 0.0)
                .fold(f64::INFINITY, f64::min);
            Some(if sn.is_finite() { sn } else { 1e-3 })
        }
        _ => None,
    };
    // (sigma_d, sigma_n) of joint j.
    let sigmas = |j: usize| -> (f64, f64) {
        let sn = match paper_sigma {
            Some(sn) => sn,
            None => noise
                .and_then(|v| v.get(j).copied().flatten())
                .or_else(|| noise_sigma(s, j))
                .unwrap_or(0.01)
                .max(0.001),
        };
        (2.0 * sn, sn)
    };

    // U(i,j,r) for r = 1..R; NaN where a boundary sample is absent on both sides.
    let similarity = |i: usize, j: usize, rr: usize, sigma_u: f64| -> f64 {
        let c = s.pos(i, j);
        let mut acc = 0.0;
        let mut k = 0.0;
        for t in [i.checked_sub(rr), (i + rr < n).then_some(i + rr)]
            .into_iter()
            .flatten()
        {
            if present(t, j) {
                acc += geom::exp_neg(
                    (-geom::dist2(s.pos(t, j), c) / (2.0 * sigma_u * sigma_u)) as f32,
                ) as f64;
                k += 1.0;
            }
        }
        if k > 0.0 {
            acc / k
        } else {
            f64::NAN
        }
    };
    let local_step = |i: usize, j: usize| -> f64 {
        let lo = i.saturating_sub(r).max(1);
        let hi = (i + r).min(n - 1);
        let mut acc = 0.0;
        let mut k = 0.0;
        for t in lo..=hi {
            if present(t, j) && present(t - 1, j) {
                acc += geom::dist(s.pos(t, j), s.pos(t - 1, j));
                k += 1.0;
            }
        }
        if k > 0.0 {
            (acc / k).max(1e-6)
        } else {
            1e-6
        }
    };

    let mut paper_sigma_t = vec![0.0; n];
    if settings.kind == FilterKind::AbfPaper {
        for (i, st) in paper_sigma_t.iter_mut().enumerate() {
            let mut us = Vec::with_capacity(nj * r);
            for j in 0..nj {
                if !present(i, j) {
                    continue;
                }
                let su = local_step(i, j);
                for rr in 1..=r {
                    let u = similarity(i, j, rr, su);
                    if u.is_finite() {
                        us.push(u);
                    }
                }
            }
            let var = if us.len() > 1 {
                let m = us.iter().sum::<f64>() / us.len() as f64;
                us.iter().map(|u| (u - m) * (u - m)).sum::<f64>() / us.len() as f64
            } else {
                0.0
            };
            *st = (2.0 * var.sqrt()).max(1e-6);
        }
    }

    // One joint's filtered trajectory: the arithmetic of `bilateral` and of `similarity` above, operation for
    // operation (test `restructured_filter_is_bit_identical` holds it to the old loop, bit for bit), laid out
    // for speed: the joint's samples, presence and weights gathered once, each neighbour's offset and squared
    // distance computed once for both the similarity and the bilateral weight, and the Gaussians'
    // denominators once per joint or sample. Half the instructions of the loop it replaced.
    let filter_joint = |j: usize| -> Vec<Vec3> {
        let col: Vec<Vec3> = (0..n).map(|i| s.pos(i, j)).collect();
        let pres: Vec<bool> = (0..n).map(|i| present(i, j)).collect();
        let wts: Vec<f64> = (0..n)
            .map(|i| weight(s.state(i, j), settings.inferred_weight))
            .collect();
        let mut out = col.clone();
        let (sigma_d, sigma_n) = sigmas(j);
        let den_d = 2.0 * sigma_d * sigma_d;
        let su = 2.0 * sigma_n;
        let den_u = 2.0 * su * su;
        let mut off = vec![[0.0; 3]; 2 * r + 1];
        let mut dd = vec![0.0; 2 * r + 1];
        for i in 0..n {
            if !pres[i] {
                continue;
            }
            let c = col[i];
            let lo = i.saturating_sub(r);
            let hi = (i + r).min(n - 1);
            for t in lo..=hi {
                if pres[t] {
                    let d = geom::sub(col[t], c);
                    off[t - lo] = d;
                    dd[t - lo] = geom::dot(d, d);
                }
            }
            let sigma_t = match settings.kind {
                FilterKind::AbfPaper => paper_sigma_t[i],
                _ => {
                    let mut acc = 0.0;
                    let mut k = 0.0;
                    for rr in 1..=r {
                        // similarity(i, j, rr, su): its neighbours i - rr and i + rr lie in lo..=hi.
                        let mut a = 0.0;
                        let mut m = 0.0;
                        for t in [i.checked_sub(rr), (i + rr < n).then_some(i + rr)]
                            .into_iter()
                            .flatten()
                        {
                            if pres[t] {
                                a += geom::exp_neg((-dd[t - lo] / den_u) as f32) as f64;
                                m += 1.0;
                            }
                        }
                        let u = if m > 0.0 { a / m } else { f64::NAN };
                        if u.is_finite() {
                            acc += u;
                            k += 1.0;
                        }
                    }
                    let sim = if k > 0.0 { acc / k } else { 0.0 };
                    0.5 + (r as f64 - 0.5) * sim
                }
            };
            // bilateral(c, neighbours, sigma_t, sigma_d), neighbours in time order, the centre weighing 1.
            let den_t = 2.0 * sigma_t * sigma_t;
            let mut acc = [0.0; 3];
            let mut wsum = 0.0;
            for t in lo..=hi {
                if !pres[t] {
                    continue;
                }
                let w = if t == i { 1.0 } else { wts[t] };
                let dt = (s.times[t] - s.times[i]) / mdt;
                let e = -(dt * dt) / den_t - dd[t - lo] / den_d;
                let g = w * geom::exp_neg(e as f32) as f64;
                acc = geom::add(acc, geom::scale(off[t - lo], g));
                wsum += g;
            }
            out[i] = if wsum > 0.0 && wsum.is_finite() {
                geom::add(c, geom::scale(acc, 1.0 / wsum))
            } else {
                c
            };
        }
        out
    };
    // Joints are independent: long takes use a second thread for half of them.
    let cols: Vec<(usize, Vec<Vec3>)> = if n * joints.len() < 50_000 || !crate::par::parallel() {
        joints.iter().map(|&j| (j, filter_joint(j))).collect()
    } else {
        let (a, b) = joints.split_at(joints.len() / 2);
        std::thread::scope(|sc| {
            let h = sc.spawn(|| b.iter().map(|&j| (j, filter_joint(j))).collect::<Vec<_>>());
            let mut v: Vec<(usize, Vec<Vec3>)> = a.iter().map(|&j| (j, filter_joint(j))).collect();
            // A panic in the helper thread would be a bug; fall back to computing its joints here.
            match h.join() {
                Ok(rest) => v.extend(rest),
                Err(_) => v.extend(b.iter().map(|&j| (j, filter_joint(j)))),
            }
            v
        })
    };
    for (j, col) in cols {
        for (i, p) in col.into_iter().enumerate() {
            out[i * nj + j] = p;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `denoise_joints` as it was before its inner loop was restructured (docs/benchmarks.md), kept verbatim as
    /// the oracle the restructured loop must match bit for bit.
    /// Detection needs 9 of a Kinect
    /// skeleton's 20-32 joints; the abf-paper mode still computes its per-frame sigma_t from every joint, as the
    /// paper defines it.
    fn denoise_joints_reference(
        s: &Samples,
        settings: &FilterSettings,
        only: Option<&[usize]>,
    ) -> Vec<Vec3> {
        let nj = s.n_joints;
        let n = s.len();
        let mut out = s.positions.clone();
        if settings.kind == FilterKind::None || n < 2 {
            return out;
        }
        let r = settings.radius.max(1);
        let mdt = s.median_dt().max(1e-9);
        let present = |i: usize, j: usize| {
            s.state(i, j) != Tracking::Missing && geom::is_present(s.pos(i, j))
        };

        let joints: Vec<usize> = match only {
            Some(js) => js.iter().copied().filter(|j| *j < nj).collect(),
            None => (0..nj).collect(),
        };
        let mut wanted = vec![false; nj];
        for &j in &joints {
            wanted[j] = true;
        }

        // sigma_d per joint, and the paper's per-frame sigma_t (shared by all joints).
        let (sigma_d, sigma_n): (Vec<f64>, Vec<f64>) = match settings.kind {
            FilterKind::AbfPaper => {
                let sn = (0..nj)
                    .filter_map(|j| whole_take_std(s, j))
                    .filter(|v| *v > 0.0)
                    .fold(f64::INFINITY, f64::min);
                let sn = if sn.is_finite() { sn } else { 1e-3 };
                (vec![2.0 * sn; nj], vec![sn; nj])
            }
            _ => {
                // Per joint, and only for the joints filtered: each is a median and a MAD of every second
                // difference, and detection filters 9 of a Kinect skeleton's 20-32 joints (the unused values are
                // never read).
                let sn: Vec<f64> = (0..nj)
                    .map(|j| match wanted[j] {
                        true => noise_sigma(s, j).unwrap_or(0.01).max(0.001),
                        false => f64::NAN,
                    })
                    .collect();
                (sn.iter().map(|v| 2.0 * v).collect(), sn)
            }
        };

        // U(i,j,r) for r = 1..R; NaN where a boundary sample is absent on both sides.
        let similarity = |i: usize, j: usize, rr: usize, sigma_u: f64| -> f64 {
            let c = s.pos(i, j);
            let mut acc = 0.0;
            let mut k = 0.0;
            for t in [i.checked_sub(rr), (i + rr < n).then_some(i + rr)]
                .into_iter()
                .flatten()
            {
                if present(t, j) {
                    acc += geom::exp_neg(
                        (-geom::dist2(s.pos(t, j), c) / (2.0 * sigma_u * sigma_u)) as f32,
                    ) as f64;
                    k += 1.0;
                }
            }
            if k > 0.0 {
                acc / k
            } else {
                f64::NAN
            }
        };
        let local_step = |i: usize, j: usize| -> f64 {
            let lo = i.saturating_sub(r).max(1);
            let hi = (i + r).min(n - 1);
            let mut acc = 0.0;
            let mut k = 0.0;
            for t in lo..=hi {
                if present(t, j) && present(t - 1, j) {
                    acc += geom::dist(s.pos(t, j), s.pos(t - 1, j));
                    k += 1.0;
                }
            }
            if k > 0.0 {
                (acc / k).max(1e-6)
            } else {
                1e-6
            }
        };

        let mut paper_sigma_t = vec![0.0; n];
        if settings.kind == FilterKind::AbfPaper {
            for (i, st) in paper_sigma_t.iter_mut().enumerate() {
                let mut us = Vec::with_capacity(nj * r);
                for j in 0..nj {
                    if !present(i, j) {
                        continue;
                    }
                    let su = local_step(i, j);
                    for rr in 1..=r {
                        let u = similarity(i, j, rr, su);
                        if u.is_finite() {
                            us.push(u);
                        }
                    }
                }
                let var = if us.len() > 1 {
                    let m = us.iter().sum::<f64>() / us.len() as f64;
                    us.iter().map(|u| (u - m) * (u - m)).sum::<f64>() / us.len() as f64
                } else {
                    0.0
                };
                *st = (2.0 * var.sqrt()).max(1e-6);
            }
        }

        // One joint's filtered trajectory.
        let filter_joint = |j: usize| -> Vec<Vec3> {
            let mut col: Vec<Vec3> = (0..n).map(|i| s.pos(i, j)).collect();
            let mut nb: Vec<(f64, Vec3, f64)> = Vec::with_capacity(2 * r + 1);
            for i in 0..n {
                if !present(i, j) {
                    continue;
                }
                let sigma_t = match settings.kind {
                    FilterKind::AbfPaper => paper_sigma_t[i],
                    _ => {
                        let su = 2.0 * sigma_n[j];
                        let mut acc = 0.0;
                        let mut k = 0.0;
                        for rr in 1..=r {
                            let u = similarity(i, j, rr, su);
                            if u.is_finite() {
                                acc += u;
                                k += 1.0;
                            }
                        }
                        let sim = if k > 0.0 { acc / k } else { 0.0 };
                        0.5 + (r as f64 - 0.5) * sim
                    }
                };
                nb.clear();
                for t in i.saturating_sub(r)..=(i + r).min(n - 1) {
                    if !present(t, j) {
                        continue;
                    }
                    let w = if t == i {
                        1.0
                    } else {
                        weight(s.state(t, j), settings.inferred_weight)
                    };
                    nb.push(((s.times[t] - s.times[i]) / mdt, s.pos(t, j), w));
                }
                col[i] = bilateral(s.pos(i, j), &nb, sigma_t, sigma_d[j]);
            }
            col
        };
        // Joints are independent: long takes use a second thread for half of them.
        let cols: Vec<(usize, Vec<Vec3>)> = if n * joints.len() < 50_000 {
            joints.iter().map(|&j| (j, filter_joint(j))).collect()
        } else {
            let (a, b) = joints.split_at(joints.len() / 2);
            std::thread::scope(|sc| {
                let h = sc.spawn(|| b.iter().map(|&j| (j, filter_joint(j))).collect::<Vec<_>>());
                let mut v: Vec<(usize, Vec<Vec3>)> =
                    a.iter().map(|&j| (j, filter_joint(j))).collect();
                // A panic in the helper thread would be a bug; fall back to computing its joints here.
                match h.join() {
                    Ok(rest) => v.extend(rest),
                    Err(_) => v.extend(b.iter().map(|&j| (j, filter_joint(j)))),
                }
                v
            })
        };
        for (j, col) in cols {
            for (i, p) in col.into_iter().enumerate() {
                out[i * nj + j] = p;
            }
        }
        out
    }

    #[test]
    fn restructured_filter_is_bit_identical() {
        // Noisy walking-like trajectories with missing and inferred joints, repeated poses and irregular steps.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut uni = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..12 {
            let (n, nj) = (50 + 300 * case, 1 + case % 5);
            let mut t = 0.0;
            let mut s = Samples {
                n_joints: nj,
                times: Vec::new(),
                positions: Vec::new(),
                tracking: Vec::new(),
                frame_to_sample: (0..n).collect(),
                repeated_times: 0,
                repeated_poses: 0,
            };
            for i in 0..n {
                t += [1.0 / 30.0, 0.003, 0.07, 1.0 / 30.0][(uni() * 4.0) as usize % 4];
                s.times.push(t);
                for j in 0..nj {
                    let base = [(i as f64 * 0.05 + j as f64).sin(), 0.1 * j as f64, 2.0];
                    let r = uni();
                    let (p, st) = if r < 0.05 {
                        ([f64::NAN; 3], Tracking::Missing)
                    } else {
                        let p = geom::add(base, [0.01 * uni(), 0.01 * uni(), 0.03 * uni()]);
                        (
                            p,
                            if r < 0.15 {
                                Tracking::Inferred
                            } else {
                                Tracking::Tracked
                            },
                        )
                    };
                    s.positions.push(p);
                    s.tracking.push(st);
                }
            }
            for kind in [FilterKind::Abf, FilterKind::AbfPaper, FilterKind::None] {
                for radius in [1, 3, 5] {
                    let set = FilterSettings {
                        kind,
                        radius,
                        inferred_weight: 0.3,
                    };
                    let only: Vec<usize> = (0..nj).step_by(2).collect();
                    for o in [None, Some(&only[..])] {
                        let (a, b) = (
                            denoise_joints(&s, &set, o),
                            denoise_joints_reference(&s, &set, o),
                        );
                        for (k, (p, q)) in a.iter().zip(&b).enumerate() {
                            assert!(
                                p.iter().zip(q).all(|(x, y)| x.to_bits() == y.to_bits()),
                                "case {case} {kind:?} r {radius} value {k}: {p:?} vs {q:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    fn samples(xs: &[f64]) -> Samples {
        Samples {
            n_joints: 1,
            times: (0..xs.len()).map(|i| i as f64 / 30.0).collect(),
            positions: xs.iter().map(|x| [*x, 0.0, 0.0]).collect(),
            tracking: vec![Tracking::Tracked; xs.len()],
            frame_to_sample: (0..xs.len()).collect(),
            repeated_times: 0,
            repeated_poses: 0,
        }
    }

    /// Golden value computed by hand. Centre 0 with neighbours at -1 and +1 frame, positions 0.0, 0.3, 0.1 m;
    /// sigma_t = 1 frame, sigma_d = 0.2 m:
    /// w(0)  = 1
    /// w(+1) = exp(-1/2) * exp(-0.09/0.08) = 0.606531 * 0.324652 = 0.196911
    /// w(-1) = exp(-1/2) * exp(-0.01/0.08) = 0.606531 * 0.882497 = 0.535261
    /// bf = (0 + 0.3 * 0.196911 + 0.1 * 0.535261) / (1 + 0.196911 + 0.535261) = 0.112600 / 1.732172 = 0.065005
    #[test]
    fn golden_bilateral_by_hand() {
        let nb = [
            (0.0, [0.0, 0.0, 0.0], 1.0),
            (1.0, [0.3, 0.0, 0.0], 1.0),
            (-1.0, [0.1, 0.0, 0.0], 1.0),
        ];
        let v = bilateral([0.0; 3], &nb, 1.0, 0.2);
        assert!((v[0] - 0.065005).abs() < 1e-6, "{v:?}");
        // A zero-weight (missing) neighbour changes nothing.
        let nb2 = [nb[0], nb[1], nb[2], (2.0, [5.0, 0.0, 0.0], 0.0)];
        assert_eq!(bilateral([0.0; 3], &nb2, 1.0, 0.2), v);
    }

    #[test]
    fn constant_trajectory_unchanged_and_missing_stays_missing() {
        for kind in [FilterKind::Abf, FilterKind::AbfPaper, FilterKind::None] {
            let mut s = samples(&[0.5; 12]);
            s.positions[4] = [f64::NAN; 3];
            s.tracking[4] = Tracking::Missing;
            let out = denoise(
                &s,
                &FilterSettings {
                    kind,
                    ..Default::default()
                },
            );
            for (i, p) in out.iter().enumerate() {
                if i == 4 {
                    assert!(p[0].is_nan());
                } else {
                    assert_eq!(p[0], 0.5, "{kind:?} {i}");
                }
            }
        }
    }

    #[test]
    fn robust_filter_reduces_still_joint_noise() {
        // Gaussian noise, 1 cm per axis, from a fixed xorshift stream (Box-Muller).
        let mut state = 0x2545F4914F6CDD1Du64;
        let mut uni = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut gauss = move || {
            let (u, v) = (uni().max(1e-12), uni());
            (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
        };
        let mut s = samples(&vec![0.0; 300]);
        for p in s.positions.iter_mut() {
            *p = [0.01 * gauss(), 0.01 * gauss(), 2.0 + 0.01 * gauss()];
        }
        let xs: Vec<f64> = s.positions.iter().map(|p| p[0]).collect();
        let out = denoise(&s, &FilterSettings::default());
        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let before = sd(&xs);
        let after = sd(&out.iter().map(|p| p[0]).collect::<Vec<_>>());
        assert!(after < 0.7 * before, "{after} vs {before}");
    }

    #[test]
    fn noise_estimate_ignores_smooth_motion() {
        // A joint moving at 1 m/s with no noise has zero second differences.
        let xs: Vec<f64> = (0..100).map(|i| i as f64 / 30.0).collect();
        assert!(noise_sigma(&samples(&xs), 0).unwrap() < 1e-9);
    }
}
