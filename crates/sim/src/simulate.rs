//! Driving a path: the run loop shared by the physics and the kinematic model, and the batch.

use std::time::Instant;

use nalgebra::{Matrix3, Point2, Point3, Vector3};
use rayon::prelude::*;
use roughplan_terrain::{Heightfield, Threads};

use crate::path::Polyline;
use crate::robot::{ChassisState, PhysicsRobot, terrain_frame};
use crate::{
    Command, CrossTrackStats, Outcome, PathFollower, SimConfig, SimError, SimModel, SimResult,
    TrajectorySample,
};

/// The robot starts heading towards the path's point this far along it, metres.
const INITIAL_HEADING_DISTANCE: f64 = 1.0;

/// Drives `path` (its x and y; the heights come from the terrain) over `field`.
///
/// The robot is put at the path's first point, heading towards the path's point 1 m along it
/// (along the first segment when that is longer), laid on the terrain; with the physics model it is then left `settle_time` seconds, wheels braked, to
/// come to rest. Then the [`PathFollower`] drives it, one command per step, until the first of:
/// the axle centre leaves the known terrain ([`Outcome::LeftTerrain`]), roll or pitch exceed
/// the tip limit ([`Outcome::TippedOver`]), the centre is within the goal tolerance of the last
/// point ([`Outcome::GoalReached`]), for `stuck_time` neither the progress along the path has
/// grown by `stuck_distance` nor the heading turned by `stuck_yaw_deg` ([`Outcome::Stuck`]),
/// or `max_time` has passed ([`Outcome::Timeout`]). The follower's commands are
/// [`PathFollower::command_at`]'s, with its stall recovery.
///
/// The run is deterministic: the same inputs give a bit-identical trajectory (rapier runs
/// single-threaded here).
///
/// Only the path's points are checked against the terrain: a segment that crosses unknown
/// cells is driven, and the run ends with [`Outcome::LeftTerrain`] when the robot gets there.
///
/// The robot, the path follower, the model ([`SimModel::Physics`] or
/// [`SimModel::Kinematic`]), the time step and the time limit all come from `config`.
///
/// ```
/// use roughplan_sim::{Outcome, SimConfig, simulate};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
/// use nalgebra::Point3;
///
/// let grid = synthetic(SyntheticKind::Flat, [8.0, 8.0], 0.25, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bilinear);
/// let path = [Point3::new(1.0, 1.0, 0.0), Point3::new(6.0, 1.0, 0.0), Point3::new(6.0, 6.0, 0.0)];
/// let physics = simulate(&field, &path, &SimConfig::new(1.0 / 120.0, 120.0)).unwrap();
/// let kinematic = simulate(&field, &path, &SimConfig::kinematic(0.01, 120.0)).unwrap();
/// for run in [&physics, &kinematic] {
///     assert_eq!(run.outcome, Outcome::GoalReached);
///     assert!(run.cross_track.max < 0.3);
/// }
/// ```
///
/// Errors: invalid settings, a path of fewer than 2 distinct finite points, a path point with
/// no terrain under it, or a physics state that became non-finite.
pub fn simulate(
    field: &Heightfield,
    path: &[Point3<f64>],
    config: &SimConfig,
) -> Result<SimResult, SimError> {
    let clock = Instant::now();
    config.validate()?;
    let (robot, controller, sim) = (&config.robot, &config.controller, config);
    let line = Polyline::from_path(path)?;
    for (index, p) in path.iter().enumerate() {
        if let Err(e) = field.try_sample(Point2::new(p.x, p.y)) {
            return Err(SimError::PathOutsideTerrain {
                index,
                x: p.x,
                y: p.y,
                reason: e.to_string(),
            });
        }
    }
    let follower = PathFollower::new(
        path,
        controller,
        robot.robot.track_width,
        robot.robot.wheel_radius,
    )?;
    let start = line.points()[0];
    // Heading: towards the path's point one metre along (the first segment's direction when it
    // is longer), so that a short first segment (a grid path's hop from the start onto the
    // grid) does not set the heading.
    let d = line.point_at(INITIAL_HEADING_DISTANCE) - start;
    let yaw = d.y.atan2(d.x);
    let mut result = match sim.model {
        SimModel::Physics => {
            let mut plant = PhysicsRobot::new(field, start, yaw, robot, sim)?;
            let settle = (sim.settle_time / sim.dt).round() as usize;
            for _ in 0..settle {
                plant.step();
            }
            run(&mut plant, follower, &line, field, sim)?
        }
        SimModel::Kinematic => {
            let mut plant = Unicycle {
                field,
                x: start.x,
                y: start.y,
                yaw,
                cmd: Command::default(),
                centre_height: robot.chassis_centre_height(),
            };
            run(&mut plant, follower, &line, field, sim)?
        }
    };
    result.wall_seconds = clock.elapsed().as_secs_f64();
    Ok(result)
}

/// [`simulate`] over many paths in parallel on `threads`, with the same `config` for every
/// path. The results are in the order of `paths` and do not depend on the number of threads.
///
/// ```
/// use roughplan_sim::{Outcome, SimConfig, simulate, simulate_batch};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, Threads, synthetic};
/// use nalgebra::Point3;
///
/// let grid = synthetic(SyntheticKind::Flat, [8.0, 8.0], 0.25, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bilinear);
/// let there = vec![Point3::new(1.0, 1.0, 0.0), Point3::new(6.0, 5.0, 0.0)];
/// let back: Vec<_> = there.iter().rev().copied().collect();
/// let config = SimConfig::kinematic(0.01, 60.0);
/// let paths = [there, back, vec![Point3::new(1.0, 1.0, 0.0)]];
/// let runs = simulate_batch(&field, &paths, &config, Threads::new(2).unwrap());
/// let single = simulate(&field, &paths[0], &config).unwrap();
/// assert_eq!(runs[0].as_ref().unwrap().trajectory, single.trajectory);
/// assert_eq!(runs[1].as_ref().unwrap().outcome, Outcome::GoalReached);
/// assert!(runs[2].is_err()); // one point is not a path; the other runs are unaffected
/// ```
///
/// Errors (for every path, before any thread starts): the system cannot start the threads.
pub fn simulate_batch(
    field: &Heightfield,
    paths: &[Vec<Point3<f64>>],
    config: &SimConfig,
    threads: Threads,
) -> Vec<Result<SimResult, SimError>> {
    let runs = threads.install(|| {
        paths
            .par_iter()
            .map(|p| simulate(field, p, config))
            .collect()
    });
    runs.unwrap_or_else(|e| {
        let err = SimError::from(e);
        paths.iter().map(|_| Err(err.clone())).collect()
    })
}

/// A robot model the run loop can drive.
trait Plant {
    /// The chassis' state, `None` if it is not finite.
    fn state(&self) -> Option<ChassisState>;
    /// Sets the command for the next step.
    fn apply(&mut self, cmd: &Command);
    /// Advances one step of `dt`.
    fn step(&mut self, dt: f64);
}

impl Plant for PhysicsRobot {
    fn state(&self) -> Option<ChassisState> {
        PhysicsRobot::state(self)
    }
    fn apply(&mut self, cmd: &Command) {
        PhysicsRobot::apply(self, cmd)
    }
    fn step(&mut self, _dt: f64) {
        PhysicsRobot::step(self)
    }
}

/// The kinematic unicycle laid on the heightfield: `ẋ = v cos ψ`, `ẏ = v sin ψ`, `ψ̇ = ω`,
/// integrated exactly over each step for the constant command (an arc of a circle). The chassis
/// sits `chassis_centre_height` above h(x, y), its z axis on the terrain's normal.
struct Unicycle<'a> {
    field: &'a Heightfield,
    x: f64,
    y: f64,
    yaw: f64,
    cmd: Command,
    centre_height: f64,
}

impl Plant for Unicycle<'_> {
    fn state(&self) -> Option<ChassisState> {
        let (h, rotation) = match self.field.sample(Point2::new(self.x, self.y)) {
            Some(s) => (
                s.height,
                terrain_frame([s.gradient.x, s.gradient.y], self.yaw),
            ),
            // Off the terrain: the run loop stops on the missing ground height.
            None => (0.0, terrain_frame([0.0, 0.0], self.yaw)),
        };
        Some(ChassisState {
            position: Vector3::new(self.x, self.y, h + self.centre_height),
            rotation,
            forward_speed: self.cmd.v,
            yaw_rate: self.cmd.omega,
        })
    }
    fn apply(&mut self, cmd: &Command) {
        self.cmd = *cmd;
    }
    fn step(&mut self, dt: f64) {
        let Command { v, omega, .. } = self.cmd;
        let dpsi = omega * dt;
        if dpsi.abs() > 1e-9 {
            let r = v / omega;
            self.x += r * ((self.yaw + dpsi).sin() - self.yaw.sin());
            self.y -= r * ((self.yaw + dpsi).cos() - self.yaw.cos());
        } else {
            // Second-order in dpsi: exact to rounding for |dpsi| <= 1e-9.
            let mid = self.yaw + 0.5 * dpsi;
            self.x += v * dt * mid.cos();
            self.y += v * dt * mid.sin();
        }
        self.yaw = wrap_angle(self.yaw + dpsi);
    }
}

/// Wraps an angle into (−π, π].
fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// Z-Y-X angles `(roll, pitch, yaw)` of a rotation `R = Rz(yaw) Ry(pitch) Rx(roll)`.
pub(crate) fn roll_pitch_yaw(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    (roll, pitch, yaw)
}

fn run<P: Plant>(
    plant: &mut P,
    mut follower: PathFollower,
    line: &Polyline,
    field: &Heightfield,
    sim: &SimConfig,
) -> Result<SimResult, SimError> {
    let max_steps = (sim.max_time / sim.dt).ceil() as usize;
    let record_every = ((sim.record_period / sim.dt).round() as usize).max(1);
    let tip_limit = sim.tip_limit_deg.to_radians();
    let mut trajectory = Vec::new();
    let (mut sum, mut sum_sq, mut max_xte) = (0.0, 0.0, 0.0f64);
    let (mut max_tilt, mut max_roll, mut max_pitch) = (0.0f64, 0.0f64, 0.0f64);
    let stuck_yaw = sim.stuck_yaw_deg.to_radians();
    let (mut best_progress, mut best_step, mut ref_yaw) = (0.0f64, 0usize, None::<f64>);
    let mut driven = 0.0;
    let mut last_xy: Option<Point2<f64>> = None;
    let mut step = 0usize;
    let mut next_record = 0usize;
    let outcome = loop {
        let t = step as f64 * sim.dt;
        let st = plant.state().ok_or(SimError::Diverged { time: t })?;
        let xy = Point2::new(st.position.x, st.position.y);
        if let Some(q) = last_xy {
            driven += (xy - q).norm();
        }
        last_xy = Some(xy);
        let (roll, pitch, yaw) = roll_pitch_yaw(&st.rotation);
        let tilt = st.rotation[(2, 2)].clamp(-1.0, 1.0).acos();
        max_tilt = max_tilt.max(tilt);
        max_roll = max_roll.max(roll.abs());
        max_pitch = max_pitch.max(pitch.abs());
        let xte = line.closest(xy).distance;
        sum += xte;
        sum_sq += xte * xte;
        max_xte = max_xte.max(xte);
        let ground = field.height(xy);

        let ended = if ground.is_none() {
            Some(Outcome::LeftTerrain)
        } else if roll.abs() > tip_limit || pitch.abs() > tip_limit {
            Some(Outcome::TippedOver)
        } else if follower.goal_reached(xy.x, xy.y) {
            Some(Outcome::GoalReached)
        } else if (step - best_step) as f64 * sim.dt >= sim.stuck_time {
            Some(Outcome::Stuck)
        } else if step >= max_steps {
            Some(Outcome::Timeout)
        } else {
            None
        };
        let cmd = if ended.is_some() {
            Command::default()
        } else {
            follower.command_at(t, xy.x, xy.y, yaw)
        };
        let turned = ref_yaw.is_some_and(|r| wrap_angle(yaw - r).abs() >= stuck_yaw);
        if follower.progress() >= best_progress + sim.stuck_distance || turned || ref_yaw.is_none()
        {
            best_progress = best_progress.max(follower.progress());
            best_step = step;
            ref_yaw = Some(yaw);
        }
        if step == next_record || ended.is_some() {
            next_record = step + record_every;
            trajectory.push(TrajectorySample {
                t,
                x: st.position.x,
                y: st.position.y,
                z: st.position.z,
                ground_z: ground.unwrap_or(f64::NAN),
                roll,
                pitch,
                yaw,
                cmd_v: cmd.v,
                cmd_omega: cmd.omega,
                cmd_left: cmd.left,
                cmd_right: cmd.right,
                v: st.forward_speed,
                omega: st.yaw_rate,
                cross_track: xte,
            });
        }
        if let Some(o) = ended {
            break o;
        }
        if step.is_multiple_of(16) && roughplan_terrain::Cancel::is_set(sim.cancel.as_ref()) {
            return Err(SimError::Cancelled);
        }
        plant.apply(&cmd);
        plant.step(sim.dt);
        step += 1;
    };
    let n = (step + 1) as f64;
    let last = trajectory.last().copied();
    let final_goal_distance =
        last.map_or(f64::NAN, |s| (Point2::new(s.x, s.y) - line.end()).norm());
    Ok(SimResult {
        outcome,
        model: sim.model,
        trajectory,
        cross_track: CrossTrackStats {
            max: max_xte,
            mean: sum / n,
            rms: (sum_sq / n).sqrt(),
        },
        max_tilt_deg: max_tilt.to_degrees(),
        max_roll_deg: max_roll.to_degrees(),
        max_pitch_deg: max_pitch.to_degrees(),
        duration: step as f64 * sim.dt,
        steps: step,
        path_length: line.length(),
        progress: follower.progress(),
        final_goal_distance,
        distance_driven: driven,
        wall_seconds: 0.0,
        recoveries: follower.recoveries(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Rotation3;

    #[test]
    fn euler_angles_round_trip() {
        for &(r, p, y) in &[
            (0.1, -0.2, 0.3),
            (-1.0, 0.5, 3.0),
            (0.0, 0.0, -2.0),
            (2.5, -1.2, 0.7),
        ] {
            let m = Rotation3::from_euler_angles(r, p, y).into_inner();
            let (r2, p2, y2) = roll_pitch_yaw(&m);
            assert_relative_eq!(r2, r, epsilon = 1e-12);
            assert_relative_eq!(p2, p, epsilon = 1e-12);
            assert_relative_eq!(y2, y, epsilon = 1e-12);
        }
    }

    #[test]
    fn terrain_frame_lies_on_the_plane_and_keeps_the_heading() {
        // Plane rising 30 degrees along x; heading 40 degrees.
        let t = 30f64.to_radians().tan();
        let yaw = 40f64.to_radians();
        let m = terrain_frame([t, 0.0], yaw);
        assert_relative_eq!(m.determinant(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(m.transpose() * m, Matrix3::identity(), epsilon = 1e-12);
        let n = Vector3::new(-t, 0.0, 1.0).normalize();
        assert_relative_eq!(m.column(2).into_owned(), n, epsilon = 1e-12);
        let (_, pitch, y) = roll_pitch_yaw(&m);
        assert_relative_eq!(y, yaw, epsilon = 1e-12);
        // Uphill component along the heading: slope along heading = t cos(yaw); pitch is nose-down positive.
        assert_relative_eq!(pitch, -(t * yaw.cos()).atan(), epsilon = 1e-12);
        assert_relative_eq!(
            wrap_angle(3.0 * std::f64::consts::PI),
            std::f64::consts::PI,
            epsilon = 1e-12
        );
        assert_relative_eq!(wrap_angle(-0.5), -0.5, epsilon = 1e-15);
    }
}
