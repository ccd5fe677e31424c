//! footplant: foot-plant detection for noisy Kinect and clean mocap skeletons.
//!
//! Pipeline: [`take`] (read any layout into canonical metres, +y up) -> [`sampling`] (irregular and repeated
//! frames) -> [`denoise`] (the paper's adaptive bilateral filter) -> [`ground`] (floor plane) -> [`features`]
//! (F1-F10 and extended) -> [`svm`] / [`knn`] / [`classify`] (nu-SVM, KNN, threshold baselines) ->
//! [`smooth`] (HMM decoding) -> [`segments`] (plants per foot). [`train`], [`simulate`] (Kinect-like takes
//! from clean mocap), [`eval`] and [`experiment`] (the evaluation protocol) build and measure models. [`rig`]
//! turns a take into a Blender armature (rest bones, per-frame rotations) for the add-on.
//! [`lock`] pins feet to the floor during plants (two-bone IK); [`footskate`] and [`lockeval`] measure it.

// Numeric code here indexes several parallel arrays (frames x joints x axes, two feet) with one index;
// iterator chains over zipped slices would hide which array is which.
#![allow(clippy::needless_range_loop)]

pub mod error;
pub mod geom;
pub mod take;
pub mod train;

pub use error::{Error, Result};
pub mod classify;
pub mod denoise;
pub mod eval;
pub mod experiment;
pub mod features;
pub mod footskate;
pub mod ground;
pub mod knn;
pub mod labels;
pub mod lock;
pub mod lockeval;
pub mod model;
pub mod nusvc;
pub mod output;
pub mod par;
pub mod pipeline;
pub mod plot;
pub mod rig;
pub mod sampling;
pub mod segments;
pub mod simulate;

pub mod smooth;
pub mod svm;

#[cfg(feature = "python")]
mod python;
