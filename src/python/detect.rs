//! `Detection` and `detect`; reference labels, label files and `train`.

use super::convert::{
    bool_array, bools_in, f64_array, filter_arg, method_arg, smoothing_arg, LabelPair,
};
use super::errors::{self, invalid, to_py};
use super::model::{model_or_default, FootplantModel};
use super::signal::{wrap_ground, Ground};
use super::take::Take;
use crate::detect::classify::Method;
use crate::detect::segments::SegmentSettings;
use crate::model::Model;
use crate::pipeline::{self, DetectOptions};
use crate::take::{self};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::PathBuf;
use std::sync::Arc;

// ---------------------------------------------------------------------------------------------------------
// Detection

/// Foot plants of one take: per-frame labels and probabilities per foot, plant segments, and the settings
/// used. `to_csv()` gives exactly the `footplant detect` CSV.
#[pyclass(frozen, module = "footplant")]
pub struct Detection {
    pub(super) take: Arc<take::Take>,
    pub(super) det: Arc<pipeline::Detection>,
    pub(super) model_name: String,
}

#[pymethods]
impl Detection {
    /// Planted per frame, left foot (bool array, shape (frames,)).
    #[getter]
    fn left<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        bool_array(py, &self.det.labels[0])
    }
    #[getter]
    fn right<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        bool_array(py, &self.det.labels[1])
    }
    /// Probability of a plant per frame, left foot (float64, shape (frames,)).
    #[getter]
    fn left_p<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        f64_array(py, &self.det.probs[0])
    }
    #[getter]
    fn right_p<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        f64_array(py, &self.det.probs[1])
    }
    /// Plants as a dict {"left": [...], "right": [...]} of dicts with start_frame, end_frame (inclusive
    /// input rows), start_time and end_time (seconds).
    #[getter]
    fn segments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (foot, segs) in ["left", "right"].into_iter().zip(self.det.segments.iter()) {
            let l = PyList::empty(py);
            for s in segs {
                let e = PyDict::new(py);
                e.set_item("start_frame", s.start_frame)?;
                e.set_item("end_frame", s.end_frame)?;
                e.set_item("start_time", s.start_time)?;
                e.set_item("end_time", s.end_time)?;
                l.append(e)?;
            }
            d.set_item(foot, l)?;
        }
        Ok(d)
    }
    /// Gait events from the final plants, in time order: a list of (foot, event, frame, time) with foot "left"
    /// or "right", event "heel_strike" (a plant's first frame) or "toe_off" (the first frame after it), as
    /// `footplant detect --events` writes them. Edges outside the take (a plant already under way at frame 0,
    /// or still going at the end) are not events.
    #[getter]
    fn events(&self) -> Vec<(&'static str, &'static str, usize, f64)> {
        pipeline::gait_events(&self.det, &self.take.times)
            .into_iter()
            .map(|e| (e.foot, e.event, e.frame, e.time))
            .collect()
    }
    /// The `footplant detect --events` CSV (foot,event,frame,time).
    fn events_csv(&self) -> String {
        crate::output::events_csv(&self.take, &self.det)
    }
    #[getter]
    fn method(&self) -> &'static str {
        self.det.method.name()
    }
    #[getter]
    fn filter(&self) -> &'static str {
        self.det.filter.kind.name()
    }
    #[getter]
    fn min_plant_s(&self) -> f64 {
        self.det.segment_settings.min_plant_s
    }
    #[getter]
    fn max_gap_s(&self) -> f64 {
        self.det.segment_settings.max_gap_s
    }
    /// "default" for the embedded model, else the model file it was loaded from (when known).
    #[getter]
    fn model(&self) -> String {
        self.model_name.clone()
    }
    #[getter]
    fn ground(&self) -> Ground {
        wrap_ground(&self.det.ground)
    }
    /// Frames masked as implausible while reading (their rows are kept and labelled from their neighbours).
    #[getter]
    fn masked_frames(&self) -> Vec<usize> {
        self.take.glitches.masked_frames.clone()
    }
    /// Frames where a track break starts a new stretch (nothing is carried across one).
    #[getter]
    fn breaks(&self) -> Vec<usize> {
        self.take.glitches.breaks.iter().map(|b| b.frame).collect()
    }
    /// The `footplant detect` CSV (frame,time,left,right,left_p,right_p).
    fn to_csv(&self) -> String {
        crate::output::detection_csv(&self.take, &self.det)
    }
    /// The `footplant detect --segments` JSON.
    fn segments_json(&self) -> String {
        crate::output::segments_json(&self.take, &self.det)
    }
    /// Write the detect CSV atomically.
    fn write_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let csv = self.to_csv();
        py.detach(|| crate::output::write_atomic(&path, csv.as_bytes()))
            .map_err(to_py)
    }
    /// Write a PNG of both feet's toe heights with the detected plant spans (atomically).
    #[pyo3(signature = (path, *, title=None))]
    fn write_figure(&self, py: Python<'_>, path: PathBuf, title: Option<String>) -> PyResult<()> {
        let (t, d) = (self.take.clone(), self.det.clone());
        let title = title.unwrap_or_else(|| t.name());
        py.detach(|| crate::plot::detection_figure(&path, &t, &d, &title))
            .map_err(to_py)
    }
    fn __repr__(&self) -> String {
        let share = |f: usize| {
            let l = &self.det.labels[f];
            100.0 * l.iter().filter(|b| **b).count() as f64 / l.len().max(1) as f64
        };
        format!(
            "<footplant.Detection {} frames, method={} left: {} plants ({:.0}% planted), right: {} plants ({:.0}%)>",
            self.det.labels[0].len(),
            self.det.method.name(),
            self.det.segments[0].len(),
            share(0),
            self.det.segments[1].len(),
            share(1)
        )
    }
}

/// Detect foot plants. `model`: a FootplantModel (default: the embedded one); `method`: svm, knn, height,
/// velocity or dual (default: the model's); `filter`: none, abf-paper or abf; `min_plant_s` / `max_gap_s`:
/// segment clean-up in seconds; `smoothing`: threshold, hmm or support.
#[pyfunction]
#[pyo3(signature = (take, model=None, *, method=None, filter=None, min_plant_s=None, max_gap_s=None, smoothing=None))]
#[allow(clippy::too_many_arguments)]
pub(super) fn detect(
    py: Python<'_>,
    take: &Take,
    model: Option<&FootplantModel>,
    method: Option<&str>,
    filter: Option<&str>,
    min_plant_s: Option<f64>,
    max_gap_s: Option<f64>,
    smoothing: Option<&str>,
) -> PyResult<Detection> {
    let m = model_or_default(model)?;
    let mut seg: SegmentSettings = m.segments;
    if let Some(v) = min_plant_s {
        seg.min_plant_s = v;
    }
    if let Some(v) = max_gap_s {
        seg.max_gap_s = v;
    }
    let opts = DetectOptions {
        method: method_arg(method)?,
        filter: filter_arg(filter)?,
        segments: Some(seg),
        smoothing: smoothing_arg(smoothing)?,
        threshold: None,
        support: None,
    };
    let t = take.inner.clone();
    let mm = m.clone();
    let det = py
        .detach(|| pipeline::detect(&t, &mm, &opts))
        .map_err(to_py)?;
    errors::warn_glitches(py, &t)?;
    Ok(Detection {
        take: t,
        det: Arc::new(det),
        model_name: model
            .map(|m| m.origin.clone())
            .unwrap_or_else(|| "default".into()),
    })
}

// ---------------------------------------------------------------------------------------------------------
// Labels and training

/// Reference labels for clean mocap (toe or ankle within 4 cm of its floor level and slower than 0.5 m/s,
/// plants under 0.1 s dropped, gaps up to 0.05 s filled): (left, right) bool arrays.
#[pyfunction]
pub(super) fn reference_labels<'py>(py: Python<'py>, take: &Take) -> PyResult<LabelPair<'py>> {
    labels_of(py, take, crate::train::labels::reference_labels)
}

/// One of the engine's label definitions on `take`, computed with the GIL released.
fn labels_of<'py>(
    py: Python<'py>,
    take: &Take,
    rule: fn(&crate::take::Take) -> crate::Result<[Vec<bool>; 2]>,
) -> PyResult<LabelPair<'py>> {
    let t = take.inner.clone();
    let [l, r] = py.detach(|| rule(&t)).map_err(to_py)?;
    Ok((bool_array(py, &l), bool_array(py, &r)))
}

/// Contact labels for clean mocap: the reference labels plus the support rule on takes without flight (while
/// one foot is clearly up, more than 10 cm, the other, within 5 cm of its floor level, bears the weight and is
/// planted whatever its speed; as `footplant train --labels contact`): (left, right) bool arrays.
#[pyfunction]
pub(super) fn contact_labels<'py>(py: Python<'py>, take: &Take) -> PyResult<LabelPair<'py>> {
    labels_of(py, take, crate::train::contact_labels::contact_labels)
}

/// Read a labels CSV (`frame,left,right`, one row per frame of `take`): (left, right) bool arrays.
#[pyfunction]
pub(super) fn read_labels<'py>(
    py: Python<'py>,
    path: PathBuf,
    take: &Take,
) -> PyResult<LabelPair<'py>> {
    let n = take.inner.n_frames();
    let [l, r] = py
        .detach(|| crate::train::labels::read_labels(&path, n))
        .map_err(to_py)?;
    Ok((bool_array(py, &l), bool_array(py, &r)))
}

// `train`'s `max_samples` default (a literal in its signature) is the engine's.
const _: () = assert!(crate::detect::svm::DEFAULT_MAX_SAMPLES == 12000);

/// Train a model from labelled takes. `labels[i]` is a (left, right) pair of per-frame arrays for
/// `takes[i]`; `groups[i]` (e.g. a subject id) keeps an actor out of the folds that test it during the
/// cross-validation of nu and gamma (default: each take its own group). `simulate` > 0 turns each take into
/// that many Kinect-like copies first (for clean mocap); `slips` adds the simulator's stance slips to those
/// copies (a supporting foot slid along the floor for a few frames, its labels kept planted; as `footplant
/// train --slips`). `max_samples` caps the SVM's training samples (every m-th sample of each take; as
/// `footplant train --max-samples`). Returns the model; `model.save(path)` writes it.
#[pyfunction]
// `max_samples` is written as a literal so Python's signature (and stubtest) sees the number; the assertion
// above the doc comment keeps it equal to the engine's default.
#[pyo3(signature = (takes, labels, *, groups=None, simulate=0, slips=false, filter=None, svm=true, knn=true, max_samples=12000))]
#[allow(clippy::too_many_arguments)]
pub(super) fn train(
    py: Python<'_>,
    takes: Vec<PyRef<'_, Take>>,
    labels: Vec<(Bound<'_, PyAny>, Bound<'_, PyAny>)>,
    groups: Option<Vec<u32>>,
    simulate: usize,
    slips: bool,
    filter: Option<&str>,
    svm: bool,
    knn: bool,
    max_samples: usize,
) -> PyResult<FootplantModel> {
    if takes.is_empty() {
        return Err(invalid("train needs at least one labelled take"));
    }
    if slips && simulate == 0 {
        return Err(invalid(
            "slips adds stance slips to the Kinect-like copies: it needs simulate > 0",
        ));
    }
    if max_samples < 2 {
        return Err(invalid(format!(
            "max_samples must be at least 2 (one per class), got {max_samples}"
        )));
    }
    if labels.len() != takes.len() {
        return Err(invalid(format!(
            "{} label pairs for {} takes",
            labels.len(),
            takes.len()
        )));
    }
    if let Some(g) = &groups {
        if g.len() != takes.len() {
            return Err(invalid(format!(
                "{} groups for {} takes",
                g.len(),
                takes.len()
            )));
        }
    }
    let mut inputs = Vec::with_capacity(takes.len());
    for (i, (t, (l, r))) in takes.iter().zip(labels.iter()).enumerate() {
        let n = t.inner.n_frames();
        let lab = [
            bools_in(l, n, &format!("labels[{i}] left"))?,
            bools_in(r, n, &format!("labels[{i}] right"))?,
        ];
        let group = groups.as_ref().map(|g| g[i]).unwrap_or(i as u32);
        inputs.push((t.inner.clone(), lab, group));
    }
    let kind = filter_arg(filter)?;
    let model = py
        .detach(|| -> crate::Result<Model> {
            let noise = if simulate > 0 {
                Some(crate::simulate::NoiseParams::embedded()?)
            } else {
                None
            };
            let mut training = Vec::new();
            for (t, lab, group) in inputs {
                match &noise {
                    None => training.push(crate::train::TrainingTake {
                        take: (*t).clone(),
                        labels: lab,
                        group,
                    }),
                    Some(np) => {
                        let mut copies = crate::train::recipe::kinect_like_with(
                            &t,
                            &lab,
                            &t.name(),
                            simulate,
                            np,
                        )?;
                        if slips {
                            copies = crate::train::recipe::with_slips(
                                copies,
                                &t.name(),
                                &crate::simulate::slips::SlipParams::default(),
                            );
                        }
                        for (tk, l) in copies {
                            training.push(crate::train::TrainingTake {
                                take: tk,
                                labels: l,
                                group,
                            });
                        }
                    }
                }
            }
            let mut cfg = crate::train::recipe::default_recipe();
            if let Some(k) = kind {
                cfg.filter.kind = k;
            }
            if !svm {
                cfg.svm = None;
                cfg.default_method = if knn { Method::Knn } else { Method::Dual };
            }
            if !knn {
                cfg.knn_points = None;
            }
            if let Some(o) = cfg.svm.as_mut() {
                o.subsample = crate::detect::svm::Subsample::Cap(max_samples);
            }
            let (mut m, _rep) = crate::train::train(&training, &cfg)?;
            m.provenance.command = "footplant.train (Python API)".into();
            m.provenance.data = training
                .iter()
                .map(|t| t.take.name())
                .collect::<std::collections::BTreeSet<_>>()
                .into_iter()
                .collect();
            Ok(m)
        })
        .map_err(to_py)?;
    Ok(FootplantModel {
        inner: Arc::new(model),
        origin: "trained".into(),
    })
}
