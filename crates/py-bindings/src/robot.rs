//! `roughplan.Robot` and `roughplan.RobotPoses`: the robot description and its poses on a
//! terrain.

use std::sync::Arc;

use nalgebra::Point2;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roughplan_terrain::{Heightfield, Robot, RobotPose, WHEEL_COUNT};

use crate::errors::{terrain_err, value_err};
use crate::points::extract_points;

/// The rigid six-wheeled robot (geometry and limits) the planners plan for and the simulation
/// drives; the defaults are the EspeleoRobô's.
#[pyclass(name = "Robot", module = "roughplan._native", frozen)]
#[derive(Clone)]
pub struct PyRobot {
    pub(crate) inner: Robot,
}

/// The fields of [`Robot`], in order, as Python sees them.
pub const ROBOT_FIELDS: [&str; 14] = [
    "chassis_length",
    "chassis_width",
    "chassis_height",
    "mass",
    "wheel_radius",
    "wheel_width",
    "wheelbase",
    "track_width",
    "ground_clearance",
    "max_roll_deg",
    "max_pitch_up_deg",
    "max_pitch_down_deg",
    "max_step",
    "min_clearance",
];

fn fields(r: &Robot) -> [f64; 14] {
    [
        r.chassis_length,
        r.chassis_width,
        r.chassis_height,
        r.mass,
        r.wheel_radius,
        r.wheel_width,
        r.wheelbase,
        r.track_width,
        r.ground_clearance,
        r.max_roll_deg,
        r.max_pitch_up_deg,
        r.max_pitch_down_deg,
        r.max_step,
        r.min_clearance,
    ]
}

#[pymethods]
impl PyRobot {
    #[new]
    #[pyo3(signature = (
        *,
        chassis_length = None,
        chassis_width = None,
        chassis_height = None,
        mass = None,
        wheel_radius = None,
        wheel_width = None,
        wheelbase = None,
        track_width = None,
        ground_clearance = None,
        max_roll_deg = None,
        max_pitch_up_deg = None,
        max_pitch_down_deg = None,
        max_step = None,
        min_clearance = None,
    ))]
    // One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
    #[allow(clippy::too_many_arguments)]
    fn new(
        chassis_length: Option<f64>,
        chassis_width: Option<f64>,
        chassis_height: Option<f64>,
        mass: Option<f64>,
        wheel_radius: Option<f64>,
        wheel_width: Option<f64>,
        wheelbase: Option<f64>,
        track_width: Option<f64>,
        ground_clearance: Option<f64>,
        max_roll_deg: Option<f64>,
        max_pitch_up_deg: Option<f64>,
        max_pitch_down_deg: Option<f64>,
        max_step: Option<f64>,
        min_clearance: Option<f64>,
    ) -> PyResult<Self> {
        let d = Robot::default();
        let r = Robot {
            chassis_length: chassis_length.unwrap_or(d.chassis_length),
            chassis_width: chassis_width.unwrap_or(d.chassis_width),
            chassis_height: chassis_height.unwrap_or(d.chassis_height),
            mass: mass.unwrap_or(d.mass),
            wheel_radius: wheel_radius.unwrap_or(d.wheel_radius),
            wheel_width: wheel_width.unwrap_or(d.wheel_width),
            wheelbase: wheelbase.unwrap_or(d.wheelbase),
            track_width: track_width.unwrap_or(d.track_width),
            ground_clearance: ground_clearance.unwrap_or(d.ground_clearance),
            max_roll_deg: max_roll_deg.unwrap_or(d.max_roll_deg),
            max_pitch_up_deg: max_pitch_up_deg.unwrap_or(d.max_pitch_up_deg),
            max_pitch_down_deg: max_pitch_down_deg.unwrap_or(d.max_pitch_down_deg),
            max_step: max_step.unwrap_or(d.max_step),
            min_clearance: min_clearance.unwrap_or(d.min_clearance),
        };
        r.validate().map_err(terrain_err)?;
        Ok(PyRobot { inner: r })
    }
    #[getter]
    fn chassis_length(&self) -> f64 {
        self.inner.chassis_length
    }
    #[getter]
    fn chassis_width(&self) -> f64 {
        self.inner.chassis_width
    }
    #[getter]
    fn chassis_height(&self) -> f64 {
        self.inner.chassis_height
    }
    #[getter]
    fn mass(&self) -> f64 {
        self.inner.mass
    }
    #[getter]
    fn wheel_radius(&self) -> f64 {
        self.inner.wheel_radius
    }
    #[getter]
    fn wheel_width(&self) -> f64 {
        self.inner.wheel_width
    }
    #[getter]
    fn wheelbase(&self) -> f64 {
        self.inner.wheelbase
    }
    #[getter]
    fn track_width(&self) -> f64 {
        self.inner.track_width
    }
    #[getter]
    fn ground_clearance(&self) -> f64 {
        self.inner.ground_clearance
    }
    #[getter]
    fn max_roll_deg(&self) -> f64 {
        self.inner.max_roll_deg
    }
    #[getter]
    fn max_pitch_up_deg(&self) -> f64 {
        self.inner.max_pitch_up_deg
    }
    #[getter]
    fn max_pitch_down_deg(&self) -> f64 {
        self.inner.max_pitch_down_deg
    }
    #[getter]
    fn max_step(&self) -> f64 {
        self.inner.max_step
    }
    #[getter]
    fn min_clearance(&self) -> f64 {
        self.inner.min_clearance
    }
    /// Overall footprint length (chassis or wheels, whichever is longer), metres.
    #[getter]
    fn footprint_length(&self) -> f64 {
        self.inner.footprint_length()
    }
    /// Largest spacing of the poses checked along a segment (a quarter of the footprint
    /// length), metres.
    #[getter]
    fn pose_spacing(&self) -> f64 {
        self.inner.pose_spacing()
    }
    /// Every field as a dict (`Robot(**robot.to_dict())` is the same robot).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in ROBOT_FIELDS.iter().zip(fields(&self.inner)) {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyRobot>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }
    fn __repr__(&self) -> String {
        let parts: Vec<String> = ROBOT_FIELDS
            .iter()
            .zip(fields(&self.inner))
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        format!("Robot({})", parts.join(", "))
    }
}

/// The robot's poses at N points (see `Terrain.pose`): arrays of length N, NaN (and `known`
/// False) where part of the footprint has no terrain height.
#[pyclass(name = "RobotPoses", module = "roughplan._native", frozen)]
pub struct PyRobotPoses {
    poses: Vec<Option<RobotPose>>,
    violations: Vec<Option<String>>,
}

impl PyRobotPoses {
    fn column<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&RobotPose) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self
            .poses
            .iter()
            .map(|p| p.as_ref().map_or(f64::NAN, &f))
            .collect();
        Array1::from(v).into_pyarray(py)
    }
}

#[pymethods]
impl PyRobotPoses {
    fn __len__(&self) -> usize {
        self.poses.len()
    }
    /// True where the whole footprint has terrain under it.
    #[getter]
    fn known<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self.poses.iter().map(|p| p.is_some()).collect();
        Array1::from(v).into_pyarray(py)
    }
    /// True where the pose keeps every limit of the robot (False where unknown).
    #[getter]
    fn allowed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let v: Vec<bool> = self
            .poses
            .iter()
            .zip(&self.violations)
            .map(|(p, v)| p.is_some() && v.is_none())
            .collect();
        Array1::from(v).into_pyarray(py)
    }
    /// Per pose, the first limit broken as a sentence, or None (also None where unknown).
    #[getter]
    fn violations(&self) -> Vec<Option<String>> {
        self.violations.clone()
    }
    /// Roll, degrees, positive when the left side is higher.
    #[getter]
    fn roll_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |p| p.roll_deg)
    }
    /// Pitch, degrees, positive nose up.
    #[getter]
    fn pitch_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |p| p.pitch_deg)
    }
    /// Largest step between neighbouring wheels, metres.
    #[getter]
    fn step<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |p| p.step)
    }
    /// Belly clearance, metres.
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |p| p.clearance)
    }
    /// RMS of the wheels' gaps below the chassis plane, metres.
    #[getter]
    fn roughness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |p| p.roughness)
    }
    /// Ground height under the centre as the chassis sees it, metres.
    #[getter]
    fn height<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |p| p.height)
    }
    /// (N, 6) support height of each wheel (left front, middle, rear, right front, middle,
    /// rear), metres.
    #[getter]
    fn wheel_support<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let mut v = Vec::with_capacity(self.poses.len() * WHEEL_COUNT);
        for p in &self.poses {
            match p {
                Some(p) => v.extend_from_slice(&p.wheel_support),
                None => v.extend_from_slice(&[f64::NAN; WHEEL_COUNT]),
            }
        }
        Array2::from_shape_vec((self.poses.len(), WHEEL_COUNT), v)
            .expect("n x 6 values")
            .into_pyarray(py)
    }
    fn __repr__(&self) -> String {
        let known = self.poses.iter().filter(|p| p.is_some()).count();
        let allowed = self
            .poses
            .iter()
            .zip(&self.violations)
            .filter(|(p, v)| p.is_some() && v.is_none())
            .count();
        format!(
            "RobotPoses(n={}, known={known}, allowed={allowed})",
            self.poses.len()
        )
    }
}

/// `Terrain.pose`: the robot at each (x, y) with the yaw (one float for all, or one per
/// point).
pub fn poses(
    py: Python<'_>,
    field: &Arc<Heightfield>,
    xy: &Bound<'_, PyAny>,
    yaw: &Bound<'_, PyAny>,
    robot: Option<&PyRobot>,
) -> PyResult<PyRobotPoses> {
    let robot = robot.map(|r| r.inner).unwrap_or_default();
    let pts = extract_points::<2>(xy, "xy")?;
    let n = pts.rows.len();
    let yaws: Vec<f64> = if let Ok(y) = yaw.extract::<f64>() {
        vec![y; n]
    } else {
        let v: Vec<f64> = yaw
            .extract()
            .map_err(|_| value_err("yaw must be a float or a sequence of floats (radians)"))?;
        if v.len() != n {
            return Err(value_err(format!(
                "yaw has {} values for {n} points: expected one float or one per point",
                v.len()
            )));
        }
        v
    };
    if let Some((i, y)) = yaws.iter().enumerate().find(|(_, y)| !y.is_finite()) {
        return Err(value_err(format!(
            "yaw[{i}] = {y}: expected a finite angle in radians"
        )));
    }
    let b = field.bounds();
    if robot.footprint_length() > b.width().max(b.height()) {
        return Err(value_err(format!(
            "the robot's footprint ({} m long) is larger than the terrain ({} m x {} m)",
            robot.footprint_length(),
            b.width(),
            b.height()
        )));
    }
    let field = Arc::clone(field);
    let rows = pts.rows;
    let out: Vec<(Option<RobotPose>, Option<String>)> = py.detach(move || {
        rows.iter()
            .zip(&yaws)
            .map(
                |(p, &yaw)| match robot.pose(&field, Point2::new(p[0], p[1]), yaw) {
                    Ok(pose) => (Some(pose), robot.violation(&pose).map(|v| v.to_string())),
                    Err(_) => (None, None),
                },
            )
            .collect()
    });
    let (poses, violations) = out.into_iter().unzip();
    Ok(PyRobotPoses { poses, violations })
}

/// The robot argument of `simulate`: a `Robot` or a dict of overrides (handled by the caller).
pub fn robot_of(obj: &Bound<'_, PyAny>) -> Option<Robot> {
    obj.cast::<PyRobot>().ok().map(|r| r.get().inner)
}
