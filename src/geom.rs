//! Small 3-vector helpers. Positions are `[f64; 3]`: plain arrays keep takes `Copy`, flat and cheap to hand to
//! numpy; nalgebra is used where linear algebra is real (plane fits, rotations).

pub type Vec3 = [f64; 3];

#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub fn dist(a: Vec3, b: Vec3) -> f64 {
    norm(sub(a, b))
}
#[inline]
pub fn dist2(a: Vec3, b: Vec3) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}
/// Unit vector, or zero for a zero vector.
#[inline]
pub fn normalize(a: Vec3) -> Vec3 {
    let n = norm(a);
    if n > 0.0 {
        scale(a, 1.0 / n)
    } else {
        [0.0; 3]
    }
}

/// Two unit vectors perpendicular to the unit vector `u` and to each other: axes of the plane whose normal is
/// `u`.
pub fn plane_axes(u: Vec3) -> (Vec3, Vec3) {
    let a = if u[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let e1 = normalize(cross(u, a));
    let e2 = cross(u, e1);
    (e1, e2)
}
#[inline]
pub fn is_present(a: Vec3) -> bool {
    a.iter().all(|v| v.is_finite())
}
/// Angle between two vectors in radians, NaN when either is zero or missing.
pub fn angle(a: Vec3, b: Vec3) -> f64 {
    let (na, nb) = (norm(a), norm(b));
    if !(na > 0.0 && nb > 0.0) {
        return f64::NAN;
    }
    (dot(a, b) / (na * nb)).clamp(-1.0, 1.0).acos()
}

/// Median of the finite values (the slice is reordered).
pub fn median(v: &mut [f64]) -> Option<f64> {
    quantile(v, 0.5)
}

/// Per-axis median of points (0 on an axis without a finite value): the step a body made as one, from its
/// joints' steps, robust to a limb's own motion.
pub fn median_point(points: &[Vec3]) -> Vec3 {
    [0, 1, 2].map(|k| {
        let mut v: Vec<f64> = points.iter().map(|p| p[k]).collect();
        median(&mut v).unwrap_or(0.0)
    })
}

/// Linear-interpolated quantile q in [0, 1] of the finite values (the slice is reordered).
pub fn quantile(v: &mut [f64], q: f64) -> Option<f64> {
    let mut n = 0;
    for i in 0..v.len() {
        if v[i].is_finite() {
            v.swap(n, i);
            n += 1;
        }
    }
    let v = &mut v[..n];
    if v.is_empty() {
        return None;
    }
    // Selection, not a full sort: medians run per sample in the filter and features (docs/benchmarks.md).
    let pos = q.clamp(0.0, 1.0) * (n - 1) as f64;
    let lo = pos.floor() as usize;
    let (_, lo_v, upper) = v.select_nth_unstable_by(lo, f64::total_cmp);
    let lo_v = *lo_v;
    let frac = pos - lo as f64;
    if frac == 0.0 || upper.is_empty() {
        return Some(lo_v);
    }
    let hi_v = upper.iter().copied().fold(f64::INFINITY, f64::min);
    Some(lo_v + (hi_v - lo_v) * frac)
}

/// Median absolute deviation scaled to a normal standard deviation (x 1.4826).
pub fn mad_sigma(v: &[f64]) -> Option<f64> {
    mad_sigma_in(v, &mut Vec::new(), &mut Vec::new())
}

/// [`mad_sigma`] with its two working buffers given, for a caller that takes it many times (the floor fit's
/// iterations); the same value, since a median does not depend on the order of its values.
pub fn mad_sigma_in(v: &[f64], w: &mut Vec<f64>, dev: &mut Vec<f64>) -> Option<f64> {
    w.clear();
    w.extend(v.iter().copied().filter(|x| x.is_finite()));
    let m = median(w)?;
    dev.clear();
    dev.extend(w.iter().map(|x| (x - m).abs()));
    median(dev).map(|d| d * 1.4826)
}

/// Constants of [`exp_neg`], shared with the explicit AVX2 copy in `svm.rs`, which must compute the same bits.
pub(crate) mod expf {
    /// 1.5 * 2^23: adding it rounds to an integer.
    pub const MAGIC: f32 = 12_582_912.0;
    pub const LOW: f32 = -87.0;
    /// ln 2 split in two (Cody-Waite): n ln 2 = n C1 + n C2 with C1 exact in few bits.
    pub const C1: f32 = 0.693_359_4;
    pub const C2: f32 = -2.121_944_4e-4;
    /// The polynomial, highest degree first.
    pub const P: [f32; 6] = [
        1.987_569_1e-4,
        1.398_199_9e-3,
        8.333_452e-3,
        4.166_579_6e-2,
        0.166_666_65,
        0.5,
    ];
}

/// `exp(x)` for `x <= 0` in f32, branch-free so that loops over it vectorise: Cephes' `expf` (range reduction
/// `x = n ln 2 + r`, |r| <= ln 2 / 2, degree-6 polynomial, about 2 ulp), clamped below at -87 (result ~1e-38).
#[inline(always)]
pub fn exp_neg(x: f32) -> f32 {
    use expf::*;
    let x = if x < LOW { LOW } else { x };
    let x = if x > 0.0 { 0.0 } else { x };
    let t = x * std::f32::consts::LOG2_E + MAGIC;
    let n = t - MAGIC;
    let ni = (t.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
    let r = x - n * C1 - n * C2;
    let mut p = P[0];
    p = p * r + P[1];
    p = p * r + P[2];
    p = p * r + P[3];
    p = p * r + P[4];
    p = p * r + P[5];
    let e = p * r * r + r + 1.0;
    e * f32::from_bits((ni.wrapping_add(127) as u32) << 23)
}

/// Constants of [`exp_neg64`], shared with the explicit AVX2 copy in `svm.rs` (same bits, as for [`expf`]).
pub(crate) mod expd {
    /// 1.5 * 2^52: adding it rounds to an integer held in the low mantissa bits.
    pub const MAGIC: f64 = 6_755_399_441_055_744.0;
    /// exp(-700) ~ 1e-304, still a normal number, so `2^n` below never leaves the exponent range.
    pub const LOW: f64 = -700.0;
    /// ln 2 split in two (fdlibm's ln2_hi / ln2_lo): `n C1` is exact for |n| < 2^11.
    pub const C1: f64 = 0.693_147_180_369_123_8;
    pub const C2: f64 = 1.908_214_929_270_587_7e-10;
    /// Taylor coefficients 1 / k! for k = 12 down to 2: on |r| <= ln 2 / 2 the truncation error is
    /// r^13 / 13! < 2e-16, below an f64 ulp.
    pub const P: [f64; 11] = [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ];
}

/// `exp(x)` for `x <= 0` in f64, branch-free like [`exp_neg`] (for the f64 SVM predictor, whose models need
/// more than f32's precision): the same range reduction with a degree-12 polynomial, a few ulp, clamped below at
/// -700.
#[inline(always)]
pub fn exp_neg64(x: f64) -> f64 {
    use expd::*;
    let x = if x < LOW { LOW } else { x };
    let x = if x > 0.0 { 0.0 } else { x };
    let t = x * std::f64::consts::LOG2_E + MAGIC;
    let n = t - MAGIC;
    let ni = (t.to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64);
    let r = x - n * C1 - n * C2;
    let mut p = P[0];
    for c in &P[1..] {
        p = p * r + c;
    }
    let e = p * r * r + r + 1.0;
    e * f64::from_bits((ni.wrapping_add(1023) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn quantiles() {
        let mut v = vec![3.0, f64::NAN, 1.0, 2.0, 4.0];
        assert_eq!(median(&mut v), Some(2.5));
        let mut v = vec![0.0, 10.0];
        assert_eq!(quantile(&mut v, 0.05), Some(0.5));
        assert_eq!(median(&mut []), None);
        assert!(
            (angle([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]) - std::f64::consts::FRAC_PI_2).abs() < 1e-12
        );
        assert!(angle([0.0; 3], [1.0, 0.0, 0.0]).is_nan());
    }

    #[test]
    fn selection_quantile_matches_sorting() {
        let mut state = 12345u64;
        for n in 1..60 {
            let v: Vec<f64> = (0..n)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 11) as f64 / (1u64 << 53) as f64
                })
                .collect();
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            for q in [0.0, 0.05, 0.2, 0.5, 0.77, 1.0] {
                let pos = q * (n - 1) as f64;
                let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
                let want = sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64);
                let got = quantile(&mut v.clone(), q).unwrap();
                assert!((got - want).abs() < 1e-12, "n {n} q {q}: {got} vs {want}");
            }
        }
    }
}
