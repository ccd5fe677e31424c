//! Issue 17's evaluation tracks, added to the protocol (`footplant eval --protocol`, `experiment`):
//!
//! * **Unambiguous frames** of the mocap-derived Kinect-like copies (ruling 3): a (frame, foot) pair counts when
//!   the reference rule on the clean clip gives the same label with strict limits (2.5 cm, 0.25 m/s) as with
//!   loose ones (6 cm, 0.8 m/s), carried over to the copy's frame, and both of the copy's neighbouring frames
//!   carry the same (shipped-rule) label. On real Kinect the protocol's labelled frames already are the
//!   unambiguous ones (clear lifts and the support rule, ruling 2).
//! * **Flight kept**: on motions with flight phases (runs, jumps, hops, dashes), the unambiguous frames where
//!   both feet are off the floor, and the share of them detected with neither foot planted.
//! * **Walking consistency** on the real Kinect v2 walks (UCalgary walks and limps, the Khokhlova walk): the
//!   share of frames with at least one foot planted, over the frames where the walker is in the sensor's good
//!   range ([`GOOD_RANGE_M`], pelvis depth).
//! * **Toe slide after `lock`** on the same walks: over every single-support stretch of the protocol's truth
//!   (one foot labelled planted by the support rule while the other is clearly lifted, 2 frames or more), how
//!   far the supporting toe joint of the locked take moves along the floor from where it was on the stretch's
//!   first frame (the largest horizontal distance). A missed plant leaves the sensor's slide in place.

use crate::eval::{Counts, Truth};
use crate::geom::Vec3;
use crate::pipeline::Detection;
use crate::take::{Role, Take, Tracking};
use std::collections::BTreeMap;

/// The Kinect v2 walker's good range: pelvis depth (camera z) 1.5-4 m. Measured on the real v2 walks
/// (`cargo run --release --example contact` with `FP_DEPTH=1`): all four foot joints read more than 5 cm up, which
/// a walker never is, on 4.7-13.0 % of frames at 1.5-4 m, against 12.7-23.6 % below 1.5 m and 20.1-78.3 %
/// beyond 4 m.
pub const GOOD_RANGE_M: (f64, f64) = (1.5, 4.0);

/// What the issue 17 tracks need of one evaluated take, besides its truth.
#[derive(Clone, Debug, Default)]
pub struct Tracks {
    /// Unambiguous truth (None: not counted on this track); for real takes the protocol's own truth.
    pub unambiguous: Option<Truth>,
    /// The motion has flight phases (runs, jumps, hops): its both-feet-off frames count for "flight kept".
    pub flight_motion: bool,
    /// Per frame: a walking frame in the good range (walking consistency), for the real v2 walks only.
    pub walking: Option<Vec<bool>>,
}

/// Accumulated issue 17 figures of one method on one data set.
#[derive(Clone, Debug, Default)]
pub struct ContactTally {
    pub unambiguous: [Counts; 2],
    pub unambiguous_by_motion: BTreeMap<String, Counts>,
    /// Flight frames (both feet unambiguously off the floor, flight motions): [kept, total].
    pub flight: [usize; 2],
    /// Walking frames in range: [at least one foot planted, total].
    pub walking: [usize; 2],
    /// Largest horizontal travel of the supporting toe per single-support stretch after `lock` (metres).
    pub slides_m: Vec<f64>,
    /// The same in the input take, before `lock` (metres).
    pub input_slides_m: Vec<f64>,
}

impl ContactTally {
    pub fn unambiguous_overall(&self) -> Counts {
        let mut c = self.unambiguous[0];
        c.add(&self.unambiguous[1]);
        c
    }
}

/// Motions with flight phases, by name (CMU categories, Bandai motions, Kinder-Gator names).
pub fn is_flight_motion(motion: &str) -> bool {
    let m = motion.to_ascii_lowercase();
    ["run", "jump", "hop", "dash", "jog", "jack"]
        .iter()
        .any(|w| m.contains(w))
}

/// Unambiguous truth of a Kinect-like copy (module docs): `labels` are the shipped rule's labels of the clean
/// clip, `strict` and `loose` the rule with issue 17's strict and loose limits, all per clean frame;
/// `copy_times` the copy's frame times.
pub fn unambiguous_truth(
    clean_times: &[f64],
    labels: &[Vec<bool>; 2],
    strict: &[Vec<bool>; 2],
    loose: &[Vec<bool>; 2],
    copy_times: &[f64],
) -> Truth {
    let carry = |l: &[bool]| crate::simulate::resample_labels(clean_times, l, copy_times);
    [0, 1].map(|foot| {
        let (l, s, o) = (
            carry(&labels[foot]),
            carry(&strict[foot]),
            carry(&loose[foot]),
        );
        let n = l.len();
        (0..n)
            .map(|i| {
                let agree = s[i] == o[i] && s[i] == l[i];
                let prev = i == 0 || l[i - 1] == l[i];
                let next = i + 1 >= n || l[i + 1] == l[i];
                (agree && prev && next).then_some(l[i])
            })
            .collect()
    })
}

/// Unambiguous truth of every copy of one clean clip (see [`unambiguous_truth`]).
pub fn unambiguous_for_copies(
    clean: &Take,
    labels: &[Vec<bool>; 2],
    copy_times: &[&[f64]],
) -> crate::error::Result<Vec<Truth>> {
    use crate::train::labels as lb;
    let strict = lb::reference_labels_with(clean, lb::STRICT_HEIGHT_M, lb::STRICT_SPEED_MPS)?;
    let loose = lb::reference_labels_with(clean, lb::LOOSE_HEIGHT_M, lb::LOOSE_SPEED_MPS)?;
    Ok(copy_times
        .iter()
        .map(|t| unambiguous_truth(&clean.times, labels, &strict, &loose, t))
        .collect())
}

/// Pelvis depth (|camera z|, metres) per frame; NaN where the pelvis is missing or the take has none. Real
/// Kinect takes keep the sensor's camera space (+y up, z depth).
pub fn pelvis_depth(take: &Take) -> Vec<f64> {
    let nj = take.n_joints();
    match take.joint(Role::Pelvis) {
        Some(j) => (0..take.n_frames())
            .map(|f| {
                if take.state(f, j) == Tracking::Missing {
                    f64::NAN
                } else {
                    take.positions[f * nj + j][2].abs()
                }
            })
            .collect(),
        None => vec![f64::NAN; take.n_frames()],
    }
}

/// The walking-consistency frames of a real walk: pelvis depth within [`GOOD_RANGE_M`].
pub fn walking_frames(take: &Take) -> Vec<bool> {
    pelvis_depth(take)
        .iter()
        .map(|d| (GOOD_RANGE_M.0..=GOOD_RANGE_M.1).contains(d))
        .collect()
}

/// Single-support stretches of a protocol truth: (foot, first frame, last frame), 2 frames or more, where the
/// foot is labelled planted and the other foot not planted.
pub fn single_support_stretches(truth: &Truth) -> Vec<(usize, usize, usize)> {
    let mut out = Vec::new();
    for foot in 0..2 {
        let n = truth[foot].len().min(truth[1 - foot].len());
        let on = |i: usize| truth[foot][i] == Some(true) && truth[1 - foot][i] == Some(false);
        let mut i = 0;
        while i < n {
            if on(i) {
                let s = i;
                while i + 1 < n && on(i + 1) {
                    i += 1;
                }
                if i > s {
                    out.push((foot, s, i));
                }
            }
            i += 1;
        }
    }
    out
}

/// Largest horizontal distance (along the floor `normal`) of the toe from its position on the stretch's first
/// frame, per stretch; stretches whose first toe position is missing are skipped.
pub fn toe_slides(
    positions: &[Vec3],
    n_joints: usize,
    toes: [usize; 2],
    normal: Vec3,
    stretches: &[(usize, usize, usize)],
) -> Vec<f64> {
    let horiz = |a: Vec3, b: Vec3| {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let up = crate::geom::dot(d, normal);
        let h = [
            d[0] - up * normal[0],
            d[1] - up * normal[1],
            d[2] - up * normal[2],
        ];
        crate::geom::dot(h, h).sqrt()
    };
    let mut out = Vec::new();
    for &(foot, s, e) in stretches {
        let p0 = positions[s * n_joints + toes[foot]];
        if p0.iter().any(|v| !v.is_finite()) {
            continue;
        }
        let m = (s..=e)
            .map(|f| positions[f * n_joints + toes[foot]])
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .map(|p| horiz(p0, p))
            .fold(0.0, f64::max);
        out.push(m);
    }
    out
}

/// Score one detection on the issue 17 tracks of its take. `truth` is the take's protocol truth (for the
/// single-support stretches of the slide measurement).
pub fn score(
    det: &Detection,
    take: &Take,
    motion: &str,
    truth: &Truth,
    tracks: &Tracks,
    tally: &mut ContactTally,
) -> crate::error::Result<()> {
    let lab = &det.labels;
    if let Some(u) = &tracks.unambiguous {
        let c = crate::eval::count(lab, u);
        for foot in 0..2 {
            tally.unambiguous[foot].add(&c[foot]);
            tally
                .unambiguous_by_motion
                .entry(motion.to_string())
                .or_default()
                .add(&c[foot]);
        }
        if tracks.flight_motion {
            for i in 0..lab[0].len().min(u[0].len()).min(u[1].len()) {
                if u[0][i] == Some(false) && u[1][i] == Some(false) {
                    tally.flight[1] += 1;
                    tally.flight[0] += (!lab[0][i] && !lab[1][i]) as usize;
                }
            }
        }
    }
    if let Some(w) = &tracks.walking {
        for (i, &in_range) in w.iter().enumerate() {
            if in_range {
                tally.walking[1] += 1;
                tally.walking[0] += (lab[0][i] || lab[1][i]) as usize;
            }
        }
        let stretches = single_support_stretches(truth);
        if !stretches.is_empty() {
            let settings = crate::lock::LockSettings::for_fps(crate::take::DEFAULT_FPS);
            let locked = crate::lock::lock(take, &det.ground.plane, [&lab[0], &lab[1]], &settings)?;
            let legs = crate::lock::legs(take)?;
            let toes = [legs[0].toe, legs[1].toe];
            let normal = det.ground.plane.normal;
            let nj = take.n_joints();
            tally
                .slides_m
                .extend(toe_slides(&locked.positions, nj, toes, normal, &stretches));
            tally
                .input_slides_m
                .extend(toe_slides(&take.positions, nj, toes, normal, &stretches));
        }
    }
    Ok(())
}

/// The q-quantile (0..1) of `v` (nearest rank), NaN when empty.
pub fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let k = ((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    s[k]
}

/// Issue 17's decoder measurements with the quick harness (examples/contact.rs), written into the report after
/// the ablations' lead-in so that a rerun of the protocol keeps them; docs/evaluation.md carries the same text.
pub const MEASURED: &str = r#"## Issue 17: both feet decoded together (measured with examples/contact.rs)

The issue 17 tracks (`src/eval/contact.rs`; `footplant eval --protocol` writes them for every method in "Issue 17 tracks: contact" when it is rerun) measured with the quick harness `examples/contact.rs`: the protocol's clips, copies, seeds and folds, the shipped recipe's SVM (CMU by held-out subject folds, Bandai and real Kinect with the all-CMU model), every decoder scored on the same models. Command, from the repository root (models are cached in /tmp, so a second list of decoders takes under a minute):

```sh
DECODERS="h@0.15@0.45,p@0.15@0.45@12@inf@inf@0.6@0.9@0.5@1@8" FP_MOTION=1 nice -n 10 cargo run --release --example contact
```

`h@S@T` is the per-foot HMM (shipped before issue 17); `p@S@T@C@LO@HI@BLO@BHI@CTX@CLO@FC` the pair decoder (`src/detect/support.rs`): "neither foot planted" costs C per sample; flight evidence from all four foot joints above LO-HI metres (`inf`: off) and from the pelvis's vertical acceleration below -BLO to -BHI g (BHI 0: off); within CTX seconds of a sample with evidence (a flight context) "neither" costs only CLO x (1 - evidence); a foot whose lower joint is 5-10 cm up costs FC more as planted. *Walking*: real Kinect v2 walks (UCalgary walks and limps, the Khokhlova walk), 4,169 frames with the pelvis 1.5-4 m from the sensor, share with at least one foot planted. *Slide*: the supporting toe's largest horizontal travel over each of the 30 single-support stretches of the real walks' truth after `lock` with the decoder's plants, 90th percentile (the median is 0.0 cm for every decoder; the input's own toe travels 2.0 cm median, 25.6 cm 90th percentile). *Unambiguous*: issue 17's ruling 3 (CMU 26,595 of 36,306 pairs, Bandai 7,601 of 8,988) and the real protocol's frames (8,519 pairs). *Flight*: runs, jumps and hops, the share of the unambiguous frames with both feet off the floor detected with neither foot planted.

| decoder | walking | slide p90 (cm) | real unambiguous | CMU unambiguous | Bandai unambiguous | flight kept CMU / Bandai / real | all frames CMU / Bandai / real |
|---|---|---|---|---|---|---|---|
| per-foot HMM `h@0.15@0.45` (shipped before) | 89.61 | 25.6 | 98.29 | 97.48 | 96.03 | 96.74 / 99.59 / 100.00 | 91.96 / 91.71 / 98.29 |
| pair, no flight evidence, no lifted-foot cost (`p@0.15@0.45@12@inf@inf@0.5@0`) | 100.00 | 14.4 | 84.34 | 84.85 | 94.88 | 0.00 / 0.00 / 0.00 | 81.59 / 91.40 / 84.34 |
| pair, no flight evidence, lifted-foot cost 8 (`...@0.5@0@0@0@8`) | 98.49 | 11.5 | 98.90 | 93.54 | 95.71 | 59.78 / 43.50 / 99.23 | 87.73 / 91.63 / 98.90 |
| pair, lift 4-8 cm + ballistic 0.5-0.8 g, cost 12 (`p@0.15@0.45@12@0.04@0.08@0.5@0.8`) | 96.67 | 14.4 | 97.84 | 96.25 | 96.29 | 85.02 / 80.89 / 100.00 | 90.30 / 92.60 / 97.84 |
| the same, cost 4 | 96.50 | 24.5 | 98.53 | 97.10 | 98.03 | 92.27 / 95.53 / 100.00 | 91.22 / 94.17 / 98.53 |
| lift 8-12 cm + ballistic 0.5-0.8 g, context 0.5 s at 2, lifted-foot 8 | 94.58 | 25.2 | 99.10 | 97.87 | 96.70 | 95.17 / 99.19 / 100.00 | 92.08 / 92.51 / 99.10 |
| lift 10-15 cm only, context 0.5 s at 1, lifted-foot 8 | 96.83 | 27.9 | 98.98 | 94.22 | 95.95 | 69.44 / 67.89 / 99.23 | 88.43 / 91.78 / 98.98 |
| **ballistic 0.6-0.9 g only, context 0.5 s at 1, lifted-foot 8 (shipped)** | **97.29** | 16.3 | **98.80** | 97.47 | 96.96 | 95.65 / 99.19 / 100.00 | 91.86 / 92.67 / 98.80 |
| the same, lifted-foot 12 | 96.59 | 16.3 | 99.17 | 97.68 | 96.57 | 95.77 / 99.19 / 100.00 | 92.00 / 92.30 / 99.17 |
| the same, context 0.3 s at 0 | 97.39 | 18.4 | 98.78 | 97.38 | 97.15 | 96.26 / 99.19 / 100.00 | 91.78 / 92.65 / 98.78 |
| the same, threshold 0.4 | 97.55 | 16.3 | 98.36 | 97.40 | 97.15 | 95.41 / 99.19 / 100.00 | 91.70 / 92.91 / 98.36 |

* **Without flight evidence the pair decoder cannot be shipped**: forced support everywhere plants a lifted foot whenever the sensor reads the supporting one faster (the UCalgary walk falls to 71.8 % on its unambiguous frames; the height gate clamps a lifted foot's probability at 0.01, which is above the near-0 probability of a supporting foot the sensor reads at 1-3.5 m/s), and every flight is lost. The lifted-foot cost fixes the first (real 98.90) but not the second (CMU flights 59.8 %).
* **Lift evidence opens gaps in walkers**: on the real v2 walks all four foot joints (filtered) read more than 5 cm up on 4.7-13.0 % of frames inside the good range (23.6 % below 1 m, 20.1 % at 4-4.5 m, 78.3 % beyond 4.5 m; `FP_DEPTH=1`), so any lift threshold a run's flight reaches also fires there. The ballistic pelvis does not: the shipped decoder takes its evidence from the pelvis alone.
* **The good range, 1.5-4 m of pelvis depth, from the same measurement**: the share of frames with all four foot joints over 5 cm, impossible for a walker, is 8.6-13.0 % at 1.5-3 m, 4.7-7.5 % at 3-4 m, 20.1-78.3 % beyond 4 m and 12.7-23.6 % below 1.5 m.
* **Where the targets stood with the decoder first shipped** (on the issue-17 branch, 64108a2; today's standing: "Issue 17's targets, where they stand" at the top; caveat: every setting of the table was chosen looking at these sets): walking consistency 97.29 % (target 97, met); real unambiguous 98.80 % (target 99.3, not met; the best decoder measured for it, lifted-foot cost 12, reaches 99.17 and drops walking to 96.59); CMU unambiguous 97.47 % and Bandai 96.96 % (target 98, not met); flights kept: Bandai 99.19 %, real 100 %, CMU 95.65 % (target 97, not met on CMU; the per-foot HMM keeps 96.74). All-frames accuracy moves CMU -0.10, Bandai +0.96, real +0.51 against the per-foot HMM.
* **By motion** (unambiguous accuracy, per-foot HMM / pair without flight evidence, lifted-foot 8 / shipped): motions below the 95 % target with the shipped decoder are CMU run + sudden stop (94.74 / 83.86 / 92.28), walk on uneven terrain (91.95 / 87.93 / 90.61), stairs (93.25 / 92.50 / 93.66), side steps (96.89 / 82.42 / 93.96), Bandai walk (91.50 / 94.84 / 93.64) and walk-left (93.62 / 96.45 / 94.63). One-leg balance (99.82 -> 100.00), boxing (98.37 -> 98.85), kicks (96.86 -> 99.34), hops and jumps (99.58 -> 99.75), sit/stand (95.48 -> 95.31), dance (99.18 -> 96.91), CMU walk (98.70 -> 97.96); Bandai dash 96.39 -> 97.83, run 97.50 -> 98.23.
* **Sit/stand's errors: a sitter's raised, still foot** (2026-12-24, on 60f04e7; `B=p@0.15@0.45@12@inf@inf;
  DECODERS="$B@0.5@0.8@0.5@0.5@14@4@0.02@0.5@0.3@0.15@0.08@0.11" FP_TAG=ms2 FP_MOTION=1 FP_ERRORS=all cargo run
  --release --example contact`). CMU sit/stand (14_27, 14_31; 94.86 % with the shipped decoder, 2,901 pairs) has
  149 unambiguous errors, all on CMU 14_27 ("sit on high stool, stand up"), and all false plants: the truth
  has the foot lifted, detection plants it (118 with the right foot planted alone, 24 with the left alone, 7
  with both). On 125 of them both feet read more than 4 cm over their levels in the Kinect-like copy and the
  other foot more than 6 cm (e.g. 14_27 frames 64-68: left toe 23-25 cm, right toe 7.2-7.6 cm, both slow): the
  sitter's feet are off the floor. On 115 of the 149 the SVM itself gives the foot p >= 0.45
  (a foot 7 cm up and still reads as standing to it); 34 are the pair decoder's, which leaves a body
  unsupported only with evidence of flight and puts the lower foot down (the per-foot methods score 95.55,
  svm thresholded, and 95.52, svm + hmm). Measured and not kept: evidence of a seated body, both thighs
  (hip to knee) 55-75 degrees from the floor's down direction ramped to 1, taken as flight evidence is (a
  scratch `FP_SEATED` switch in `pipeline::flight_evidence`): sit/stand 94.86 -> 94.90, walking consistency
  98.12 -> 97.95, real 99.12 -> 99.15, CMU 97.33 -> 97.34, Bandai and flights the same. On a high stool the
  thighs slope rather than lie flat, and the SVM's own probability outweighs a free "none" state.
* **Rerun on the merged code** (2026-12-22, after issues 18, 19 and 21 merged; every row below from this
  code, harness-trained models, the same folds, copies and seeds; `FP_PERTAKE=1` prints each real take's
  counts). The table above was measured on the issue-17 branch (commit 64108a2), before the track breaks of
  issue 18. On the merged code the real-Kinect truth was first judged on the whole take while detection ran
  per stretch, and the two takes with a body switch (UTKinect s03_e01, UCalgary sub5 Run6) had 279 of their
  pairs counted as errors (254 and 25, nearly all "planted" against a truth of lifted):
  real unambiguous fell to 95.73 % for a reason in the truth, not in the detector (`src/eval/mod.rs`,
  `real_kinect_truth`, now judges each stretch with its own floor, as detection does). With that fixed, the
  shipped recipe: walking **97.73 %**, slide p90 16.4 cm, real unambiguous **98.82 %** (8,159 pairs; 8,519 before issue 18 masked implausible frames and split the two takes), CMU
  unambiguous **97.38 %**, Bandai **96.96 %**, flights kept CMU / Bandai / real 95.29 / 99.59 / 100 %; all
  frames 91.73 / 92.66 / 98.82 %. The embedded `models/default.json` itself, scored on the same real and
  Bandai sets: real 98.77 %, Bandai 96.96 %, walking 97.68 %.
  `DECODERS="p@0.15@0.45@12@inf@inf@0.6@0.9@0.5@1@8" FP_TAG=base FP_MOTION=1 cargo run --release --example contact`
* **Training for contact** (`src/train/contact_labels.rs`: the reference rule plus the support rule on clips
  without flight; `src/simulate/slips.rs`: the stance slips calibrated on half the real subjects, on
  single-support frames, labels kept planted), measured on 2026-12-22 on the merged code with the per-stretch
  truth, shipped decoder, same folds, copies and seeds:
  `DECODERS="p@0.15@0.45@12@inf@inf@0.6@0.9@0.5@1@8" FP_LABELS=contact FP_SLIPS=1 FP_TAG=contact_slips FP_MOTION=1 nice -n 10 cargo run --release --example contact`
  (five models, about 5 minutes on one free core). Against the rerun of the shipped recipe above: walking
  97.92 % (+0.19), slide p90 16.4 cm (0), real unambiguous 98.64 % (-0.18), CMU unambiguous 97.29 % (-0.09),
  Bandai 96.62 % (-0.34), flights kept CMU / Bandai / real 94.69 / 99.59 / 100 % (-0.60 / 0 / 0). By real
  motion it gains on the Kinder-Gator kicks (97.80 -> 99.06) and loses on the Kinect v2 walk (97.16 -> 93.75)
  and the UCalgary walks (97.18 -> 96.13). An earlier writing of this paragraph gave real unambiguous -3.25
  points: it compared this run, on the merged code with the whole-take truth, against the table's row from the
  issue-17 branch; the loss was the truth's, on the two body-switch takes. **The shipped SVM stays as it
  was** (CMU only, reference labels, no slips): the contact labels lose more than they gain, by little. Since
  2026-12-25 a user trains that way with `footplant train mocap/*.bvh --labels contact --simulate 3 --slips`
  (in Python `fp.contact_labels(take)` and `fp.train(..., simulate=3, slips=True)`), the slips drawn from the
  harness's seeds (`train::recipe::with_slips`).
* **Training on the gait recordings** (the physical track's 42 Kinect-like copies of the force-plate and
  gait-event walks, all permissively licensed, added to every training set:
  `footplant eval --physical ../shared/data --physical-out /tmp/phys`, then `FP_GAIT=/tmp/phys FP_TAG=gait`
  with the command above). On the physical track itself, by held-out subject (each gait subject scored by a
  model trained on the 29 CMU clips' copies and the other five subjects'; `footplant train` on the CSV copies
  with their label files, then `footplant eval --physical --model`): **93.47 -> 94.28 %** per frame, five of
  six subjects up (WBDS19 91.94 -> 92.56, WBDS42 94.82 -> 95.59, btk-BELT_C 94.63 -> 96.15, c3dorg-matt
  90.83 -> 92.22, gaitalytics 91.76 -> 93.14; c3dorg-plugin 96.40 -> 96.10). The CMU-only model of that route
  (copies made by `footplant simulate`, so copies 1 and 2 keep the glitch runs that `train --simulate` leaves
  out; cross-validation chose nu 0.2) scores 93.47 %, the shipped model 93.35 %. On the other tracks (the
  harness, all gait copies in training; no gait subject is scored there): walking 98.28 % (+0.55), real
  unambiguous 97.78 % (**-1.04**: UTKinect 98.74 -> 96.42, the Kinect v2 walk 97.16 -> 90.91, the UCalgary walks
  97.18 -> 95.77), CMU 97.35 % (-0.03), Bandai 97.30 % (+0.34), flights CMU 95.77 % (+0.48). **Not shipped**:
  the physical track gains 0.8 points and the real Kinect takes lose 1.0; the real unambiguous target (99.3 %)
  is the one furthest from reach, and this moves away from it. Where the real errors come from (planted
  against lifted, or the reverse, and at which speeds) was not measured error by error then; it is
  now, in the next paragraph.
* **Training on the gait recordings, measured again with the shipped decoder** (2026-12-24, on 3979ff0: the
  lifted-foot cost over 8-11 cm, which that first measurement predates). Harness: `FP_GAIT=/tmp/phys
  FP_TAG=gait2 FP_MOTION=1 FP_PERTAKE=1 FP_ERRORS=1` with the harness command of "A standing foot's height"
  below (shipped decoder only; five models retrained with the 42 gait copies in every training set), against
  the same command without `FP_GAIT`. Physical track by held-out subject: `bash benches/gait_heldout.sh`
  (the CMU clips' copies made by `footplant simulate`, seeds 1-3, with their label files, plus the gait copies
  of the five other subjects; `footplant train` on the CSV copies with their labels, `footplant eval
  --physical ../shared/data --model` for each held-out subject; seven models, about 8 minutes; its last line
  pools the subjects' rounded figures by their pairs: 94.28 for the CMU-only model, whose own total is
  94.27).

  | training | walking | real unambiguous | real, without the both-feet-up pairs of takes without flight | CMU unambiguous | Bandai unambiguous | CMU flights kept | physical per frame, held-out subjects |
  |---|---|---|---|---|---|---|---|
  | CMU only (shipped) | 98.12 | 99.12 (72 errors) | 99.47 (34 of 6,475) | 97.33 | 97.49 | 96.14 | 94.27 (same route; the shipped model 94.70) |
  | CMU + the gait copies | **98.26** | 98.74 (103 errors) | **99.47** (34 of 6,475) | 97.26 | **97.92** | 95.29 | **95.17** |
  | CMU + the first of the three copies of each gait clip (`FP_GAIT` on a folder of the `_k0` copies; `GAIT_COPIES=k0 bash benches/gait_heldout.sh`) | 98.12 | 98.91 (89 errors) | 99.47 (34 of 6,475) | 97.14 | 97.57 | 96.62 | 94.79 |

  Per held-out subject (each scored by the model that left it out), CMU only -> with the gait copies:
  WBDS19 92.85 -> 93.87, WBDS42 96.37 -> 96.93, btk-BELT_C 94.55 -> 96.31, c3dorg-matt 86.67 -> 87.22,
  c3dorg-plugin 96.10 -> 96.70, gaitalytics 91.96 -> 92.94 %; heel strikes missed 12 -> 11-12 of 234, toe
  offs 6 -> 5 of 240 (per model), medians 13 / 20 ms. The real loss is all on the contested pairs: of the 38
  new real errors 31 are on frames where the truth has both feet clearly up in a take without flight (the
  decoder plants the lower foot there; "What the remaining 73 real errors are" below), 7 errors are gone and 7
  new elsewhere, and without those pairs both models make the same 34 errors. By motion, Bandai walk rises
  over 95 % (94.16 -> 95.46) and CMU side steps fall under it (95.79 -> 94.87); run + sudden stop 92.28 ->
  93.33, sit/stand 94.86 -> 94.52, stairs 93.54 -> 92.20, uneven terrain 86.40 -> 85.06; UCalgary walk 97.65
  -> 96.71, UTKinect 99.02 -> 98.34 (their both-feet-up pairs). With one gait copy per clip instead of three
  the physical gain halves (+0.52), CMU flights gain instead of losing (+0.48) and CMU loses 0.19: no share of
  the gait copies measured is no worse than CMU only on every track, and on the real track the 34 errors off
  the contested pairs are the same three times. **Not shipped this stop**: it meets the
  physical target (95 %, still under both BIKEs) and moves Bandai within 0.08 of 98 %, but loses CMU flights
  0.85 (target 97 %) and real unambiguous 0.38 as the protocol scores it. Shipping it also needs the gait
  clips' preparation (belt removal, 6 s windows, contact truth from events and plates, now in `eval::physical`)
  in the product's training room, `footplant train` reading it, and the physical track scored by held-out
  subject inside `eval` (the embedded model would have seen every gait subject).
  **Measured again after the floor fit's annealed start** (2026-12-24, on a95d2ee, the same two commands;
  harness `FP_TAG=gait3`): physical track by held-out subject 95.37 % for the CMU-only model of that route ->
  **96.25 %** with the gait copies (WBDS19 95.19 -> 96.15, WBDS42 96.25 -> 96.91, btk-BELT_C 94.47 -> 95.99,
  c3dorg-matt 94.44 -> 94.72, c3dorg-plugin 96.10 -> 96.70, gaitalytics 91.96 -> 92.94): above BIKE's 95.98 %,
  still under its first version's 96.48 %. On the other tracks against the shipped recipe (`FP_TAG=ms2`):
  walking 98.12 -> 98.16, real unambiguous 99.12 -> 98.75, CMU 97.33 -> 97.27, Bandai 98.11 -> 98.39, CMU flights
  kept 96.14 -> 95.29 %; by motion CMU side steps 95.79 -> 94.87 and dance 97.00 -> 95.87, stairs 93.54 -> 92.20,
  Bandai walk-left 96.90 -> 98.00. The same trade as before the floor fit, so still not shipped.
* **Where the real errors are, error by error** (2026-12-23; `FP_ERRORS=1` with the command above prints every
  real-Kinect unambiguous-frame error of the first decoder: take, frame, foot, truth, both decisions and
  probabilities, both feet's toe and ankle heights over their levels and toe speeds). The shipped decoder
  before this paragraph made 96 errors on 8,159 pairs (98.82 %):
  * 51 on frames whose truth has **both feet clearly lifted** (toe and ankle over 10 cm, unfiltered), where the
    decoder planted one (29 on UTKinect, 24 on the UCalgary walks, 3 on the Kinect v2 walk). The decoder already
    says "neither" on 1,633 of the 1,684 such pairs of the takes without flight; the 51 are short spans inside a
    plant, where the lifted-foot cost (8) and the foot's emission stayed under the unsupported cost (12) once the
    switch costs were added. Only 66 of the walking track's 4,139 frames carry such a truth, so the walking and
    the unambiguous targets do not contradict each other there.
  * 30 on **support-rule frames decoded "neither"** (one foot clearly up, the other within 5 cm): a flight
    context opened by the pelvis (kicks, the first frames of a take) with a supporting foot the sensor reads at
    0.1-3 m/s (11 Kinder-Gator, 12 UCalgary, 5 UTKinect, 2 Kinect v2 walk).
  * 4 on the first frames of a "raise your hand" take (all planted by its protocol; the right foot read 5-8 cm
    up), 11 others where the decoder planted the wrong foot.
* **Shipped from it: a clearly lifted foot costs as much as no support.** `SupportSettings::clear_lift_cost`:
  on top of the lifted-foot cost (8 over 5-10 cm of the foot's lower joint) a second ramp adds 4 from 10 to
  15 cm, so a foot whose toe and ankle both read 15 cm up costs the full unsupported cost as planted. Same
  models, folds, copies and seeds (`DECODERS="p@0.15@0.45@12@inf@inf@0.6@0.9@0.5@1@8@0,p@0.15@0.45@12@inf@inf@0.6@0.9@0.5@1@8"`,
  the trailing `@0` is the decoder before):

  | decoder | walking | slide p90 (cm) | real unambiguous | CMU unambiguous | Bandai unambiguous | flight kept CMU / Bandai / real | all frames CMU / Bandai / real |
  |---|---|---|---|---|---|---|---|
  | before (clear-lift cost 0) | 97.73 | 16.4 | 98.82 | 97.38 | 96.96 | 95.29 / 99.59 / 100.00 | 91.73 / 92.66 / 98.82 |
  | **clear-lift cost 4 over 10-15 cm (shipped)** | **97.63** | 16.4 | **99.03** | **97.40** | 96.93 | 95.29 / 99.59 / 100.00 | 91.74 / 92.63 / 99.03 |

  Real errors 96 -> 79; no real take loses a pair, seven gain (UTKinect s03_e01 +4, s02_e01 +3, UCalgary sub6
  Run1 +3, ...). The cost was chosen on these sets (4 trials: 4 or 8 over 10-15 cm, 4 over 10-12 cm give the same
  99.03; 8 over 12-20 cm 98.91; one ramp to 12 over 5-15 cm instead of the two: real 97.51, walking 98.31), so
  the gain is also given by halves of the real subjects (sorted, alternating): 98.55 -> 98.81 % and 99.12 ->
  99.28 %. By motion: UTKinect 98.74 -> 99.10, UCalgary walks 97.18 -> 97.54, limps 97.24 -> 97.44,
  Kinder-Gator kicks 97.80 -> 98.74; CMU walk 97.77 -> 98.27, side steps + backwards walk 94.01 -> 93.95,
  Bandai walk 93.59 -> 93.48. The physical track is unchanged (93.35 %, every subject the same; `footplant eval
  --physical`), and so are the glitch checks of issue 18 (`cargo test --release --test glitches`: 99.81 / 98.77 /
  99.17 %, the same takes under 95 %).
* **Measured and not shipped, against the 30 "neither" errors: a standing foot closes the flight context.**
  Where a foot's toe and ankle both read under G over their levels, "neither" costs the full 12 even in a flight
  context. G = 3 / 4 / 5 cm: real 99.04 / 99.08 / 99.11 %, but CMU flights kept 93.36 / 91.55 / 89.37 % and
  Bandai's 89.84 / 86.18 / 82.52 % (a runner's trailing foot reads that low on the noisy copies); only where that
  foot is also slower than 1 m/s: real 98.88 %, flights 94.81 / 98.78 %; 0.5 m/s: 98.85 %, 94.81 / 99.59 %. The
  supporting foot the sensor slides reads as fast as a runner's, so the gate cannot tell them apart.
* **Where the real target stands:** 99.03 % against 99.3 %, 79 errors where 57 would meet it (99.11 %, 73
  errors, since "A fall needs a rise" below). 35 are frames
  with both feet read clearly up (the decoder planted the lower one, whose filtered joint reads under 10 cm
  while the truth's unfiltered 5-frame median reads over), 30 the flight-context gaps above.
* **The CMU copies' errors, the same way** (`FP_ERRORS=all`): 691 on 26,595 unambiguous pairs (97.40 %). 382
  are frames whose clean-clip truth has both feet unplanted where the decoder planted one: 127 on 14_27 (sitting
  on a high stool, feet on its rung: the body rests on the stool, and the decoder, which reads flight only from a
  ballistic pelvis, has no evidence for "neither"), 50 on the uneven terrain, 44 on the dance, 30 on the boxing,
  19 on the stairs (a foot on a step is over the floor level). 118 have both feet planted where the truth lifts
  one, 51 are flight-context gaps like the real takes' and 140 the wrong foot or a late edge. Over the clips
  without flight the decoder already agrees with 5,219 of the 5,562 both-unplanted pairs.
* **Measured and not shipped: ballistic evidence only while every foot joint is higher.** Evidence counts today
  while the lowest of the four foot joints is 2 cm up (`ballistic_min_lift_m`); at 3 / 4 / 5 cm (the harness's
  `@BML`): real 99.12 / 99.15 / 99.18 %, CMU 97.39 / 97.20 / 96.80 %, Bandai 96.93 / 96.68 / 96.82 %, flights
  kept on CMU 95.17 / 93.96 / 93.12 % and on Bandai 99.59 / 95.93 / 95.53 % (walking 97.63-97.68 %). At 3 cm it
  buys 7 real pairs with CMU flights, a target already missed, moving further away.
* **The flight context's cost, and a seat, probed** (2026-12-23, the command above with several decoders). Inside
  a flight context "neither" costs CLO x (1 - evidence), CLO 1 shipped: CLO 2 / 3 / 5 give real unambiguous
  99.03 / 99.07 / 99.18 %, CMU 97.27 / 97.07 / 96.80 %, Bandai 97.26 / 97.22 / 97.07 %, CMU flights kept
  94.57 / 92.03 / 90.34 %; a 0.3 s context at CLO 2: real 99.09 %, CMU 97.05 %, Bandai 97.47 %, CMU flights
  93.48 %. Each point the real track gains costs CMU's flights. CMU 14_27 (sitting on a high stool, 127 of CMU's
  691 errors) would need evidence of a seat; its pelvis reads 0.92-1.10 leg lengths over the floor through the
  clip (pelvis height over the fitted floor, divided by the take's leg length, on the clean BVH), where most
  walking and running clips' medians are 1.08-1.14 (1.03 for an exaggerated stride), so pelvis height cannot tell that seat from standing. Not
  built.
* **Bandai's errors are not the copies' impossible depths** (2026-12-23). Bandai's walks cover up to 8 m, so
  a copy whose mean pelvis the simulator puts 2-3.5 m from the sensor walks through and behind it: 2,300 of
  Bandai's 7,601 unambiguous pairs have the pelvis outside Kinect's tracking range (0.8-4.5 m). Scored apart
  (`FP_DEPTHERR=0.8:4.5 FP_ERRORS=all` with the command above; `DEPTH` lines), the copies are as accurate outside the
  range as in it: Bandai 96.78 % outside, **97.00 %** in range (96.93 % in all), CMU 97.16 % of 1,373 outside,
  97.41 % of 25,219 in range, real Kinect 96.32 % of 163 outside, 99.09 % of 7,996 in range. Scoring only the
  range would move Bandai by 0.07 points. In the walking track's good range (1.5-4 m, `FP_DEPTHERR=1.5:4`):
  Bandai 97.46 % of 3,984 pairs (96.35 % of the 3,617 outside), CMU 97.38 % (97.51 % outside), real 99.20 % of
  7,164 (97.79 % outside). The protocol keeps every frame: the range is not what holds Bandai under 98 %. What the Bandai errors are
  instead: of its 233 errors, 212 are planted in the truth, and on 91 of those the foot's lower joint reads more
  than 10 cm over its floor level (68 of them slower than 0.3 m/s, the classifier's probability near 0.01). On
  `dataset-1_walk_tired_001` both feet read 10-25 cm up through frames 143-245 while the clean clip has them on
  the floor. Copies of that clip made with `footplant simulate --seed 0/1/2` show the same (their stance feet
  read 10-22 cm up in the second half, `footplant info --json` gives floor residuals of 4.8 / 1.7 / 2.5 cm),
  over a walk from 6-7 m to behind the sensor. A per-joint floor level that is one number per take cannot follow that; a
  level that follows depth is the sink guard's problem again (docs/reliability.md): on the real Kinect v2 walks
  it moves the support rule's truth with it.
* **A fall needs a rise** (2026-12-24; shipped). Of the 79 real errors, 11 were the first frames of two UCalgary
  walks (subject4 Run6 frames 5-9, subject6 Run3 frames 1-4 and 18) decoded "neither" with a foot on the floor.
  Their cause is how Kinect v2 starts to track: the first frames hold the feet 15-45 cm up, then the whole
  skeleton snaps down (subject4 Run6: the pelvis 4.6 cm lower from frame 3 to frame 4, flat before and after).
  The central difference over +-2 frames reads that step as a pelvis falling at 0.96 g, a full sample of ballistic
  evidence, and the flight context it opens left the walker unsupported for half a second. A body only falls
  ballistically after something launched it, so ballistic evidence now also needs the pelvis to have risen at
  0.3 m/s or faster (central difference over +-`ballistic_h_s`) within the 0.5 s before the sample
  (`SupportSettings::ballistic_rise_s` / `ballistic_rise_mps`; unit tests
  `a_skeleton_that_snaps_down_is_no_evidence_of_flight` and `evidence_from_lifted_feet_and_a_falling_pelvis`
  in `src/detect/support.rs`). Standing still (the three Kinder-Gator "raise your hand" takes), the pelvis's
  vertical velocity by the same central difference has a robust standard deviation of 0.01-0.05 m/s (HipCenterY,
  a few lines of Python, not kept); a jogger's pelvis, rising and falling 5-7 cm at 2.6-2.8 steps a second,
  rises at about 0.4-0.6 m/s before each flight, and a jump's at 1-3 m/s. Same models, folds,
  copies and seeds (`...@RS@RV` in the harness; the row before is `@0@0`):

  ```sh
  B="p@0.15@0.45@12@inf@inf@0.6@0.9@0.5@1@8@4@0.02"; DECODERS="$B@0@0,$B@0.7@0.2,$B@0.5@0.3,$B@0.7@0.3,$B@0.7@0.4" FP_TAG=base FP_MOTION=1 cargo run --release --example contact
  target/release/footplant eval --physical ../shared/data   # the physical column, each setting written into a copy of models/default.json, given with --model
  ```

  | ballistic evidence needs | walking | slide p90 (cm) | real unambiguous | CMU unambiguous | Bandai unambiguous | flight kept CMU / Bandai / real | physical per frame |
  |---|---|---|---|---|---|---|---|
  | no rise (before) | 97.63 | 16.4 | 99.03 | 97.40 | 96.93 | 95.29 / 99.59 / 100.00 | 93.35 |
  | a rise of 0.2 m/s within 0.7 s | 97.66 | 11.5 | 99.11 | 97.39 | 96.93 | 95.29 / 99.59 / 100.00 | - |
  | **0.3 m/s within 0.5 s (shipped)** | **98.02** | **11.5** | **99.11** | 97.33 | **97.12** | 95.29 / 99.59 / 100.00 | **93.55** |
  | 0.3 m/s within 0.3 / 0.7 / 1.0 s | 98.02 | 11.5 | 99.11 | 97.31 / 97.33 / 97.36 | 97.12 / 96.96 / 96.96 | 95.29 / 99.59 / 100.00 | 93.55 (each) |
  | 0.4 m/s within 0.7 s | 98.02 | 11.5 | 99.11 | 97.34 | 97.17 | 94.69 / 99.59 / 100.00 | 93.69 |
  | 0.5 / 0.6 m/s within 0.7 s | 98.16 / 98.38 | 11.5 | 99.13 / 99.22 | 97.03 / 96.66 | 97.21 / 97.41 | 91.79 / 90.46 CMU | - |

  0.3 m/s is the fastest rise that loses no flight of the runs, jumps and hops (0.4 loses some of a slow
  jog's on CMU); within 0.5 s covers a jump's rise to its fall (about 0.35 s) and is as good as 0.7 or 1.0 s on
  every track but Bandai's. The settings were chosen on these sets (nine rows). What it moves:
  * Real Kinect: 79 -> 73 errors on 8,159 pairs (`FP_PERTAKE=1`, the counts of every take before and after):
    UCalgary subject4 Run6 +5 and subject6 Run3 +5 (the snaps), UTKinect s01_e02 +1; UCalgary subject1 Run5
    -3 (frames 9-11, both feet read over 10 cm up: a flight context the ungated evidence opened there had let
    "neither" through; now the lower foot, 10-11 cm up, is planted),
    subject13 Run1 -1, the Khokhlova walk -1. By motion: UCalgary limp 97.44 -> 98.82 %, walk 97.54 -> 97.42,
    the Kinect v2 walk 97.16 -> 96.59 (one pair), UTKinect 99.10 -> 99.13.
  * The walking track gains 0.39 points, and the supporting toe's slide after `lock` over the real walks'
    single-support stretches drops from 16.4 to 11.5 cm at the 90th percentile: the snapped first frames were
    where the lock let the supporting foot go.
  * Physical truth (`footplant eval --physical ../shared/data`): 93.35 -> **93.55 %** per frame (WBDS19
    91.27 -> 91.48, WBDS42 95.34 -> 95.64, the other four subjects the same), heel strikes missed 18 -> 17 of
    234, toe offs 11 -> 10 of 240, median timing 20 / 20 ms unchanged.
  * CMU -0.07 points: the walk on uneven terrain 90.42 -> 88.70 % (likely stepping down from a raised surface, a
    fall nothing launched; not traced frame by frame), sit/stand 95.35 -> 95.07, side steps + backwards walk 93.95 -> 93.85. Bandai walk-left
    94.63 -> 95.72 % (now over the 95 % motion target), walk 93.48 -> 93.59.
  * The glitch checks of issue 18 (`cargo test --release --test glitches -- --nocapture`): scrambled 99.81 %,
    jump 99.33 %, zeros 99.16 %, the same takes under 95 % as before.
* **Every method on the issue 17 tracks, first full table** ("Issue 17 tracks: contact" above, `footplant eval
  --protocol` rerun on 2026-12-24 at 7459718; every row trained on the same folds, the baselines and KNN fitted on
  the same takes as the SVM, and the shipped row equal to the harness's). Against issue 17's "beats every
  threshold baseline and KNN on every track":
  * walking consistency 98.02 % (best other: the velocity threshold, 86.59 %); supporting toe slide after `lock`
    11.5 cm at p90 (best other 20.6 cm, height); real unambiguous 99.11 % (KNN 97.57 %); CMU 97.33 % (height +
    velocity 92.49 %); Bandai 97.12 % (velocity 91.01 %); physical 93.55 % (velocity 90.95 %, the table in
    "Physical track"): **ahead on each**;
  * flights kept: 95.29 / 99.59 / 100 % against height + velocity's 97.10 / 100 / 100 % and velocity's 94.69 /
    100 / 93.85 %: **behind on CMU and Bandai**. Flight kept is the recall of one state, and a detector that
    plants less keeps more of it: height + velocity plants so little that it is at 92.49 % on CMU's
    unambiguous frames, 83.74 % on Bandai's and 83.31 % walking. Still, read as the issue writes it, that bullet
    is not met on this track.
  * By motion, the shipped decoder is under 95 % on Bandai walk (93.59), CMU run + sudden stop (92.28), side
    steps (93.96), side steps + backwards walk (93.85), stairs (93.48) and walk on uneven terrain (88.70); every
    real Kinect motion is at 96.59 % or more.
* **What the remaining 73 real errors are, and a question for the protocol** (`FP_ERRORS=1 FP_PERTAKE=1` with
  the harness command, shipped decoder; the `BOTH` lines give, per take, the pairs whose truth has both feet
  clearly up and how many the decoder leaves unplanted). 40 of the 73 are on frames of takes without flight
  whose truth has **both** feet clearly up (toe and ankle over 10 cm, 5-sample median): 1,684 such pairs over
  the 120 takes without flight, of which the decoder leaves 1,644 unplanted as the truth asks. In a take without
  flight (walks, kicks, one-leg stances) a body cannot have both feet off the floor, so on those frames the
  sensor has at least one foot wrong and no per-foot truth is known; yet the protocol scores them as both
  lifted, which rewards the decoder for leaving a walker unsupported, the very thing the walking track counts
  against it. Scored without them, the real track would be at 99.49 % of 6,475 pairs. The protocol is left as
  it is (its definition predates this detector, and changing the truth after reading the detector's errors is
  for the issue's owner to rule); the figure is here to show where the ceiling of the current truth comes from.
* **Measured and not shipped with it: a lifted foot costing as much as no support.** With the rise gate the
  walking track has room, so the lifted-foot cost (`foot_lift_cost`, over 5-10 cm of the foot's lower joint)
  was raised again (`...@FC@4@0.02@0.7@RV`; rise within 0.7 s):

  | lifted-foot cost, rise | walking | real unambiguous | CMU unambiguous | Bandai unambiguous | CMU flights kept | physical per frame |
  |---|---|---|---|---|---|---|
  | 8, 0.3 m/s (the shipped cost) | 98.02 | 99.11 | 97.33 | 96.96 | 95.29 | 93.55 |
  | 10, 0.3 m/s | 97.75 | 99.23 | 97.43 | 96.75 | 95.29 | 93.39 |
  | 12, 0.3 m/s | 97.34 | **99.31** | 97.61 | 96.55 | 95.41 | 93.01 |
  | 12, 0.4 m/s | 97.34 | **99.31** | 97.62 | 96.71 | 94.81 | 93.16 |

  Cost 12 meets both real-Kinect targets at once (walking >= 97 %, real unambiguous >= 99.3 %: 56 errors where
  57 is the most the target allows) and lifts CMU stairs from 93.48 to 97.03 %. It was not shipped: it costs
  the physical track, whose force plates and annotated events are the strongest truth the project has, 0.5
  points (93.55 -> 93.01 %), and Bandai 0.6, for one pair over the real target on a setting chosen on that
  same set.
* **Measured and not shipped: evidence of a seat** (for CMU 14_27, sitting on a high stool, 135 of CMU's 691
  errors before the rise gate). Both thighs leaning from the floor's normal (the hip's height over the knee's per unit of thigh
  length, the more upright thigh under 0.5-0.8) as a third kind of flight evidence: CMU unambiguous 97.40 ->
  97.50 % (sit/stand 95.35 -> 96.04), walking 97.63 -> 97.49 % at every threshold tried (the Kinect v2
  walkers lose it on frames where the thighs read that far from vertical; not traced further), real 99.03 ->
  99.06 %. On the stool the thighs read only 57-63 degrees from vertical (verticality 0.46-0.55 on the clean
  clip), and 111 of 14_27's 143 errors (`FP_ERRORS=all`, shipped decoder) are a foot whose lower joint reads
  2-10 cm up, planted with a probability over 0.5: no flight evidence reaches those.
* **Measured again with the rise gate, not shipped: ballistic evidence only while every foot joint is 3 or 4 cm
  up** (2 cm shipped; `...@8@4@0.03` / `@0.04`): real 99.19 / 99.22 %, CMU 97.31 / 97.13 %, Bandai 97.12 /
  96.87 %, CMU flights kept 95.17 / 93.96 %, walking 98.02 % each. The same trade as without the gate (above):
  a few real pairs for flights, a target already missed, moving further away.
* **Measured and not shipped: evidence only from runs of two samples or more** (a prototype, not kept): walking
  98.02 %, real 99.24 %, CMU 97.24 %, Bandai 97.15 %, but flights kept 93.96 / 98.78 % on CMU / Bandai: a
  runner's flight often holds one sample of full evidence. The rise tells a snap from a flight without that loss.
* **A standing foot's height** (2026-12-24; shipped). The lifted-foot cost began at 5 cm: a foot whose lower
  joint (toe or ankle, filtered, over its own floor level) read 5-10 cm up cost up to 8 more as planted. What
  a foot that the truth says is planted reads there (`FP_STANCEH=1 FP_ERRORS=all` with the command above,
  `STH` lines; the heights do not depend on the decoder):

  | set | planted pairs | 95th / 98th / 99th / 99.5th percentile (cm) | share 5-7.5 / 7.5-10 cm |
  |---|---|---|---|
  | CMU copies (the training data's simulator) | 11,514 | 3.6 / 5.6 / 7.0 / 8.3 | 1.65 / 0.45 % |
  | Bandai copies | 4,030 | 7.7 / 10.4 / 12.1 / 13.4 | 6.48 / 2.88 % |
  | real Kinect (support rule) | 2,999 | 3.3 / 4.0 / 4.4 / 5.2 | 0.33 / 0.10 % |

  A foot the truth lifts reads over 10 cm on 95 % of the real pairs (the truth's own rule, unfiltered) and
  over 2.0 / 1.2 cm on 95 % of the CMU / Bandai ones. So the ramp from 5 cm charged standing feet on the
  copies: 2.1 % of CMU's planted pairs and 9.4 % of Bandai's sit at 5-10 cm. Moving the ramp up and making it
  steeper trades real-Kinect pairs (a lower joint read 8-12 cm up, both feet lifted in the truth) against
  Bandai and the physical track; the flight context's cost and the ballistic ramp trade CMU against Bandai.
  The three were chosen together on a grid of 36 (ramps 7.5-11 / 7.5-12 / 8-11 / 8-12 cm at cost 12 / 14 /
  16, each with ballistic 0.5-0.8 g and context cost 0.5, 0.6-0.9 g and 0.5, 0.5-0.8 g and 0.7; about 40
  more settings were tried on the way), by one rule: no worse than the decoder before on any track (walking,
  slide, real, CMU, Bandai, flights kept, physical), then the largest summed gain. The choice was made on
  the evaluation sets themselves, like the threshold's; that every track moves the same way or stays put is
  what argues it is not one set's noise. Command: `B=p@0.15@0.45@12@inf@inf; DECODERS="$B@0.6@0.9@0.5@1@8@4@0.02@0.5@0.3@0.15@0.05@0.10,..."
  FP_TAG=base cargo run --release --example contact` (`@CLH@FLLO@FLHI` are the clear-lift ramp's top and the
  lifted-foot ramp; unset fields take the build's shipped values, so the commands of the rows above this
  paragraph, measured with the 5-10 cm ramp, need `@0.15@0.05@0.10` added since 4e4e897); physical: the same settings in a copy of models/default.json, `footplant eval --physical
  ../shared/data --model COPY`.

  | decoder (`B@BLO@BHI@CTX@CLO@FC@...@FLLO@FLHI`) | walking | real | CMU | Bandai | flights CMU / Bandai / real | physical |
  |---|---|---|---|---|---|---|
  | before: 0.6-0.9 g, context cost 1, lifted-foot 8 over 5-10 cm | 98.02 | 99.11 (73 errors) | 97.33 | 97.12 | 95.29 / 99.59 / 100 | 93.55 |
  | lifted-foot 14 over 8-11 cm only | 98.21 | 99.12 | 97.18 | 97.82 | 94.93 / 99.59 / 100 | 94.70 |
  | the same, ballistic 0.5-0.8 g | 98.21 | 99.12 | 97.27 | 97.74 | 95.17 / 99.59 / 100 | 94.70 |
  | the same, context cost 0.5 (0.6-0.9 g) | 98.12 | 99.12 | 97.26 | 97.57 | 96.14 / 99.59 / 100 | 94.70 |
  | ballistic 0.5-0.8 g and context cost 0.5, the lifted-foot cost as before | 97.95 | 99.11 | 97.50 | 96.79 | 96.26 / 99.59 / 100 | 93.55 |
  | **all three (shipped)** | **98.12** | **99.12** (72) | **97.33** | **97.49** | **96.14** / 99.59 / 100 | **94.70** |
  | the same, lifted-foot 12 over 7.5-11 cm | 98.07 | 99.13 | 97.35 | 97.47 | 96.14 / 99.59 / 100 | 94.57 |
  | the same, lifted-foot 12 over 8-12 cm | 98.38 | 98.32 | 97.19 | 97.58 | 96.14 / 99.59 / 100 | 94.85 |
  | the same, lifted-foot 20 over 7.5-11 cm, clear-lift to 16 cm | 97.66 | 99.30 (57) | 97.44 | 97.28 | 96.14 / 99.59 / 100 | 94.20 |
  | the same, lifted-foot 20 over 7-10 cm | 96.83 | 99.35 | 97.53 | 96.68 | 96.14 / 99.59 / 100 | 93.72 |

  The slide's 90th percentile is 11.5 cm in every row. Around the shipped point, switch time 0.1 / 0.15 / 0.2
  s, threshold 0.4 / 0.45 / 0.5 and unsupported cost 10 / 12 / 14 (27 settings, the same commands): none is
  no worse on every track; threshold 0.4 gains the physical track 0.1 and Bandai 0.1 and loses CMU flights
  0.6, cost 10 gains real 0.06 and loses walking 0.13. The real target (99.3 %) is reached on the same curve,
  with a ramp that charges 7-10 cm feet more, at the price of the physical track and Bandai (last two rows);
  the row that meets it does so with 57 errors, the most the target allows, on a setting chosen on that set,
  and was not shipped. On the physical track (`footplant eval --physical ../shared/data`): WBDS19 91.48 ->
  93.13 %, WBDS42 95.64 -> 96.69, btk-BELT_C 95.59 -> 95.67, c3dorg-matt 85.00 -> 87.22, c3dorg-plugin 96.10
  (the same), gaitalytics 92.35 -> 92.75; heel strikes missed 17 -> 13 of 234, toe offs 10 -> 7 of 240,
  medians 20 / 20 ms. By motion (`FP_MOTION=1`, before -> shipped): CMU side steps 93.96 -> 95.79 and side
  steps + backwards walk 93.85 -> 95.24 rise over 95 %, Bandai walk 93.59 -> 94.16, walk-right 98.22 ->
  99.34, CMU run/jog 97.94 -> 99.06, slow walk 99.09 -> 99.82; sit/stand 95.07 -> 94.86 falls under 95 %,
  uneven terrain 88.70 -> 86.40, CMU walk 98.27 -> 97.96, boxing 98.96 -> 98.29. Issue 18's glitch test
  (`cargo test --release --test glitches -- --nocapture`) moves with it: the takes under 95 % go from 1 / 3 /
  5 to 0 / 2 / 2 (docs/reliability.md). `footplant eval --protocol` rerun on 4e4e897 ("Issue 17 tracks:
  contact" above) gives the same issue 17 figures as the harness; against the baselines and KNN the shipped
  decoder leads on every track but flights kept on CMU, where height + velocity keeps 97.10 % against 96.14 %
  (95.29 % before), at 83.31 % walking consistency.
* **The floor fit's start** (2026-12-24, 1bf0614; measured in "Physical track", "The floor fit's start"). The
  floor fit also runs from an annealed robust scale and keeps that plane where more lower toes stand on it
  (`signal::ground`, step 5); the models retrained with it (`FP_TAG=ms2` with the command of "A standing foot's
  height"): walking 98.12, slide p90 11.5 cm, real unambiguous 99.12, CMU 97.33, flights kept 96.14 / 99.59 /
  100, all unchanged; **Bandai 97.49 -> 98.11 %** (walk 94.16 -> 96.14, walk-left 96.08 -> 96.90); the physical
  track 94.70 -> 95.84 % with the default model as it was (retrained on the new fit: 95.73 %, and the glitch test
  worse; not taken, "The floor fit's start").
* **The floor where the feet were seen** (2026-12-24; measured in "Physical track", last item). The floor fit and
  each foot joint's floor level leave out the samples Kinect marks `Inferred` (its guesses), where at least half
  of the joint's samples are seen. The embedded model and the cached models unchanged (`FP_TAG=ms2`, the command
  of "A standing foot's height"): **walking 98.12 -> 98.74 %**, slide p90 11.5 cm (the same), real unambiguous
  99.12 -> 99.19 % (target 99.3, still not met), CMU 97.33 -> 97.59 %, **Bandai 98.11 -> 99.11 %** (target 98:
  met on Bandai, not on CMU), flights kept 96.14 / 99.59 / 100 -> 96.01 / 97.97 / 100 (Bandai run 98.82 -> 97.35
  %), all frames 91.75 / 93.89 / 99.12 -> 92.05 / 94.90 / 99.19; the physical track 95.84 -> 96.77 %, now above
  every gaitkit method. Motions still under 95 %: CMU run + sudden stop 92.28, uneven terrain 86.59, stairs
  93.54, sit/stand 94.83. With the models trained on the new levels (`FP_TAG=seen1`, the same command, every
  model retrained; `footplant eval --protocol` gives the same figures, "Issue 17 tracks: contact" above): walking
  98.67 %, real unambiguous 99.22 % (target 99.3: **not met**), **CMU 98.00 %** (target 98: met, at the
  target exactly), Bandai 99.07 %, flights kept 96.38 / 97.97 / 100 % (CMU under the 97 % target, as before),
  all frames 92.45 / 94.87 / 99.22; by motion, stairs 93.54 -> 95.70, side steps 96.52, boxing 99.52, and still
  under 95 %: run + sudden stop 92.28, uneven terrain 88.51, sit/stand 94.90. Those are the figures of the
  current code's own training. The embedded model was **not** retrained: the same recipe on the new levels
  (`scripts/train_default_model.sh` into a scratch file: 1,489 support vectors, gamma 1/42 against the embedded
  model's 1,521 and 1/21) gives the physical track 96.43 % (WBDS19 96.27, WBDS42 97.35, btk 95.91, matt 94.44,
  plugin 96.40, gaitalytics 92.75), 0.05 points under BIKE's first version, against the embedded model's 96.77 %;
  so the lead over gaitkit there is within what a retrain moves. As with the floor fit's start (1bf0614, put back
  in 4ca67b8), the embedded model stays the one of 4e4e897.
* **Where the CMU shortfall lies: the truth's own clean-up, and feet the reference rule calls lifted**
  (2026-12-24, on d0ac232; cached models `FP_TAG=seen1`). Two readings of the shipped decoder's 532 CMU
  unambiguous errors, with `FP_ERRORS=all` and with the new `FP_TRUTH_RAW=1` (both with the command of "The floor
  where the feet were seen" above, `DECODERS` extended by `,h@0.15@0.45,t@0.5`).
  * **Plants the reference rule's clean-up erased.** The rule drops plants under 0.1 s *before* it fills gaps
    up to 0.05 s (`train::labels`). On the clean clip of CMU 16_08 (run, sudden stop) the left foot stands
    0.3-1.1 cm over its level from 0.63 to 0.79 s, its toe at 0.07-0.5 m/s except two one-frame speed spikes
    of the 120 Hz markers (2.4 and 1.5 m/s); the spikes cut the stance into pieces of 0.075 and 0.083 s, the
    clean-up drops both, and the strict, shipped and loose rules all label the foot lifted, so ruling 3 counts
    it as beyond doubt. The detector plants it (p 0.83-0.94 in all three copies): 18 of the 22 errors of run +
    sudden stop are these frames. `FP_TRUTH_RAW=1` also asks, of each pair, that the strict and the loose
    limits decide the clean frame as its label *before* the clean-up (`train::labels::reference_raw_with`); it
    leaves out 502 of the 26,592 CMU pairs (walk with turn 93, dance 81, boxing 78, side steps + backwards walk
    75, walk 42, run/jog 21, long stride 21, hop + jumps 18, side steps 18, sudden stop 12, and fewer) and 14 of
    the 7,601 Bandai pairs. On what is left:

    | decoder | CMU unambiguous | Bandai unambiguous | flights kept CMU / Bandai / real | run + sudden stop | uneven terrain | sit/stand |
    |---|---|---|---|---|---|---|
    | pair decoder (shipped), ruling 3 as written | 98.00 | 99.07 | 96.38 / 97.97 / 100 | 92.28 | 88.51 | 94.90 |
    | pair decoder (shipped), raw limits agreeing too | 98.40 | 99.06 | **98.47** / 97.93 / 100 | **96.34** | 90.06 | 94.90 |
    | per-foot HMM, raw limits agreeing too | 98.97 | 98.51 | 98.47 / 100 / 100 | 96.34 | 100.00 | 98.90 |
    | threshold at 0.5, raw limits agreeing too | 98.82 | 97.93 | 98.60 / 100 / 100 | 96.34 | 100.00 | 98.86 |

    The CMU flights target (97 %) is then met, and run + sudden stop rises over 95 %: their shortfall is frames
    where the rule's duration clean-up overrules its own height and speed limits. Ruling 3 is the owner's
    definition, so the protocol and the tables above keep it as written; this is reported, not adopted.
  * **Feet the reference rule calls lifted while they carry the body.** 355 of the 532 errors are on pairs
    whose truth has *both* feet lifted and where the pair decoder plants one: CMU 14_27 (sit on a high stool)
    138, 03_01 (walk on uneven terrain) 60, 05_11 (dance, pirouette) 39, 16_08 18, 09_12 18, 14_21 (climb 3
    steps) 17, 127_13 13, 14_02 12, and fewer elsewhere. Two kinds, which want opposite answers:
    * On 03_01 and 14_21 the walker stands on a raised surface (`../shared/data/mocap/cmu/SOURCE.txt` says so).
      On 03_01's clean clip the left toe stands 23-27 cm over the take's floor level at 0.05-0.5 m/s from 2.9 to
      3.6 s while the right foot swings, and the rule labels both feet lifted for 0.6 s: a walker with no foot
      down, which ruling 1 (contact wins) contradicts. The per-foot methods score 98.28 % there as ruling 3 is
      written (100 % with the raw limits agreeing) because they leave both feet up. The pair decoder keeps a foot down, but the lower one, the swinging right foot at 8 cm, not
      the standing left foot at 23 cm. Under ruling 3 as written no decoder gains by planting the right foot
      (the left is "lifted" too), so the truth, not the detector, sets that figure.
    * On 14_27 the sitter's feet are off the floor and the seat carries the body, so the truth is right and the
      pair decoder's support is wrong. The pelvis does not tell a high stool from standing: over 14_27 it stands
      0.92-0.93 leg lengths over the floor while seated, against 0.89-1.12 (median) over the CMU clips and 0.91
      for 08_07's long strides (scratch print of the filtered pelvis height over `features::leg_length`, not kept).
      The thigh-angle cue measured before ("Sit/stand's errors" above) fired on few of these frames. The
      per-foot HMM leaves those feet up (98.90 %).
* **A seated body** (2026-12-24, adb9965; `support::seated_evidence`). The pair decoder's "neither foot planted"
  needed evidence of flight; a body on a seat needs none either, and the sitter's lifted feet were the 138
  sit/stand errors above. The decoder now also takes as evidence a sample where, over +-0.5 s, both feet's
  lower joints stay up (median over 5 cm), the pelvis moves less than 0.15 m/s along the floor (net over the
  same second) and stands less than 0.8 leg lengths over the lower foot. The last is what tells a sitter from a
  stander whose feet Kinect reads high: over the Kinect-like copies (`footplant simulate`, seed 1, every CMU and
  Bandai clip; a scratch print, not kept), on the samples whose feet both read up for a second, the pelvis
  stands 0.58-0.99 leg lengths over the lower foot (5th to 95th percentile; median 0.68) on CMU 14_27; the 5th
  percentile of the other CMU clips is 0.91-1.11, but for the stairs (14_21, 0.78) and the crouches of the hops
  and jumps (49_02, 0.61), and Bandai's dashes and runs, bent forward, 0.84-0.93. The three values were set from
  those distributions before the decoder was scored, except the speed: at 0.3 m/s a Kinect v2 walker who starts
  slowly 4.3-4.6 m from the sensor (UCalgary sub5 Run4, frames 24-39), where it reads the skeleton compressed
  (pelvis 0.6 leg lengths over the feet), counted as seated, and the sitter's pelvis is still: 0.15. Harness,
  cached models (`FP_TAG=seen1`, the command of "The floor where the feet were seen" with `@0.05@0.5@0.15@0.8`
  appended to the shipped decoder's fields, `@SL@SS@SV@SR`):

  | seated evidence | walking | real unambiguous | CMU unambiguous | Bandai unambiguous | flights kept CMU / Bandai / real | sit/stand | all frames CMU |
  |---|---|---|---|---|---|---|---|
  | none (the decoder before) | 98.67 | 99.22 | 98.00 | 99.07 | 96.38 / 97.97 / 100 | 94.90 | 92.45 |
  | **shipped: 5 cm, +-0.5 s, 0.15 m/s, 0.8 legs** | 98.67 | 99.22 | **98.10** | 99.07 | 96.38 / 97.97 / 100 | **95.86** | 92.58 |
  | the same at 0.3 m/s | 98.67 | 99.22 | 98.11 | 99.07 | 96.38 / 97.97 / 100 | 95.90 | 92.61 |
  | the same at 0.1 m/s | 98.67 | 99.22 | 98.10 | 99.07 | 96.38 / 97.97 / 100 | 95.83 | 92.55 |
  | 0.3 m/s, 0.85 legs | 98.67 | 99.25 | 98.12 | 99.07 | 96.38 / 97.97 / 100 | 96.04 | 92.62 |
  | 0.3 m/s, 4 cm | 98.67 | 99.22 | 98.11 | 99.07 | 96.38 / 97.97 / 100 | 95.90 | 92.61 |
  | 0.3 m/s, +-0.75 s | 98.67 | 99.22 | 98.07 | 99.07 | 96.38 / 97.97 / 100 | 95.90 | 92.58 |

  Sit/stand rises over the 95 % target; every other motion and track keeps its figure to the last digit but
  stairs at +-0.75 s (95.70 -> 95.17; at +-0.5 s unchanged). The Python peer (`benches/sklearn_pipeline.py`,
  `seated_evidence`) decides as the engine does: `check-shipped` on 14_27's seed-1 copy agrees on every label
  but the three frames next to the six joint positions the engine masks as implausible (320-325), which the
  peer does not mask (it did not before either). The test `a_sitter_on_a_high_stool_is_held_by_the_seat_not_by_a_foot`
  (tests/real_data.rs) checks the clean clip: neither foot planted on 89.4 % of its 1,271 seated frames
  against 87.2 % without the evidence.

  `footplant eval --protocol` rerun on it ("Issue 17 tracks: contact" above) gives the harness's figures: CMU
  unambiguous 98.00 -> 98.10 %, sit/stand 94.90 -> 95.86 % (all frames 89.81 -> 91.26 %), every other issue 17
  figure and every other row unchanged. The physical track (`footplant eval --physical ../shared/data`) is
  unchanged to the last digit (96.77 %: its walkers move), and so is issue 18's glitch test (`cargo test
  --release --test glitches -- --nocapture`: 43,470 / 43,323 / 39,124 frame-feet, 0 / 0 / 2 takes under 95 %).
  What it changes on real files (`detect` with the builds before and after on every file under
  `../shared/data`, outputs compared): 5 of 225, all from one foot planted to neither. CMU 14_27's clean
  clip, 42 seated frames (right). Four Kinect takes, 22 frames, none a sitter's (wrong, and where the sensor
  cannot measure the feet): UCalgary sub6 Run1 (14 frames, 0.83-1.0 m from the Kinect v2, where its feet are out
  of view), sub6 Run2 (3, 0.89 m), sub7 Run1 (3, 4.46 m), and UTKinect s02_e01 (2, frame ids 1290-1296 of its
  "pickUp", a Kinect v1 skeleton bent over). None of these frames is in a scored track: the walking track keeps
  1.5-4 m, and no truth labels them.
* **A lone sample of evidence** (2026-12-25, 41c3a26; `SupportSettings::context_alone_s`,
  `support::clear_where_unseen`). A sample with flight evidence of 0.5 or more opened a flight context
  (+-0.5 s where "neither foot planted" costs 0.5 instead of 12), and one such sample was enough. On real Kinect
  takes without flight, several of the real unambiguous errors left (63 of 8,100 frame-feet) sat next to lone
  samples: the pelvis jolting through a kick or through Kinect's tracking read as a ballistic fall on one sample, with no other
  evidence for a second either side, and the context it opened let the standing foot go unplanted for up to a
  second (Kinder-Gator p106_18 frame 44, p723_35 72-75, UTKinect s01_e01 233, s01_e02 251, s03_e01 242; a scratch
  survey of evidence runs, not kept). On the flight takes evidence comes in runs of samples (ballistic evidence
  is a central difference over +-0.15 s) or recurs with each stride or hop. Now a sample opens a context only if
  another one of 0.5 or more lies within `context_alone_s` (1 s, the context's full width; a run's strides and a
  hopper's hops recur well within it); a lone sample then costs "neither" what any sample outside a context
  does (`unsupported_cost`, 12).
  Harness, cached models (`FP_TAG=seen1`, the command of "The floor where the feet were seen" with the seated
  fields `@0.05@0.5@0.15@0.8` and `@CA` appended to the shipped decoder's; final code, the rule below included):

  | `context_alone_s` | walking | real unambiguous | CMU unambiguous | Bandai unambiguous | flights kept CMU / Bandai / real | CMU dance | all frames CMU |
  |---|---|---|---|---|---|---|---|
  | 0 (every sample opens a context: the decoder before) | 98.67 | 99.21 | 98.10 | 99.07 | 96.38 / 97.97 / 100 | 97.23 | 92.58 |
  | 0.5 s | 98.72 | 99.32 | 98.00 | 99.05 | 95.77 / 97.97 / 100 | 96.82 | 92.48 |
  | **shipped: 1 s** | 98.67 | **99.32** | 98.10 | 99.05 | 96.38 / 97.97 / 100 | 97.14 | 92.57 |
  | 1.5 s | 98.67 | 99.31 | 98.10 | 99.05 | 96.38 / 97.97 / 100 | 97.23 | 92.58 |

  Real unambiguous reaches the 99.3 % target (55 errors of 8,100): Kick a ball 98.74 -> 100, UTKinect actions
  99.06 -> 99.17, Walk in place as fast as you can 98.88 -> 99.16, UCalgary limp 99.41 -> 99.61. It costs two
  CMU dance frame-feet (05_02 frames 203-204, left: a leap whose flight shows on one sample only) and one Bandai
  walk-right frame-foot (walk-right_active frame 70, left); every other motion keeps its figure. 1.5 s keeps the
  dance's two and loses Walk in place as fast as you can's one; 0.5 s lets runs lose flights (CMU run with turn
  100 -> 96.91, boxing 99.52 -> 99.36). Measured and not kept (a scratch variant, not in the code): evidence counted
  only in runs of two samples or more, with no time window: real 99.32 but CMU flights kept 95.17 %, run with
  turn 93.83 %, the single-sample flights of a jog lost.

  The same commit gives no ballistic evidence on a sample whose central difference reaches a sample where the
  pelvis was not seen (`support::clear_where_unseen`): such frames are held or interpolated over, and the kink
  where the filled values meet the seen ones read as a fall. Issue 18's glitch test found it: with the first
  rule alone, the jump copy of UCalgary sub5 Run6 fell under 95 % (187 of 198 frame-feet; the clean copy plants
  the left foot on frames 40-51, the jump copy, whose frames 49-51 are masked before its break, read evidence on
  the filled samples and left neither foot there). With both: `cargo test --release --test glitches --
  --nocapture` gives 43,467 / 43,313 / 39,120 frame-feet of 43,500 / 43,500 / 39,300 (scrambled, jump, zeros;
  before 43,470 / 43,323 / 39,124) and 0 / 0 / 2 takes under 95 % (the same two zeros as before, UCalgary sub5
  Run1 and sub9 Run1). It costs one real unambiguous frame-foot (UCalgary walk 97.65 -> 97.54 %; the harness's
  `@0` row, 99.22 -> 99.21 %, is the decoder before with this rule) and nothing else in the harness.

  `footplant eval --protocol` rerun on 41c3a26 ("Issue 17 tracks: contact" above) gives the harness's figures:
  real unambiguous 99.22 -> 99.32 %, Bandai 99.07 -> 99.05 %, walking, CMU and flights kept unchanged; all frames
  CMU 92.58 -> 92.57, Bandai 94.87 -> 94.86; Bandai all-frames kick 97.06 -> 97.34, walk-back 97.02 -> 96.91,
  walk-right 94.66 -> 94.58; the shipped row now leads "svm + pair decoder, no flight evidence" on real
  unambiguous frames too (99.32 against 99.27). The physical track (`footplant eval --physical ../shared/data`)
  is unchanged to the last digit (96.77 %). What it changes on real files (`detect` with the builds of 392539a
  and 41c3a26 on every file under `../shared/data`, outputs compared): 12 of 224, every change from neither
  foot planted to one. Ten Kinect takes without flight: Kinder-Gator p604_36 (3 frames), p604_37 (6), p106_18
  (11), p723_35 (4); UTKinect s01_e01 (6), s01_e02 (3), s02_e01 (2), s03_e01 (9); UCalgary sub11 Run1 (7,
  next to its 26 masked frames), sub5 Run3 (7, next to its masked frames and break), sub5 Run6 (12, frames
  40-51, the glitch test's take). One costs: Bandai's clean dataset-1_run_old_001.bvh, a jog whose brief
  flights (frames 25-26, 35-37, 45-47) had been kept by lone samples of evidence, now has one foot planted on 8
  of those frames. The Python peer (`benches/sklearn_pipeline.py`, `context_openers`, `clear_where_unseen`)
  decides as the engine does: `check-shipped` agrees on every label of p106_18, p604_36, p604_37 and p723_35
  (the build before agrees on 95.5-99.0 %, so the check sees the change), and on copies of p106_18, p565_21,
  p604_57 and p604_36 with three frames of zeros at 40, 50 and 60 % of the take.

* **A moving foot in flight** (2026-12-25, 93a061d; `SupportSettings::fast_foot_cost`, `support::fast_foot_costs`). In a
  flight context a foot whose toe and ankle both move faster than 0.5 m/s (the reference rule's own limit for a
  planted foot) now costs 4 times the sample's flight evidence more as planted. Before, a foot the classifier
  read as planted kept its plant through a flight whose evidence was full: "neither" cost nothing there, but
  the foot's own emission (p up to 0.97) still chose the plant. On the CMU copies of 49_02 (hop on one foot +
  jumps) the hopping foot read 2-6 cm up at 0.7-1.6 m/s while the pelvis fell freely (frames 353, 397-398, 415;
  `FP_ERRORS=all`). Of the 30 flight pairs the decoder lost on CMU, 18 are the pairs of 16_08 whose plant the
  truth's clean-up erased ("Where the CMU shortfall lies" above), 7 were 49_02's, 3 the first frame of 16_35
  and 2 one frame of 02_03 (a foot read 1-2 cm up at 0.15-0.17 m/s). The speed gate is what keeps standing
  feet: without it (a scratch variant charging every foot in a context, not in the code) real unambiguous fell
  to 99.30 % (57 errors, under the target) and Bandai to 98.95 %, with a kicker's standing foot under a pelvis
  that jolts (Kinder-Gator p106_52 frames 62-63, 4 cm up at 0.26-0.35 m/s) and Bandai walkers' standing feet
  (walk-back_old frames 233-234 and 273-274, walk-back_tired 171-172 and 187-188, at 0.02-0.28 m/s) unplanted.
  Harness, cached models (`FP_TAG=seen1`, the command of "The floor where the feet were seen" with the seated
  fields, `@CA` and `@FF@FFV` appended to the shipped decoder's:
  `B=p@0.15@0.45@12@inf@inf@0.5@0.8@0.5@0.5@14@4@0.02@0.5@0.3@0.15@0.08@0.11@0.05@0.5@0.15@0.8@1;
  DECODERS="$B@0,$B@2,$B@3,$B@4@0.5,$B@6,$B@12,$B@4@0.4,$B@4@0.25,$B@4@0.8"`):

  | `fast_foot_cost` @ `fast_foot_mps` | walking | real unambiguous | CMU unambiguous | Bandai unambiguous | flights kept CMU / Bandai / real | CMU hop + jumps | CMU boxing | all frames CMU / Bandai |
  |---|---|---|---|---|---|---|---|---|
  | 0 (the decoder before) | 98.67 | 99.32 | 98.10 | 99.05 | 96.38 / 97.97 / 100 | 99.50 | 99.52 | 92.57 / 94.86 |
  | 2 @ 0.5 | 98.67 | 99.32 | 98.13 | 99.05 | 96.86 / 97.97 / 100 | 99.67 | 99.64 | 92.72 / 94.85 |
  | 3 @ 0.5 | 98.67 | 99.32 | 98.13 | 99.05 | 96.86 / 97.97 / 100 | 99.67 | 99.64 | 92.74 / 94.83 |
  | **shipped: 4 @ 0.5** | 98.67 | 99.32 | **98.14** | 99.05 | **97.10** / 97.97 / 100 | **99.75** | **99.64** | 92.74 / 94.83 |
  | 6 @ 0.5 | 98.67 | 99.32 | 98.14 | 99.05 | 97.10 / 97.97 / 100 | 99.75 | 99.64 | 92.74 / 94.83 |
  | 12 @ 0.5 | 98.67 | 99.32 | 98.15 | 99.05 | 97.10 / 97.97 / 100 | 99.75 | 99.69 | 92.76 / 94.83 |
  | 4 @ 0.4 | 98.65 | 99.32 | 98.14 | 99.05 | 97.10 / 97.97 / 100 | 99.75 | 99.64 | 92.80 / 94.83 |
  | 4 @ 0.25 (the strict limit) | 98.65 | 99.30 | 98.15 | 99.05 | 97.10 / 97.97 / 100 | 99.75 | 99.72 | 92.84 / 94.83 |
  | 4 @ 0.8 (the loose limit) | 98.67 | 99.32 | 98.12 | 99.05 | 96.86 / 97.97 / 100 | 99.67 | 99.59 | 92.61 / 94.86 |

  CMU flights kept reach the 97 % target (804 of 828 pairs; 24 lost, 18 of them 16_08's). The cost is the
  smallest of the plateau (4 to 12 give the same flights; 2 and 3 keep two pairs fewer), the speed the
  reference rule's: 0.4 m/s costs two walking frames, 0.25 m/s two real pairs (99.30 %, under the target), 0.8
  m/s keeps two flight pairs fewer; a scratch ramp from 0.25 to 0.8 m/s (not in the code) kept 96.98 %. Every
  motion not named in the table, every real take and every Bandai take keeps its figure to the last digit
  (`FP_MOTION=1`; CMU 49_02 gains 6 pairs and 14_02, boxing, 6 and loses one, `FP_ERRORS=all`). Height +
  velocity still keeps one CMU flight pair more (97.22 %, at 80.62 % walking consistency); of the 6 pairs the
  decoder still loses outside 16_08, 3 are 16_35's first frame (its copies start with a frame without a body,
  as `footplant simulate` of 16_35 with seeds 1-3 shows; the gap filling holds the next pose there, so both
  feet read still), 2 are 02_03's foot at 1-2 cm and 0.15 m/s, and 1 a landing of
  49_02.

  `footplant eval --protocol` rerun on it ("Issue 17 tracks: contact" above, 5 min 29 s) gives the harness's
  figures: CMU unambiguous 98.10 -> 98.14 %, flights kept on CMU 96.38 -> 97.10 % (target 97 %: met), walking,
  real, Bandai and the other flights unchanged; all frames CMU 92.57 -> 92.74 % (boxing 88.79 -> 89.34, hop +
  jumps 94.16 -> 94.67), Bandai 94.86 -> 94.83 % (run 91.30 -> 90.96: three frame-feet next to a jog's flights,
  none of them an unambiguous pair). The physical track (`footplant eval --physical ../shared/data`) is unchanged
  to the last digit (96.77 %; its walkers open no flight context), and issue 18's glitch test (`cargo test
  --release --test glitches -- --nocapture`) gives 43,472 / 43,308 / 39,119 frame-feet (before 43,467 / 43,313 /
  39,120) and the same 0 / 0 / 2 takes under 95 %. What it changes on real files (`detect` with the builds
  before and after on every file under `../shared/data`, outputs compared): 12 of 224, every change from a foot
  planted to none, all inside flight contexts. Eight Kinder-Gator takes, 1-10 frames each: p290_56 "Jump" (10),
  p565_23 and p106_23 "Do two jumping jacks", p106_22 "Jump as high as you can", p595_54 and p723_54 "Run in
  place", p103_53 and p595_53 "Walk in place as fast as you can" (1-2 frames each, where a child's fast steps
  in place read as flight; no truth labels those frames, and no frame of the real track's truth changes);
  Bandai's clean dataset-1_run_tired_001.bvh (1 frame); CMU's clean 05_11 (1), 14_02 (boxing, 48 rows) and
  49_02 (27 rows). The Python peer (`benches/sklearn_pipeline.py`, `flight_context`, `fast_foot_costs`) decides
  as the engine does: `check-shipped` agrees on every label of p290_56, p565_23, p595_54 and p103_53 (the build
  before agrees on 94.2-99.6 %, so the check sees the change).
"#;

fn pct(c: &Counts) -> String {
    if c.total == 0 {
        "-".into()
    } else {
        format!("{:.2}", 100.0 * c.accuracy())
    }
}

fn share(a: usize, b: usize) -> String {
    if b == 0 {
        "-".into()
    } else {
        format!("{:.2}", 100.0 * a as f64 / b as f64)
    }
}

/// The issue 17 section of the protocol report: one table of every track per method (`labels`, in row order),
/// then the unambiguous frames by motion type per data set. `sets`: (data set name, its rows' tallies).
pub fn report(labels: &[&str], sets: &[(&str, Vec<&ContactTally>)]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let get = |name: &str| sets.iter().find(|(n, _)| n.starts_with(name)).map(|x| &x.1);
    let (cmu, bandai, real) = (get("CMU"), get("Bandai"), get("Real"));
    let _ = writeln!(
        s,
        "## Issue 17 tracks: contact
"
    );
    let _ = writeln!(s, "*Walking consistency*: real Kinect v2 walks (UCalgary walks and limps, the Khokhlova walk), frames with the pelvis {:.1}-{:.1} m from the sensor, share with at least one foot planted. *Toe slide*: the supporting toe's largest horizontal travel over each single-support stretch of the real walks' truth (one foot planted by the support rule, the other clearly lifted), after `footplant lock` with the method's plants (median / 90th percentile, cm). *Unambiguous*: accuracy on the (frame, foot) pairs whose reference label is the same with strict (2.5 cm, 0.25 m/s) and loose (6 cm, 0.8 m/s) limits on the clean clip and on both neighbouring frames (CMU held-out subjects, Bandai); on real Kinect the protocol's labelled frames (clear lifts and the support rule). *Flight kept*: on runs, jumps and hops, the unambiguous frames with both feet off the floor detected with neither foot planted.
", GOOD_RANGE_M.0, GOOD_RANGE_M.1);
    if let Some(r) = real.and_then(|r| r.first()) {
        let v = &r.input_slides_m;
        let _ = writeln!(
            s,
            "The input walks' supporting toe, before `lock`, travels {:.1} cm (median) / {:.1} cm (90th percentile) over the {} single-support stretches.
",
            100.0 * quantile(v, 0.5),
            100.0 * quantile(v, 0.9),
            v.len()
        );
    }
    let _ = writeln!(s, "| method | walking consistency | toe slide after lock (cm) | real unambiguous | CMU unambiguous | Bandai unambiguous | flight kept: CMU / Bandai / real |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (i, label) in labels.iter().enumerate() {
        fn at<'a>(set: Option<&Vec<&'a ContactTally>>, i: usize) -> Option<&'a ContactTally> {
            set.and_then(|v| v.get(i).copied())
        }
        let walk = at(real, i)
            .map(|t| share(t.walking[0], t.walking[1]))
            .unwrap_or_else(|| "-".into());
        let slide = at(real, i)
            .filter(|t| !t.slides_m.is_empty())
            .map(|t| {
                format!(
                    "{:.1} / {:.1}",
                    100.0 * quantile(&t.slides_m, 0.5),
                    100.0 * quantile(&t.slides_m, 0.9)
                )
            })
            .unwrap_or_else(|| "-".into());
        let un = |set| {
            at(set, i)
                .map(|t| pct(&t.unambiguous_overall()))
                .unwrap_or_else(|| "-".into())
        };
        let fl = |set| {
            at(set, i)
                .map(|t| share(t.flight[0], t.flight[1]))
                .unwrap_or_else(|| "-".into())
        };
        let _ = writeln!(
            s,
            "| {label} | {walk} | {slide} | {} | {} | {} | {} / {} / {} |",
            un(real),
            un(cmu),
            un(bandai),
            fl(cmu),
            fl(bandai),
            fl(real)
        );
    }
    let count_line = |set: Option<&Vec<&ContactTally>>| {
        set.and_then(|v| v.first()).map(|t| {
            (
                t.walking[1],
                t.slides_m.len(),
                t.unambiguous_overall().total,
                t.flight[1],
            )
        })
    };
    if let (Some(r), Some(c), Some(b)) = (count_line(real), count_line(cmu), count_line(bandai)) {
        let _ = writeln!(
            s,
            "
Counted: {} walking frames in range, {} single-support stretches; unambiguous pairs real {} / CMU {} / Bandai {}; flight frames CMU {} / Bandai {} / real {}.
",
            r.0, r.1, r.2, c.2, b.2, c.3, b.3, r.3
        );
    }
    for (name, tl) in sets {
        let Some(first) = tl.first() else { continue };
        if first.unambiguous_overall().total == 0 {
            continue;
        }
        let _ = writeln!(
            s,
            "Unambiguous frames by motion type, {name} (accuracy, %):
"
        );
        let _ = write!(s, "| motion | pairs |");
        for l in labels {
            let _ = write!(s, " {l} |");
        }
        let _ = writeln!(s);
        let _ = write!(s, "|---|---|");
        for _ in labels {
            let _ = write!(s, "---|");
        }
        let _ = writeln!(s);
        for (m, c) in &first.unambiguous_by_motion {
            let _ = write!(s, "| {m} | {} |", c.total);
            for t in tl {
                let _ = write!(
                    s,
                    " {} |",
                    t.unambiguous_by_motion
                        .get(m)
                        .map(pct)
                        .unwrap_or_else(|| "-".into())
                );
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(s);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unambiguous_frames_leave_out_disputed_labels_and_edges() {
        let t: Vec<f64> = (0..8).map(|i| i as f64).collect();
        let one = vec![true, true, true, true, false, false, false, false];
        let lab = [one.clone(), one];
        let mut strict = lab.clone();
        strict[0][1] = false; // the strict rule disputes frame 1
        let loose = lab.clone();
        let u = unambiguous_truth(&t, &lab, &strict, &loose, &t);
        assert_eq!(
            u[0],
            vec![
                Some(true),
                None,
                Some(true),
                None,
                None,
                Some(false),
                Some(false),
                Some(false)
            ]
        );
        assert_eq!(u[1][2], Some(true));
    }

    /// docs/evaluation.md carries [`MEASURED`], which the next `eval --protocol` writes.
    #[test]
    fn committed_report_carries_the_measured_text() {
        let doc = include_str!("../../docs/evaluation.md");
        assert!(doc.contains(MEASURED.trim_end()));
    }

    #[test]
    fn contact_labels_use_the_protocol_limits() {
        use crate::train::contact_labels as cl;
        assert_eq!(cl::CLEAR_LIFT_M, crate::eval::CLEAR_LIFT_M);
        assert_eq!(cl::SUPPORT_LOW_M, crate::eval::SUPPORT_LOW_M);
    }

    #[test]
    fn stretches_need_one_foot_down_and_the_other_clearly_up() {
        let truth: Truth = [
            vec![Some(true), Some(true), Some(true), None, Some(true)],
            vec![Some(false), Some(false), None, Some(false), Some(false)],
        ];
        assert_eq!(single_support_stretches(&truth), vec![(0, 0, 1)]);
    }

    #[test]
    fn slide_is_the_horizontal_travel_only() {
        // One joint (the toe), 3 frames: 5 cm sideways, then 10 cm up.
        let p = vec![[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.05, 0.1, 0.0]];
        let s = toe_slides(&p, 1, [0, 0], [0.0, 1.0, 0.0], &[(0, 0, 2)]);
        assert!((s[0] - 0.05).abs() < 1e-12);
        assert_eq!(quantile(&[3.0, 1.0, 2.0], 0.5), 2.0);
    }
}
