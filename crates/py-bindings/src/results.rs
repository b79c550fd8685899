//! Typed, immutable result objects of `evaluate` and `summarize`.

use pyo3::prelude::*;
use roughplan_planners::{BatchSummary, Evaluation, Quartiles};

/// What the evaluator measured of a path: the paper's Table 1 columns, energy, and the total
/// cost of each metric asked for, in the order asked.
///
/// `costs` is a list of `(metric description, cost)` pairs, one per metric passed to
/// `evaluate`, in that order, so two metrics of one kind (two `Combined` with different
/// weights, say) each keep their own cost. The description is the metric's `repr()` (or the
/// name, for a metric given by name).
#[pyclass(name = "Evaluation", module = "roughplan._native", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyEvaluation {
    /// Total 3D distance, metres.
    #[pyo3(get)]
    distance: f64,
    /// Total planar length, metres.
    #[pyo3(get)]
    planar_length: f64,
    /// Total height variation (the paper's three-point rule over the planar length), metres.
    #[pyo3(get)]
    height_variation: f64,
    /// Total inclination: the slope metric summed over the segments, degrees.
    #[pyo3(get)]
    inclination_deg: f64,
    /// The largest slope angle at any sample (segment ends and midpoints), degrees.
    #[pyo3(get)]
    max_slope_deg: f64,
    /// Energy of the default 30 kg robot, joules.
    #[pyo3(get)]
    energy_j: f64,
    /// Path points after resampling.
    #[pyo3(get)]
    samples: usize,
    /// The resampling step in metres, or None when the path's own vertices were used.
    #[pyo3(get)]
    step: Option<f64>,
    /// `(metric description, total cost)` of each metric asked for, in order.
    #[pyo3(get)]
    costs: Vec<(String, f64)>,
}

impl PyEvaluation {
    /// Wraps an evaluation; `descriptions[i]` names the i-th metric of `e.metrics`.
    pub(crate) fn new(e: Evaluation, step: Option<f64>, descriptions: Vec<String>) -> Self {
        let costs = descriptions
            .into_iter()
            .zip(e.metrics.iter().map(|(_, c)| *c))
            .collect();
        PyEvaluation {
            distance: e.distance,
            planar_length: e.planar_length,
            height_variation: e.height_variation,
            inclination_deg: e.inclination_deg,
            max_slope_deg: e.max_slope_deg,
            energy_j: e.energy_j,
            samples: e.samples,
            step,
            costs,
        }
    }
}

#[pymethods]
impl PyEvaluation {
    /// The cost of the i-th metric asked for (the same as `costs[i][1]`).
    fn cost(&self, index: usize) -> PyResult<f64> {
        self.costs.get(index).map(|(_, c)| *c).ok_or_else(|| {
            pyo3::exceptions::PyIndexError::new_err(format!(
                "cost index {index} out of range: {} metric(s) were evaluated",
                self.costs.len()
            ))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Evaluation(distance={:?}, planar_length={:?}, height_variation={:?}, \
             inclination_deg={:?}, max_slope_deg={:?}, energy_j={:?}, samples={}, step={}, costs={:?})",
            self.distance,
            self.planar_length,
            self.height_variation,
            self.inclination_deg,
            self.max_slope_deg,
            self.energy_j,
            self.samples,
            self.step.map_or("None".to_string(), |s| format!("{s:?}")),
            self.costs
        )
    }
}

/// Minimum, quartiles and maximum of a sample (numpy's default "linear" quantiles).
#[pyclass(name = "Quartiles", module = "roughplan._native", frozen, eq)]
#[derive(Clone, Copy, PartialEq)]
pub struct PyQuartiles {
    /// The smallest value.
    #[pyo3(get)]
    min: f64,
    /// The first quartile.
    #[pyo3(get)]
    q1: f64,
    /// The median.
    #[pyo3(get)]
    median: f64,
    /// The third quartile.
    #[pyo3(get)]
    q3: f64,
    /// The largest value.
    #[pyo3(get)]
    max: f64,
}

impl From<Quartiles> for PyQuartiles {
    fn from(q: Quartiles) -> Self {
        PyQuartiles {
            min: q.min,
            q1: q.q1,
            median: q.median,
            q3: q.q3,
            max: q.max,
        }
    }
}

#[pymethods]
impl PyQuartiles {
    fn __repr__(&self) -> String {
        format!(
            "Quartiles(min={:?}, q1={:?}, median={:?}, q3={:?}, max={:?})",
            self.min, self.q1, self.median, self.q3, self.max
        )
    }
}

/// Summary statistics of a batch of RRT* runs, for box plots.
#[pyclass(name = "BatchSummary", module = "roughplan._native", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyBatchSummary {
    /// Number of runs.
    #[pyo3(get)]
    runs: usize,
    /// Runs that reached the goal.
    #[pyo3(get)]
    found: usize,
    /// Path cost over the runs that reached the goal (None when none did).
    #[pyo3(get)]
    cost: Option<PyQuartiles>,
    /// Planning time in seconds over all runs (None for an empty batch).
    #[pyo3(get)]
    seconds: Option<PyQuartiles>,
}

impl From<BatchSummary> for PyBatchSummary {
    fn from(s: BatchSummary) -> Self {
        PyBatchSummary {
            runs: s.runs,
            found: s.found,
            cost: s.cost.map(Into::into),
            seconds: s.seconds.map(Into::into),
        }
    }
}

#[pymethods]
impl PyBatchSummary {
    fn __repr__(&self) -> String {
        let q = |q: &Option<PyQuartiles>| q.map_or("None".to_string(), |q| q.__repr__());
        format!(
            "BatchSummary(runs={}, found={}, cost={}, seconds={})",
            self.runs,
            self.found,
            q(&self.cost),
            q(&self.seconds)
        )
    }
}
