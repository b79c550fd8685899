//! The `roughplan._native` extension module: thin pyo3 wrappers over the pure-Rust crates.
//! This crate converts types and errors and releases the GIL around long work; all logic lives
//! in `roughplan-terrain`, `roughplan-planners` and `roughplan-sim`.
#![allow(missing_docs)]

use pyo3::prelude::*;

mod errors;
mod formats;
mod interrupt;
mod metrics;
mod planners;
mod points;
mod results;
mod robot;
mod sim;
mod terrain;

/// The native module; the Python package `roughplan` re-exports its contents.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<terrain::PyTerrain>()?;
    m.add_class::<metrics::PyDistance>()?;
    m.add_class::<metrics::PyHeightVariation>()?;
    m.add_class::<metrics::PySlope>()?;
    m.add_class::<metrics::PyCombined>()?;
    m.add_class::<metrics::PyEnergy>()?;
    m.add_class::<metrics::PyTraversability>()?;
    m.add_class::<metrics::PyLimits>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<robot::PyRobotPoses>()?;
    m.add_class::<planners::PyPlanResult>()?;
    m.add_class::<planners::PyRrtStarResult>()?;
    m.add_function(wrap_pyfunction!(planners::py_dijkstra, m)?)?;
    m.add_function(wrap_pyfunction!(planners::py_astar, m)?)?;
    m.add_function(wrap_pyfunction!(planners::py_theta_star, m)?)?;
    m.add_function(wrap_pyfunction!(planners::py_shortcut, m)?)?;
    m.add_function(wrap_pyfunction!(planners::py_cost_to_come, m)?)?;
    m.add_function(wrap_pyfunction!(planners::py_rrt_star, m)?)?;
    m.add_function(wrap_pyfunction!(planners::py_rrt_star_batch, m)?)?;
    m.add_class::<results::PyEvaluation>()?;
    m.add_class::<results::PyQuartiles>()?;
    m.add_class::<results::PyBatchSummary>()?;
    m.add_function(wrap_pyfunction!(planners::summarize, m)?)?;
    m.add_function(wrap_pyfunction!(planners::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(formats::py_read_las, m)?)?;
    m.add_function(wrap_pyfunction!(formats::py_write_las, m)?)?;
    m.add_class::<sim::PySimResult>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::simulate_batch, m)?)?;
    Ok(())
}
