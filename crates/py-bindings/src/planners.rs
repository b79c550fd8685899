//! Planner functions and result objects for Python.

use nalgebra::{Point2, Point3};
use numpy::ndarray::{Array1, Array2};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use roughplan_planners::{
    Batch, BatchSummary, Metric, MetricKind, PlanResult, Query, RrtStarConfig, RrtStarResult,
    SearchConfig, astar_with, cost_to_come_costs_into, cost_to_come_costs_with, dijkstra_with,
    evaluate_with, rrt_star, rrt_star_batch, shortcut, theta_star,
};

use crate::errors::{count, plan_err, unsigned64, value_err};
use crate::interrupt::{LONG_GRID_NODES, LONG_ITERATIONS, interruptible};
use crate::metrics::{PyLimits, limits_of, metric_kind};
use crate::points::{extract_points, extract_xy};
use crate::results::{PyBatchSummary, PyEvaluation};
use crate::terrain::PyTerrain;

pub(crate) fn path_array<'py>(py: Python<'py>, path: &[Point3<f64>]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = path.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    Array2::from_shape_vec((path.len(), 3), flat)
        .expect("3 values per point")
        .into_pyarray(py)
}

/// The result of a grid planner (Dijkstra, A* or Lazy Theta*) or of `shortcut`.
///
/// An unreachable goal is not an exception: `found` is False, `path` is empty (shape (0, 3))
/// and `cost` is infinite.
#[pyclass(name = "PlanResult", module = "roughplan._native", frozen)]
pub struct PyPlanResult {
    inner: PlanResult,
    planner: &'static str,
    metric: String,
    scales: Option<[f64; 3]>,
}

/// The scales a Combined metric planned with (computed for the terrain under the limits when
/// none were given), or None for the other metrics.
fn scales_of(metric: &MetricKind) -> Option<[f64; 3]> {
    match metric {
        MetricKind::Combined(c) => Some(c.scales()),
        _ => None,
    }
}

#[pymethods]
impl PyPlanResult {
    /// The path, an (N, 3) array of x, y, z points on the terrain.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        path_array(py, &self.inner.path)
    }
    /// The path's cost in the planner's metric.
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.cost
    }
    /// Whether a path was found.
    #[getter]
    fn found(&self) -> bool {
        self.inner.found
    }
    /// Nodes taken from the priority queue.
    #[getter]
    fn nodes_expanded(&self) -> usize {
        self.inner.nodes_expanded
    }
    /// Wall-clock seconds spent planning.
    #[getter]
    fn seconds(&self) -> f64 {
        self.inner.seconds
    }
    /// "dijkstra", "astar", "thetastar" or "shortcut".
    #[getter]
    fn planner(&self) -> &'static str {
        self.planner
    }
    /// The metric's name.
    #[getter]
    fn metric(&self) -> &str {
        &self.metric
    }
    /// For the Combined metric, the scales (s1, s2, s3) this run used: the ones given, or the
    /// terrain's mean costs per planar metre computed under this run's limits (so a limit
    /// changes them; pass `scales=` or use `Combined.for_terrain` to compare costs across
    /// limits). None for the other metrics.
    #[getter]
    fn scales(&self) -> Option<(f64, f64, f64)> {
        self.scales.map(|s| (s[0], s[1], s[2]))
    }
    fn __bool__(&self) -> bool {
        self.inner.found
    }
    fn __repr__(&self) -> String {
        format!(
            "PlanResult(planner={:?}, metric={:?}, found={}, cost={:.6}, points={}, nodes_expanded={}, seconds={:.4})",
            self.planner,
            self.metric,
            if self.inner.found { "True" } else { "False" },
            self.inner.cost,
            self.inner.path.len(),
            self.inner.nodes_expanded,
            self.inner.seconds
        )
    }
}

/// The result of an RRT* run: the grid planners' fields plus `iterations`, `cost_history`
/// and, with `keep_tree=True`, the tree (`tree_vertices` (M, 3), `tree_parents` (M,), -1 for
/// the root).
#[pyclass(name = "RrtStarResult", module = "roughplan._native", frozen)]
pub struct PyRrtStarResult {
    pub(crate) inner: RrtStarResult,
    metric: String,
    seed: u64,
    scales: Option<[f64; 3]>,
}

#[pymethods]
impl PyRrtStarResult {
    /// The best path, an (N, 3) array from the start to a vertex in the goal region.
    #[getter]
    fn path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        path_array(py, &self.inner.path)
    }
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.cost
    }
    #[getter]
    fn found(&self) -> bool {
        self.inner.found
    }
    #[getter]
    fn seconds(&self) -> f64 {
        self.inner.seconds
    }
    /// Iterations done.
    #[getter]
    fn iterations(&self) -> usize {
        self.inner.iterations
    }
    /// Tree vertices (the start included); also available as `nodes_expanded`.
    #[getter]
    fn nodes(&self) -> usize {
        self.inner.nodes
    }
    #[getter]
    fn nodes_expanded(&self) -> usize {
        self.inner.nodes
    }
    /// Best cost after each `history_every`-th iteration (inf before the first solution).
    #[getter]
    fn cost_history<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from(self.inner.cost_history.clone()).into_pyarray(py)
    }
    /// Whether informed sampling was used (requested and the metric allows it).
    #[getter]
    fn informed(&self) -> bool {
        self.inner.informed
    }
    #[getter]
    fn steer_length(&self) -> f64 {
        self.inner.steer_length
    }
    #[getter]
    fn gamma(&self) -> f64 {
        self.inner.gamma
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }
    #[getter]
    fn metric(&self) -> &str {
        &self.metric
    }
    /// For the Combined metric, the scales (s1, s2, s3) this run used: the ones given, or the
    /// terrain's mean costs per planar metre computed under this run's limits (so a limit
    /// changes them; pass `scales=` or use `Combined.for_terrain` to compare costs across
    /// limits). None for the other metrics.
    #[getter]
    fn scales(&self) -> Option<(f64, f64, f64)> {
        self.scales.map(|s| (s[0], s[1], s[2]))
    }
    #[getter]
    fn planner(&self) -> &'static str {
        "rrtstar"
    }
    /// Tree vertices, (M, 3), or None when the tree was not kept.
    #[getter]
    fn tree_vertices<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.inner
            .tree
            .as_ref()
            .map(|t| path_array(py, &t.vertices))
    }
    /// Parent index of each tree vertex (-1 for the root), or None when the tree was not kept.
    #[getter]
    fn tree_parents<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<i64>>> {
        self.inner
            .tree
            .as_ref()
            .map(|t| Array1::from(t.parent_indices()).into_pyarray(py))
    }
    fn __bool__(&self) -> bool {
        self.inner.found
    }
    fn __repr__(&self) -> String {
        format!(
            "RrtStarResult(metric={:?}, seed={}, found={}, cost={:.6}, points={}, iterations={}, nodes={}, seconds={:.4})",
            self.metric,
            self.seed,
            if self.inner.found { "True" } else { "False" },
            self.inner.cost,
            self.inner.path.len(),
            self.inner.iterations,
            self.inner.nodes,
            self.inner.seconds
        )
    }
}

/// A planner's arguments converted from Python: the query, the metric and the limits.
struct Request {
    query: Query,
    metric: MetricKind,
    limits: roughplan_planners::Limits,
}

fn request(
    py: Python<'_>,
    terrain: &PyTerrain,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
) -> PyResult<Request> {
    let s = extract_xy(start, "start")?;
    let g = extract_xy(goal, "goal")?;
    let limits = limits_of(limits);
    let metric = metric_kind(py, metric, &terrain.field, &limits)?;
    Ok(Request {
        query: Query::new(s, g),
        metric,
        limits,
    })
}

fn grid_plan(
    py: Python<'_>,
    planner: &'static str,
    terrain: &PyTerrain,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
) -> PyResult<PyPlanResult> {
    let q = request(py, terrain, start, goal, metric, limits)?;
    let field = terrain.field.clone();
    let long = field.grid().nx() * field.grid().ny() >= LONG_GRID_NODES;
    let result = interruptible(py, long, |cancel| {
        let config = SearchConfig {
            cancel: Some(cancel),
        };
        match planner {
            "astar" => astar_with(&field, q.query, &q.metric, &q.limits, &config),
            // Lazy Theta* takes no cancel handle: it is a small fraction of a full search.
            "thetastar" => theta_star(&field, q.query, &q.metric, &q.limits),
            _ => dijkstra_with(&field, q.query, &q.metric, &q.limits, &config),
        }
    })?
    .map_err(plan_err)?;
    Ok(PyPlanResult {
        inner: result,
        planner,
        metric: q.metric.name().to_string(),
        scales: scales_of(&q.metric),
    })
}

/// Dijkstra on the implicit 8-connected grid of the terrain's nodes. `start` and `goal` are
/// (x, y) anywhere in the known area: each is joined to its nearest traversable node by a
/// straight segment whose cost is counted. The GIL is released while planning.
#[pyfunction(name = "dijkstra")]
#[pyo3(signature = (terrain, start, goal, *, metric = None, limits = None))]
pub fn py_dijkstra(
    py: Python<'_>,
    terrain: &PyTerrain,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
) -> PyResult<PyPlanResult> {
    grid_plan(py, "dijkstra", terrain, start, goal, metric, limits)
}

/// A* on the same graph as `dijkstra`, with the metric's admissible heuristic: the same cost,
/// usually far fewer nodes expanded.
#[pyfunction(name = "astar")]
#[pyo3(signature = (terrain, start, goal, *, metric = None, limits = None))]
pub fn py_astar(
    py: Python<'_>,
    terrain: &PyTerrain,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
) -> PyResult<PyPlanResult> {
    grid_plan(py, "astar", terrain, start, goal, metric, limits)
}

/// Lazy Theta*: any-angle paths whose vertices are grid nodes, joined by straight segments
/// over the continuous terrain, each costed by the metric and checked against every limit (as
/// RRT*'s are). Not optimal, but free of the grid's 8-direction detour; heuristic: the metric's
/// any-angle lower bound.
#[pyfunction(name = "theta_star")]
#[pyo3(signature = (terrain, start, goal, *, metric = None, limits = None))]
pub fn py_theta_star(
    py: Python<'_>,
    terrain: &PyTerrain,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
) -> PyResult<PyPlanResult> {
    grid_plan(py, "thetastar", terrain, start, goal, metric, limits)
}

fn path_points(path: &Bound<'_, PyAny>) -> PyResult<Vec<Point2<f64>>> {
    let path = &crate::points::checked_array(path, "path", crate::points::Masked::Refused)?;
    Ok(match extract_points::<3>(path, "path") {
        Ok(p) => p.rows.iter().map(|r| Point2::new(r[0], r[1])).collect(),
        Err(_) => extract_points::<2>(path, "path")
            .map_err(|_| value_err("path must be an array of shape (N, 2) or (N, 3)"))?
            .rows
            .iter()
            .map(|r| Point2::new(r[0], r[1]))
            .collect(),
    })
}

/// Shortens any planner's path (an (N, 2) or (N, 3) array, or a result with a `path`) in
/// `metric` by straight segments between its vertices where they cost less and pass the
/// limits; deterministic. Returns a PlanResult (planner "shortcut"); `nodes_expanded` counts
/// the segments tried.
#[pyfunction(name = "shortcut")]
#[pyo3(signature = (path, terrain, metric = None, limits = None))]
pub fn py_shortcut(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    terrain: &PyTerrain,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
) -> PyResult<PyPlanResult> {
    // A planner's result stands for its path.
    let path = path.getattr("path").unwrap_or_else(|_| path.clone());
    let pts = path_points(&path)?;
    let limits = limits_of(limits);
    let metric = metric_kind(py, metric, &terrain.field, &limits)?;
    let field = terrain.field.clone();
    let result = py
        .detach(|| shortcut(&pts, &field, &metric, &limits))
        .map_err(plan_err)?;
    Ok(PyPlanResult {
        inner: result,
        planner: "shortcut",
        metric: metric.name().to_string(),
        scales: scales_of(&metric),
    })
}

/// The whole cost-to-come field from `start`: a (ny, nx) array of each node's least cost
/// (inf where unreachable). With `out` (a writeable, C-contiguous float64 array of shape
/// (ny, nx)) the field is written into it and `out` is returned: the same values bit for bit,
/// whatever `out` held, without fresh memory for each call. The GIL is released while the
/// search runs: other threads must not use `out` until the call returns.
#[pyfunction(name = "cost_to_come")]
#[pyo3(signature = (terrain, start, *, metric = None, limits = None, out = None))]
pub fn py_cost_to_come<'py>(
    py: Python<'py>,
    terrain: &PyTerrain,
    start: &Bound<'py, PyAny>,
    metric: Option<&Bound<'py, PyAny>>,
    limits: Option<&PyLimits>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = extract_xy(start, "start")?;
    let (ny, nx) = (terrain.field.grid().ny(), terrain.field.grid().nx());
    // Checked before the metric, which may take a while to prepare (Combined's scales).
    let out = out.map(|o| out_array(o, (ny, nx))).transpose()?;
    let limits = limits_of(limits);
    let metric = metric_kind(py, metric, &terrain.field, &limits)?;
    let field = terrain.field.clone();
    let long = nx * ny >= LONG_GRID_NODES;
    // Only the costs are returned, so the search keeps no parents (4 bytes per node less).
    if let Some(out) = out {
        let mut guard = out.try_readwrite().map_err(|e| {
            value_err(format!(
                "out cannot be written: {e} (is it being written elsewhere?)"
            ))
        })?;
        let costs = guard
            .as_slice_mut()
            .map_err(|e| value_err(format!("out: {e}")))?;
        interruptible(py, long, |cancel| {
            let config = SearchConfig {
                cancel: Some(cancel),
            };
            cost_to_come_costs_into(&field, s, &metric, &limits, &config, costs)
        })?
        .map_err(plan_err)?;
        drop(guard);
        return Ok(out);
    }
    let costs = interruptible(py, long, |cancel| {
        let config = SearchConfig {
            cancel: Some(cancel),
        };
        cost_to_come_costs_with(&field, s, &metric, &limits, &config)
    })?
    .map_err(plan_err)?;
    Ok(Array2::from_shape_vec((ny, nx), costs)
        .expect("ny * nx costs")
        .into_pyarray(py))
}

/// `out` of `cost_to_come` as the float64 array of shape `(ny, nx)` it must be: a numpy
/// array (not a masked one: its mask would not follow the values), of that dtype and shape,
/// C-contiguous, aligned and writeable. Each refusal says what was given and what is expected.
fn out_array<'py>(
    out: &Bound<'py, PyAny>,
    (ny, nx): (usize, usize),
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let expected = format!(
        "expected a writeable C-contiguous numpy array of dtype float64 and shape ({ny}, {nx}), \
         the terrain's (ny, nx)"
    );
    let py = out.py();
    let Ok(array) = out.cast::<PyUntypedArray>() else {
        let kind = out.get_type().name()?;
        return Err(value_err(format!("out is a {kind}; {expected}")));
    };
    if py
        .import("numpy.ma")?
        .call_method1("isMaskedArray", (out,))?
        .is_truthy()?
    {
        return Err(value_err(format!(
            "out is a masked array (its mask would not follow the values); {expected}"
        )));
    }
    let dtype = array.dtype();
    if !dtype.is_equiv_to(&numpy::dtype::<f64>(py)) {
        let given = dtype.str()?;
        return Err(value_err(format!(
            "out has dtype {given}, not float64 in native byte order; {expected}"
        )));
    }
    if array.shape() != [ny, nx] {
        let given = array
            .shape()
            .iter()
            .map(|d| d.to_string())
            .collect::<Vec<_>>();
        let given = match given.len() {
            1 => format!("({},)", given[0]),
            _ => format!("({})", given.join(", ")),
        };
        return Err(value_err(format!("out has shape {given}; {expected}")));
    }
    let flags = out.getattr("flags")?;
    for (flag, what) in [
        (
            "c_contiguous",
            "is not C-contiguous (a view with strides, or Fortran order)",
        ),
        ("aligned", "is not aligned to 8 bytes"),
        ("writeable", "is read-only"),
    ] {
        if !flags.getattr(flag)?.is_truthy()? {
            return Err(value_err(format!("out {what}; {expected}")));
        }
    }
    Ok(array.cast::<PyArray2<f64>>()?.clone())
}

/// RRT* (Karaman & Frazzoli) on the continuous heightfield, optionally informed (Gammell et
/// al.). Deterministic for a given seed unless `time_budget` is set. The GIL is released.
#[pyfunction(name = "rrt_star")]
#[pyo3(signature = (terrain, start, goal, *, metric = None, limits = None, iterations = 10_000, time_budget = None,
    steer_length = None, gamma = None, radius = None, goal_radius = 0.5, goal_bias = 0.05, seed = 0,
    informed = false, keep_tree = false, history_every = 1))]
// One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
#[allow(clippy::too_many_arguments)]
pub fn py_rrt_star(
    py: Python<'_>,
    terrain: &PyTerrain,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
    iterations: i128,
    time_budget: Option<f64>,
    steer_length: Option<f64>,
    gamma: Option<f64>,
    radius: Option<f64>,
    goal_radius: f64,
    goal_bias: f64,
    seed: i128,
    informed: bool,
    keep_tree: bool,
    history_every: i128,
) -> PyResult<PyRrtStarResult> {
    let seed = unsigned64("seed", seed)?;
    let config = RrtStarConfig {
        iterations: count("iterations", iterations)?,
        time_budget,
        steer_length,
        gamma,
        radius,
        goal_radius,
        goal_bias,
        seed,
        informed,
        keep_tree,
        history_every: count("history_every", history_every)?,
        ..Default::default()
    };
    config.validate().map_err(plan_err)?;
    let q = request(py, terrain, start, goal, metric, limits)?;
    let field = terrain.field.clone();
    let long = config.time_budget.is_some()
        || config.iterations == 0
        || config.iterations >= LONG_ITERATIONS;
    let r = interruptible(py, long, |cancel| {
        let config = RrtStarConfig {
            cancel: Some(cancel),
            ..config
        };
        rrt_star(&field, q.query, &q.metric, &q.limits, &config)
    })?
    .map_err(plan_err)?;
    Ok(PyRrtStarResult {
        inner: r,
        metric: q.metric.name().to_string(),
        seed,
        scales: scales_of(&q.metric),
    })
}

/// One RRT* run per seed, in parallel on `threads` threads (None: all cores); results in seed
/// order, identical whatever the thread count.
#[pyfunction(name = "rrt_star_batch")]
#[pyo3(signature = (terrain, start, goal, *, seeds = None, threads = None, metric = None, limits = None,
    iterations = 10_000, time_budget = None, steer_length = None, gamma = None, radius = None, goal_radius = 0.5,
    goal_bias = 0.05, informed = false, keep_tree = false, history_every = 1))]
// One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
#[allow(clippy::too_many_arguments)]
pub fn py_rrt_star_batch(
    py: Python<'_>,
    terrain: &PyTerrain,
    start: &Bound<'_, PyAny>,
    goal: &Bound<'_, PyAny>,
    seeds: Option<Vec<i128>>,
    threads: Option<i128>,
    metric: Option<&Bound<'_, PyAny>>,
    limits: Option<&PyLimits>,
    iterations: i128,
    time_budget: Option<f64>,
    steer_length: Option<f64>,
    gamma: Option<f64>,
    radius: Option<f64>,
    goal_radius: f64,
    goal_bias: f64,
    informed: bool,
    keep_tree: bool,
    history_every: i128,
) -> PyResult<Vec<PyRrtStarResult>> {
    let seeds: Vec<u64> = match seeds {
        Some(s) => s
            .into_iter()
            .enumerate()
            .map(|(i, v)| unsigned64(&format!("seeds[{i}]"), v))
            .collect::<PyResult<_>>()?,
        None => (0..5).collect(),
    };
    let batch = Batch::seeds(seeds).with_threads(crate::errors::threads(threads)?);
    let config = RrtStarConfig {
        iterations: count("iterations", iterations)?,
        time_budget,
        steer_length,
        gamma,
        radius,
        goal_radius,
        goal_bias,
        informed,
        keep_tree,
        history_every: count("history_every", history_every)?,
        ..Default::default()
    };
    config.validate().map_err(plan_err)?;
    let q = request(py, terrain, start, goal, metric, limits)?;
    let field = terrain.field.clone();
    let long = config.time_budget.is_some()
        || config.iterations == 0
        || config.iterations.saturating_mul(batch.seeds.len()) >= LONG_ITERATIONS;
    let runs = interruptible(py, long, |cancel| {
        let config = RrtStarConfig {
            cancel: Some(cancel),
            ..config
        };
        rrt_star_batch(&field, q.query, &q.metric, &q.limits, &config, &batch)
    })?
    .map_err(plan_err)?;
    let name = q.metric.name().to_string();
    Ok(runs
        .into_iter()
        .zip(batch.seeds)
        .map(|(r, seed)| PyRrtStarResult {
            inner: r,
            metric: name.clone(),
            seed,
            scales: scales_of(&q.metric),
        })
        .collect())
}

/// Summary statistics of a batch: a `BatchSummary` with the run counts, and the minimum,
/// quartiles and maximum of the cost (found runs) and of the planning time.
#[pyfunction]
pub fn summarize(results: Vec<PyRef<'_, PyRrtStarResult>>) -> PyBatchSummary {
    let inner: Vec<RrtStarResult> = results.iter().map(|r| r.inner.clone()).collect();
    BatchSummary::from_results(&inner).into()
}

/// Measures any path (an (N, 2) or (N, 3) array; heights are re-read from the terrain) in the
/// paper's Table 1 columns and energy, plus the total cost of each metric in `metrics`.
///
/// `step=None` uses the path's own vertices (a planner's sampling: its reported cost equals
/// the evaluator's); `step=s` cuts every segment into pieces of at most s metres first, so
/// that paths from different planners are measured alike. Returns an `Evaluation`.
#[pyfunction]
#[pyo3(signature = (path, terrain, *, step = None, metrics = Vec::new(), limits = None))]
pub fn evaluate<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    terrain: &PyTerrain,
    step: Option<f64>,
    metrics: Vec<Bound<'py, PyAny>>,
    limits: Option<&PyLimits>,
) -> PyResult<PyEvaluation> {
    let pts = path_points(path)?;
    let limits = limits_of(limits);
    let kinds: Vec<MetricKind> = metrics
        .iter()
        .map(|m| metric_kind(py, Some(m), &terrain.field, &limits))
        .collect::<PyResult<_>>()?;
    let descriptions: Vec<String> = metrics
        .iter()
        .map(|m| match m.extract::<String>() {
            Ok(name) => Ok(name),
            Err(_) => m.repr().map(|r| r.to_string()),
        })
        .collect::<PyResult<_>>()?;
    let field = terrain.field.clone();
    let e = py
        .detach(|| {
            let refs: Vec<&dyn Metric> = kinds.iter().map(|k| k as &dyn Metric).collect();
            evaluate_with(&pts, &field, step, &refs)
        })
        .map_err(plan_err)?;
    Ok(PyEvaluation::new(e, step, descriptions))
}
