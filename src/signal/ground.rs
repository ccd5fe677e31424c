//! The floor.
//!
//! From the file when it has one (Kinect's floor clip plane); otherwise estimated from the feet:
//!
//! 1. The skeleton's up direction u: the mean over frames of pelvis minus mid-ankles, normalised. It follows a
//!    tilted sensor (people stand upright, sensors do not).
//! 2. Candidates: per sample, the lower of the two toe joints. One foot lifted for seconds leaves the other one
//!    as the candidate; a jump gives a few high outliers.
//! 3. A robust ridge regression of height h = u.p on the horizontal coordinates, h = c0 + c1 x + c2 y, by
//!    iteratively reweighted least squares with Tukey's biweight (scale = MAD of residuals, at least 1 cm). The
//!    ridge penalty lambda = W (0.25 m)^2 on the slopes pulls the normal toward u when the feet cover a small
//!    area (walking in place: a 20 cm footprint cannot tell a tilt), and vanishes when they cover metres (a
//!    walker approaching the sensor, whose floor tilt is then measured, not assumed).
//! 4. The candidate choice (lower toe) is redone against the current plane in each of 12 iterations.
//! 5. The same fit again with the robust scale annealed ([`ANNEAL_SCALES_M`]: its first iterations use a scale
//!    of at least 32, 16, 8, 4 and 2 cm, then the 12 of step 4), and of the two planes the one with more
//!    candidates within [`CONSENSUS_BAND_M`] of it is kept (the plain one on a tie). Step 3 starts from the
//!    skeleton's up, and the biweight gives no weight to a toe more than 2 robust scales above the current
//!    plane, so where the floor's real tilt lifts one end of a long walk beyond that, the fit locks onto the
//!    other end and never sees it: a Kinect-like copy of a Fukuchi walk (WBDS19, 2.7 m toward the sensor, the
//!    skeleton's up 3.3 degrees off the floor's) kept 80 % of its candidates with 6.5 cm RMS, its toes reading 0
//!    cm over the plane at 4.5 m and 14 cm at 2 m, and its stances went undetected (1.2 cm RMS once annealed).
//!    Annealing, where every candidate first weighs in and the cut then closes on the stance cluster (graduated
//!    non-convexity), fits the whole walk. It is not kept everywhere because the whole walk is not always the
//!    floor: a UCalgary walker who reaches the sensor (sub6 Run3) ends with 16 frames of toes 7-12 cm under the
//!    floor (the depth camera's near range), which the annealed fit tilts toward (the toes of the second before
//!    then read 2-7 cm up) and the plain fit leaves out; the plain plane has more candidates on it (96 against
//!    71 within 2 cm). Measured in docs/evaluation.md, "The floor fit's start".
//!
//! The estimated plane passes through the toe joints at rest, not through the physical floor: a Kinect
//! "FootLeft" joint sits a few centimetres above it, a BVH toe joint about the same. Heights (F1, F2) are
//! relative to that level; where the file's floor clip plane is used they are relative to the real floor.

use crate::geom::{self, Vec3};
use crate::take::{Plane, Role};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundSource {
    File,
    Estimated,
    /// Too few foot samples for a fit: horizontal through the 5th percentile of toe heights.
    Fallback,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Ground {
    pub plane: Plane,
    pub source: GroundSource,
    /// RMS distance of the inlier candidates to the plane (metres); for a file plane, of the stance candidates.
    pub residual_m: f64,
    /// Share of candidates within 2.5 robust scales of the plane.
    pub inlier_fraction: f64,
    pub n_candidates: usize,
    /// Angle between the plane normal and the skeleton's up direction (degrees).
    pub tilt_from_skeleton_deg: f64,
}

/// Scale floors (m) of the annealed fit's first iterations (module docs, step 5). Starting at 16, 32 or 64 cm
/// gives the same physical-track figures; starting at 8 cm leaves a c3d.org copy locked (docs/evaluation.md).
pub const ANNEAL_SCALES_M: [f64; 5] = [0.32, 0.16, 0.08, 0.04, 0.02];

/// A lower-toe candidate within this distance of a plane counts for it when the plain and the annealed fit are
/// compared (m): the width of a stance cluster (the inlier RMS of a good fit is 0.5-2 cm on real takes). 1, 2
/// and 3 cm give the same physical-track figures and keep UCalgary sub6 Run3's plain plane; at 4 cm it ties.
pub const CONSENSUS_BAND_M: f64 = 0.02;

/// Inputs: sample-major positions (missing filled or NaN), joint indices of the roles.
pub struct GroundInput<'a> {
    pub positions: &'a [Vec3],
    pub n_joints: usize,
    pub pelvis: usize,
    pub ankles: [usize; 2],
    pub toes: [usize; 2],
}

impl<'a> GroundInput<'a> {
    pub fn from_roles(
        positions: &'a [Vec3],
        n_joints: usize,
        roles: &crate::take::RoleMap,
    ) -> Option<Self> {
        Some(GroundInput {
            positions,
            n_joints,
            pelvis: roles.get(Role::Pelvis)?,
            ankles: [roles.get(Role::LeftAnkle)?, roles.get(Role::RightAnkle)?],
            toes: [roles.get(Role::LeftToe)?, roles.get(Role::RightToe)?],
        })
    }
    fn n(&self) -> usize {
        self.positions.len() / self.n_joints.max(1)
    }
    fn p(&self, i: usize, j: usize) -> Vec3 {
        self.positions[i * self.n_joints + j]
    }
}

/// The skeleton's mean up direction; +y when it cannot be measured.
pub fn skeleton_up(g: &GroundInput) -> Vec3 {
    let mut acc = [0.0; 3];
    for i in 0..g.n() {
        let (a, b, c) = (g.p(i, g.pelvis), g.p(i, g.ankles[0]), g.p(i, g.ankles[1]));
        if geom::is_present(a) && geom::is_present(b) && geom::is_present(c) {
            acc = geom::add(
                acc,
                geom::normalize(geom::sub(a, geom::scale(geom::add(b, c), 0.5))),
            );
        }
    }
    let u = geom::normalize(acc);
    if geom::norm(u) > 0.5 {
        u
    } else {
        [0.0, 1.0, 0.0]
    }
}

fn tukey(r: f64, c: f64) -> f64 {
    let x = r / c;
    if x.abs() >= 1.0 {
        0.0
    } else {
        let t = 1.0 - x * x;
        t * t
    }
}

/// A toe sample as the floor fit's iterations use it: the point, its regression row (1 and its floor
/// coordinates about the candidates' centroid) and its height along the skeleton's up.
type ToeSample = (Vec3, nalgebra::Vector3<f64>, f64);

/// The lower of a sample's two toes against `pl` (the first on a tie; the one there if the other is absent), with
/// its height: the floor fit's candidate. `at` gives a sample's point.
fn lower_toe<T: Copy>(pl: &Plane, t: [Option<T>; 2], at: impl Fn(&T) -> Vec3) -> Option<(T, f64)> {
    match t {
        [Some(a), Some(b)] => {
            let (ha, hb) = (pl.height(at(&a)), pl.height(at(&b)));
            Some(if ha <= hb { (a, ha) } else { (b, hb) })
        }
        [Some(a), None] => Some((a, pl.height(at(&a)))),
        [None, Some(b)] => Some((b, pl.height(at(&b)))),
        [None, None] => None,
    }
}

/// Estimate the ground plane, or take the file's.
pub fn ground(g: &GroundInput, file_plane: Option<Plane>) -> Ground {
    let u = skeleton_up(g);
    let n = g.n();
    // Candidate toe points per sample (both toes; the lower one is chosen per iteration).
    let toes: Vec<[Vec3; 2]> = (0..n)
        .map(|i| [g.p(i, g.toes[0]), g.p(i, g.toes[1])])
        .collect();
    let lower = |pl: &Plane, t: &[Vec3; 2]| -> Option<Vec3> {
        lower_toe(pl, t.map(|p| geom::is_present(p).then_some(p)), |p| *p).map(|(p, _)| p)
    };
    let stats = |pl: &Plane| -> (f64, f64, usize) {
        let r: Vec<f64> = toes
            .iter()
            .filter_map(|t| lower(pl, t))
            .map(|p| pl.height(p))
            .collect();
        let s = geom::mad_sigma(&r).unwrap_or(0.01).max(0.01);
        let inl: Vec<f64> = r.iter().copied().filter(|x| x.abs() < 2.5 * s).collect();
        let rms = if inl.is_empty() {
            f64::NAN
        } else {
            (inl.iter().map(|x| x * x).sum::<f64>() / inl.len() as f64).sqrt()
        };
        (rms, inl.len() as f64 / r.len().max(1) as f64, r.len())
    };
    let tilt = |pl: &Plane| geom::angle(pl.normal, u).to_degrees();
    if let Some(fp) = file_plane {
        let (rms, inl, k) = stats(&fp);
        return Ground {
            plane: fp,
            source: GroundSource::File,
            residual_m: rms,
            inlier_fraction: inl,
            n_candidates: k,
            tilt_from_skeleton_deg: tilt(&fp),
        };
    }
    let (e1, e2) = geom::plane_axes(u);
    let horizontal = Plane { normal: u, d: 0.0 };
    let first: Vec<Vec3> = toes.iter().filter_map(|t| lower(&horizontal, t)).collect();
    let mut heights: Vec<f64> = first.iter().map(|p| geom::dot(u, *p)).collect();
    let base = geom::quantile(&mut heights, 0.05).unwrap_or(0.0);
    let fallback = Plane {
        normal: u,
        d: -base,
    };
    if first.len() < 10 {
        let (rms, inl, k) = stats(&fallback);
        return Ground {
            plane: fallback,
            source: GroundSource::Fallback,
            residual_m: rms,
            inlier_fraction: inl,
            n_candidates: k,
            tilt_from_skeleton_deg: 0.0,
        };
    }
    let m = geom::scale(
        first.iter().fold([0.0; 3], |a, p| geom::add(a, *p)),
        1.0 / first.len() as f64,
    );
    // Start from the 20th percentile height: most samples have a foot on the floor.
    let mut hs: Vec<f64> = first.iter().map(|p| geom::dot(u, *p)).collect();
    let c0 = [geom::quantile(&mut hs, 0.2).unwrap_or(base), 0.0, 0.0];
    let to_plane = |c: &[f64; 3]| -> Plane {
        let nrm = geom::sub(geom::sub(u, geom::scale(e1, c[1])), geom::scale(e2, c[2]));
        let len = geom::norm(nrm);
        let d = -(c[0] - c[1] * geom::dot(e1, m) - c[2] * geom::dot(e2, m));
        Plane {
            normal: geom::scale(nrm, 1.0 / len),
            d: d / len,
        }
    };
    let ridge = 0.25f64 * 0.25;
    // What each toe sample contributes that does not depend on the plane, computed once for both fits and all
    // their iterations (the same expressions as inside the loop would give, so the same bits): its regression
    // row (1 and its floor coordinates about m) and its height along u.
    let pre: Vec<[Option<ToeSample>; 2]> = toes
        .iter()
        .map(|t| {
            t.map(|p| {
                geom::is_present(p).then(|| {
                    let q = geom::sub(p, m);
                    let row = nalgebra::Vector3::new(1.0, geom::dot(e1, q), geom::dot(e2, q));
                    (p, row, geom::dot(u, p))
                })
            })
        })
        .collect();
    let irls = |anneal: &[f64]| -> [f64; 3] {
        let mut c = c0;
        let mut res: Vec<f64> = Vec::with_capacity(pre.len());
        let mut chosen: Vec<(nalgebra::Vector3<f64>, f64)> = Vec::with_capacity(pre.len());
        let (mut w_buf, mut dev_buf) = (Vec::new(), Vec::new());
        for it in 0..12 + anneal.len() {
            let pl = to_plane(&c);
            // The lower toe of each sample against the current plane, as `lower` picks it.
            res.clear();
            chosen.clear();
            for t in &pre {
                if let Some(((_, row, hu), h)) = lower_toe(&pl, *t, |s| s.0) {
                    res.push(h);
                    chosen.push((row, hu));
                }
            }
            let s = geom::mad_sigma_in(&res, &mut w_buf, &mut dev_buf)
                .unwrap_or(0.01)
                .max(0.01)
                .max(anneal.get(it).copied().unwrap_or(0.0));
            let mut ata = nalgebra::Matrix3::<f64>::zeros();
            let mut atb = nalgebra::Vector3::<f64>::zeros();
            let mut wsum = 0.0;
            for ((row, hu), r) in chosen.iter().zip(&res) {
                // Asymmetric: a toe above the plane is often a foot in the air (swing, flight phases of a run),
                // one below it is noise or sinking; so points above are cut off sooner and the plane settles on
                // the stance cluster instead of between stance and flight.
                let w = if *r > 0.0 {
                    tukey(*r, 2.0 * s)
                } else {
                    tukey(*r, 4.685 * s)
                };
                if w == 0.0 {
                    continue;
                }
                ata += w * row * row.transpose();
                atb += w * row * *hu;
                wsum += w;
            }
            if wsum <= 0.0 {
                break;
            }
            ata[(1, 1)] += wsum * ridge;
            ata[(2, 2)] += wsum * ridge;
            match ata.lu().solve(&atb) {
                Some(sol) if sol.iter().all(|v| v.is_finite()) => {
                    // Heights were regressed on centred coordinates: c0 is the height at the centroid m, which
                    // is what `to_plane` expects.
                    let next = [sol[0], sol[1], sol[2]];
                    // Past the annealing every iteration is the same map of c, so once c maps to itself bit
                    // for bit the remaining iterations cannot change it: stopping is exact, and saves most
                    // of them (docs/benchmarks.md).
                    if it >= anneal.len() && next == c {
                        break;
                    }
                    c = next;
                }
                _ => break,
            }
        }
        c
    };
    // Two fits from the same start, the plain one and the annealed one; the annealed plane is kept only where
    // more candidates stand on it (module docs, step 5).
    let plain = irls(&[]);
    let annealed = irls(&ANNEAL_SCALES_M);
    let consensus = |c: &[f64; 3]| {
        let pl = to_plane(c);
        toes.iter()
            .filter_map(|t| lower(&pl, t))
            .filter(|p| pl.height(*p).abs() < CONSENSUS_BAND_M)
            .count()
    };
    let c = if consensus(&annealed) > consensus(&plain) {
        annealed
    } else {
        plain
    };
    let plane = to_plane(&c);
    let (rms, inl, k) = stats(&plane);
    Ground {
        plane,
        source: GroundSource::Estimated,
        residual_m: rms,
        inlier_fraction: inl,
        n_candidates: k,
        tilt_from_skeleton_deg: tilt(&plane),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic walker: pelvis 0.9 m above the floor, toes alternating on the floor and 10 cm up, walking
    /// `span` metres along z on a floor tilted by `tilt` degrees about x.
    fn walker(tilt_deg: f64, span: f64, lift_left_for: usize) -> (Vec<Vec3>, Vec3) {
        let t = tilt_deg.to_radians();
        let n = 300;
        let up = [0.0, t.cos(), -t.sin()];
        let fwd = [0.0, t.sin(), t.cos()];
        let mut pos = Vec::new();
        for i in 0..n {
            let s = span * i as f64 / n as f64;
            let ground_pt = geom::add(geom::scale(fwd, s + 1.0), [0.0, -1.0, 0.0]);
            let phase = (i / 15) % 2 == 0;
            let (hl, hr) = if i < lift_left_for {
                (0.3, 0.0)
            } else if phase {
                (0.0, 0.1)
            } else {
                (0.1, 0.0)
            };
            let toe_l = geom::add(geom::add(ground_pt, [-0.1, 0.0, 0.0]), geom::scale(up, hl));
            let toe_r = geom::add(geom::add(ground_pt, [0.1, 0.0, 0.0]), geom::scale(up, hr));
            let ank_l = geom::add(toe_l, geom::scale(up, 0.08));
            let ank_r = geom::add(toe_r, geom::scale(up, 0.08));
            let pelvis = geom::add(ground_pt, geom::scale(up, 0.9));
            pos.extend([pelvis, ank_l, ank_r, toe_l, toe_r]);
        }
        (pos, up)
    }

    fn fit(pos: &[Vec3]) -> Ground {
        let g = GroundInput {
            positions: pos,
            n_joints: 5,
            pelvis: 0,
            ankles: [1, 2],
            toes: [3, 4],
        };
        ground(&g, None)
    }

    #[test]
    fn tilted_floor_walker_approaching() {
        let (pos, up) = walker(12.0, 3.0, 0);
        let g = fit(&pos);
        assert_eq!(g.source, GroundSource::Estimated);
        assert!(geom::angle(g.plane.normal, up).to_degrees() < 1.0, "{g:?}");
        // Planted toes are on the plane.
        assert!(g.plane.height(pos[3]).abs() < 0.01 || g.plane.height(pos[4]).abs() < 0.01);
        assert!(g.residual_m < 0.01);
    }

    #[test]
    fn one_foot_lifted_for_seconds() {
        let (pos, _) = walker(0.0, 0.0, 200);
        let g = fit(&pos);
        assert!(g.plane.height(pos[4]).abs() < 0.01, "{g:?}");
        assert!(g.plane.normal[1] > 0.999);
    }
}
