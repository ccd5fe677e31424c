//! Python bindings (feature `python`): the only place that imports pyo3 and numpy. Conversions, GIL release
//! and docstrings live here; every algorithm is the engine's. Engine work runs inside `py.detach` on owned
//! data (borrowed numpy input is copied once into the engine's layout first), so other Python threads run
//! meanwhile. Errors map through the one table in `errors.rs`.
//!
//! One file per binding group, importing only downward: `convert` <- `take`, `model` <- `signal` <- `detect`,
//! `rig`; this file only registers them.

mod convert;
mod detect;
mod errors;
mod model;
mod rig;
mod signal;
mod take;

use pyo3::prelude::*;

#[pymodule]
fn footplant(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<take::Take>()?;
    m.add_class::<model::FootplantModel>()?;
    m.add_class::<signal::Ground>()?;
    m.add_class::<detect::Detection>()?;
    m.add_class::<rig::Rig>()?;
    m.add_function(wrap_pyfunction!(rig::rigs, m)?)?;
    m.add_function(wrap_pyfunction!(rig::plan_foot_lock, m)?)?;
    m.add_function(wrap_pyfunction!(rig::pole_targets, m)?)?;
    m.add_function(wrap_pyfunction!(rig::ik_pole_angle, m)?)?;
    m.add_function(wrap_pyfunction!(rig::lock, m)?)?;
    m.add_function(wrap_pyfunction!(take::read_take, m)?)?;
    m.add_function(wrap_pyfunction!(take::take_from_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(signal::denoise, m)?)?;
    m.add_function(wrap_pyfunction!(signal::ground, m)?)?;
    m.add_function(wrap_pyfunction!(signal::features, m)?)?;
    m.add_function(wrap_pyfunction!(detect::detect, m)?)?;
    m.add_function(wrap_pyfunction!(detect::reference_labels, m)?)?;
    m.add_function(wrap_pyfunction!(detect::contact_labels, m)?)?;
    m.add_function(wrap_pyfunction!(detect::read_labels, m)?)?;
    m.add_function(wrap_pyfunction!(detect::train, m)?)?;
    Ok(())
}
