//! Quick harness for issue 17's decoders and tracks (not the product's evaluation): the shipped recipe's SVM
//! only (CMU by held-out subject folds, Bandai and real Kinect with an all-CMU model), scored on every track of
//! `footplant eval --protocol` (`eval::contact`) for a list of decoders, so decoders are compared on the same
//! models. Trained models are cached under `$FP_CACHE` (default /tmp/footplant_contact/<FP_TAG>), so a second
//! run with other decoders skips training.
//!
//! Environment (all optional):
//! * `DECODERS`: comma-separated; `t@T` threshold, `h@S@T` the per-foot HMM, `p@S@T@C@LO@HI@BLO@BHI` the
//!   pair decoder (switch time S, threshold T, unsupported cost C, lift evidence ramp LO-HI metres, ballistic
//!   ramp BLO-BHI g; BHI 0 = no ballistic evidence; LO `inf` = no lift evidence), optionally `@CTX@CLO@FC`:
//!   flight context +-CTX s with cost CLO there, and the lifted-foot cost FC (unset: 0, no context, no lifted-
//!   foot cost), `@CL` the clear-lift cost (unset: the shipped 4; `@0` is the decoder before it) and `@BML`
//!   the ballistic evidence's lowest-joint height (unset: the shipped 0.02 m), `@RS@RV` the rise a fall
//!   needs (the pelvis rising at RV m/s within RS s before; unset: the shipped 0.5 s, 0.3 m/s; `@0@0`: no
//!   rise needed, the decoder before it), `@CLH@FLLO@FLHI` the clear-lift ramp's top and the lifted-foot
//!   ramp (unset: the shipped 0.15, 0.08-0.11 m), `@SL@SS@SV@SR` the seated evidence (both feet's median lower
//!   joint over SL metres within +-SS s, the pelvis moving under SV m/s and under SR leg lengths over the lower
//!   foot; unset: the shipped values, SL 0 off), `@CA` the time within which a sample of evidence needs
//!   another to open a flight context (unset: the shipped 1 s; `@0` is the decoder before it), `@FF@FFV` the
//!   cost of a foot planted in a flight context while it moves faster than FFV m/s (unset: the shipped 4 over
//!   0.5 m/s; `@0` is the decoder before it). Unset fields
//!   take the build's shipped values, so a row measured before 4e4e897 (lifted-foot ramp 5-10 cm) is
//!   reproduced with `@0.15@0.05@0.10` added. Default: the shipped HMM, the pair decoder without flight
//!   evidence and with the default evidence.
//! * `FP_TAG`: the cache tag (change it with the training recipe).
//! * `FP_LABELS=contact`: train on contact labels (reference rule plus the support rule on takes without
//!   flight; `train::contact_labels`).
//! * `FP_SLIPS=1`: train on copies with the simulator's stance slips (`simulate::slips`).
//! * `FP_GAIT=DIR`: also train every model on the physical track's Kinect-like gait copies in DIR (written by
//!   `footplant eval --physical ../shared/data --physical-out DIR`; benches/PHYSICAL.md), each cut to the span
//!   its truth labels on both feet. None of the tracks scored here holds a gait subject.
//! * `FP_PERTAKE=1`: also print, per real Kinect take, the first decoder's unambiguous-frame counts (`PT name
//!   Counts {..}`), to find which takes move when the code changes.
//! * `FP_MOTION=1`: also print unambiguous accuracy per motion.
//! * `FP_ERRORS=1`: print every unambiguous-frame error of the first decoder on the real Kinect takes (`ERR`
//!   take frame foot truth, both decisions and probabilities, both feet's toe and ankle heights over their
//!   floor levels in cm and toe speeds in m/s); `FP_ERRORS=all` also on the CMU copies.
//! * `FP_STANCEH=1` (with `FP_ERRORS`): also print, per unambiguous (frame, foot), its truth and the lower of
//!   its filtered toe and ankle heights over their floor levels in metres (`STH name truth height`): what a
//!   standing foot reads (docs/evaluation.md, "A standing foot's height").
//! * `FP_DEPTHERR=LO:HI` (with `FP_ERRORS`): also print, per take, the unambiguous pairs and errors with the
//!   pelvis LO-HI metres from the sensor and outside (`DEPTH name out N E in N E`; other values: 0.8:4.5,
//!   Kinect's tracking range).
//! * `FP_TRUTH_RAW=1`: score the CMU and Bandai copies on a narrower unambiguous truth: a pair also needs the
//!   strict and the loose rule's frame decisions before their segment clean-up (no plant under 0.1 s dropped,
//!   no gap filled; `train::labels::reference_raw_with`) to give its label; prints, per motion, the pairs
//!   this leaves out (`RAWOUT`).
//! * `FP_DEPTH=1`: print, per 0.5 m band of pelvis depth on the real v2 walks, frames and the share of foot
//!   joints not tracked, then exit.
use footplant::detect::classify::Method;
use footplant::detect::smooth::SmoothingKind;
use footplant::detect::support::SupportSettings;
use footplant::eval::experiment::{self, Row, Tally, TrainVariant};
use footplant::model::Model;
use std::path::PathBuf;

fn decoders() -> Vec<(String, Row)> {
    let spec = std::env::var("DECODERS").unwrap_or(
        "h@0.15@0.45,p@0.15@0.45@12@inf@inf@0.5@0,p@0.15@0.45@12@0.04@0.08@0.5@0.8".into(),
    );
    spec.split(',')
        .map(|d| {
            let p: Vec<&str> = d.split('@').collect();
            let f = |i: usize| -> f64 { p[i].parse().unwrap() };
            // An optional field: its value when given, else `default`.
            let opt = |i: usize, default: f64| -> f64 {
                p.get(i).map_or(default, |v| v.parse().unwrap())
            };
            let shipped = SupportSettings::default();
            let (smoothing, threshold, support) = match p[0] {
                "t" => (SmoothingKind::Threshold, Some(f(1)), None),
                "h" => (SmoothingKind::Hmm, Some(f(2)), None),
                _ => (
                    SmoothingKind::Support,
                    Some(f(2)),
                    Some(SupportSettings {
                        unsupported_cost: f(3),
                        lift_lo_m: f(4),
                        lift_hi_m: f(5),
                        ballistic_lo_g: f(6),
                        ballistic_hi_g: f(7),
                        context_s: opt(8, 0.0),
                        flight_context_cost: opt(9, 0.0),
                        foot_lift_cost: opt(10, 0.0),
                        clear_lift_cost: opt(11, shipped.clear_lift_cost),
                        ballistic_min_lift_m: opt(12, shipped.ballistic_min_lift_m),
                        ballistic_rise_s: opt(13, shipped.ballistic_rise_s),
                        ballistic_rise_mps: opt(14, shipped.ballistic_rise_mps),
                        clear_lift_hi_m: opt(15, shipped.clear_lift_hi_m),
                        foot_lift_lo_m: opt(16, shipped.foot_lift_lo_m),
                        foot_lift_hi_m: opt(17, shipped.foot_lift_hi_m),
                        seated_lift_m: opt(18, shipped.seated_lift_m),
                        seated_span_s: opt(19, shipped.seated_span_s),
                        seated_still_mps: opt(20, shipped.seated_still_mps),
                        seated_reach_legs: opt(21, shipped.seated_reach_legs),
                        context_alone_s: opt(22, shipped.context_alone_s),
                        fast_foot_cost: opt(23, shipped.fast_foot_cost),
                        fast_foot_mps: opt(24, shipped.fast_foot_mps),
                        ..Default::default()
                    }),
                ),
            };
            let label: &'static str = Box::leak(d.to_string().into_boxed_str());
            (
                d.to_string(),
                Row {
                    label,
                    variant: TrainVariant::Base,
                    method: Method::Svm,
                    smoothing,
                    threshold,
                    support,
                },
            )
        })
        .collect()
}

fn switch_time(d: &str) -> Option<f64> {
    let p: Vec<&str> = d.split('@').collect();
    (p[0] != "t").then(|| p[1].parse().unwrap())
}

fn cached_model(
    path: &PathBuf,
    train: &dyn Fn() -> footplant::Result<Model>,
) -> footplant::Result<Model> {
    if let Ok(m) = Model::load(path) {
        return Ok(m);
    }
    let m = train()?;
    std::fs::write(path, m.to_json()).map_err(|e| footplant::Error::io(path, e))?;
    Ok(m)
}

/// The gait copies of `footplant eval --physical-out DIR` (manifest.csv, `<copy>.csv`, `<copy>_labels.csv`),
/// each cut to its labelled span; one group per gait subject, numbered from `first_group`.
fn gait_copies(
    dir: &std::path::Path,
    first_group: u32,
) -> footplant::Result<Vec<footplant::train::TrainingTake>> {
    let man = dir.join("manifest.csv");
    let text = std::fs::read_to_string(&man).map_err(|e| footplant::Error::io(&man, e))?;
    let mut subjects: Vec<String> = Vec::new();
    let mut out = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (copy, subject) = (f[0], f[1].to_string());
        let g = match subjects.iter().position(|s| *s == subject) {
            Some(i) => i,
            None => {
                subjects.push(subject);
                subjects.len() - 1
            }
        };
        let tp = dir.join(format!("{copy}.csv"));
        let take = footplant::take::read(&tp, &Default::default())?;
        let truth = footplant::train::labels::read_truth(
            &dir.join(format!("{copy}_labels.csv")),
            &tp,
            take.n_frames(),
        )?;
        if let Some((a, b, labels)) = footplant::train::labels::labelled_span(&truth) {
            out.push(footplant::train::TrainingTake {
                take: take.slice(a, b),
                labels,
                group: first_group + g as u32,
            });
        }
    }
    Ok(out)
}

fn main() -> footplant::Result<()> {
    let data = std::path::Path::new("../shared/data");
    let noise = footplant::simulate::NoiseParams::embedded()?;
    let mut pd = experiment::load(data, &noise, 3, &mut |s| eprintln!("{s}"))?;
    if std::env::var("FP_DEPTH").is_ok() {
        depth_report(&pd);
        return Ok(());
    }
    let tag = std::env::var("FP_TAG").unwrap_or("shipped".into());
    let cache =
        PathBuf::from(std::env::var("FP_CACHE").unwrap_or(format!("/tmp/footplant_contact/{tag}")));
    std::fs::create_dir_all(&cache).map_err(|e| footplant::Error::io(&cache, e))?;
    if std::env::var("FP_LABELS").ok().as_deref() == Some("contact") {
        for clip in &mut pd.cmu {
            let clean = footplant::take::read(
                &data.join(format!("mocap/cmu/{}.bvh", clip.name)),
                &Default::default(),
            )?;
            let l = footplant::train::contact_labels::contact_labels(&clean)?;
            for (t, lab) in &mut clip.copies {
                *lab = [
                    footplant::simulate::resample_labels(&clean.times, &l[0], &t.times),
                    footplant::simulate::resample_labels(&clean.times, &l[1], &t.times),
                ];
            }
        }
    }
    if std::env::var("FP_TRUTH_RAW").is_ok() {
        truth_raw(data, &mut pd)?;
    }
    let slips = std::env::var("FP_SLIPS").is_ok();
    let mut subjects: Vec<String> = pd.cmu.iter().map(|c| c.subject.clone()).collect();
    subjects.sort();
    subjects.dedup();
    let fold_of = |s: &str| subjects.iter().position(|x| x == s).unwrap() % experiment::FOLDS;
    let training = |keep: &dyn Fn(&str) -> bool| -> Vec<footplant::train::TrainingTake> {
        let mut out = Vec::new();
        for clip in &pd.cmu {
            if !keep(&clip.subject) {
                continue;
            }
            let group = subjects.iter().position(|s| *s == clip.subject).unwrap() as u32;
            for (c, (t, l)) in clip.copies.iter().enumerate() {
                let take = if slips {
                    footplant::simulate::slips::slip_copy(
                        t,
                        l,
                        experiment::seed_for(&clip.name, c),
                        &footplant::simulate::slips::SlipParams::default(),
                    )
                } else {
                    t.clone()
                };
                out.push(footplant::train::TrainingTake {
                    take,
                    labels: l.clone(),
                    group,
                });
            }
        }
        out
    };
    let gait = match std::env::var("FP_GAIT") {
        Ok(dir) => gait_copies(std::path::Path::new(&dir), subjects.len() as u32)?,
        Err(_) => Vec::new(),
    };
    if !gait.is_empty() {
        eprintln!(
            "FP_GAIT: {} gait copies added to every training set",
            gait.len()
        );
    }
    let training = |keep: &dyn Fn(&str) -> bool| {
        let mut out = training(keep);
        out.extend(gait.iter().map(|g| footplant::train::TrainingTake {
            take: g.take.clone(),
            labels: g.labels.clone(),
            group: g.group,
        }));
        out
    };
    let cfg = experiment::default_recipe();
    let decs = decoders();
    let mut cmu = vec![Tally::default(); decs.len()];
    for fold in 0..experiment::FOLDS {
        let m = cached_model(&cache.join(format!("fold{fold}.json")), &|| {
            Ok(footplant::train::train(&training(&|s| fold_of(s) != fold), &cfg)?.0)
        })?;
        eprintln!("fold {fold} model ready");
        for clip in pd.cmu.iter().filter(|c| fold_of(&c.subject) == fold) {
            for (ci, (t, l)) in clip.copies.iter().enumerate() {
                let et = experiment::EvalTake {
                    name: clip.name.clone(),
                    subject: clip.subject.clone(),
                    motion: clip.motion.clone(),
                    take: t.clone(),
                    truth: footplant::eval::full_truth(l),
                    full: true,
                    tracks: footplant::eval::contact::Tracks {
                        unambiguous: clip.unambiguous.get(ci).cloned(),
                        flight_motion: footplant::eval::contact::is_flight_motion(&clip.motion),
                        walking: None,
                    },
                };
                for (di, (d, row)) in decs.iter().enumerate() {
                    let mut mm = m.clone();
                    if let Some(s) = switch_time(d) {
                        mm.smoothing.switch_time_s = s;
                    }
                    experiment::score_take(&mm, row, &et, &mut cmu[di])?;
                    if di == 0 && std::env::var("FP_ERRORS").ok().as_deref() == Some("all") {
                        dump_errors(&mm, row, &et)?;
                    }
                }
            }
        }
    }
    let m = cached_model(&cache.join("all.json"), &|| {
        Ok(footplant::train::train(&training(&|_| true), &cfg)?.0)
    })?;
    eprintln!("all-CMU model ready");
    let mut bandai = vec![Tally::default(); decs.len()];
    let mut real = vec![Tally::default(); decs.len()];
    for (set, tl) in [(&pd.bandai, &mut bandai), (&pd.real, &mut real)] {
        for et in set.iter() {
            for (di, (d, row)) in decs.iter().enumerate() {
                let mut mm = m.clone();
                if let Some(s) = switch_time(d) {
                    mm.smoothing.switch_time_s = s;
                }
                experiment::score_take(&mm, row, et, &mut tl[di])?;
                if di == 0 && std::env::var("FP_ERRORS").is_ok() {
                    dump_errors(&mm, row, et)?;
                }
                if di == 0 && std::env::var("FP_PERTAKE").is_ok() {
                    let mut one = Tally::default();
                    experiment::score_take(&mm, row, et, &mut one)?;
                    println!("PT {} {:?}", et.name, one.contact.unambiguous_overall());
                }
            }
        }
    }
    let pc = |c: &footplant::eval::Counts| format!("{:.2}", 100.0 * c.accuracy());
    let share = |a: [usize; 2]| format!("{:.2}", 100.0 * a[0] as f64 / a[1].max(1) as f64);
    let q = footplant::eval::contact::quantile;
    println!("decoder | walk | slide cm med/p90 | real unamb | CMU unamb | Bandai unamb | flight CMU/Bandai/real | all-frames CMU / Bandai / real");
    for (di, (d, _)) in decs.iter().enumerate() {
        let (c, b, r) = (&cmu[di], &bandai[di], &real[di]);
        println!(
            "{d} | {} | {:.1}/{:.1} | {} | {} | {} | {}/{}/{} | {} / {} / {}",
            share(r.contact.walking),
            100.0 * q(&r.contact.slides_m, 0.5),
            100.0 * q(&r.contact.slides_m, 0.9),
            pc(&r.contact.unambiguous_overall()),
            pc(&c.contact.unambiguous_overall()),
            pc(&b.contact.unambiguous_overall()),
            share(c.contact.flight),
            share(b.contact.flight),
            share(r.contact.flight),
            pc(&c.overall()),
            pc(&b.overall()),
            pc(&r.overall()),
        );
    }
    println!(
        "input slide cm med/p90 {:.1}/{:.1} over {} stretches; walking frames {}",
        100.0 * q(&real[0].contact.input_slides_m, 0.5),
        100.0 * q(&real[0].contact.input_slides_m, 0.9),
        real[0].contact.input_slides_m.len(),
        real[0].contact.walking[1]
    );
    if std::env::var("FP_MOTION").is_ok() {
        for (name, tl) in [("CMU", &cmu), ("Bandai", &bandai), ("real", &real)] {
            for (m, c) in &tl[0].contact.unambiguous_by_motion {
                let cells: Vec<String> = tl
                    .iter()
                    .map(|t| pc(&t.contact.unambiguous_by_motion[m]))
                    .collect();
                println!("  {name} {m:45} {:6} {}", c.total, cells.join(" "));
            }
        }
    }
    Ok(())
}

/// `FP_TRUTH_RAW`: each CMU and Bandai copy's unambiguous truth keeps only the pairs whose clean frame the
/// strict and the loose limits decide as the label before the segment clean-up (carried to the copy's times
/// as the labels are).
fn truth_raw(data: &std::path::Path, pd: &mut experiment::ProtocolData) -> footplant::Result<()> {
    use footplant::train::labels as lb;
    // The strict and the loose rule's frame decisions, once per clean clip; `narrow` carries them to a copy's
    // times and leaves out the pairs they do not both decide as labelled, returning how many.
    let raw = |clean: &footplant::take::Take| -> footplant::Result<[[Vec<bool>; 2]; 2]> {
        Ok([
            lb::reference_raw_with(clean, lb::STRICT_HEIGHT_M, lb::STRICT_SPEED_MPS)?,
            lb::reference_raw_with(clean, lb::LOOSE_HEIGHT_M, lb::LOOSE_SPEED_MPS)?,
        ])
    };
    let narrow = |clean: &footplant::take::Take,
                  [s, o]: &[[Vec<bool>; 2]; 2],
                  copy_times: &[f64],
                  u: &mut footplant::train::labels::Truth|
     -> usize {
        let mut out = 0;
        for foot in 0..2 {
            let carry =
                |l: &[bool]| footplant::simulate::resample_labels(&clean.times, l, copy_times);
            let (s, o) = (carry(&s[foot]), carry(&o[foot]));
            for (i, v) in u[foot].iter_mut().enumerate() {
                if let Some(l) = *v {
                    if s[i] != l || o[i] != l {
                        *v = None;
                        out += 1;
                    }
                }
            }
        }
        out
    };
    let mut left_out: std::collections::BTreeMap<String, usize> = Default::default();
    for clip in &mut pd.cmu {
        let clean = footplant::take::read(
            &data.join(format!("mocap/cmu/{}.bvh", clip.name)),
            &Default::default(),
        )?;
        let so = raw(&clean)?;
        for (ci, (t, _)) in clip.copies.iter().enumerate() {
            let n = narrow(&clean, &so, &t.times, &mut clip.unambiguous[ci]);
            *left_out.entry(format!("CMU {}", clip.motion)).or_default() += n;
        }
    }
    for et in &mut pd.bandai {
        let stem = et.name.split('#').next().unwrap_or(&et.name).to_string();
        let clean = footplant::take::read(
            &data.join(format!("mocap/bandai/{stem}.bvh")),
            &Default::default(),
        )?;
        if let Some(u) = et.tracks.unambiguous.as_mut() {
            let n = narrow(&clean, &raw(&clean)?, &et.take.times, u);
            *left_out.entry(format!("Bandai {}", et.motion)).or_default() += n;
        }
    }
    for (m, n) in &left_out {
        println!("RAWOUT {m}: {n} pairs left out");
    }
    Ok(())
}

/// Frames and the share of foot joints (toes, ankles) not tracked, per 0.5 m band of pelvis depth, on the real
/// Kinect v2 walks.
fn depth_report(pd: &experiment::ProtocolData) {
    use footplant::take::{Role, Tracking};
    let mut bands: std::collections::BTreeMap<i64, [usize; 4]> = Default::default();
    for et in pd.real.iter().filter(|e| e.tracks.walking.is_some()) {
        let depth = footplant::eval::contact::pelvis_depth(&et.take);
        let js: Vec<usize> = [
            Role::LeftToe,
            Role::LeftAnkle,
            Role::RightToe,
            Role::RightAnkle,
        ]
        .iter()
        .filter_map(|r| et.take.joint(*r))
        .collect();
        let a = footplant::pipeline::analyse(&et.take, &Default::default()).unwrap();
        let col = |foot: usize, n: &str| a.features.column(foot, n).unwrap();
        let (t0, t1, a0, a1) = (
            col(0, "toe_height_rel"),
            col(1, "toe_height_rel"),
            col(0, "ankle_height_rel"),
            col(1, "ankle_height_rel"),
        );
        for (f, d) in depth.iter().enumerate() {
            if !d.is_finite() {
                continue;
            }
            let b = bands.entry((d * 2.0).floor() as i64).or_default();
            b[0] += 1;
            let si = a.samples.frame_to_sample[f];
            let low = t0[si].min(t1[si]).min(a0[si]).min(a1[si]);
            b[3] += (low > 0.05) as usize;
            for &j in &js {
                b[1] += 1;
                b[2] += (et.take.state(f, j) != Tracking::Tracked) as usize;
            }
        }
    }
    for (b, c) in bands {
        println!(
            "depth {:.1}-{:.1} m: {} frames, foot joints not tracked {:.1} %, all four foot joints over 5 cm (filtered) {:.1} %",
            b as f64 / 2.0,
            (b + 1) as f64 / 2.0,
            c[0],
            100.0 * c[2] as f64 / c[1].max(1) as f64,
            100.0 * c[3] as f64 / c[0].max(1) as f64
        );
    }
}

/// One line per unambiguous-frame error of `row` on a real take (`FP_ERRORS`).
fn dump_errors(
    m: &Model,
    row: &Row,
    et: &footplant::eval::experiment::EvalTake,
) -> footplant::error::Result<()> {
    let Some(u) = &et.tracks.unambiguous else {
        return Ok(());
    };
    let opts = footplant::pipeline::DetectOptions {
        method: Some(row.method),
        smoothing: Some(row.smoothing),
        threshold: row.threshold,
        support: row.support,
        ..Default::default()
    };
    let det = footplant::pipeline::detect(&et.take, m, &opts)?;
    let f = &det.analysis.features;
    let col = |foot: usize, n: &str| f.column(foot, n).unwrap_or_else(|| vec![f64::NAN; f.n]);
    let th = [col(0, "toe_height_rel"), col(1, "toe_height_rel")];
    let ah = [col(0, "ankle_height_rel"), col(1, "ankle_height_rel")];
    let ts = [col(0, "f9_toe_speed"), col(1, "f9_toe_speed")];
    let lab = &det.labels;
    let fs = &det.analysis.samples.frame_to_sample;
    let ev = footplant::pipeline::flight_evidence(
        &det.analysis,
        &et.take,
        &row.support.unwrap_or_default(),
    );
    if std::env::var_os("FP_STANCEH").is_some() {
        for fr in 0..u[0].len().min(u[1].len()).min(lab[0].len()) {
            for foot in 0..2 {
                if let Some(t) = u[foot][fr] {
                    let i = fs[fr];
                    println!(
                        "STH {} {} {:.4}",
                        et.name,
                        u8::from(t),
                        th[foot][i].min(ah[foot][i])
                    );
                }
            }
        }
    }
    let (mut both, mut both_ok) = (0, 0);
    for fr in 0..u[0].len().min(u[1].len()).min(lab[0].len()) {
        if u[0][fr] == Some(false) && u[1][fr] == Some(false) {
            both += 2;
            both_ok += usize::from(!lab[0][fr]) + usize::from(!lab[1][fr]);
        }
    }
    // Walking-track frames (a walker in the sensor's good range) whose truth has both feet clearly lifted:
    // where the two tracks ask for opposite answers.
    let (mut wf, mut wboth) = (0, 0);
    if let Some(w) = &et.tracks.walking {
        for (fr, &inr) in w.iter().enumerate() {
            if inr {
                wf += 1;
                wboth += usize::from(
                    u[0].get(fr) == Some(&Some(false)) && u[1].get(fr) == Some(&Some(false)),
                );
            }
        }
    }
    println!(
        "BOTH {} {:?} {both} {both_ok} walking {wf} both-lifted {wboth}",
        et.name, et.tracks.flight_motion
    );
    if let Ok(range) = std::env::var("FP_DEPTHERR") {
        // Unambiguous pairs and errors by the pelvis's depth from the sensor: within LO-HI m (default
        // Kinect's tracking range, 0.8-4.5 m) or not.
        let (lo, hi) = range
            .split_once(':')
            .and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?)))
            .unwrap_or((0.8, 4.5));
        let pj = et.take.joint(footplant::take::Role::Pelvis);
        let mut c = [[0usize; 2]; 2];
        for foot in 0..2 {
            for fr in 0..u[foot].len().min(lab[foot].len()) {
                let Some(t) = u[foot][fr] else { continue };
                let z = pj.map_or(f64::NAN, |j| et.take.pos(fr, j)[2]);
                let inr = usize::from((lo..=hi).contains(&z));
                c[inr][0] += 1;
                c[inr][1] += usize::from(t != lab[foot][fr]);
            }
        }
        println!(
            "DEPTH {} out {} {} in {} {}",
            et.name, c[0][0], c[0][1], c[1][0], c[1][1]
        );
    }
    for foot in 0..2 {
        for fr in 0..u[foot].len().min(lab[foot].len()) {
            let Some(t) = u[foot][fr] else { continue };
            let i = fs.get(fr).copied().unwrap_or(usize::MAX);
            if t == lab[foot][fr] || i >= f.n {
                continue;
            }
            println!(
                "ERR {} {} {} t{} d{}{} p{:.2}/{:.2} toe {:.1}/{:.1} ank {:.1}/{:.1} v {:.2}/{:.2} ev {:.2} tr {}{}",
                et.name,
                fr,
                ["L", "R"][foot],
                t as u8,
                lab[0][fr] as u8,
                lab[1][fr] as u8,
                det.probs[0][fr],
                det.probs[1][fr],
                100.0 * th[0][i],
                100.0 * th[1][i],
                100.0 * ah[0][i],
                100.0 * ah[1][i],
                ts[0][i],
                ts[1][i],
                ev.get(i).copied().unwrap_or(f64::NAN),
                u[0][fr].map_or("-".into(), |b| (b as u8).to_string()),
                u[1][fr].map_or("-".into(), |b| (b as u8).to_string()),
            );
        }
    }
    Ok(())
}
