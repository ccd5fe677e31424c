//! Model files: versioned, self-describing JSON.
//!
//! A model holds everything `detect` needs to reproduce a result: the feature set and its version, the filter
//! settings, segment clean-up, the threshold baselines, the classifier the model defaults to, and provenance
//! (which data, under which licences, the metrics it reached and how they were measured). Loading checks the
//! `format` tag and `version` before anything else, so a model of another version gets a clear message rather
//! than a serde error about some field.

use crate::detect::classify::{Method, Thresholds};
use crate::detect::segments::SegmentSettings;
use crate::error::{Error, Location, Result};
use crate::signal::denoise::FilterSettings;
use crate::signal::features::{FeatureSet, FEATURE_VERSION};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

pub const MODEL_FORMAT: &str = "footplant-model";
pub const MODEL_VERSION: u32 = 1;

/// The model embedded in the binary (used when no `--model` is given); `models/default.json` in the repository,
/// produced by the command in its `provenance.command`.
pub const DEFAULT_MODEL_JSON: &str = include_str!("../models/default.json");

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The exact command that produced the model.
    pub command: String,
    /// Data used, one entry per source (folder and number of takes).
    pub data: Vec<String>,
    /// Licences of that data.
    pub licences: Vec<String>,
    /// Metrics reached, by name (e.g. `train_accuracy_dual`).
    pub metrics: BTreeMap<String, f64>,
    /// How the metrics were measured.
    pub how_measured: String,
    /// footplant version that trained it.
    pub footplant_version: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub format: String,
    pub version: u32,
    pub feature_set: FeatureSet,
    pub feature_version: u32,
    pub filter: FilterSettings,
    pub segments: SegmentSettings,
    /// How per-sample probabilities become decisions before the segment clean-up.
    #[serde(default)]
    pub smoothing: crate::detect::smooth::Smoothing,
    /// Physical gate for the learned classifiers: a foot whose toe and ankle are both higher than this above
    /// their floor levels is not planted, whatever the classifier says. Fitted by `train` as the 99.5th
    /// percentile, over planted training samples, of the lower of the two heights (so it includes the
    /// simulator's sensor noise and float); None: no gate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_gate_m: Option<f64>,
    /// The classifier `detect` uses when `--method` is absent.
    pub default_method: Method,
    pub thresholds: Thresholds,
    /// The KNN baseline's reference set (`--method knn`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub knn: Option<crate::detect::knn::KnnModel>,
    /// The learned nu-SVC (`--method svm`, `src/detect/svm.rs`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub svm: Option<crate::detect::svm::SvmModel>,
    pub provenance: Provenance,
}

/// [`Model`] with its KNN reference set skipped unparsed (for [`Model::embedded_without_knn`]). The fields
/// and their attributes are Model's (test `embedded_without_knn_is_the_model_but_its_knn`).
#[derive(Deserialize)]
struct ModelSansKnn {
    format: String,
    version: u32,
    feature_set: FeatureSet,
    feature_version: u32,
    filter: FilterSettings,
    segments: SegmentSettings,
    #[serde(default)]
    smoothing: crate::detect::smooth::Smoothing,
    #[serde(default)]
    height_gate_m: Option<f64>,
    default_method: Method,
    thresholds: Thresholds,
    #[serde(default)]
    #[allow(dead_code)]
    knn: Option<serde::de::IgnoredAny>,
    #[serde(default)]
    svm: Option<crate::detect::svm::SvmModel>,
    provenance: Provenance,
}

impl Default for Model {
    fn default() -> Self {
        Model {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            feature_set: FeatureSet::Extended,
            feature_version: FEATURE_VERSION,
            filter: FilterSettings::default(),
            segments: SegmentSettings::default(),
            smoothing: Default::default(),
            height_gate_m: None,
            default_method: Method::Dual,
            thresholds: Thresholds::default(),
            knn: None,
            svm: None,
            provenance: Provenance::default(),
        }
    }
}

/// Largest filter window radius a model may ask for, in samples (the shipped model uses 3; 256 is 2 s at 120 Hz).
pub const MAX_FILTER_RADIUS: usize = 256;

impl Model {
    /// Parse and validate model JSON. `origin` names the file in messages.
    pub fn from_json(text: &str, origin: &str) -> Result<Model> {
        let at = || Location {
            path: Some(origin.into()),
            ..Default::default()
        };
        // Straight into the structs when the text is a well-formed model of this version: the tree of
        // `serde_json::Value`s for the embedded model's ~60,000 numbers cost more than the parse itself (3% of
        // `detect` on an 11,000-frame take, docs/benchmarks.md). Anything else takes the checked path below,
        // whose messages say what is wrong; both end in the same checks.
        if let Ok(m) = serde_json::from_str::<Model>(text) {
            if m.format == MODEL_FORMAT && m.version == MODEL_VERSION {
                return Model::checked(m, at());
            }
        }
        let v: serde_json::Value = serde_json::from_str(text).map_err(|e| Error::Model {
            at: Location {
                line: Some(e.line()),
                column: Some(e.column().to_string()),
                ..at()
            },
            message: format!(
                "not a valid model file (corrupt or truncated JSON: {})",
                crate::error::json_message(&e)
            ),
        })?;
        let fmt = v.get("format").and_then(|f| f.as_str());
        if fmt != Some(MODEL_FORMAT) {
            return Err(Error::Model {
                at: at(),
                message: format!(
                    "not a footplant model (format tag {fmt:?}, expected \"{MODEL_FORMAT}\")"
                ),
            });
        }
        match v.get("version").and_then(|x| x.as_u64()) {
            Some(ver) if ver == MODEL_VERSION as u64 => {}
            Some(ver) => {
                return Err(Error::Model {
                    at: at(),
                    message: format!("model file version {ver}; this footplant (v{}) reads version {MODEL_VERSION}: retrain it with `footplant train`", env!("CARGO_PKG_VERSION")),
                })
            }
            None => return Err(Error::Model { at: at(), message: "model file has no version".into() }),
        }
        let m: Model = serde_json::from_value(v).map_err(|e| Error::Model {
            at: at(),
            message: format!(
                "model file is incomplete or has wrong fields: {}",
                crate::error::one_line(&e.to_string())
            ),
        })?;
        Model::checked(m, at())
    }

    /// What a parsed model must satisfy beyond its JSON shape.
    fn checked(m: Model, at: Location) -> Result<Model> {
        let at = || at.clone();
        if m.feature_version != FEATURE_VERSION {
            return Err(Error::Model {
                at: at(),
                message: format!("model uses feature definitions v{}, this footplant computes v{FEATURE_VERSION}; retrain it", m.feature_version),
            });
        }
        // The SVM names its input columns; they must be the feature set's, in order. Checked here rather than
        // at the first detection, so the error names the model file.
        if let Some(svm) = &m.svm {
            let want = m.feature_set.names();
            let have: Vec<&str> = svm.features().iter().map(String::as_str).collect();
            if let Some(i) = (0..want.len().max(have.len())).find(|&i| want.get(i) != have.get(i)) {
                let name = |v: Option<&str>| match v {
                    Some(s) => format!("'{}'", crate::error::shown(s)),
                    None => "missing".into(),
                };
                return Err(Error::Model {
                    at: at(),
                    message: format!(
                        "the SVM's features do not match feature set '{}': feature {} is {}, expected {}",
                        m.feature_set.name(),
                        i + 1,
                        name(have.get(i).copied()),
                        name(want.get(i).copied())
                    ),
                });
            }
        }
        // The KNN reference set too: its f32 points parse from any JSON number, and one past f32's range
        // (0.01e96, found by the `model` fuzz target) became infinite, was refused only at the first `--method
        // knn`, and wrote back as `null`, which no longer loads.
        if let Some(knn) = &m.knn {
            knn.validate().map_err(|e| Error::Model {
                at: at(),
                message: crate::error::one_line(&e.to_string()),
            })?;
        }
        let t = &m.thresholds;
        if ![
            t.height_m,
            t.speed_mps,
            t.dual_height_m,
            t.dual_speed_mps,
            m.segments.min_plant_s,
            m.segments.max_gap_s,
            m.filter.inferred_weight,
        ]
        .iter()
        .all(|v| v.is_finite())
        {
            return Err(Error::Model {
                at: at(),
                message: "model has non-finite settings".into(),
            });
        }
        // Settings that are finite but out of range: the filter's cost grows with its radius (a corrupt
        // radius of 10^8 samples kept detection of a 24-frame take busy past 30 s, and the work grows with frames x
        // radius), and negative weights or times mean nothing.
        let bad = |what: &str, v: String| Error::Model {
            at: at(),
            message: format!("model setting {what} = {v} is out of range"),
        };
        if m.filter.radius > MAX_FILTER_RADIUS {
            return Err(bad(
                &format!("filter.radius (at most {MAX_FILTER_RADIUS} samples)"),
                m.filter.radius.to_string(),
            ));
        }
        if !(0.0..=1.0).contains(&m.filter.inferred_weight) {
            return Err(bad(
                "filter.inferred_weight (0 to 1)",
                m.filter.inferred_weight.to_string(),
            ));
        }
        if !(m.smoothing.switch_time_s.is_finite() && m.smoothing.switch_time_s >= 0.0) {
            return Err(bad(
                "smoothing.switch_time_s (seconds, 0 or more)",
                m.smoothing.switch_time_s.to_string(),
            ));
        }
        let sp = &m.smoothing.support;
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(sp.unsupported_cost)
            && ok(sp.lift_lo_m)
            && ok(sp.lift_hi_m)
            && ok(sp.ballistic_lo_g)
            && ok(sp.ballistic_hi_g)
            && ok(sp.ballistic_h_s)
            && ok(sp.ballistic_min_lift_m)
            && ok(sp.ballistic_rise_s)
            && ok(sp.ballistic_rise_mps)
            && ok(sp.context_s)
            && ok(sp.flight_context_cost)
            && ok(sp.context_alone_s)
            && ok(sp.foot_lift_cost)
            && ok(sp.foot_lift_lo_m)
            && ok(sp.foot_lift_hi_m)
            && ok(sp.clear_lift_cost)
            && ok(sp.clear_lift_hi_m)
            && ok(sp.seated_lift_m)
            && ok(sp.seated_span_s)
            && ok(sp.seated_still_mps)
            && ok(sp.seated_reach_legs)
            && ok(sp.fast_foot_cost)
            && ok(sp.fast_foot_mps))
        {
            return Err(bad(
                "smoothing.support (finite, 0 or more)",
                format!("{sp:?}"),
            ));
        }
        if m.segments.min_plant_s < 0.0 || m.segments.max_gap_s < 0.0 {
            return Err(bad(
                "segments (seconds, 0 or more)",
                format!("{:?}", (m.segments.min_plant_s, m.segments.max_gap_s)),
            ));
        }
        if let Some(g) = m.height_gate_m.filter(|g| !g.is_finite()) {
            return Err(bad("height_gate_m", g.to_string()));
        }
        Ok(m)
    }

    pub fn load(path: &Path) -> Result<Model> {
        let text = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let text = String::from_utf8(text).map_err(|_| Error::Model {
            at: Location {
                path: Some(path.into()),
                ..Default::default()
            },
            message: "not a valid model file (not UTF-8 text)".into(),
        })?;
        Model::from_json(&text, &path.display().to_string())
    }

    /// The model compiled into the binary. An error here means `models/default.json` is stale (e.g. trained on
    /// other feature definitions): it is reported, never silently replaced by a model without a classifier.
    pub fn embedded() -> Result<Model> {
        Model::from_json(DEFAULT_MODEL_JSON, "<embedded default model>").map_err(|e| match e {
            Error::Model { at, message } => Error::Model {
                at,
                message: format!(
                    "{message} (rebuild it with `bash scripts/train_default_model.sh`)"
                ),
            },
            other => other,
        })
    }

    /// The embedded model without its KNN reference set (`knn` None), for detection by any other method: the
    /// reference set is four fifths of the model's JSON, and parsing it was most of a short take's `detect`
    /// (docs/benchmarks.md). Everything else is parsed and checked as in [`Model::embedded`].
    pub fn embedded_without_knn() -> Result<Model> {
        match serde_json::from_str::<ModelSansKnn>(DEFAULT_MODEL_JSON) {
            Ok(m) if m.format == MODEL_FORMAT && m.version == MODEL_VERSION => {
                let at = Location {
                    path: Some("<embedded default model>".into()),
                    ..Default::default()
                };
                Model::checked(
                    Model {
                        format: m.format,
                        version: m.version,
                        feature_set: m.feature_set,
                        feature_version: m.feature_version,
                        filter: m.filter,
                        segments: m.segments,
                        smoothing: m.smoothing,
                        height_gate_m: m.height_gate_m,
                        default_method: m.default_method,
                        thresholds: m.thresholds,
                        knn: None,
                        svm: m.svm,
                        provenance: m.provenance,
                    },
                    at,
                )
            }
            // Whatever is wrong, the full load says it.
            _ => Model::embedded(),
        }
    }

    pub fn to_json(&self) -> String {
        // Compact: a model holds thousands of support-vector and KNN numbers, one per line when pretty-printed.
        serde_json::to_string(self).unwrap_or_default() + "\n"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_model_loads() {
        let m = Model::embedded().unwrap();
        assert!(
            m.svm.is_some() && m.knn.is_some(),
            "the shipped model has its classifiers"
        );
        assert_eq!(m.version, MODEL_VERSION);
        assert!(!m.provenance.command.is_empty());
    }

    #[test]
    fn embedded_without_knn_is_the_model_but_its_knn() {
        let full = Model::embedded().unwrap();
        let lean = Model::embedded_without_knn().unwrap();
        assert!(lean.knn.is_none());
        assert_eq!(Model { knn: None, ..full }, lean);
    }

    #[test]
    fn round_trip_and_refusals() {
        let m = Model::default();
        let j = m.to_json();
        assert_eq!(Model::from_json(&j, "x").unwrap(), m);
        let v2 = j.replace("\"version\":1", "\"version\":2");
        assert!(Model::from_json(&v2, "x")
            .unwrap_err()
            .to_string()
            .contains("version 2"));
        let trunc = &j[..j.len() / 2];
        assert!(Model::from_json(trunc, "x")
            .unwrap_err()
            .to_string()
            .contains("corrupt or truncated"));
        assert!(Model::from_json("{\"a\":1}", "x")
            .unwrap_err()
            .to_string()
            .contains("not a footplant model"));
    }

    /// Models written before the pair decoder (issue 17) have no `smoothing.support`: they load with its
    /// defaults and decode as they did; a `support` model round-trips, and a bad setting is refused.
    #[test]
    fn smoothing_support_is_optional_and_checked() {
        let m = Model::default();
        let j = m.to_json();
        let start = j.find(",\"support\":{").expect("support settings written");
        let end = start + j[start..].find('}').unwrap() + 1;
        let old = format!("{}{}", &j[..start], &j[end..]);
        let back = Model::from_json(&old, "x").unwrap();
        assert_eq!(
            back.smoothing.support,
            crate::detect::support::SupportSettings::default()
        );
        let mut pair = Model::default();
        pair.smoothing.kind = crate::detect::smooth::SmoothingKind::Support;
        pair.smoothing.support.unsupported_cost = 5.0;
        assert_eq!(Model::from_json(&pair.to_json(), "x").unwrap(), pair);
        let bad = pair
            .to_json()
            .replace("\"unsupported_cost\":5.0", "\"unsupported_cost\":-1.0");
        assert!(Model::from_json(&bad, "x")
            .unwrap_err()
            .to_string()
            .contains("smoothing.support"));
    }
}
