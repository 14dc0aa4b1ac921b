//! Conversions at the boundary: the one exception type (`TtwrError`), scenarios from JSON, and
//! the core's vectors, matrices and records as numpy arrays and dicts.

use nalgebra::{Vector2, Vector4};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use ttwr_sim::record::Recorder;
use ttwr_sim::scenario::Scenario;

create_exception!(_ttwr, TtwrError, PyValueError, "An error reported by the ttwr Rust core (a ValueError).");

pub(crate) fn err(e: impl std::fmt::Display) -> PyErr {
    TtwrError::new_err(e.to_string())
}

/// `json` (which the Python package wrote from the user's objects) as a `T`. A field that does
/// not fit is an error naming it by its path as the user wrote it (`plant.m0_kg`,
/// `windows[1]`), never by a position in this internal text.
pub(crate) fn from_json<T: serde::de::DeserializeOwned>(json: &str, what: &str) -> PyResult<T> {
    let mut de = serde_json::Deserializer::from_str(json);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let message = without_position(e.inner());
        match e.path().to_string().as_str() {
            "." | "" => err(format!("invalid {what}: {message}")),
            path => err(format!("invalid {what} field `{path}`: {message}")),
        }
    })?;
    // As `serde_json::from_str`: nothing but white space may follow the value.
    de.end().map_err(|e| err(format!("invalid {what}: {}", without_position(&e))))?;
    Ok(value)
}

/// A serde_json error's text without the line and column it appends: positions in text the
/// package wrote mean nothing to the user.
fn without_position(e: &serde_json::Error) -> String {
    let message = e.to_string();
    let at = format!(" at line {} column {}", e.line(), e.column());
    message.strip_suffix(&at).map_or(message.clone(), str::to_owned)
}

/// A scenario from the Python package's JSON, validated.
pub(crate) fn parse_scenario(json: &str) -> PyResult<Scenario> {
    let s: Scenario = from_json(json, "scenario")?;
    s.validate().map_err(err)?;
    Ok(s)
}

pub(crate) fn vec2<'py>(py: Python<'py>, v: &Vector2<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

pub(crate) fn vec4<'py>(py: Python<'py>, v: &Vector4<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// A row-major 2-D array from a column-major nalgebra matrix.
pub(crate) fn matrix<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> PyResult<Bound<'py, PyAny>> {
    let rows: Vec<f64> = (0..R).flat_map(|i| (0..C).map(move |j| m[(i, j)])).collect();
    Ok(PyArray1::from_vec(py, rows).reshape([R, C])?.into_any())
}

/// Moves a row-major buffer into a numpy array of shape (rows, width) without copying.
pub(crate) fn columns<'py>(py: Python<'py>, data: Vec<f64>, width: usize) -> PyResult<Bound<'py, PyAny>> {
    if width == 1 {
        return Ok(PyArray1::from_vec(py, data).into_any());
    }
    let rows = data.len() / width;
    Ok(PyArray1::from_vec(py, data).reshape([rows, width])?.into_any())
}

pub(crate) fn recorder_dict<'py>(py: Python<'py>, r: Recorder) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", columns(py, r.t, 1)?)?;
    d.set_item("q", columns(py, r.q, 4)?)?;
    d.set_item("q_ref", columns(py, r.q_ref, 4)?)?;
    d.set_item("u", columns(py, r.u, 2)?)?;
    d.set_item("u_c", columns(py, r.u_c, 2)?)?;
    d.set_item("tau_cmd", columns(py, r.tau_cmd, 2)?)?;
    d.set_item("tau", columns(py, r.tau, 2)?)?;
    d.set_item("gamma_hat", columns(py, r.gamma_hat, 4)?)?;
    d.set_item("e", columns(py, r.e, 4)?)?;
    Ok(d)
}
