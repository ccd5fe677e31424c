//! Python bindings (feature `python`): the only place that imports pyo3. The full API (numpy arrays in and
//! out, the exception hierarchy, GIL release around engine work) is issue 4; this first cut exposes the
//! version and `read_take_info`, a JSON description of a take, so the wheel builds and imports from day one.

use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;

fn to_py_err(e: crate::Error) -> PyErr {
    match &e {
        crate::Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            PyFileNotFoundError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Read a take and return a dict-like JSON string: format, skeleton, frames, units, up axis, joint names.
#[pyfunction]
fn read_take_info(py: Python<'_>, path: std::path::PathBuf) -> PyResult<String> {
    let res = py.detach(|| crate::take::read(&path, &Default::default()));
    let t = res.map_err(to_py_err)?;
    let v = serde_json::json!({
        "format": t.format.name(),
        "skeleton": t.skeleton.name(),
        "frames": t.n_frames(),
        "units": t.units.name(),
        "up_axis": t.up.name(),
        "joints": t.joint_names,
    });
    Ok(v.to_string())
}

#[pymodule]
fn footplant(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(read_take_info, m)?)?;
    Ok(())
}
