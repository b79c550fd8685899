//! The ground robot as the planners and the simulation see it: its geometry and its limits.
//!
//! [`Robot`] describes a rigid six-wheeled skid-steer robot (three wheels a side, no
//! suspension) and what it can drive: the largest roll, the largest pitch uphill and
//! downhill, the largest step between neighbouring wheels and the smallest belly clearance.
//! [`Robot::pose`] places it on a heightfield (see [`RobotPose`] for the model).
//!
//! ```
//! use nalgebra::Point2;
//! use roughplan_terrain::{Heightfield, Interpolation, Robot, SyntheticKind, synthetic};
//!
//! let grid = synthetic(SyntheticKind::Incline { angle_deg: 20.0 }, [10.0, 10.0], 0.1, 0).unwrap();
//! let field = Heightfield::new(grid, Interpolation::Bicubic);
//! let robot = Robot::default();
//! // Heading up the incline (+x): 20 degrees nose up, no roll.
//! let up = robot.pose(&field, Point2::new(5.0, 5.0), 0.0).unwrap();
//! assert!((up.pitch_deg - 20.0).abs() < 1e-6 && up.roll_deg.abs() < 1e-6);
//! assert_eq!(robot.violation(&up), None);
//! // Across it: 20 degrees of roll.
//! let across = robot.pose(&field, Point2::new(5.0, 5.0), std::f64::consts::FRAC_PI_2).unwrap();
//! assert!((across.roll_deg.abs() - 20.0).abs() < 1e-6);
//! ```

mod certify;
mod node_poses;
mod plane;
mod pose;

pub(crate) use certify::CertificateCache;
pub use certify::{PoseBounds, RobotCertificate};

pub use pose::{PoseFrame, PreparedRobot, RobotPose, WHEEL_COUNT};

use crate::TerrainError;

/// A rigid six-wheeled skid-steer robot: a box chassis, three wheels a side, no suspension, and
/// the limits of what it can drive.
///
/// The defaults are the EspeleoRobô's proportions, the inspection robot the paper plans for
/// (the same numbers the simulation's robot has): a 0.55 m × 0.35 m × 0.12 m chassis, 30 kg,
/// wheels of radius 0.15 m and width 0.07 m on a 0.54 m wheelbase and a 0.44 m track, 0.08 m
/// of ground clearance. The default limits are the ones the calibration experiment chose on
/// its training half: random straight drives and pieces of paths planned under the limits
/// chosen so far, driven in the simulation (the repository's `docs/traversability.md` has the
/// procedure and the held-out figures).
///
/// Frame of the chassis: x forward, y to the left, z up. The wheels' axles are parallel to y
/// at x = −wheelbase/2, 0 and +wheelbase/2 and y = ±track_width/2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// Chassis length along x, metres.
    pub chassis_length: f64,
    /// Chassis width along y, metres.
    pub chassis_width: f64,
    /// Chassis height along z, metres.
    pub chassis_height: f64,
    /// Total mass, kg.
    pub mass: f64,
    /// Wheel radius, metres.
    pub wheel_radius: f64,
    /// Wheel width, metres.
    pub wheel_width: f64,
    /// Distance between the front and the rear axle, metres (the middle axle is halfway).
    pub wheelbase: f64,
    /// Distance between the centre planes of the left and the right wheels, metres.
    pub track_width: f64,
    /// Gap between the bottom of the chassis and flat ground, metres.
    pub ground_clearance: f64,
    /// Largest roll (either side) the robot may drive at, degrees in (0, 90].
    pub max_roll_deg: f64,
    /// Largest pitch nose up (driving uphill), degrees in (0, 90].
    pub max_pitch_up_deg: f64,
    /// Largest pitch nose down (driving downhill), degrees in (0, 90].
    pub max_pitch_down_deg: f64,
    /// Largest step between neighbouring wheels of a side, metres > 0 (see [`RobotPose::step`]).
    pub max_step: f64,
    /// Smallest belly clearance, metres, from 0 up to `ground_clearance` (see
    /// [`RobotPose::clearance`]).
    pub min_clearance: f64,
}

impl Default for Robot {
    fn default() -> Self {
        Robot {
            chassis_length: 0.55,
            chassis_width: 0.35,
            chassis_height: 0.12,
            mass: 30.0,
            wheel_radius: 0.15,
            wheel_width: 0.07,
            wheelbase: 0.54,
            track_width: 0.44,
            ground_clearance: 0.08,
            max_roll_deg: 30.0,
            max_pitch_up_deg: 32.5,
            max_pitch_down_deg: 50.0,
            max_step: 0.19,
            min_clearance: 0.02,
        }
    }
}

/// Which limit of a [`Robot`] a pose breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum RobotLimit {
    /// [`Robot::max_roll_deg`].
    Roll,
    /// [`Robot::max_pitch_up_deg`].
    PitchUp,
    /// [`Robot::max_pitch_down_deg`].
    PitchDown,
    /// [`Robot::max_step`].
    Step,
    /// [`Robot::min_clearance`].
    Clearance,
}

impl RobotLimit {
    /// Every limit, in the order [`Robot::violation`] checks them.
    pub const ALL: [RobotLimit; 5] = [
        RobotLimit::Roll,
        RobotLimit::PitchUp,
        RobotLimit::PitchDown,
        RobotLimit::Step,
        RobotLimit::Clearance,
    ];

    /// The limit's field name: `max_roll_deg`, `max_pitch_up_deg`, `max_pitch_down_deg`,
    /// `max_step` or `min_clearance`.
    pub fn name(&self) -> &'static str {
        match self {
            RobotLimit::Roll => "max_roll_deg",
            RobotLimit::PitchUp => "max_pitch_up_deg",
            RobotLimit::PitchDown => "max_pitch_down_deg",
            RobotLimit::Step => "max_step",
            RobotLimit::Clearance => "min_clearance",
        }
    }

    /// The unit of the limit's values, `"degrees"` or `"m"`.
    pub fn unit(&self) -> &'static str {
        match self {
            RobotLimit::Roll | RobotLimit::PitchUp | RobotLimit::PitchDown => "degrees",
            RobotLimit::Step | RobotLimit::Clearance => "m",
        }
    }
}

impl std::fmt::Display for RobotLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A pose that breaks one of a robot's limits: which, the pose's value and the limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotViolation {
    /// The limit broken.
    pub limit: RobotLimit,
    /// The pose's value: |roll|, pitch up, pitch down (positive, degrees), step or clearance
    /// (metres).
    pub value: f64,
    /// The limit's value.
    pub bound: f64,
}

impl RobotViolation {
    /// By how much the limit is broken, in its unit (always > 0).
    pub fn excess(&self) -> f64 {
        match self.limit {
            RobotLimit::Clearance => self.bound - self.value,
            _ => self.value - self.bound,
        }
    }

    /// [`RobotViolation::excess`] relative to the limit's value (for comparing violations of
    /// different limits).
    pub fn relative_excess(&self) -> f64 {
        match self.limit {
            RobotLimit::Clearance => self.excess() / self.bound.max(1e-3),
            _ => self.excess() / self.bound,
        }
    }
}

impl std::fmt::Display for RobotViolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let unit = self.limit.unit();
        let what = match self.limit {
            RobotLimit::Roll => "roll",
            RobotLimit::PitchUp => "pitch uphill",
            RobotLimit::PitchDown => "pitch downhill",
            RobotLimit::Step => "step between wheels",
            RobotLimit::Clearance => "belly clearance",
        };
        let side = if self.limit == RobotLimit::Clearance {
            "below"
        } else {
            "beyond"
        };
        write!(
            f,
            "{what} of {:.3} {unit}, {side} {} = {} {unit} by {:.3} {unit}",
            self.value,
            self.limit.name(),
            self.bound,
            self.excess()
        )
    }
}

fn positive(name: &'static str, v: f64) -> Result<(), TerrainError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(TerrainError::invalid(
            name,
            v,
            "a finite number of metres (or kg) > 0",
        ))
    }
}

fn angle(name: &'static str, v: f64) -> Result<(), TerrainError> {
    if v.is_finite() && v > 0.0 && v <= 90.0 {
        Ok(())
    } else {
        Err(TerrainError::invalid(
            name,
            v,
            "an angle in degrees in (0, 90]",
        ))
    }
}

impl Robot {
    /// The EspeleoRobô with the given limits in place of the defaults.
    pub fn with_limits(
        max_roll_deg: f64,
        max_pitch_up_deg: f64,
        max_pitch_down_deg: f64,
        max_step: f64,
        min_clearance: f64,
    ) -> Result<Self, TerrainError> {
        let r = Robot {
            max_roll_deg,
            max_pitch_up_deg,
            max_pitch_down_deg,
            max_step,
            min_clearance,
            ..Robot::default()
        };
        r.validate()?;
        Ok(r)
    }

    /// Checks every field: dimensions and mass finite and > 0, the track wider than a wheel,
    /// angles in (0, 90] degrees, the step limit > 0, the clearance limit from 0 to the ground
    /// clearance. The error names the field and its value.
    pub fn validate(&self) -> Result<(), TerrainError> {
        positive("chassis_length", self.chassis_length)?;
        positive("chassis_width", self.chassis_width)?;
        positive("chassis_height", self.chassis_height)?;
        positive("mass", self.mass)?;
        positive("wheel_radius", self.wheel_radius)?;
        positive("wheel_width", self.wheel_width)?;
        positive("wheelbase", self.wheelbase)?;
        positive("track_width", self.track_width)?;
        positive("ground_clearance", self.ground_clearance)?;
        if self.track_width <= self.wheel_width {
            return Err(TerrainError::invalid(
                "track_width",
                self.track_width,
                format!(
                    "more than the wheel width {} m (the wheels of both sides would overlap)",
                    self.wheel_width
                ),
            ));
        }
        angle("max_roll_deg", self.max_roll_deg)?;
        angle("max_pitch_up_deg", self.max_pitch_up_deg)?;
        angle("max_pitch_down_deg", self.max_pitch_down_deg)?;
        positive("max_step", self.max_step)?;
        if !(self.min_clearance.is_finite()
            && self.min_clearance >= 0.0
            && self.min_clearance <= self.ground_clearance)
        {
            return Err(TerrainError::invalid(
                "min_clearance",
                self.min_clearance,
                format!(
                    "metres from 0 to the ground clearance {} m",
                    self.ground_clearance
                ),
            ));
        }
        Ok(())
    }

    /// Overall length of the footprint along x, metres: the chassis or the wheels' extent
    /// (wheelbase plus a wheel diameter), whichever is longer.
    pub fn footprint_length(&self) -> f64 {
        self.chassis_length
            .max(self.wheelbase + 2.0 * self.wheel_radius)
    }

    /// Overall width of the footprint along y, metres.
    pub fn footprint_width(&self) -> f64 {
        self.chassis_width.max(self.track_width + self.wheel_width)
    }

    /// Largest spacing of the poses checked along a segment: a quarter of the footprint's
    /// length.
    pub fn pose_spacing(&self) -> f64 {
        0.25 * self.footprint_length()
    }

    /// Radius of the circle around the centre that holds the whole footprint at any heading.
    pub fn footprint_radius(&self) -> f64 {
        0.5 * self.footprint_length().hypot(self.footprint_width())
    }

    /// Wheel-centre positions `[x, y]` in the chassis frame: left front, left middle, left
    /// rear, right front, right middle, right rear.
    pub fn wheel_xy(&self) -> [[f64; 2]; WHEEL_COUNT] {
        let (hx, hy) = (0.5 * self.wheelbase, 0.5 * self.track_width);
        [
            [hx, hy],
            [0.0, hy],
            [-hx, hy],
            [hx, -hy],
            [0.0, -hy],
            [-hx, -hy],
        ]
    }

    /// The first limit (in the order of [`RobotLimit::ALL`]) that `pose` breaks, if any.
    /// Pitch is judged in the direction the pose heads: nose up against
    /// `max_pitch_up_deg`, nose down against `max_pitch_down_deg`.
    pub fn violation(&self, pose: &RobotPose) -> Option<RobotViolation> {
        self.bounds_violation(&PoseBounds::of(pose))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_fields_are_named_with_their_value() {
        let cases: Vec<(Robot, &str)> = vec![
            (
                Robot {
                    wheel_radius: 0.0,
                    ..Robot::default()
                },
                "invalid wheel_radius = 0",
            ),
            (
                Robot {
                    chassis_length: f64::NAN,
                    ..Robot::default()
                },
                "invalid chassis_length = NaN",
            ),
            (
                Robot {
                    max_roll_deg: 95.0,
                    ..Robot::default()
                },
                "invalid max_roll_deg = 95",
            ),
            (
                Robot {
                    max_pitch_down_deg: -1.0,
                    ..Robot::default()
                },
                "invalid max_pitch_down_deg = -1",
            ),
            (
                Robot {
                    max_step: 0.0,
                    ..Robot::default()
                },
                "invalid max_step = 0",
            ),
            (
                Robot {
                    min_clearance: 0.2,
                    ..Robot::default()
                },
                "invalid min_clearance = 0.2",
            ),
            (
                Robot {
                    track_width: 0.05,
                    ..Robot::default()
                },
                "invalid track_width = 0.05",
            ),
        ];
        for (robot, start) in cases {
            let err = robot.validate().unwrap_err().to_string();
            assert!(err.starts_with(start), "{err}");
        }
        assert_eq!(Robot::default().validate(), Ok(()));
    }

    #[test]
    fn footprint_of_the_default_robot() {
        let r = Robot::default();
        assert!((r.footprint_length() - 0.84).abs() < 1e-12);
        assert!((r.footprint_width() - 0.51).abs() < 1e-12);
        assert!((r.pose_spacing() - 0.21).abs() < 1e-12);
    }

    #[test]
    fn violation_display_says_which_limit_and_by_how_much() {
        let v = RobotViolation {
            limit: RobotLimit::PitchUp,
            value: 34.5,
            bound: 30.0,
        };
        assert_eq!(
            v.to_string(),
            "pitch uphill of 34.500 degrees, beyond max_pitch_up_deg = 30 degrees by 4.500 degrees"
        );
        let c = RobotViolation {
            limit: RobotLimit::Clearance,
            value: 0.01,
            bound: 0.02,
        };
        assert!((c.excess() - 0.01).abs() < 1e-12);
        assert!(c.to_string().contains("below min_clearance"));
    }
}
