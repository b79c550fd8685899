//! Metric and limit objects for Python: `Distance()`, `HeightVariation()`, `Slope()`,
//! `Combined(weights, scales)`, `Energy(mass)` and `Limits(max_slope, no_go)`.

use nalgebra::Point2;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roughplan_planners::{
    Combined, Distance, Energy, HeightRule, HeightVariation, Limits, Metric, MetricKind, PlanError,
    Slope, SlopeRule, Traversability, Violation,
};
use roughplan_terrain::{Heightfield, THREE_POINT_DELTA};

use crate::errors::{plan_err, value_err};
use crate::points::{extract_points, extract_xy};
use crate::robot::PyRobot;
use crate::terrain::PyTerrain;

/// The paper's distance metric: 3D length of each segment's chord over the terrain (metres).
#[pyclass(name = "Distance", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PyDistance;

#[pymethods]
impl PyDistance {
    #[new]
    fn new() -> Self {
        PyDistance
    }
    fn __repr__(&self) -> &'static str {
        "Distance()"
    }
}

/// Height variation: the line integral of ‖∇h‖ along the path over its planar length (metres).
/// `rule="three_point"` is the paper's rule per segment; `"subsampled"` applies it on pieces of
/// about `step` metres (default: the grid resolution), so long segments cannot jump over relief.
#[pyclass(name = "HeightVariation", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PyHeightVariation {
    pub(crate) inner: HeightVariation,
}

#[pymethods]
impl PyHeightVariation {
    #[new]
    #[pyo3(signature = (rule = "three_point", step = None))]
    fn new(rule: &str, step: Option<f64>) -> PyResult<Self> {
        let inner = match (rule, step) {
            ("three_point", None) => HeightVariation::three_point(),
            ("three_point", Some(_)) => {
                return Err(value_err("step is only used with rule=\"subsampled\""));
            }
            ("subsampled", s) => HeightVariation::subsampled(s),
            _ => {
                return Err(value_err(format!(
                    "rule must be \"three_point\" or \"subsampled\", got {rule:?}"
                )));
            }
        };
        inner.validate().map_err(plan_err)?;
        Ok(PyHeightVariation { inner })
    }
    #[getter]
    fn rule(&self) -> &'static str {
        match self.inner.rule {
            HeightRule::ThreePoint => "three_point",
            HeightRule::Subsampled { .. } => "subsampled",
        }
    }
    fn __repr__(&self) -> String {
        match self.inner.rule {
            HeightRule::ThreePoint => "HeightVariation(rule='three_point')".into(),
            HeightRule::Subsampled { step } => {
                format!("HeightVariation(rule='subsampled', step={step:?})")
            }
        }
    }
}

/// The paper's slope metric: θ(p1) + θ(p2) + θ(m) + max(θ(p1), θ(p2), θ(m)) per segment, in
/// degrees, with θ from the heightfield's analytic normal (`rule="analytic"`) or the paper's
/// three-point stencil (`rule="three_point"`, step `delta`).
#[pyclass(name = "Slope", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PySlope {
    pub(crate) inner: Slope,
}

#[pymethods]
impl PySlope {
    #[new]
    #[pyo3(signature = (rule = "analytic", delta = THREE_POINT_DELTA))]
    fn new(rule: &str, delta: f64) -> PyResult<Self> {
        let inner = match rule {
            "analytic" => Slope::analytic(),
            "three_point" => Slope {
                rule: SlopeRule::ThreePoint { delta },
            },
            _ => {
                return Err(value_err(format!(
                    "rule must be \"analytic\" or \"three_point\", got {rule:?}"
                )));
            }
        };
        inner.validate().map_err(plan_err)?;
        Ok(PySlope { inner })
    }
    fn __repr__(&self) -> String {
        match self.inner.rule {
            SlopeRule::Analytic => "Slope(rule='analytic')".into(),
            SlopeRule::ThreePoint { delta } => format!("Slope(rule='three_point', delta={delta})"),
        }
    }
}

/// β1·D/s1 + β2·H/s2 + β3·S/s3 with weights β > 0 summing to 1. Without `scales`, each s_i is
/// the terrain's mean cost per planar metre of that metric (computed when planning, or once with
/// `for_terrain`), so that the weights mean what they say. With `traversability`, a fourth term
/// β4·T (the robot's Traversability, 1 per flat metre) and four weights summing to 1.
#[pyclass(name = "Combined", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PyCombined {
    pub(crate) weights: [f64; 3],
    pub(crate) scales: Option<[f64; 3]>,
    /// The fourth term and its weight β4.
    pub(crate) traversability: Option<(Traversability, f64)>,
}

/// Three weights, or four when there is a traversability term.
fn extract_weights(obj: &Bound<'_, PyAny>, four: bool) -> PyResult<Vec<f64>> {
    let n = if four { 4 } else { 3 };
    let what = if four {
        "four numbers (distance, height, slope, traversability) since traversability is given"
    } else {
        "three numbers (distance, height, slope), or four with traversability=Traversability(...)"
    };
    let shown = || {
        obj.repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "an unprintable object".into())
    };
    let v: Vec<f64> = obj
        .extract::<Vec<f64>>()
        .map_err(|_| value_err(format!("weights must be {what}, got {}", shown())))?;
    if v.len() != n {
        return Err(value_err(format!(
            "weights must be {what}, got {} numbers: {}",
            v.len(),
            shown()
        )));
    }
    Ok(v)
}

impl PyCombined {
    /// The Rust metric with the given scales.
    pub(crate) fn with_scales(&self, scales: [f64; 3]) -> Result<Combined, PlanError> {
        let c = Combined::with_scales(self.normalised(), scales)?;
        self.finish(c)
    }

    /// The Rust metric with the scales of `field` under `limits`.
    pub(crate) fn for_field(
        &self,
        field: &Heightfield,
        limits: &Limits,
    ) -> Result<Combined, PlanError> {
        let c = Combined::for_terrain(field, self.normalised(), limits)?;
        self.finish(c)
    }

    /// The first three weights scaled to sum to 1 (what the three-term constructors check).
    fn normalised(&self) -> [f64; 3] {
        match self.traversability {
            None => self.weights,
            Some((_, w4)) => self.weights.map(|w| w / (1.0 - w4)),
        }
    }

    fn all_weights(&self) -> Vec<f64> {
        let mut w = self.weights.to_vec();
        w.extend(self.traversability.map(|(_, w4)| w4));
        w
    }

    fn finish(&self, c: Combined) -> Result<Combined, PlanError> {
        match self.traversability {
            None => Ok(c),
            Some((t, w4)) => {
                let [a, b, d] = self.weights;
                c.with_traversability([a, b, d, w4], t)
            }
        }
    }
}

#[pymethods]
impl PyCombined {
    #[new]
    #[pyo3(signature = (weights = None, scales = None, traversability = None))]
    fn new(
        weights: Option<&Bound<'_, PyAny>>,
        scales: Option<&Bound<'_, PyAny>>,
        traversability: Option<PyRef<'_, PyTraversability>>,
    ) -> PyResult<Self> {
        let t = traversability.map(|t| t.inner);
        let w = match weights {
            Some(w) => extract_weights(w, t.is_some())?,
            None if t.is_some() => vec![0.25; 4],
            None => vec![1.0 / 3.0; 3],
        };
        let scales = scales
            .map(|s| crate::points::extract_triple(s, "scales"))
            .transpose()?;
        let m = PyCombined {
            weights: [w[0], w[1], w[2]],
            scales,
            traversability: t.map(|t| (t, w[3])),
        };
        // Validate now, so that a bad weight fails at construction.
        match t {
            None => Combined::with_scales(m.weights, scales.unwrap_or([1.0; 3])).map(|_| ()),
            Some(t) => Combined::with_scales([1.0 / 3.0; 3], scales.unwrap_or([1.0; 3]))
                .and_then(|c| c.with_traversability([w[0], w[1], w[2], w[3]], t))
                .map(|_| ()),
        }
        .map_err(plan_err)?;
        Ok(m)
    }

    /// The same weights with the scales of `terrain` (under `limits`) fixed.
    #[pyo3(signature = (terrain, limits = None))]
    fn for_terrain(
        &self,
        py: Python<'_>,
        terrain: &crate::terrain::PyTerrain,
        limits: Option<&PyLimits>,
    ) -> PyResult<PyCombined> {
        let limits = limits.map(|l| l.inner.clone()).unwrap_or_default();
        let field = terrain.field.clone();
        let c = py
            .detach(|| self.for_field(&field, &limits))
            .map_err(plan_err)?;
        Ok(PyCombined {
            scales: Some(c.scales()),
            ..self.clone()
        })
    }

    /// (β1, β2, β3), or (β1, β2, β3, β4) with a traversability term.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        pyo3::types::PyTuple::new(py, self.all_weights())
    }
    #[getter]
    fn scales(&self) -> Option<(f64, f64, f64)> {
        self.scales.map(|s| (s[0], s[1], s[2]))
    }
    /// The traversability term, if any.
    #[getter]
    fn traversability(&self) -> Option<PyTraversability> {
        self.traversability
            .map(|(inner, _)| PyTraversability { inner })
    }
    fn __repr__(&self) -> String {
        let w: Vec<String> = self.all_weights().iter().map(|w| w.to_string()).collect();
        let t = match self.traversability {
            Some((t, _)) => format!(", traversability=Traversability(weight={})", t.weight),
            None => String::new(),
        };
        format!(
            "Combined(weights=({}), scales={:?}{t})",
            w.join(", "),
            self.scales()
        )
    }
}

/// Energy in joules: work against gravity on climbs (m·g·Δh, descents give nothing back) plus
/// rolling resistance m·g·C_rr per planar metre. Defaults: the EspeleoRobô's 30 kg, g = 9.81,
/// C_rr = 0.1.
#[pyclass(name = "Energy", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PyEnergy {
    pub(crate) inner: Energy,
}

#[pymethods]
impl PyEnergy {
    #[new]
    #[pyo3(signature = (mass = 30.0, gravity = 9.81, rolling_resistance = 0.1))]
    fn new(mass: f64, gravity: f64, rolling_resistance: f64) -> PyResult<Self> {
        Ok(PyEnergy {
            inner: Energy::new(mass, gravity, rolling_resistance).map_err(plan_err)?,
        })
    }
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass_kg
    }
    fn __repr__(&self) -> String {
        format!(
            "Energy(mass={}, gravity={}, rolling_resistance={})",
            self.inner.mass_kg, self.inner.gravity, self.inner.rolling_resistance
        )
    }
}

/// Distance weighted by how close the robot's poses come to its limits: a segment costs
/// `L (1 + weight · mean risk)`, the risk of a pose the sum of (roll / max roll)², (pitch /
/// max pitch up or down)², (step / max step)², (roughness / max step)² and the lost belly
/// clearance's share of the allowed loss, squared (docs/traversability.md). Metres.
#[pyclass(name = "Traversability", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PyTraversability {
    pub(crate) inner: Traversability,
}

#[pymethods]
impl PyTraversability {
    #[new]
    #[pyo3(signature = (robot = None, weight = 4.0))]
    fn new(robot: Option<PyRef<'_, PyRobot>>, weight: f64) -> PyResult<Self> {
        let inner = Traversability {
            robot: robot.map(|r| r.inner).unwrap_or_default(),
            weight,
        };
        inner.validate().map_err(plan_err)?;
        Ok(PyTraversability { inner })
    }
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot {
            inner: self.inner.robot,
        }
    }
    #[getter]
    fn weight(&self) -> f64 {
        self.inner.weight
    }
    fn __repr__(&self) -> String {
        format!(
            "Traversability(robot=Robot(...), weight={})",
            self.inner.weight
        )
    }
}

/// Hard limits: nothing is planned across unknown cells, slopes above `max_slope` degrees, or
/// into a no-go polygon (each an (N, 2) array of vertices, N ≥ 3), nor, with a `robot`,
/// through a pose that breaks the robot's limits (roll, pitch, step, clearance).
#[pyclass(name = "Limits", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PyLimits {
    pub(crate) inner: Limits,
}

#[pymethods]
impl PyLimits {
    #[new]
    #[pyo3(signature = (max_slope = None, no_go = Vec::new(), robot = None))]
    fn new(
        max_slope: Option<f64>,
        no_go: Vec<Bound<'_, PyAny>>,
        robot: Option<PyRef<'_, PyRobot>>,
    ) -> PyResult<Self> {
        let mut polygons = Vec::with_capacity(no_go.len());
        for (i, poly) in no_go.iter().enumerate() {
            let pts = extract_points::<2>(poly, &format!("no_go[{i}]"))?;
            polygons.push(pts.rows.iter().map(|p| Point2::new(p[0], p[1])).collect());
        }
        let mut inner = Limits::new(max_slope, polygons).map_err(plan_err)?;
        if let Some(r) = robot {
            inner = inner.with_robot(r.inner).map_err(plan_err)?;
        }
        Ok(PyLimits { inner })
    }
    /// The robot whose limits apply, or None.
    #[getter]
    fn robot(&self) -> Option<PyRobot> {
        self.inner.robot.map(|inner| PyRobot { inner })
    }
    #[getter]
    fn max_slope(&self) -> Option<f64> {
        self.inner.max_slope_deg
    }
    #[getter]
    fn no_go_count(&self) -> usize {
        self.inner.no_go.len()
    }
    /// Why the straight segment `a → b` is not traversable on `terrain`, or `None` when it is
    /// (the planners' own check): a dict with `reason` ("no_height", "slope", "no_go",
    /// "robot" or "robot_no_height"), `point` ((x, y) of the witness: the robot's centre for
    /// the robot's reasons, None for "no_go"), `slope_deg`, `zone`, and for the robot
    /// `limit` (the field broken, e.g. "max_roll_deg"), `value`, `bound`, `excess` (by how
    /// much, in the limit's unit) and `yaw_deg` (the pose's heading); absent values are None.
    fn check<'py>(
        &self,
        py: Python<'py>,
        terrain: &PyTerrain,
        a: &Bound<'py, PyAny>,
        b: &Bound<'py, PyAny>,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let [ax, ay] = extract_xy(a, "a")?;
        let [bx, by] = extract_xy(b, "b")?;
        let field = terrain.field.clone();
        let limits = &self.inner;
        let found = py
            .detach(|| limits.check_segment(&field, Point2::new(ax, ay), Point2::new(bx, by)))
            .map_err(plan_err)?;
        let Some(v) = found else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        let none = py.None();
        for k in ["limit", "value", "bound", "excess", "yaw_deg"] {
            d.set_item(k, &none)?;
        }
        match v {
            Violation::NoHeight { x, y } => {
                d.set_item("reason", "no_height")?;
                d.set_item("point", (x, y))?;
                d.set_item("slope_deg", &none)?;
                d.set_item("zone", &none)?;
            }
            Violation::Slope {
                x, y, slope_deg, ..
            } => {
                d.set_item("reason", "slope")?;
                d.set_item("point", (x, y))?;
                d.set_item("slope_deg", slope_deg)?;
                d.set_item("zone", &none)?;
            }
            Violation::NoGo { zone } => {
                d.set_item("reason", "no_go")?;
                d.set_item("point", &none)?;
                d.set_item("slope_deg", &none)?;
                d.set_item("zone", zone)?;
            }
            Violation::Robot {
                x,
                y,
                yaw,
                violation,
            } => {
                d.set_item("reason", "robot")?;
                d.set_item("point", (x, y))?;
                d.set_item("slope_deg", &none)?;
                d.set_item("zone", &none)?;
                d.set_item("limit", violation.limit.name())?;
                d.set_item("value", violation.value)?;
                d.set_item("bound", violation.bound)?;
                d.set_item("excess", violation.excess())?;
                d.set_item("yaw_deg", yaw.to_degrees())?;
            }
            Violation::RobotNoHeight { x, y, yaw, .. } => {
                d.set_item("reason", "robot_no_height")?;
                d.set_item("point", (x, y))?;
                d.set_item("slope_deg", &none)?;
                d.set_item("zone", &none)?;
                d.set_item("yaw_deg", yaw.to_degrees())?;
            }
            other => {
                d.set_item("reason", other.to_string())?;
                d.set_item("point", &none)?;
                d.set_item("slope_deg", &none)?;
                d.set_item("zone", &none)?;
            }
        }
        Ok(Some(d))
    }
    fn __repr__(&self) -> String {
        format!(
            "Limits(max_slope={:?}, no_go=<{} polygon(s)>, robot={})",
            self.inner.max_slope_deg,
            self.inner.no_go.len(),
            if self.inner.robot.is_some() {
                "Robot(...)"
            } else {
                "None"
            }
        )
    }
}

/// Resolves a Python metric argument (an object above or its name) into a [`MetricKind`].
pub fn metric_kind(
    py: Python<'_>,
    obj: Option<&Bound<'_, PyAny>>,
    field: &Heightfield,
    limits: &Limits,
) -> PyResult<MetricKind> {
    let Some(obj) = obj else {
        return Ok(MetricKind::Distance(Distance));
    };
    if let Ok(name) = obj.extract::<String>() {
        return py
            .detach(|| MetricKind::from_name(&name, field, limits))
            .map_err(plan_err);
    }
    if obj.cast::<PyDistance>().is_ok() {
        return Ok(MetricKind::Distance(Distance));
    }
    if let Ok(m) = obj.cast::<PyHeightVariation>() {
        return Ok(MetricKind::Height(m.get().inner));
    }
    if let Ok(m) = obj.cast::<PySlope>() {
        return Ok(MetricKind::Slope(m.get().inner));
    }
    if let Ok(m) = obj.cast::<PyEnergy>() {
        return Ok(MetricKind::Energy(m.get().inner));
    }
    if let Ok(m) = obj.cast::<PyTraversability>() {
        return Ok(MetricKind::Traversability(m.get().inner));
    }
    if let Ok(m) = obj.cast::<PyCombined>() {
        let m = m.get();
        let c = match m.scales {
            Some(s) => m.with_scales(s),
            None => py.detach(|| m.for_field(field, limits)),
        }
        .map_err(plan_err)?;
        return Ok(MetricKind::Combined(c));
    }
    Err(value_err(format!(
        "metric must be Distance(), HeightVariation(), Slope(), Combined(...), Energy(...), Traversability(...) or one of the names {:?}, got {}",
        MetricKind::NAMES,
        obj.repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "an unprintable object".into())
    )))
}

/// The limits argument: `None` for no limits.
pub fn limits_of(obj: Option<&PyLimits>) -> Limits {
    obj.map(|l| l.inner.clone()).unwrap_or_default()
}
