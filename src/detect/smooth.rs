//! Temporal smoothing of per-sample plant probabilities: a two-state hidden Markov model (planted / not)
//! decoded by Viterbi.
//!
//! Emissions are the classifier's probabilities read as scaled likelihoods (log p for planted, log(1-p) for
//! not, p clamped to [1e-4, 1 - 1e-4]); the chance of switching state between two samples dt apart is
//! 1 - exp(-dt / switch_time_s), so irregular takes are handled and a 120 Hz take is not smoothed more than a
//! 30 Hz one. A single confident frame can still flip the state, a run of weak ones cannot. The evaluation
//! (docs/evaluation.md) compares it with plain thresholding at 0.5; both are followed by the segment clean-up.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SmoothingKind {
    /// Planted where p > 0.5.
    #[default]
    Threshold,
    /// Viterbi over the two-state HMM.
    Hmm,
    /// Both feet decoded together: Viterbi over both / left / right / neither, "neither" costing unless there
    /// is evidence of flight (`crate::support`, issue 17). One foot alone decodes as `Hmm`.
    Support,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Smoothing {
    pub kind: SmoothingKind,
    /// Mean time between state switches the HMM assumes (seconds).
    pub switch_time_s: f64,
    /// Decision threshold on the probability: planted where p > threshold (thresholding); for the HMM the
    /// emissions are divided by the threshold's odds, so a lone sample decides the same way.
    #[serde(default = "half")]
    pub threshold: f64,
    /// The pair decoder's settings (read by `Support` only; models written before it load with the defaults).
    #[serde(default)]
    pub support: SupportSettings,
}

fn half() -> f64 {
    0.5
}

impl Default for Smoothing {
    fn default() -> Self {
        Smoothing {
            kind: SmoothingKind::Threshold,
            switch_time_s: 0.3,
            threshold: 0.5,
            support: Default::default(),
        }
    }
}

/// Settings of the pair decoder (`super::support`, issue 17): the `support` field of a model's `smoothing`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SupportSettings {
    /// Log-score charged per sample on "neither foot planted" without any evidence of flight.
    pub unsupported_cost: f64,
    /// Lift evidence: the lowest of the four foot joints (both toes and ankles, height over their own floor
    /// levels) ramps from no evidence at `lift_lo_m` to full evidence at `lift_hi_m`; `lift_hi_m` 0 switches
    /// it off.
    pub lift_lo_m: f64,
    pub lift_hi_m: f64,
    /// Ballistic evidence: the pelvis's vertical acceleration (central difference over +-`ballistic_h_s`)
    /// ramps from none at `-ballistic_lo_g` g to full at `-ballistic_hi_g` g; only counted while the lowest
    /// foot joint is at least `ballistic_min_lift_m` up (a body sitting down also drops). `ballistic_hi_g`
    /// 0 switches it off.
    pub ballistic_lo_g: f64,
    pub ballistic_hi_g: f64,
    pub ballistic_h_s: f64,
    pub ballistic_min_lift_m: f64,
    /// A body falls ballistically only after it was launched: ballistic evidence also needs the pelvis to have
    /// risen at `ballistic_rise_mps` or faster (central difference over +-`ballistic_h_s`) within the
    /// `ballistic_rise_s` before the sample. A Kinect skeleton that snaps down when tracking settles (the
    /// pelvis 5 cm lower from one frame to the next, flat before and after) reads as a fall of about 1 g for a
    /// sample; without the rise it opened a flight context at the start of real walks and left the walker
    /// unsupported for half a second (docs/evaluation.md, "A fall needs a rise"). `ballistic_rise_s` 0
    /// switches the gate off.
    pub ballistic_rise_s: f64,
    pub ballistic_rise_mps: f64,
    /// Flight context: a sample within +-`context_s` of one with evidence 0.5 or more is in a stretch where
    /// flight happens (a run, a jump, a hop); there "neither" costs `flight_context_cost * (1 - evidence)`,
    /// elsewhere always `unsupported_cost`. A walker's noisy foot heights then never open a gap, and a runner's
    /// brief flights need no full evidence on every sample.
    pub context_s: f64,
    pub flight_context_cost: f64,
    /// A sample of evidence 0.5 or more opens a flight context only if another one lies within
    /// `context_alone_s` of it. A flight shows on two samples or more (ballistic evidence is a central
    /// difference over +-`ballistic_h_s`), or recurs with each stride of a run or each hop; one sample alone,
    /// with none for a second either side, is the pelvis jolting in a kick or in Kinect's tracking, and the
    /// context it opened let a kicker's or a walker's standing foot go unplanted for a second
    /// (docs/evaluation.md, "A lone sample of evidence"). 0 lets every such sample open a context.
    pub context_alone_s: f64,
    /// A foot whose lower joint (toe or ankle) is `foot_lift_hi_m` over its floor level costs
    /// `foot_lift_cost` more as planted (ramping from `foot_lift_lo_m`): where one foot must carry the body,
    /// the lower one does, even when the sensor reads it faster than the lifted one (the classifier's
    /// probabilities of both are then near 0, the lifted one's clamped by the height gate). The ramp starts
    /// above what a standing foot reads: on the CMU training copies a planted foot's lower joint reads up to
    /// 7.0 cm over its level (99th percentile; 8.3 cm at 99.5), on Bandai's copies it reads 5-10 cm on 9.4 %
    /// of planted frames, and the ramp from 5 cm shipped before charged those stances (docs/evaluation.md,
    /// "A standing foot's height").
    pub foot_lift_cost: f64,
    pub foot_lift_lo_m: f64,
    pub foot_lift_hi_m: f64,
    /// A foot clearly lifted costs `clear_lift_cost` more again as planted, ramping from `foot_lift_hi_m` to
    /// `clear_lift_hi_m` of its lower joint. Once the two costs pass `unsupported_cost` (shipped: from a lower
    /// joint about 10.6 cm up, where the foot-lift ramp's 14 alone pass 12), the decoder no longer plants a
    /// foot whose toe and ankle both read that far up just because the body needs a support; it plants the
    /// other foot or, where both read that far up, neither (docs/evaluation.md, "Where the real errors are").
    /// 0 switches it off.
    pub clear_lift_cost: f64,
    pub clear_lift_hi_m: f64,
    /// Seated evidence (`super::support::seated_evidence`): a body held by a seat, not by its feet. Full
    /// evidence on a sample where, over +-`seated_span_s`, the median height of each foot's lower joint (toe
    /// or ankle, over its floor level) is above `seated_lift_m`, the pelvis moves less than
    /// `seated_still_mps` along the floor (net, over the same span), and the pelvis stands less than
    /// `seated_reach_legs` leg lengths over the lower foot (knees bent under a seat: a stander's and a
    /// walker's pelvis stands about 1.1 leg lengths over the foot it stands on). `seated_lift_m` 0 switches it
    /// off.
    pub seated_lift_m: f64,
    pub seated_span_s: f64,
    pub seated_still_mps: f64,
    pub seated_reach_legs: f64,
    /// A foot that moves while the body is in flight carries no weight: inside a flight context
    /// (`context_s`), a foot whose toe and ankle both move faster than `fast_foot_mps` costs
    /// `fast_foot_cost` times the sample's evidence more as planted (`super::support::fast_foot_costs`). The
    /// speed is the reference rule's own limit for a planted foot (0.5 m/s, `crate::train::labels`). Without
    /// it, a hopper's foot the classifier read as planted (p up to 0.97 on CMU 49_02's Kinect-like copies,
    /// 2-6 cm up at 0.7-1.6 m/s) kept its plant through a hop whose evidence was full; a kicker's standing
    /// foot under a pelvis that jolts reads 0.26-0.35 m/s and is left alone (docs/evaluation.md, "A moving
    /// foot in flight"). 0 switches it off.
    pub fast_foot_cost: f64,
    pub fast_foot_mps: f64,
}

impl Default for SupportSettings {
    fn default() -> Self {
        // Chosen with examples/contact.rs on the protocol's data (docs/evaluation.md, "Issue 17: both feet decoded together"): lift
        // evidence off (a Kinect v2 walker reads all four foot joints over 5 cm on 5-13 % of frames in the good
        // range, and lift evidence let those frames go unsupported), ballistic evidence at 0.5-0.8 g after a
        // rise of 0.3 m/s within 0.5 s (docs/evaluation.md, "A fall needs a rise": 0.3 keeps every flight
        // of the runs, jumps and hops, 0.4 loses some of a slow jog's). The lifted-foot ramp (14 over 8-11 cm,
        // after 8 over 5-10 cm), the ballistic ramp (0.5-0.8 g, after 0.6-0.9) and the flight context's cost
        // (0.5, after 1) were chosen together on a 36-point grid: the point no worse than the decoder before on
        // any of the protocol's tracks with the largest summed gain (docs/evaluation.md, "A standing foot's
        // height"); chosen on the evaluation sets themselves, like the threshold. The seated evidence (feet
        // over 5 cm, median over +-0.5 s; pelvis under 0.8 leg lengths over the lower foot, between a sitter's
        // 0.58-0.99, median 0.68, on CMU 14_27 and a stander's or walker's 1.0-1.1; pelvis under 0.15 m/s along
        // the floor) was set from those distributions before it was scored; 0.3 m/s let a Kinect v2 walker who
        // starts slowly 4.5 m from the sensor, where it reads the skeleton compressed, count as seated
        // (docs/evaluation.md, "A seated body"). The moving foot's cost in flight (4 over 0.5 m/s) is the
        // smallest of a plateau: 4, 6, 8 and 12 give the same flights kept, 2 and 3 fewer; its speed is the
        // reference rule's, and a ramp over the strict and loose limits (0.25-0.8 m/s) keeps fewer flights
        // (docs/evaluation.md, "A moving foot in flight").
        SupportSettings {
            unsupported_cost: 12.0,
            lift_lo_m: 0.0,
            lift_hi_m: 0.0,
            ballistic_lo_g: 0.5,
            ballistic_hi_g: 0.8,
            ballistic_h_s: 0.067,
            ballistic_min_lift_m: 0.02,
            ballistic_rise_s: 0.5,
            ballistic_rise_mps: 0.3,
            context_s: 0.5,
            flight_context_cost: 0.5,
            context_alone_s: 1.0,
            foot_lift_cost: 14.0,
            foot_lift_lo_m: 0.08,
            foot_lift_hi_m: 0.11,
            clear_lift_cost: 4.0,
            clear_lift_hi_m: 0.15,
            seated_lift_m: 0.05,
            seated_span_s: 0.5,
            seated_still_mps: 0.15,
            seated_reach_legs: 0.8,
            fast_foot_cost: 4.0,
            fast_foot_mps: 0.5,
        }
    }
}

/// The pair decoder without any evidence of flight: neither foot planted always costs (issue 17's
/// "joint decoder without flight evidence" alternative).
pub const NO_FLIGHT_EVIDENCE: SupportSettings = SupportSettings {
    unsupported_cost: 12.0,
    lift_lo_m: 0.0,
    lift_hi_m: 0.0,
    ballistic_lo_g: 0.6,
    ballistic_hi_g: 0.0,
    ballistic_h_s: 0.067,
    ballistic_min_lift_m: 0.02,
    ballistic_rise_s: 0.0,
    ballistic_rise_mps: 0.0,
    context_s: 0.0,
    flight_context_cost: 12.0,
    context_alone_s: 0.0,
    foot_lift_cost: 8.0,
    foot_lift_lo_m: 0.05,
    foot_lift_hi_m: 0.10,
    clear_lift_cost: 0.0,
    clear_lift_hi_m: 0.15,
    seated_lift_m: 0.0,
    seated_span_s: 0.5,
    seated_still_mps: 0.15,
    seated_reach_legs: 0.8,
    fast_foot_cost: 0.0,
    fast_foot_mps: 0.5,
};

/// Decide planted / not per sample.
pub fn decide(p: &[f64], times: &[f64], s: &Smoothing) -> Vec<bool> {
    match s.kind {
        SmoothingKind::Threshold => p.iter().map(|v| *v > s.threshold).collect(),
        SmoothingKind::Hmm | SmoothingKind::Support => {
            viterbi_at(p, times, s.switch_time_s, s.threshold)
        }
    }
}

/// The HMM's emission scores: log p / threshold for planted, log (1 - p) / (1 - threshold) for not planted,
/// with p clamped to [1e-4, 1 - 1e-4] and the threshold to [1e-3, 1 - 1e-3].
#[derive(Clone, Copy, Debug)]
pub struct Emission {
    lt: f64,
    lnt: f64,
}

impl Emission {
    pub fn new(threshold: f64) -> Self {
        let thr = threshold.clamp(1e-3, 1.0 - 1e-3);
        Emission {
            lt: thr.ln(),
            lnt: (1.0 - thr).ln(),
        }
    }
    pub fn log(&self, p: f64, planted: bool) -> f64 {
        let v = p.clamp(1e-4, 1.0 - 1e-4);
        if planted {
            v.ln() - self.lt
        } else {
            (1.0 - v).ln() - self.lnt
        }
    }
}

/// The HMM's transition scores over a step of `dt` seconds: (log switch, log keep), where a switch has
/// probability 1 - exp(-dt / switch_time_s), clamped to [1e-12, 0.5].
pub fn transition_logs(dt: f64, switch_time_s: f64) -> (f64, f64) {
    let sw = (1.0 - (-dt.max(0.0) / switch_time_s.max(1e-6)).exp()).clamp(1e-12, 0.5);
    (sw.ln(), (1.0 - sw).ln())
}

pub fn viterbi(p: &[f64], times: &[f64], switch_time_s: f64) -> Vec<bool> {
    viterbi_at(p, times, switch_time_s, 0.5)
}

/// Viterbi with emissions p / threshold (planted) and (1 - p) / (1 - threshold) (not planted).
pub fn viterbi_at(p: &[f64], times: &[f64], switch_time_s: f64, threshold: f64) -> Vec<bool> {
    let n = p.len();
    if n == 0 {
        return Vec::new();
    }
    let em = Emission::new(threshold);
    let emit = |v: f64, planted: bool| em.log(v, planted);
    // score[s] = best log-probability of a path ending in state s; back[i][s] = previous state.
    let mut score = [emit(p[0], false), emit(p[0], true)];
    let mut back: Vec<[u8; 2]> = Vec::with_capacity(n);
    back.push([0, 1]);
    for i in 1..n {
        let (ls, lk) = transition_logs(times[i] - times[i - 1], switch_time_s);
        let mut next = [0.0; 2];
        let mut b = [0u8; 2];
        for s in 0..2 {
            let stay = score[s] + lk;
            let come = score[1 - s] + ls;
            if stay >= come {
                next[s] = stay;
                b[s] = s as u8;
            } else {
                next[s] = come;
                b[s] = (1 - s) as u8;
            }
            next[s] += emit(p[i], s == 1);
        }
        score = next;
        back.push(b);
    }
    let mut state = if score[1] > score[0] { 1u8 } else { 0u8 };
    let mut out = vec![false; n];
    for i in (0..n).rev() {
        out[i] = state == 1;
        state = back[i][state as usize];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hmm_removes_isolated_weak_flips_and_keeps_confident_runs() {
        let t: Vec<f64> = (0..40).map(|i| i as f64 / 30.0).collect();
        let mut p = vec![0.9; 40];
        p[10] = 0.4; // one weak dissent inside a plant
        for v in p.iter_mut().skip(25) {
            *v = 0.05; // a confident lift
        }
        let d = viterbi(&p, &t, 0.3);
        assert!(d[..25].iter().all(|b| *b));
        assert!(d[26..].iter().all(|b| !*b));
        let th = decide(&p, &t, &Smoothing::default());
        assert!(!th[10]);
    }
}
