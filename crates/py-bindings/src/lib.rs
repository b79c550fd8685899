//! The `roughplan._native` extension module: thin pyo3 wrappers over the pure-Rust crates.
//! This crate converts types and errors and releases the GIL around long work; all logic lives
//! in `roughplan-terrain`, `roughplan-planners` and `roughplan-sim`.
#![allow(missing_docs)]

use pyo3::prelude::*;

mod errors;
mod points;
mod terrain;

/// The native module; the Python package `roughplan` re-exports its contents.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<terrain::PyTerrain>()?;
    Ok(())
}
