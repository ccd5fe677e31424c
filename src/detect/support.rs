//! Support-aware decoding of both feet together (issue 17): one hidden Markov model over the pair, with the
//! four states both / left only / right only / neither, in place of two independent per-foot HMMs.
//!
//! Emissions are the per-foot classifier probabilities, read exactly as the per-foot HMM reads them
//! ([`crate::detect::smooth::Emission`]: the decision threshold's odds divide them), added over the two feet; each foot
//! switches with the per-foot HMM's switch probability ([`crate::detect::smooth::transition_logs`]). What the pair adds
//! is the state "neither foot planted": a body is held up by something, so that state costs `unsupported_cost`
//! per sample unless there is evidence of flight ([`flight_evidence`]). With the cost above the largest
//! emission margin one foot can give (about 9.2 for p clamped to 1e-4), a walker or a one-legged stance is never
//! left unsupported: where the sensor reads both feet sliding, the foot the classifier finds likelier planted
//! carries the body. Where both feet are clearly off the floor, or the pelvis falls ballistically after it rose
//! (a skeleton that only snaps down as Kinect's tracking settles is no flight), the cost fades to zero and runs,
//! jumps and hops keep their flight phases.
//!
//! [`decode_pair`] is a pure function of one stretch's probabilities, times and per-sample costs, so callers
//! that split a take at track breaks run it per stretch.

pub use super::smooth::{SupportSettings, NO_FLIGHT_EVIDENCE};

/// Standard gravity (m/s^2).
pub const G: f64 = 9.80665;

fn ramp(x: f64, lo: f64, hi: f64) -> f64 {
    if !x.is_finite() {
        return 0.0;
    }
    if hi <= lo {
        return if x >= hi { 1.0 } else { 0.0 };
    }
    ((x - lo) / (hi - lo)).clamp(0.0, 1.0)
}

/// No evidence on a sample whose central difference (+-`h_s`, [`SupportSettings::ballistic_h_s`]) reaches a
/// sample where the pelvis was not seen (`seen` false). A frame without a body, or masked as implausible, is
/// held or interpolated over, and the kink where the filled values meet the seen ones reads as a ballistic
/// fall: on UCalgary sub5 Run6, three masked frames before a track break gave a walker's standing foot a
/// flight context (docs/evaluation.md, "A lone sample of evidence").
pub fn clear_where_unseen(evidence: &mut [f64], seen: &[bool], times: &[f64], h_s: f64) {
    let n = evidence.len().min(seen.len()).min(times.len());
    if seen[..n].iter().all(|s| *s) {
        return;
    }
    // unseen_before[k]: unseen samples among the first k; sample i's window is lo..hi.
    let mut unseen_before = Vec::with_capacity(n + 1);
    unseen_before.push(0usize);
    for s in &seen[..n] {
        unseen_before.push(unseen_before[unseen_before.len() - 1] + usize::from(!*s));
    }
    let windows = crate::signal::features::windows(&times[..n], h_s.max(0.0));
    for (e, (lo, hi)) in evidence[..n].iter_mut().zip(windows) {
        if unseen_before[hi] > unseen_before[lo] {
            *e = 0.0;
        }
    }
}

/// Per-sample evidence of flight in [0, 1] from the feet's heights over their floor levels (`toe[foot]`,
/// `ankle[foot]`, metres) and the pelvis height over the floor (`pelvis`, metres; empty: no ballistic
/// evidence), at sample `times` (seconds). Non-finite heights give no evidence.
pub fn flight_evidence(
    toe: [&[f64]; 2],
    ankle: [&[f64]; 2],
    pelvis: &[f64],
    times: &[f64],
    s: &SupportSettings,
) -> Vec<f64> {
    let n = times.len();
    let low: Vec<f64> = (0..n)
        .map(|i| {
            let v = [toe[0][i], ankle[0][i], toe[1][i], ankle[1][i]];
            if v.iter().any(|x| !x.is_finite()) {
                f64::NAN
            } else {
                v.iter().copied().fold(f64::INFINITY, f64::min)
            }
        })
        .collect();
    // The pelvis's acceleration and velocity from the same heights at t - h and t + h (interpolated once).
    let (accel, rose) = if s.ballistic_hi_g > 0.0 && pelvis.len() == n {
        let h = s.ballistic_h_s;
        let nb = around(pelvis, times, h);
        let accel = nb
            .iter()
            .zip(pelvis)
            .map(|(b, y)| b.map_or(f64::NAN, |(a, c)| (a - 2.0 * y + c) / (h * h)))
            .collect();
        let vel: Vec<f64> = nb
            .iter()
            .map(|b| b.map_or(f64::NAN, |(a, c)| (c - a) / (2.0 * h)))
            .collect();
        (accel, rose_before(&vel, times, s))
    } else {
        (vec![f64::NAN; n], vec![true; n])
    };
    (0..n)
        .map(|i| {
            let lift = if s.lift_hi_m > 0.0 {
                ramp(low[i], s.lift_lo_m, s.lift_hi_m)
            } else {
                0.0
            };
            let fall = if low[i] >= s.ballistic_min_lift_m && rose[i] {
                ramp(-accel[i] / G, s.ballistic_lo_g, s.ballistic_hi_g)
            } else {
                0.0
            };
            lift.max(fall)
        })
        .collect()
}

/// Per-sample evidence (0 or 1) that a seat, not the feet, holds the body ([`SupportSettings::seated_lift_m`]):
/// `low[foot]` the lower of each foot's toe and ankle heights over their floor levels (metres), `pelvis_h` the
/// pelvis height over the floor (metres), `pelvis_along` its position along the floor (two coordinates in the
/// floor plane, metres), `leg_m` the leg length, at sample `times`. A walker or a stander whose feet Kinect
/// reads high moves, or stands on straight legs; a sitter's feet stay up while the pelvis rests low over them
/// (CMU 14_27, "sit on high stool": 0.58-0.99 leg lengths over the lower foot, median 0.68; docs/evaluation.md,
/// "A seated body"). Non-finite inputs, or the evidence switched off, give 0.
pub fn seated_evidence(
    low: [&[f64]; 2],
    pelvis_h: &[f64],
    pelvis_along: &[[f64; 2]],
    leg_m: f64,
    times: &[f64],
    s: &SupportSettings,
) -> Vec<f64> {
    let n = times.len();
    let mut out = vec![0.0; n];
    if s.seated_lift_m <= 0.0
        || !(leg_m.is_finite() && leg_m > 0.0)
        || pelvis_h.len() != n
        || pelvis_along.len() != n
        || low[0].len() != n
        || low[1].len() != n
    {
        return out;
    }
    let mut buf = Vec::new();
    let mut median = |v: &[f64]| -> f64 {
        buf.clear();
        buf.extend(v.iter().copied().filter(|x| x.is_finite()));
        if buf.is_empty() {
            return f64::NAN;
        }
        let k = buf.len() / 2;
        *buf.select_nth_unstable_by(k, f64::total_cmp).1
    };
    let (mut lo, mut hi) = (0, 0);
    for i in 0..n {
        // The samples within +-span of sample i (two pointers: times increase).
        while times[lo] < times[i] - s.seated_span_s {
            lo += 1;
        }
        while hi < n && times[hi] <= times[i] + s.seated_span_s {
            hi += 1;
        }
        // The two cheap tests first: a walker fails the first, a stander the second.
        let (a, b) = (pelvis_along[lo], pelvis_along[hi - 1]);
        let dt = times[hi - 1] - times[lo];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        if !(dt > 0.0 && (dx * dx + dy * dy).sqrt() / dt < s.seated_still_mps) {
            continue;
        }
        if !(low[0][i].is_finite() && low[1][i].is_finite()) {
            continue;
        }
        let reach = (pelvis_h[i] - low[0][i].min(low[1][i])) / leg_m;
        if reach.is_nan() || reach >= s.seated_reach_legs {
            continue;
        }
        if median(&low[0][lo..hi]) > s.seated_lift_m && median(&low[1][lo..hi]) > s.seated_lift_m {
            out[i] = 1.0;
        }
    }
    out
}

/// Per sample, whether the pelvis rose at [`SupportSettings::ballistic_rise_mps`] or faster (`vel`, its
/// vertical velocity per sample) at some sample within [`SupportSettings::ballistic_rise_s`] before it (that
/// sample included); all true with the gate off.
fn rose_before(vel: &[f64], times: &[f64], s: &SupportSettings) -> Vec<bool> {
    let n = times.len();
    if s.ballistic_rise_s <= 0.0 {
        return vec![true; n];
    }
    let mut out = vec![false; n];
    // The latest sample at or before i that rose fast enough (a sweep, so the gate is linear in n).
    let mut last = f64::NEG_INFINITY;
    for i in 0..n {
        if vel[i] >= s.ballistic_rise_mps {
            last = times[i];
        }
        out[i] = times[i] - last <= s.ballistic_rise_s;
    }
    out
}

/// `y` interpolated at t - h and t + h of each sample (`None` where either falls outside the stretch, or h is
/// not positive).
fn around(y: &[f64], times: &[f64], h: f64) -> Vec<Option<(f64, f64)>> {
    let n = y.len();
    let at = |t: f64| -> Option<f64> {
        if n == 0 || t < times[0] || t > times[n - 1] {
            return None;
        }
        let j = times.partition_point(|&x| x < t).min(n - 1);
        if j == 0 {
            return Some(y[0]);
        }
        let (t0, t1) = (times[j - 1], times[j]);
        let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
        Some(y[j - 1] + w * (y[j] - y[j - 1]))
    };
    (0..n)
        .map(|i| match (at(times[i] - h), at(times[i] + h)) {
            (Some(a), Some(b)) if h > 0.0 => Some((a, b)),
            _ => None,
        })
        .collect()
}

/// The samples that open a flight context ([`SupportSettings::context_alone_s`]): evidence 0.5 or more, and,
/// with `alone_s` over 0, another such sample within `alone_s` seconds before or after.
fn context_openers(evidence: &[f64], times: &[f64], alone_s: f64) -> Vec<bool> {
    let n = evidence.len().min(times.len());
    let strong: Vec<bool> = (0..n).map(|i| evidence[i].clamp(0.0, 1.0) >= 0.5).collect();
    if alone_s <= 0.0 {
        return strong;
    }
    // The previous and the next strong sample of each strong one, in one sweep over the strong indices.
    let idx: Vec<usize> = (0..n).filter(|&i| strong[i]).collect();
    let mut out = vec![false; n];
    for (k, &i) in idx.iter().enumerate() {
        let before = k > 0 && times[i] - times[idx[k - 1]] <= alone_s;
        let after = k + 1 < idx.len() && times[idx[k + 1]] - times[i] <= alone_s;
        out[i] = before || after;
    }
    out
}

/// Per sample, whether it lies in a flight context: within `context_s` of a sample that opens one
/// ([`context_openers`]); with `context_s` 0, wherever there is evidence.
pub fn flight_context(evidence: &[f64], times: &[f64], s: &SupportSettings) -> Vec<bool> {
    let n = evidence.len().min(times.len());
    if s.context_s <= 0.0 {
        return evidence[..n].iter().map(|e| *e > 0.0).collect();
    }
    let strong = context_openers(evidence, times, s.context_alone_s);
    // Nearest opening sample before and after each sample (two sweeps).
    let mut last = vec![f64::NEG_INFINITY; n];
    let mut t = f64::NEG_INFINITY;
    for i in 0..n {
        if strong[i] {
            t = times[i];
        }
        last[i] = t;
    }
    let mut next = f64::INFINITY;
    let mut out = vec![false; n];
    for i in (0..n).rev() {
        if strong[i] {
            next = times[i];
        }
        out[i] = times[i] - last[i] <= s.context_s || next - times[i] <= s.context_s;
    }
    out
}

/// Per-sample cost of "neither foot planted" (see [`SupportSettings::context_s`]): in a flight context
/// ([`flight_context`]) `flight_context_cost * (1 - evidence)`, elsewhere `unsupported_cost`; with
/// `context_s` 0, `unsupported_cost * (1 - evidence)` everywhere.
pub fn unsupported_costs(evidence: &[f64], times: &[f64], s: &SupportSettings) -> Vec<f64> {
    unsupported_costs_in(evidence, &flight_context(evidence, times, s), s)
}

/// [`unsupported_costs`] with the flight context already found (`in_context`, from [`flight_context`]), for
/// callers that also need it for [`fast_foot_costs`].
pub fn unsupported_costs_in(
    evidence: &[f64],
    in_context: &[bool],
    s: &SupportSettings,
) -> Vec<f64> {
    let n = evidence.len().min(in_context.len());
    let e = |i: usize| evidence[i].clamp(0.0, 1.0);
    if s.context_s <= 0.0 {
        return (0..n)
            .map(|i| s.unsupported_cost.max(0.0) * (1.0 - e(i)))
            .collect();
    }
    (0..n)
        .map(|i| {
            if in_context[i] {
                s.flight_context_cost.max(0.0) * (1.0 - e(i))
            } else {
                s.unsupported_cost.max(0.0)
            }
        })
        .collect()
}

/// Per-sample extra cost of one foot planted while the body is in flight
/// ([`SupportSettings::fast_foot_cost`]): in a flight context (`in_context`), `fast_foot_cost` times the
/// sample's evidence where the foot's toe and ankle (`toe_speed`, `ankle_speed`, m/s) both move faster than
/// `fast_foot_mps`; 0 elsewhere, and where a speed is not finite.
pub fn fast_foot_costs(
    evidence: &[f64],
    in_context: &[bool],
    toe_speed: &[f64],
    ankle_speed: &[f64],
    s: &SupportSettings,
) -> Vec<f64> {
    let n = evidence
        .len()
        .min(in_context.len())
        .min(toe_speed.len())
        .min(ankle_speed.len());
    (0..n)
        .map(|i| {
            let v = toe_speed[i].min(ankle_speed[i]);
            if s.fast_foot_cost > 0.0 && in_context[i] && v.is_finite() && v > s.fast_foot_mps {
                s.fast_foot_cost * evidence[i].clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect()
}

/// Per-sample extra cost of one foot planted: `foot_lift_cost` times the ramp of its lower joint's height
/// (toe or ankle, metres over its floor level) from `foot_lift_lo_m` to `foot_lift_hi_m`, plus
/// `clear_lift_cost` times its ramp from `foot_lift_hi_m` to `clear_lift_hi_m`.
pub fn foot_lift_costs(toe: &[f64], ankle: &[f64], s: &SupportSettings) -> Vec<f64> {
    toe.iter()
        .zip(ankle)
        .map(|(t, a)| {
            let low = t.min(*a);
            s.foot_lift_cost.max(0.0) * ramp(low, s.foot_lift_lo_m, s.foot_lift_hi_m)
                + s.clear_lift_cost.max(0.0) * ramp(low, s.foot_lift_hi_m, s.clear_lift_hi_m)
        })
        .collect()
}

/// Viterbi over the four joint states of one stretch (bit 0 left planted, bit 1 right planted). `p`: the
/// per-foot probabilities, `times` the sample times, `none_cost[i]` the log-score charged on sample i for
/// neither foot planted (see [`unsupported_costs`]), `planted_cost[foot][i]` the log-score charged for that
/// foot planted (see [`foot_lift_costs`]; an empty slice charges nothing), `switch_time_s` and `threshold` as in
/// the per-foot HMM.
/// Returns the [left, right] decisions. With `none_cost` all 0 the two feet decode independently and the
/// result equals two runs of [`crate::detect::smooth::viterbi_at`] (up to ties).
pub fn decode_pair(
    p: [&[f64]; 2],
    times: &[f64],
    none_cost: &[f64],
    planted_cost: [&[f64]; 2],
    switch_time_s: f64,
    threshold: f64,
) -> [Vec<bool>; 2] {
    let n = times.len().min(p[0].len()).min(p[1].len());
    let mut out = [vec![false; n], vec![false; n]];
    if n == 0 {
        return out;
    }
    let em = crate::detect::smooth::Emission::new(threshold);
    let cost = |i: usize| none_cost.get(i).copied().unwrap_or(0.0);
    let pc = |f: usize, i: usize| planted_cost[f].get(i).copied().unwrap_or(0.0);
    let e = |i: usize, s: usize| {
        let mut v = em.log(p[0][i], s & 1 == 1) + em.log(p[1][i], s & 2 == 2);
        if s == 0 {
            v -= cost(i);
        }
        if s & 1 == 1 {
            v -= pc(0, i);
        }
        if s & 2 == 2 {
            v -= pc(1, i);
        }
        v
    };
    let mut score: [f64; 4] = std::array::from_fn(|s| e(0, s));
    let mut back: Vec<[u8; 4]> = Vec::with_capacity(n);
    back.push([0, 1, 2, 3]);
    for i in 1..n {
        let (ls, lk) =
            crate::detect::smooth::transition_logs(times[i] - times[i - 1], switch_time_s);
        let mut next = [f64::NEG_INFINITY; 4];
        let mut b = [0u8; 4];
        for (s, nx) in next.iter_mut().enumerate() {
            for (q, sq) in score.iter().enumerate() {
                let flips = ((s ^ q) as u32).count_ones();
                let v = sq + flips as f64 * ls + (2 - flips) as f64 * lk;
                if v > *nx {
                    *nx = v;
                    b[s] = q as u8;
                }
            }
            *nx += e(i, s);
        }
        score = next;
        back.push(b);
    }
    let mut st = (0..4)
        .max_by(|a, b| score[*a].total_cmp(&score[*b]))
        .unwrap_or(0) as u8;
    for i in (0..n).rev() {
        out[0][i] = st & 1 == 1;
        out[1][i] = st & 2 == 2;
        st = back[i][st as usize];
    }
    out
}

/// After the per-foot segment clean-up (which drops plants shorter than the minimum): where the cleaned
/// labels leave both feet unplanted on a sample the decoder supported and that had no evidence of flight
/// (`evidence` below one half), the decoder's support is put back, so the clean-up does not reopen the gaps
/// the pair model closed.
pub fn keep_support(cleaned: &mut [Vec<bool>; 2], raw: &[Vec<bool>; 2], evidence: &[f64]) {
    let n = cleaned[0].len().min(cleaned[1].len());
    for i in 0..n {
        let e = evidence.get(i).copied().unwrap_or(0.0);
        if !cleaned[0][i] && !cleaned[1][i] && e < 0.5 {
            cleaned[0][i] = raw[0][i];
            cleaned[1][i] = raw[1][i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 / 30.0).collect()
    }

    #[test]
    fn without_cost_the_feet_decode_as_two_hmms() {
        let t = times(60);
        let l: Vec<f64> = (0..60)
            .map(|i| if i % 20 < 10 { 0.9 } else { 0.1 })
            .collect();
        let r: Vec<f64> = (0..60)
            .map(|i| if i % 20 < 12 { 0.2 } else { 0.8 })
            .collect();
        let d = decode_pair([&l, &r], &t, &vec![0.0; 60], [&[], &[]], 0.15, 0.45);
        assert_eq!(d[0], crate::detect::smooth::viterbi_at(&l, &t, 0.15, 0.45));
        assert_eq!(d[1], crate::detect::smooth::viterbi_at(&r, &t, 0.15, 0.45));
    }

    #[test]
    fn a_walker_is_never_left_unsupported_but_a_flight_stays() {
        let n = 60;
        let t = times(n);
        // Frames 20-29: the sensor reads both feet as moving (both probabilities low), the right foot a little
        // likelier planted; frames 40-44: a real flight.
        let mut l = vec![0.9; n];
        let mut r = vec![0.05; n];
        for i in 20..30 {
            l[i] = 0.02;
            r[i] = 0.06;
        }
        for i in 40..45 {
            l[i] = 0.02;
            r[i] = 0.02;
        }
        let mut ev = vec![0.0; n];
        for e in ev.iter_mut().take(45).skip(40) {
            *e = 1.0;
        }
        let s = SupportSettings {
            context_s: 0.0,
            ..Default::default()
        };
        let d = decode_pair(
            [&l, &r],
            &t,
            &unsupported_costs(&ev, &t, &s),
            [&[], &[]],
            0.15,
            0.45,
        );
        for i in 0..n {
            let supported = d[0][i] || d[1][i];
            assert_eq!(supported, !(40..45).contains(&i), "sample {i}");
        }
        assert!((20..30).all(|i| d[1][i] || d[0][i]));
    }

    #[test]
    fn a_seat_holds_a_body_whose_feet_stay_up_under_a_low_pelvis() {
        let s = SupportSettings::default();
        let n = 90;
        let t = times(n);
        let leg = 0.85;
        // Seated: both feet 7 and 20 cm up, the pelvis 0.6 m over the floor (0.62 leg lengths over the lower
        // foot), still.
        let l0 = vec![0.07; n];
        let l1 = vec![0.20; n];
        let pel = vec![0.6; n];
        let still = vec![[0.0, 2.0]; n];
        let e = seated_evidence([&l0, &l1], &pel, &still, leg, &t, &s);
        assert!(e.iter().all(|v| *v == 1.0));
        // Standing on straight legs with feet Kinect reads high: the pelvis 0.95 m over them.
        let e = seated_evidence([&l0, &l1], &vec![0.95 + 0.07; n], &still, leg, &t, &s);
        assert!(e.iter().all(|v| *v == 0.0));
        // A walker (1.2 m/s along the floor), pelvis low as above: no seat.
        let walk: Vec<[f64; 2]> = t.iter().map(|x| [1.2 * x, 2.0]).collect();
        let e = seated_evidence([&l0, &l1], &pel, &walk, leg, &t, &s);
        assert!(e.iter().all(|v| *v == 0.0));
        // One foot down most of each window (a squat, a crouch): no seat, whatever the pelvis.
        let down: Vec<f64> = (0..n)
            .map(|i| if i % 5 == 0 { 0.07 } else { 0.01 })
            .collect();
        let e = seated_evidence([&down, &l1], &pel, &still, leg, &t, &s);
        assert!(e.iter().all(|v| *v == 0.0));
        // A foot unknown: no evidence; switched off: none.
        let nan = vec![f64::NAN; n];
        assert!(seated_evidence([&nan, &l1], &pel, &still, leg, &t, &s)
            .iter()
            .all(|v| *v == 0.0));
        let off = SupportSettings {
            seated_lift_m: 0.0,
            ..s
        };
        assert!(seated_evidence([&l0, &l1], &pel, &still, leg, &t, &off)
            .iter()
            .all(|v| *v == 0.0));
        // Through the decoder: without the seat's evidence the lower foot is planted; with it, neither.
        let p = [vec![0.01; n], vec![0.01; n]];
        let none_without = unsupported_costs(&vec![0.0; n], &t, &s);
        let ev = seated_evidence([&l0, &l1], &pel, &still, leg, &t, &s);
        let none_with = unsupported_costs(&ev, &t, &s);
        let lift = [foot_lift_costs(&l0, &l0, &s), foot_lift_costs(&l1, &l1, &s)];
        let d = decode_pair(
            [&p[0], &p[1]],
            &t,
            &none_without,
            [&lift[0], &lift[1]],
            0.15,
            0.45,
        );
        assert!(d[0].iter().all(|b| *b) && d[1].iter().all(|b| !*b));
        let d = decode_pair(
            [&p[0], &p[1]],
            &t,
            &none_with,
            [&lift[0], &lift[1]],
            0.15,
            0.45,
        );
        assert!(d[0].iter().all(|b| !*b) && d[1].iter().all(|b| !*b));
    }

    #[test]
    fn a_clearly_lifted_foot_costs_as_much_as_no_support() {
        let s = SupportSettings::default();
        // The shipped curve: nothing up to 8 cm (what a standing foot reads), 14 over 8-11 cm, 4 more by 15 cm.
        let h = [0.0, 0.05, 0.08, 0.095, 0.11, 0.13, 0.15, 0.40];
        let c = foot_lift_costs(&h, &[0.5; 8], &s);
        let want = [0.0, 0.0, 0.0, 7.0, 14.0, 16.0, 18.0, 18.0];
        for (got, want) in c.iter().zip(want) {
            assert!((got - want).abs() < 1e-9, "{c:?}");
        }
        // The lower joint counts: a toe 40 cm up over an ankle at 5 cm costs nothing.
        assert_eq!(foot_lift_costs(&[0.40], &[0.05], &s), vec![0.0]);
        // A lower joint 11 cm up already costs more planted than no support does.
        assert!(c[4] > s.unsupported_cost && c[3] < s.unsupported_cost);
        // Both feet 20 cm up on every sample, the classifier unsure of both (p 0.2): planting either costs
        // more than leaving the body unsupported, so neither is planted; with the lifted-foot cost shipped
        // before the clear-lift cost (8 over 5-10 cm, nothing more) one is.
        let n = 20;
        let t = times(n);
        let (p, up) = (vec![0.2; n], vec![0.2; n]);
        let lift = foot_lift_costs(&up, &up, &s);
        let none = vec![s.unsupported_cost; n];
        let d = decode_pair([&p, &p], &t, &none, [&lift, &lift], 0.15, 0.45);
        assert!((0..n).all(|i| !d[0][i] && !d[1][i]), "{d:?}");
        let old = SupportSettings {
            foot_lift_cost: 8.0,
            foot_lift_lo_m: 0.05,
            foot_lift_hi_m: 0.10,
            clear_lift_cost: 0.0,
            ..Default::default()
        };
        let lift = foot_lift_costs(&up, &up, &old);
        let d = decode_pair([&p, &p], &t, &none, [&lift, &lift], 0.15, 0.45);
        assert!((0..n).all(|i| d[0][i] || d[1][i]), "{d:?}");
    }

    #[test]
    fn evidence_from_lifted_feet_and_a_falling_pelvis() {
        let n = 30;
        let t = times(n);
        let up = vec![0.2; n];
        let down = vec![0.0; n];
        let s = SupportSettings {
            lift_lo_m: 0.04,
            lift_hi_m: 0.08,
            ..Default::default()
        };
        let e = flight_evidence([&up, &up], [&up, &up], &[], &t, &s);
        assert!(e.iter().all(|v| *v == 1.0));
        // The shipped settings take no evidence from heights.
        let e = flight_evidence([&up, &up], [&up, &up], &[], &t, &SupportSettings::default());
        assert!(e.iter().all(|v| *v == 0.0));
        let e = flight_evidence([&up, &down], [&up, &down], &[], &t, &s);
        assert!(e.iter().all(|v| *v == 0.0));
        // A pelvis launched upward at 2 m/s and then in free fall, both feet 3 cm up: ballistic evidence only,
        // from the launch until `ballistic_rise_s` (0.5 s) after the pelvis last rose at 0.3 m/s (t = 0.17 s).
        let low = vec![0.03; n];
        let pel: Vec<f64> = t.iter().map(|x| 1.0 + 2.0 * x - 0.5 * G * x * x).collect();
        let e = flight_evidence([&low, &low], [&low, &low], &pel, &t, &s);
        assert!(e[3..20].iter().all(|v| *v > 0.99), "{e:?}");
        assert!(e[22..].iter().all(|v| *v == 0.0), "{e:?}");
        let e = flight_evidence([&down, &down], [&down, &down], &pel, &t, &s);
        assert!(e.iter().all(|v| *v == 0.0));
        // The same fall without the launch (a body that was never seen to rise) is no evidence of flight.
        let dropped: Vec<f64> = t.iter().map(|x| 1.0 - 0.5 * G * x * x).collect();
        let e = flight_evidence([&low, &low], [&low, &low], &dropped, &t, &s);
        assert!(e.iter().all(|v| *v == 0.0), "{e:?}");
    }

    #[test]
    fn a_skeleton_that_snaps_down_is_no_evidence_of_flight() {
        // What Kinect does when tracking settles (UCalgary subject4 Run6's first frames): the pelvis flat,
        // then 5 cm lower from one frame to the next, then flat; the feet read far up.
        let n = 30;
        let t = times(n);
        let up = vec![0.3; n];
        let pel: Vec<f64> = (0..n).map(|i| if i < 15 { 1.0 } else { 0.95 }).collect();
        let s = SupportSettings::default();
        let e = flight_evidence([&up, &up], [&up, &up], &pel, &t, &s);
        assert!(e.iter().all(|v| *v == 0.0), "{e:?}");
        // Without the rise gate the snap reads as a fall of about 1 g, and opens a flight context.
        let ungated = SupportSettings {
            ballistic_rise_s: 0.0,
            ..s
        };
        let e = flight_evidence([&up, &up], [&up, &up], &pel, &t, &ungated);
        assert!(e.iter().any(|v| *v >= 0.5), "{e:?}");
        let c = unsupported_costs(&e, &t, &ungated);
        assert!(c[..30].iter().all(|v| *v <= s.flight_context_cost), "{c:?}");
    }

    #[test]
    fn flight_context_and_the_lower_foot() {
        let n = 90;
        let t = times(n);
        let mut ev = vec![0.0; n];
        ev[45] = 1.0;
        ev[46] = 1.0;
        let s = SupportSettings::default();
        let c = unsupported_costs(&ev, &t, &s);
        assert_eq!(c[0], s.unsupported_cost);
        assert_eq!(c[45], 0.0);
        assert_eq!(c[40], s.flight_context_cost);
        // Both feet read moving (probabilities near 0), the left one lifted 12 cm: the right one carries.
        let (l, r) = (vec![0.01; n], vec![0.001; n]);
        let (up, down) = (vec![0.12; n], vec![0.02; n]);
        let pcost = [
            foot_lift_costs(&up, &up, &s),
            foot_lift_costs(&down, &down, &s),
        ];
        let d = decode_pair(
            [&l, &r],
            &t,
            &vec![s.unsupported_cost; n],
            [&pcost[0], &pcost[1]],
            0.15,
            0.45,
        );
        assert!(d[1].iter().all(|b| *b) && d[0].iter().all(|b| !*b));
    }

    #[test]
    fn a_lone_sample_of_evidence_opens_no_flight_context() {
        let n = 150;
        let t = times(n);
        let s = SupportSettings::default();
        // One sample alone: no context, "neither" costs what it costs anywhere, the sample itself included.
        let mut lone = vec![0.0; n];
        lone[75] = 1.0;
        let c = unsupported_costs(&lone, &t, &s);
        assert!(c.iter().all(|v| *v == s.unsupported_cost), "{c:?}");
        // Switched off, the sample opens its +-context_s as before.
        let off = SupportSettings {
            context_alone_s: 0.0,
            ..s
        };
        let c = unsupported_costs(&lone, &t, &off);
        assert_eq!(c[75], 0.0);
        assert_eq!(c[70], s.flight_context_cost);
        assert_eq!(c[50], s.unsupported_cost);
        // Two samples in a row (a flight over two samples), or two single samples 0.9 s apart (a hop and
        // the next): each opens its context.
        for other in [76, 102] {
            let mut ev = lone.clone();
            ev[other] = 0.6;
            let c = unsupported_costs(&ev, &t, &s);
            assert_eq!(c[75], 0.0);
            assert_eq!(c[70], s.flight_context_cost);
            assert!((c[other] - s.flight_context_cost * 0.4).abs() < 1e-12);
        }
        // 1.1 s apart, each is alone again; evidence under one half never opens a context.
        let mut ev = lone.clone();
        ev[108] = 1.0;
        ev[90] = 0.49;
        let c = unsupported_costs(&ev, &t, &s);
        assert!(c.iter().all(|v| *v == s.unsupported_cost), "{c:?}");
    }

    #[test]
    fn evidence_next_to_an_unseen_pelvis_is_cleared() {
        let n = 40;
        let t = times(n);
        let h = 0.1; // three 30 Hz samples either side
        let mut seen = vec![true; n];
        seen[20] = false;
        seen[21] = false;
        let mut ev = vec![1.0; n];
        clear_where_unseen(&mut ev, &seen, &t, h);
        let cleared: Vec<usize> = (0..n).filter(|&i| ev[i] == 0.0).collect();
        assert_eq!(cleared, (17..=24).collect::<Vec<_>>());
        assert!(ev.iter().all(|v| *v == 0.0 || *v == 1.0));
        // Everything seen, or windows of zero width: only the unseen samples themselves go.
        let mut all = vec![0.7; n];
        clear_where_unseen(&mut all, &[true; 40], &t, h);
        assert!(all.iter().all(|v| *v == 0.7));
        let mut ev = vec![1.0; n];
        clear_where_unseen(&mut ev, &seen, &t, 0.0);
        assert_eq!(
            (0..n).filter(|&i| ev[i] == 0.0).collect::<Vec<_>>(),
            vec![20, 21]
        );
    }

    #[test]
    fn a_foot_that_moves_in_flight_is_not_held_planted() {
        let n = 90;
        let t = times(n);
        let s = SupportSettings::default();
        // A hop: evidence of flight on samples 40-46 (a context from 25 to 61); the hopping foot, which the
        // classifier reads planted (0.9), moves at 0.8 m/s on 38-48; the other foot is held up (0.01).
        let mut ev = vec![0.0; n];
        for e in &mut ev[40..47] {
            *e = 1.0;
        }
        let ctx = flight_context(&ev, &t, &s);
        assert!(ctx[25] && ctx[61] && !ctx[24] && !ctx[62]);
        let mut v = vec![0.1; n];
        for x in &mut v[38..49] {
            *x = 0.8;
        }
        let fast = fast_foot_costs(&ev, &ctx, &v, &v, &s);
        assert!(fast[40..47].iter().all(|c| *c == s.fast_foot_cost));
        assert!(fast[..40].iter().chain(&fast[47..]).all(|c| *c == 0.0));
        let (hop, held) = (vec![0.9; n], vec![0.01; n]);
        let none = unsupported_costs(&ev, &t, &s);
        let zero = vec![0.0; n];
        let d = decode_pair([&hop, &held], &t, &none, [&fast, &zero], 0.15, 0.45);
        assert!((40..47).all(|i| !d[0][i] && !d[1][i]), "{:?}", d[0]);
        assert!(d[0][..35].iter().all(|b| *b) && d[0][52..].iter().all(|b| *b));
        // Without the cost the classifier's 0.9 keeps the plant through the flight.
        let d = decode_pair([&hop, &held], &t, &none, [&zero, &zero], 0.15, 0.45);
        assert!(d[0].iter().all(|b| *b));
        // A still foot (a kicker's standing foot under a pelvis that jolts), a fast one outside any context,
        // or only one of its joints fast: no cost.
        let still = fast_foot_costs(&ev, &ctx, &vec![0.3; n], &vec![0.3; n], &s);
        assert!(still.iter().all(|c| *c == 0.0));
        let lone = fast_foot_costs(&ev, &vec![false; n], &v, &v, &s);
        assert!(lone.iter().all(|c| *c == 0.0));
        let one = fast_foot_costs(&ev, &ctx, &v, &vec![0.3; n], &s);
        assert!(one.iter().all(|c| *c == 0.0));
        let off = SupportSettings {
            fast_foot_cost: 0.0,
            ..s
        };
        assert!(fast_foot_costs(&ev, &ctx, &v, &v, &off)
            .iter()
            .all(|c| *c == 0.0));
        // Without a context width, the context is wherever there is evidence.
        let wide = SupportSettings {
            context_s: 0.0,
            ..s
        };
        let c0 = flight_context(&ev, &t, &wide);
        assert_eq!(c0, ev.iter().map(|e| *e > 0.0).collect::<Vec<_>>());
    }

    #[test]
    fn settings_load_from_partial_json() {
        let s: SupportSettings = serde_json::from_str("{\"unsupported_cost\": 3}").unwrap();
        assert_eq!(s.unsupported_cost, 3.0);
        assert_eq!(s.lift_hi_m, SupportSettings::default().lift_hi_m);
        // Model files from before the moving foot's cost load with the shipped one.
        assert_eq!(s.fast_foot_cost, 4.0);
        assert_eq!(s.fast_foot_mps, 0.5);
    }
}
