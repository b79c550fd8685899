//! Conversion of the Rust error enums into Python exceptions.

use pyo3::exceptions::{PyFileNotFoundError, PyKeyboardInterrupt, PyOSError, PyValueError};
use pyo3::{PyErr, PyResult};
use roughplan_planners::PlanError;
use roughplan_terrain::TerrainError;

/// `OSError` (`FileNotFoundError` when missing) for files that cannot be read; `ValueError` for
/// everything the user gave that is malformed or out of range.
pub fn terrain_err(e: TerrainError) -> PyErr {
    match &e {
        TerrainError::Io { message, .. }
            if message.contains("No such file") || message.contains("not found") =>
        {
            PyFileNotFoundError::new_err(e.to_string())
        }
        TerrainError::Io { .. } => PyOSError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Planner errors are all about the user's input: `ValueError` (a cancelled run, which only
/// Ctrl-C causes: `KeyboardInterrupt`).
pub fn plan_err(e: PlanError) -> PyErr {
    match e {
        PlanError::Terrain(t) => terrain_err(t),
        PlanError::Cancelled => PyKeyboardInterrupt::new_err("cancelled"),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A `ValueError` with the given message.
pub fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// A non-negative integer argument no larger than `max`, taken from Python as an `i128` so
/// that a negative or huge value gets a `ValueError` naming the argument and the value
/// (instead of a bare `OverflowError`).
fn bounded(name: &str, value: i128, max: u128) -> PyResult<u128> {
    match u128::try_from(value) {
        Ok(v) if v <= max => Ok(v),
        Ok(_) => Err(value_err(format!(
            "invalid {name} = {value}: expected an integer <= {max}"
        ))),
        Err(_) => Err(value_err(format!(
            "invalid {name} = {value}: expected an integer >= 0"
        ))),
    }
}

/// A count (iterations, threads, decimation factor, ...) given as a Python int.
pub fn count(name: &str, value: i128) -> PyResult<usize> {
    bounded(name, value, usize::MAX as u128).map(|v| v as usize)
}

/// A 64-bit unsigned value (a seed, a cell limit) given as a Python int.
pub fn unsigned64(name: &str, value: i128) -> PyResult<u64> {
    bounded(name, value, u64::MAX as u128).map(|v| v as u64)
}

/// A thread count given as a Python int or None (all cores): from 1 to
/// [`MAX_THREADS`](roughplan_terrain::MAX_THREADS), checked before any thread starts.
pub fn threads(value: Option<i128>) -> PyResult<roughplan_terrain::Threads> {
    let Some(value) = value else {
        return Ok(roughplan_terrain::Threads::ALL);
    };
    usize::try_from(value)
        .ok()
        .and_then(|n| roughplan_terrain::Threads::new(n).ok())
        .ok_or_else(|| {
            value_err(format!(
                "invalid threads = {value}: expected an integer from 1 to {}, or None for all cores",
                roughplan_terrain::MAX_THREADS
            ))
        })
}
