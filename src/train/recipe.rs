//! The training recipe of the shipped model: the training configuration, and the Kinect-like copies of clean
//! clips (seeds from the file names, so every machine builds the same training set) with labels carried over.
//! `footplant train --simulate`, the wheel's `train` and the evaluation protocol all use it.

use crate::error::Result;
use crate::take::Take;
use crate::train::TrainConfig;

/// Kinect-like copies per clean clip (different noise draws, distances and tilts).
pub const DEFAULT_SEEDS: usize = 3;

/// The training recipe of the shipped model.
pub fn default_recipe() -> TrainConfig {
    TrainConfig::default()
}

/// A deterministic seed per (file name, copy), so every machine builds the same training set.
pub fn seed_for(name: &str, copy: usize) -> u64 {
    // FNV-1a.
    let mut h: u64 = 0xcbf29ce484222325;
    for b in name.bytes().chain((copy as u64).to_le_bytes()) {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Simulator options for copy `c`. Copy 0 carries Kinect v2-style inferred-joint glitches and marks them; the
/// others have none. The glitches are calibrated on the Kinect v2 stream near the sensor (feet inferred 75-92 %
/// of frames below 1.75 m, 10 cm vertical error), and a walking clip that crosses that range in every copy
/// made foot height useless to the classifier while real Kinect v1 takes at 2-3.5 m keep it informative
/// (docs/evaluation.md has the measurement).
pub fn sim_options(c: usize) -> crate::simulate::KinectifyOptions {
    crate::simulate::KinectifyOptions {
        emit_states: c == 0,
        tracking_states: c == 0,
        ..Default::default()
    }
}

/// A clean clip and its Kinect-like copies, reference labels carried over.
pub fn kinect_like(
    clean: &Take,
    name: &str,
    copies: usize,
    noise: &crate::simulate::NoiseParams,
) -> Result<Vec<(Take, [Vec<bool>; 2])>> {
    let labels = crate::train::labels::reference_labels(clean)?;
    kinect_like_with(clean, &labels, name, copies, noise)
}

/// The same copies with the simulator's stance slips (`simulate::slips`: a supporting foot slid along the floor
/// for a few frames, as real Kinect v2 walks show, its labels kept planted). Copy `c` draws its slips from
/// [`seed_for`]`(name, c)`, as `examples/contact.rs` (`FP_SLIPS=1`) does.
pub fn with_slips(
    copies: Vec<(Take, [Vec<bool>; 2])>,
    name: &str,
    p: &crate::simulate::slips::SlipParams,
) -> Vec<(Take, [Vec<bool>; 2])> {
    copies
        .into_iter()
        .enumerate()
        .map(|(c, (t, l))| {
            let s = crate::simulate::slips::slip_copy(&t, &l, seed_for(name, c), p);
            (s, l)
        })
        .collect()
}

/// Kinect-like copies of a clean clip with its per-frame labels carried over (nearest clean frame). Copy `c`
/// uses seed [`seed_for`]`(name, c)` and [`sim_options`]`(c)`: the same on every machine.
pub fn kinect_like_with(
    clean: &Take,
    labels: &[Vec<bool>; 2],
    name: &str,
    copies: usize,
    noise: &crate::simulate::NoiseParams,
) -> Result<Vec<(Take, [Vec<bool>; 2])>> {
    let mut out = Vec::with_capacity(copies);
    for c in 0..copies {
        let sim = crate::simulate::kinectify(clean, noise, seed_for(name, c), &sim_options(c))?;
        let l = [
            crate::simulate::resample_labels(&clean.times, &labels[0], &sim.times),
            crate::simulate::resample_labels(&clean.times, &labels[1], &sim.times),
        ];
        out.push((sim, l));
    }
    Ok(out)
}
