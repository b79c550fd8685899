//! Conversion of the Rust error enums into Python exceptions.

use pyo3::PyErr;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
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

/// Planner errors are all about the user's input: `ValueError`.
pub fn plan_err(e: PlanError) -> PyErr {
    match e {
        PlanError::Terrain(t) => terrain_err(t),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// A `ValueError` with the given message.
pub fn value_err(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}
