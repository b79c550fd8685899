//! Settings of the robot, the path follower and the run.

use roughplan_terrain::Robot;

use crate::SimError;

fn positive(name: &'static str, v: f64, unit: &str) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            name,
            v,
            format!("a finite number of {unit} > 0"),
        ))
    }
}

/// The robot: a rigid box chassis on six wheels, three a side, skid-steered (all three wheels
/// of a side turn at that side's speed).
///
/// The defaults follow the proportions of the EspeleoRobô, the six-wheeled inspection robot the
/// paper plans for: a 0.55 m × 0.35 m × 0.12 m chassis, 30 kg in all, wheels of radius 0.15 m.
/// The geometry comes from [`Robot::default`], the description the planners use, so the two
/// cannot drift apart; [`RobotConfig::from_robot`] simulates any other [`Robot`].
///
/// Frame of the chassis: x forward, y to the left, z up; its origin is the chassis box's centre.
/// The wheels' axles are parallel to y, at x = −wheelbase/2, 0 and +wheelbase/2 and
/// y = ±track_width/2, at the height that leaves `ground_clearance` between the bottom of the
/// chassis and flat ground.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotConfig {
    /// The robot's geometry and mass: the planners' description of it, so the simulated robot
    /// is the one that was planned for (its limits are not used by the simulation). The
    /// chassis gets `robot.mass − 6 · wheel_mass`.
    pub robot: Robot,
    /// Mass of one wheel, kg.
    pub wheel_mass: f64,
    /// Moment of inertia of one wheel about its axle, including the reflected inertia of its
    /// motor and gearbox (rotor inertia × gear ratio²), kg·m².
    pub wheel_inertia: f64,
    /// Coulomb friction coefficient of the wheels on the terrain.
    pub wheel_friction: f64,
    /// Coulomb friction coefficient of the chassis on the terrain (when it scrapes).
    pub chassis_friction: f64,
    /// Largest torque one wheel motor can apply, N·m.
    pub max_wheel_torque: f64,
    /// Gain of the wheel velocity motors, 1/s: the motor's torque is this gain times the
    /// speed error, scaled by the wheel's inertia, capped by `max_wheel_torque` (rapier's
    /// acceleration-based velocity motor). Large values make the wheels track their command
    /// tightly.
    pub motor_gain: f64,
}

impl Default for RobotConfig {
    /// The geometry of [`Robot::default`] (the EspeleoRobô), with the dynamics below.
    fn default() -> Self {
        RobotConfig::from_robot(&Robot::default())
    }
}

impl RobotConfig {
    /// The simulated robot with `robot`'s geometry and mass (the planners' description of the
    /// same robot) and the default dynamics: wheel mass 0.5 kg, wheel inertia 0.05 kg·m²,
    /// friction 1.0 (wheels) and 0.5 (chassis), 30 N·m per wheel motor, motor gain 10⁶.
    pub fn from_robot(robot: &Robot) -> Self {
        RobotConfig {
            robot: *robot,
            wheel_mass: 0.5,
            wheel_inertia: 0.05,
            wheel_friction: 1.0,
            chassis_friction: 0.5,
            max_wheel_torque: 30.0,
            motor_gain: 1.0e6,
        }
    }

    /// Mass of the chassis alone, kg.
    pub fn chassis_mass(&self) -> f64 {
        self.robot.mass - 6.0 * self.wheel_mass
    }

    /// Height of the chassis centre above flat ground, metres.
    pub fn chassis_centre_height(&self) -> f64 {
        self.robot.ground_clearance + 0.5 * self.robot.chassis_height
    }

    /// Wheel-centre positions in the chassis frame, `[x, y, z]`: left front, left middle, left
    /// rear, right front, right middle, right rear.
    pub fn wheel_positions(&self) -> [[f64; 3]; 6] {
        let z = self.robot.wheel_radius - self.chassis_centre_height();
        let (hx, hy) = (0.5 * self.robot.wheelbase, 0.5 * self.robot.track_width);
        [
            [hx, hy, z],
            [0.0, hy, z],
            [-hx, hy, z],
            [hx, -hy, z],
            [0.0, -hy, z],
            [-hx, -hy, z],
        ]
    }

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), SimError> {
        positive("robot.chassis_length", self.robot.chassis_length, "metres")?;
        positive("robot.chassis_width", self.robot.chassis_width, "metres")?;
        positive("robot.chassis_height", self.robot.chassis_height, "metres")?;
        positive("robot.mass", self.robot.mass, "kg")?;
        positive("robot.wheel_radius", self.robot.wheel_radius, "metres")?;
        positive("robot.wheel_width", self.robot.wheel_width, "metres")?;
        positive("robot.wheel_mass", self.wheel_mass, "kg")?;
        positive("robot.wheel_inertia", self.wheel_inertia, "kg·m²")?;
        positive("robot.wheelbase", self.robot.wheelbase, "metres")?;
        positive("robot.track_width", self.robot.track_width, "metres")?;
        positive(
            "robot.ground_clearance",
            self.robot.ground_clearance,
            "metres",
        )?;
        positive(
            "robot.wheel_friction",
            self.wheel_friction,
            "(dimensionless)",
        )?;
        positive("robot.max_wheel_torque", self.max_wheel_torque, "N·m")?;
        positive("robot.motor_gain", self.motor_gain, "1/s")?;
        if !(self.chassis_friction.is_finite() && self.chassis_friction >= 0.0) {
            return Err(SimError::invalid(
                "robot.chassis_friction",
                self.chassis_friction,
                "a finite number >= 0",
            ));
        }
        if self.chassis_mass() <= 0.0 {
            return Err(SimError::invalid(
                "robot.mass",
                self.robot.mass,
                format!(
                    "more than the six wheels' mass 6 x {} = {} kg",
                    self.wheel_mass,
                    6.0 * self.wheel_mass
                ),
            ));
        }
        if self.robot.track_width <= self.robot.wheel_width {
            return Err(SimError::invalid(
                "robot.track_width",
                self.robot.track_width,
                format!(
                    "more than the wheel width {} m (the wheels of both sides would overlap)",
                    self.robot.wheel_width
                ),
            ));
        }
        Ok(())
    }
}

/// The path follower: a vector field around the path, tracked by feedback linearization (see
/// [`PathFollower`](crate::PathFollower) for the equations).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// Reference speed of the controlled point along the field, m/s (v_ref).
    pub speed: f64,
    /// Convergence gain of the field, 1/m (k_f in G = (2/π) atan(k_f d)).
    pub field_gain: f64,
    /// Distance of the controlled point ahead of the axle centre, metres (d_fl).
    pub lookahead: f64,
    /// Skid factor χ ≥ 1: the wheel speeds are computed with an effective track width χ · B,
    /// to make up for the sideways slip of skid steering (1 = ideal differential drive). Turning
    /// on the spot on flat ground with friction 1, the default robot's measured yaw rate is
    /// 0.55 to 0.65 of the ideal `(ω_R − ω_L) r / B` (χ ≈ 1.7); the default 2 was measured to
    /// track as well as 1.6 or 2.5 (the field's feedback makes up the rest).
    pub skid_factor: f64,
    /// Largest forward or backward speed commanded, m/s.
    pub max_speed: f64,
    /// Largest yaw rate commanded, rad/s.
    pub max_yaw_rate: f64,
    /// Largest wheel angular speed commanded, rad/s.
    pub max_wheel_speed: f64,
    /// The goal is reached when the axle centre is within this distance of the path's last
    /// point, metres.
    pub goal_tolerance: f64,
    /// Over the last stretch of this length the speed falls in proportion to the remaining
    /// length, metres.
    pub slow_down_distance: f64,
    /// The speed never falls below this while driving, m/s (so the goal is reached).
    pub min_speed: f64,
    /// **Stall recovery.** When for this long the progress along the path has not grown by
    /// `stall_distance` nor the heading turned by `stall_yaw_deg`, while the heading error (the
    /// angle from the heading to the field's direction at the controlled point) is at least
    /// `stall_heading_deg`, the follower stops asking for the turn it cannot make and turns on
    /// the spot towards the field's direction (`v = 0`, yaw rate `recovery_yaw_rate`: the two
    /// sides' wheels turn at equal speeds in opposite directions), until the heading error is
    /// at most `recovery_exit_deg`; then it follows the path again. Seconds; 0 turns the
    /// recovery off. A run that never stalls so is driven exactly as without the recovery.
    pub stall_time: f64,
    /// Progress along the path, metres, that resets the stall timer.
    pub stall_distance: f64,
    /// A change of heading, degrees, that resets the stall timer (a robot that turns is not
    /// stalled).
    pub stall_yaw_deg: f64,
    /// The recovery starts only at a heading error of at least this, degrees: a robot stalled
    /// facing along the path (a climb too steep) keeps its command.
    pub stall_heading_deg: f64,
    /// Yaw rate commanded while turning on the spot, rad/s (within `max_yaw_rate`).
    pub recovery_yaw_rate: f64,
    /// The turn on the spot ends at a heading error of at most this, degrees.
    pub recovery_exit_deg: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            speed: 0.4,
            field_gain: 2.0,
            lookahead: 0.2,
            skid_factor: 2.0,
            max_speed: 0.6,
            max_yaw_rate: 1.5,
            max_wheel_speed: 6.0,
            goal_tolerance: 0.25,
            slow_down_distance: 1.0,
            min_speed: 0.1,
            stall_time: 1.0,
            stall_distance: 0.05,
            stall_yaw_deg: 5.0,
            stall_heading_deg: 20.0,
            recovery_yaw_rate: 0.8,
            recovery_exit_deg: 5.0,
        }
    }
}

impl ControllerConfig {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), SimError> {
        positive("controller.speed", self.speed, "m/s")?;
        positive("controller.field_gain", self.field_gain, "1/m")?;
        positive("controller.lookahead", self.lookahead, "metres")?;
        positive("controller.max_speed", self.max_speed, "m/s")?;
        positive("controller.max_yaw_rate", self.max_yaw_rate, "rad/s")?;
        positive("controller.max_wheel_speed", self.max_wheel_speed, "rad/s")?;
        positive("controller.goal_tolerance", self.goal_tolerance, "metres")?;
        positive(
            "controller.slow_down_distance",
            self.slow_down_distance,
            "metres",
        )?;
        positive("controller.min_speed", self.min_speed, "m/s")?;
        if !(self.skid_factor.is_finite() && self.skid_factor >= 1.0) {
            return Err(SimError::invalid(
                "controller.skid_factor",
                self.skid_factor,
                "a finite number >= 1",
            ));
        }
        if !(self.stall_time.is_finite() && self.stall_time >= 0.0) {
            return Err(SimError::invalid(
                "controller.stall_time",
                self.stall_time,
                "a finite number of seconds >= 0 (0 = no stall recovery)",
            ));
        }
        positive("controller.stall_distance", self.stall_distance, "metres")?;
        for (name, v) in [
            ("controller.stall_yaw_deg", self.stall_yaw_deg),
            ("controller.stall_heading_deg", self.stall_heading_deg),
            ("controller.recovery_exit_deg", self.recovery_exit_deg),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 180.0) {
                return Err(SimError::invalid(name, v, "degrees in (0, 180)"));
            }
        }
        if self.recovery_exit_deg >= self.stall_heading_deg {
            return Err(SimError::invalid(
                "controller.recovery_exit_deg",
                self.recovery_exit_deg,
                format!(
                    "less than controller.stall_heading_deg = {} degrees",
                    self.stall_heading_deg
                ),
            ));
        }
        positive(
            "controller.recovery_yaw_rate",
            self.recovery_yaw_rate,
            "rad/s",
        )?;
        if self.recovery_yaw_rate > self.max_yaw_rate {
            return Err(SimError::invalid(
                "controller.recovery_yaw_rate",
                self.recovery_yaw_rate,
                format!(
                    "at most controller.max_yaw_rate = {} rad/s",
                    self.max_yaw_rate
                ),
            ));
        }
        if self.min_speed > self.speed {
            return Err(SimError::invalid(
                "controller.min_speed",
                self.min_speed,
                format!("at most controller.speed = {} m/s", self.speed),
            ));
        }
        Ok(())
    }
}

/// Which model of the robot is simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SimModel {
    /// Rigid-body physics (rapier): chassis, six wheels on motorised revolute joints, contact
    /// and friction with the terrain.
    #[default]
    Physics,
    /// The kinematic unicycle: the commanded speeds are followed exactly, the robot is laid on
    /// the heightfield (no slip, no dynamics). Fast.
    Kinematic,
}

impl std::str::FromStr for SimModel {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "physics" => Ok(SimModel::Physics),
            "kinematic" => Ok(SimModel::Kinematic),
            _ => Err(SimError::invalid(
                "model",
                format!("{s:?}"),
                "\"physics\" or \"kinematic\"",
            )),
        }
    }
}

/// Everything a run needs besides the terrain and the path: the robot, its path follower, the
/// model, the time step and limit, and the run's finer settings. Start from the defaults (or
/// [`SimConfig::new`] for a time step and limit) and change what you need:
///
/// ```
/// use roughplan_sim::{ControllerConfig, Outcome, RobotConfig, SimConfig, SimModel, simulate};
/// use roughplan_terrain::{Heightfield, Interpolation, Robot, SyntheticKind, synthetic};
/// use nalgebra::Point3;
///
/// // The planners' Robot (40 kg here) with the simulation's default dynamics.
/// let robot = Robot { mass: 40.0, ..Default::default() };
/// let config = SimConfig {
///     robot: RobotConfig::from_robot(&robot),
///     controller: ControllerConfig { speed: 0.3, ..Default::default() },
///     ..SimConfig::kinematic(0.01, 60.0)
/// };
/// assert_eq!(config.model, SimModel::Kinematic);
/// assert!(config.validate().is_ok());
/// let field = Heightfield::new(synthetic(SyntheticKind::Flat, [6.0, 6.0], 0.25, 0).unwrap(), Interpolation::Bilinear);
/// let path = [Point3::new(1.0, 1.0, 0.0), Point3::new(5.0, 1.0, 0.0)];
/// assert_eq!(simulate(&field, &path, &config).unwrap().outcome, Outcome::GoalReached);
/// // Every parameter is checked, and the error names it.
/// let thin = Robot { wheel_radius: -0.1, ..Default::default() };
/// let bad = SimConfig { robot: RobotConfig::from_robot(&thin), ..config };
/// assert!(bad.validate().unwrap_err().to_string().contains("robot.wheel_radius = -0.1"));
/// ```
///
/// The physics defaults (dt = 1/120 s, 8 solver iterations of rapier's soft-constraint solver)
/// were checked by convergence on a rough terrain (hills with slopes up to 28°): a 40 m drive
/// with two sharp turns took 104.4 s with a cross-track error of 0.312 m at most and 0.022 m
/// on average; with 4 iterations 104.3 s, 0.305 m and 0.029 m; with dt = 1/240 s and 16
/// iterations 104.6 s, 0.321 m and 0.023 m. 8 rather than 4 iterations because the parked
/// robot's creep falls from 2-5 mm/s to 0.5 mm/s.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The robot (its body, wheels and motors).
    pub robot: RobotConfig,
    /// The path follower that steers it.
    pub controller: ControllerConfig,
    /// Robot model.
    pub model: SimModel,
    /// Time step, seconds (physics step and control period).
    pub dt: f64,
    /// Driving time after which the run ends with [`Outcome::Timeout`](crate::Outcome::Timeout), seconds.
    pub max_time: f64,
    /// Rapier solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// Time the robot is left to settle on the terrain, wheels braked, before driving, seconds
    /// (physics only; not part of the recorded time).
    pub settle_time: f64,
    /// The run ends with [`Outcome::Stuck`](crate::Outcome::Stuck) when, for this long, the
    /// progress along the path has not grown by `stuck_distance` and the heading has not turned
    /// by `stuck_yaw_deg`, seconds.
    pub stuck_time: f64,
    /// Progress (metres of arc length) that resets the stuck timer.
    pub stuck_distance: f64,
    /// A change of heading (degrees) that also resets the stuck timer, so that a robot turning
    /// on the spot at a sharp corner is not taken for stuck.
    pub stuck_yaw_deg: f64,
    /// The run ends with [`Outcome::TippedOver`](crate::Outcome::TippedOver) when the chassis'
    /// roll or pitch exceeds this, degrees.
    pub tip_limit_deg: f64,
    /// A trajectory sample is recorded every this many seconds (at least every step; 0 = every
    /// step). The error statistics use every step regardless.
    pub record_period: f64,
    /// Each grid cell is split into `n × n` collider cells whose node heights are sampled from
    /// the heightfield's interpolant (1 = the grid's own nodes).
    pub terrain_subdivision: usize,
    /// A handle to stop the run (every run of a batch) from another thread: polled every 16
    /// steps; a cancelled run returns [`SimError::Cancelled`](crate::SimError::Cancelled).
    /// `None` by default.
    pub cancel: Option<roughplan_terrain::Cancel>,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            robot: RobotConfig::default(),
            controller: ControllerConfig::default(),
            model: SimModel::Physics,
            dt: 1.0 / 120.0,
            max_time: 300.0,
            solver_iterations: 8,
            settle_time: 1.0,
            stuck_time: 5.0,
            stuck_distance: 0.05,
            stuck_yaw_deg: 10.0,
            tip_limit_deg: 60.0,
            record_period: 0.05,
            terrain_subdivision: 1,
            cancel: None,
        }
    }
}

impl SimConfig {
    /// The defaults (physics model) with the given time step and time limit, seconds.
    pub fn new(dt: f64, max_time: f64) -> Self {
        SimConfig {
            dt,
            max_time,
            ..Default::default()
        }
    }

    /// The defaults with the kinematic model ([`SimModel::Kinematic`]) and the given time step
    /// and time limit, seconds.
    pub fn kinematic(dt: f64, max_time: f64) -> Self {
        SimConfig {
            model: SimModel::Kinematic,
            ..SimConfig::new(dt, max_time)
        }
    }

    /// Checks every parameter: the robot's (names `robot.*`), the controller's
    /// (`controller.*`), then the run's.
    pub fn validate(&self) -> Result<(), SimError> {
        self.robot.validate()?;
        self.controller.validate()?;
        positive("dt", self.dt, "seconds")?;
        if self.dt > 0.1 {
            return Err(SimError::invalid("dt", self.dt, "at most 0.1 seconds"));
        }
        positive("max_time", self.max_time, "seconds")?;
        if self.max_time / self.dt > 1e9 {
            return Err(SimError::invalid(
                "max_time",
                self.max_time,
                format!("at most 1e9 steps of dt = {} s", self.dt),
            ));
        }
        if !(1..=100).contains(&self.solver_iterations) {
            return Err(SimError::invalid(
                "solver_iterations",
                self.solver_iterations,
                "1 to 100",
            ));
        }
        for (name, v) in [
            ("settle_time", self.settle_time),
            ("record_period", self.record_period),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::invalid(
                    name,
                    v,
                    "a finite number of seconds >= 0",
                ));
            }
        }
        positive("stuck_time", self.stuck_time, "seconds")?;
        positive("stuck_distance", self.stuck_distance, "metres")?;
        positive("stuck_yaw_deg", self.stuck_yaw_deg, "degrees")?;
        if !(self.tip_limit_deg.is_finite()
            && self.tip_limit_deg > 0.0
            && self.tip_limit_deg <= 180.0)
        {
            return Err(SimError::invalid(
                "tip_limit_deg",
                self.tip_limit_deg,
                "degrees in (0, 180]",
            ));
        }
        if !(1..=16).contains(&self.terrain_subdivision) {
            return Err(SimError::invalid(
                "terrain_subdivision",
                self.terrain_subdivision,
                "1 to 16",
            ));
        }
        Ok(())
    }
}
