//! `roughplan.simulate`: drive a path with the physics (or kinematic) robot model.

use nalgebra::Point3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roughplan_sim::{
    ControllerConfig, RobotConfig, SimConfig, SimError, SimModel, SimResult, TrajectorySample,
};

use crate::errors::{count, terrain_err, value_err};
use crate::planners::path_array;
use crate::points::extract_points;
use crate::terrain::PyTerrain;

fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Terrain(t) => terrain_err(t),
        SimError::Diverged { .. } => PyRuntimeError::new_err(e.to_string()),
        SimError::Cancelled => pyo3::exceptions::PyKeyboardInterrupt::new_err("cancelled"),
        other => value_err(other.to_string()),
    }
}

/// Sets the named places (fields of a config struct) from a dict of overrides; an unknown key
/// is a ValueError listing the valid ones.
macro_rules! overrides {
    ($dict:expr, $what:literal, [$($key:ident => $place:expr),* $(,)?]) => {{
        if let Some(d) = $dict {
            for (k, v) in d.iter() {
                let key: String = k.extract().map_err(|_| value_err(concat!($what, " keys must be strings")))?;
                match key.as_str() {
                    $(stringify!($key) => {
                        $place = v.extract().map_err(|_| {
                            value_err(format!("{}[{:?}] must be a number, got {}", $what, key, v))
                        })?;
                    })*
                    _ => {
                        return Err(value_err(format!(
                            "unknown {} parameter {:?}; expected one of {:?}",
                            $what,
                            key,
                            [$(stringify!($key)),*]
                        )))
                    }
                }
            }
        }
    }};
}

/// The `robot` argument: a `Robot` (its geometry, the default dynamics) or a dict of
/// overrides of the simulated robot's parameters.
fn robot_config(obj: Option<&Bound<'_, PyAny>>) -> PyResult<RobotConfig> {
    if let Some(robot) = obj.and_then(crate::robot::robot_of) {
        return Ok(RobotConfig::from_robot(&robot));
    }
    let d = match obj {
        None => None,
        Some(o) if o.is_none() => None,
        Some(o) => Some(o.cast::<PyDict>().map_err(|_| {
            value_err(format!(
                "robot must be a Robot or a dict of simulation parameters, got {}",
                o.repr()
                    .map(|r| r.to_string())
                    .unwrap_or_else(|_| "an unprintable object".into())
            ))
        })?),
    };
    let mut r = RobotConfig::default();
    overrides!(
        d,
        "robot",
        [
            chassis_length => r.robot.chassis_length,
            chassis_width => r.robot.chassis_width,
            chassis_height => r.robot.chassis_height,
            mass => r.robot.mass,
            wheel_radius => r.robot.wheel_radius,
            wheel_width => r.robot.wheel_width,
            wheel_mass => r.wheel_mass,
            wheel_inertia => r.wheel_inertia,
            wheelbase => r.robot.wheelbase,
            track_width => r.robot.track_width,
            ground_clearance => r.robot.ground_clearance,
            wheel_friction => r.wheel_friction,
            chassis_friction => r.chassis_friction,
            max_wheel_torque => r.max_wheel_torque,
            motor_gain => r.motor_gain,
        ]
    );
    Ok(r)
}

fn controller_config(d: Option<&Bound<'_, PyDict>>) -> PyResult<ControllerConfig> {
    let mut c = ControllerConfig::default();
    overrides!(
        d,
        "controller",
        [
            speed => c.speed,
            field_gain => c.field_gain,
            lookahead => c.lookahead,
            skid_factor => c.skid_factor,
            max_speed => c.max_speed,
            max_yaw_rate => c.max_yaw_rate,
            max_wheel_speed => c.max_wheel_speed,
            goal_tolerance => c.goal_tolerance,
            slow_down_distance => c.slow_down_distance,
            min_speed => c.min_speed,
            stall_time => c.stall_time,
            stall_distance => c.stall_distance,
            stall_yaw_deg => c.stall_yaw_deg,
            stall_heading_deg => c.stall_heading_deg,
            recovery_yaw_rate => c.recovery_yaw_rate,
            recovery_exit_deg => c.recovery_exit_deg,
        ]
    );
    Ok(c)
}

/// The keyword arguments `simulate` and `simulate_batch` share, as Python gave them.
struct RunArgs<'a, 'py> {
    robot: Option<&'a Bound<'py, PyAny>>,
    controller: Option<&'a Bound<'py, PyDict>>,
    dt: f64,
    max_time: f64,
    model: &'a str,
    tip_limit: f64,
    stuck_time: f64,
    terrain_subdivision: i128,
}

impl RunArgs<'_, '_> {
    /// The run's settings (the core checks their values when the run starts).
    fn config(&self) -> PyResult<SimConfig> {
        let robot = robot_config(self.robot)?;
        let controller = controller_config(self.controller)?;
        let terrain_subdivision = count("terrain_subdivision", self.terrain_subdivision)?;
        let model: SimModel = self.model.parse().map_err(|_| {
            value_err(format!(
                "model must be \"physics\" or \"kinematic\", got {:?}",
                self.model
            ))
        })?;
        Ok(SimConfig {
            robot,
            controller,
            model,
            tip_limit_deg: self.tip_limit,
            stuck_time: self.stuck_time,
            terrain_subdivision,
            ..SimConfig::new(self.dt, self.max_time)
        })
    }
}

fn path_of(obj: &Bound<'_, PyAny>, terrain: &PyTerrain, name: &str) -> PyResult<Vec<Point3<f64>>> {
    let obj = &crate::points::checked_array(obj, name, crate::points::Masked::Refused)?;
    let rows: Vec<[f64; 2]> = match extract_points::<3>(obj, name) {
        Ok(p) => p.rows.iter().map(|r| [r[0], r[1]]).collect(),
        Err(_) => {
            extract_points::<2>(obj, name)
                .map_err(|_| {
                    value_err(format!("{name} must be an array of shape (N, 2) or (N, 3)"))
                })?
                .rows
        }
    };
    // Heights come from the terrain, so a path given in 2-D or with other z is driven alike.
    Ok(rows
        .iter()
        .map(|r| {
            let z = terrain
                .field
                .height(nalgebra::Point2::new(r[0], r[1]))
                .unwrap_or(f64::NAN);
            Point3::new(r[0], r[1], z)
        })
        .collect())
}

/// How a simulated drive went: `outcome` ("goal_reached", "tipped_over", "stuck", "timeout" or
/// "left_terrain"), the recorded `trajectory` (T, 15) with `columns`, cross-track error
/// statistics and the largest tilt.
#[pyclass(name = "SimResult", module = "roughplan._native", frozen)]
pub struct PySimResult {
    inner: SimResult,
}

#[pymethods]
impl PySimResult {
    #[getter]
    fn outcome(&self) -> &'static str {
        self.inner.outcome.as_str()
    }
    /// "physics" or "kinematic".
    #[getter]
    fn model(&self) -> &'static str {
        match self.inner.model {
            SimModel::Physics => "physics",
            SimModel::Kinematic => "kinematic",
        }
    }
    /// (T, 15) array, one row per recorded sample; see `columns` (angles in radians).
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n = self.inner.trajectory.len();
        let w = TrajectorySample::COLUMNS.len();
        Array2::from_shape_vec((n, w), self.inner.trajectory_array())
            .expect("n x w values")
            .into_pyarray(py)
    }
    /// Names of the trajectory's columns.
    #[getter]
    fn columns(&self) -> Vec<&'static str> {
        TrajectorySample::COLUMNS.to_vec()
    }
    /// The driven path (x, y, z of the chassis over the ground), (N, 3).
    #[getter]
    fn driven_path<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        path_array(py, &self.inner.driven_path())
    }
    /// The driven path resampled every `spacing` metres along it, for the evaluator.
    fn driven_path_resampled<'py>(
        &self,
        py: Python<'py>,
        spacing: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(value_err(format!(
                "spacing must be a finite number of metres > 0, got {spacing}"
            )));
        }
        Ok(path_array(py, &self.inner.driven_path_resampled(spacing)))
    }
    #[getter]
    fn max_cross_track_error(&self) -> f64 {
        self.inner.cross_track.max
    }
    #[getter]
    fn mean_cross_track_error(&self) -> f64 {
        self.inner.cross_track.mean
    }
    #[getter]
    fn rms_cross_track_error(&self) -> f64 {
        self.inner.cross_track.rms
    }
    /// Largest tilt of the chassis (angle of its up axis from the vertical), degrees.
    #[getter]
    fn max_tilt(&self) -> f64 {
        self.inner.max_tilt_deg
    }
    #[getter]
    fn max_roll(&self) -> f64 {
        self.inner.max_roll_deg
    }
    #[getter]
    fn max_pitch(&self) -> f64 {
        self.inner.max_pitch_deg
    }
    /// Simulated seconds.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }
    /// Arc length along the path of the robot's closest point at the end, metres.
    #[getter]
    fn progress(&self) -> f64 {
        self.inner.progress
    }
    /// Length of the commanded path, metres.
    #[getter]
    fn path_length(&self) -> f64 {
        self.inner.path_length
    }
    #[getter]
    fn final_goal_distance(&self) -> f64 {
        self.inner.final_goal_distance
    }
    #[getter]
    fn distance_driven(&self) -> f64 {
        self.inner.distance_driven
    }
    /// How many times the path follower turned on the spot to recover from a stall (0: driven
    /// exactly as without the recovery).
    #[getter]
    fn recoveries(&self) -> usize {
        self.inner.recoveries
    }
    /// Wall-clock seconds the simulation took.
    #[getter]
    fn wall_seconds(&self) -> f64 {
        self.inner.wall_seconds
    }
    /// Simulated seconds per wall-clock second.
    #[getter]
    fn real_time_factor(&self) -> f64 {
        self.inner.real_time_factor()
    }
    fn __repr__(&self) -> String {
        format!(
            "SimResult(outcome={:?}, model={:?}, duration={:.2}, progress={:.2} of {:.2} m, max_cross_track_error={:.4}, max_tilt={:.2}, recoveries={})",
            self.outcome(),
            self.model(),
            self.inner.duration,
            self.inner.progress,
            self.inner.path_length,
            self.inner.cross_track.max,
            self.inner.max_tilt_deg,
            self.inner.recoveries
        )
    }
}

/// Drives `path` ((N, 2) or (N, 3); heights from the terrain) with a six-wheeled skid-steer
/// robot (physics on rapier3d, or `model="kinematic"` for the unicycle model) and a
/// vector-field path follower. `robot` is a `Robot` (its geometry, the default dynamics) or a
/// dict of overrides of the defaults (EspeleoRobô proportions); `controller` a dict of
/// overrides. Deterministic; the GIL is released.
#[pyfunction]
#[pyo3(signature = (terrain, path, *, robot = None, controller = None, dt = 1.0 / 120.0, max_time = 300.0,
    model = "physics", tip_limit = 60.0, stuck_time = 5.0, terrain_subdivision = 1))]
// One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    terrain: &PyTerrain,
    path: &Bound<'_, PyAny>,
    robot: Option<&Bound<'_, PyAny>>,
    controller: Option<&Bound<'_, PyDict>>,
    dt: f64,
    max_time: f64,
    model: &str,
    tip_limit: f64,
    stuck_time: f64,
    terrain_subdivision: i128,
) -> PyResult<PySimResult> {
    let config = RunArgs {
        robot,
        controller,
        dt,
        max_time,
        model,
        tip_limit,
        stuck_time,
        terrain_subdivision,
    }
    .config()?;
    let path = path_of(path, terrain, "path")?;
    let field = terrain.field.clone();
    let r = crate::interrupt::interruptible(py, true, |cancel| {
        let config = SimConfig {
            cancel: Some(cancel),
            ..config
        };
        roughplan_sim::simulate(&field, &path, &config)
    })?
    .map_err(sim_err)?;
    Ok(PySimResult { inner: r })
}

/// Drives many paths in parallel (`threads`: None for all cores); results in input order. A
/// path that cannot be driven (bad input) raises ValueError naming its index.
#[pyfunction]
#[pyo3(signature = (terrain, paths, *, robot = None, controller = None, dt = 1.0 / 120.0, max_time = 300.0,
    model = "physics", tip_limit = 60.0, stuck_time = 5.0, terrain_subdivision = 1, threads = None))]
// One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
#[allow(clippy::too_many_arguments)]
pub fn simulate_batch(
    py: Python<'_>,
    terrain: &PyTerrain,
    paths: Vec<Bound<'_, PyAny>>,
    robot: Option<&Bound<'_, PyAny>>,
    controller: Option<&Bound<'_, PyDict>>,
    dt: f64,
    max_time: f64,
    model: &str,
    tip_limit: f64,
    stuck_time: f64,
    terrain_subdivision: i128,
    threads: Option<i128>,
) -> PyResult<Vec<PySimResult>> {
    let threads = crate::errors::threads(threads)?;
    let config = RunArgs {
        robot,
        controller,
        dt,
        max_time,
        model,
        tip_limit,
        stuck_time,
        terrain_subdivision,
    }
    .config()?;
    let paths: Vec<Vec<Point3<f64>>> = paths
        .iter()
        .enumerate()
        .map(|(i, p)| path_of(p, terrain, &format!("paths[{i}]")))
        .collect::<PyResult<_>>()?;
    let field = terrain.field.clone();
    let runs = crate::interrupt::interruptible(py, true, |cancel| {
        let config = SimConfig {
            cancel: Some(cancel),
            ..config
        };
        roughplan_sim::simulate_batch(&field, &paths, &config, threads)
    })?;
    runs.into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.map(|inner| PySimResult { inner }).map_err(|e| match e {
                SimError::Cancelled => sim_err(e),
                e => value_err(format!("paths[{i}]: {e}")),
            })
        })
        .collect()
}
