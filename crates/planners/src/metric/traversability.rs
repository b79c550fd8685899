//! The traversability metric: distance weighted by how close the robot's poses come to its
//! limits.

use nalgebra::{Point2, Point3};
use roughplan_terrain::{Heightfield, Robot, RobotPose};

use super::Metric;
use crate::{Limits, PlanError};

/// Cost per metre that grows with roll, pitch, step, roughness and lost belly clearance,
/// each relative to the robot's limit (in the spirit of ETH's critical-value scores):
///
/// `cost(a → b) = L · (1 + weight · mean risk)`, `L` the planar length, the mean over the
/// robot's poses along the segment at its heading ([`Limits::robot_poses`]), and for a pose
///
/// `risk = (|roll| / R)² + (pitch⁺ / P↑)² + (pitch⁻ / P↓)² + (step / S)² + (roughness / S)² + (lost / (c₀ − C))²`
///
/// with R, P↑, P↓, S, C the robot's `max_roll_deg`, `max_pitch_up_deg`,
/// `max_pitch_down_deg`, `max_step` and `min_clearance`, pitch⁺ / pitch⁻ the nose-up /
/// nose-down part of the pitch, `lost = max(0, c₀ − clearance)` with `c₀` the ground
/// clearance (the last term is left out when C = c₀). A pose at its limits in one respect has
/// risk 1: with the default weight 4 a metre there costs 5 metres of flat ground. The limits
/// themselves are not enforced here (that is `Limits { robot, .. }`'s job); a pose with
/// unknown terrain under its footprint makes the segment undefined (`None`).
///
/// The cost is at least the planar length, so the planar distance is an admissible,
/// consistent lower bound and the planar rate is 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Traversability {
    /// The robot (geometry and the limits the risks are relative to).
    pub robot: Robot,
    /// Weight of the mean risk (≥ 0).
    pub weight: f64,
}

impl Default for Traversability {
    fn default() -> Self {
        Traversability {
            robot: Robot::default(),
            weight: 4.0,
        }
    }
}

impl Traversability {
    /// The metric for `robot` with the default weight.
    pub fn new(robot: Robot) -> Self {
        Traversability {
            robot,
            ..Default::default()
        }
    }

    /// The risk of one pose (see [`Traversability`]).
    pub fn risk(&self, pose: &RobotPose) -> f64 {
        let r = &self.robot;
        let sq = |v: f64, limit: f64| (v / limit) * (v / limit);
        let mut risk = sq(pose.roll_deg.abs(), r.max_roll_deg)
            + sq(pose.pitch_deg.max(0.0), r.max_pitch_up_deg)
            + sq((-pose.pitch_deg).max(0.0), r.max_pitch_down_deg)
            + sq(pose.step, r.max_step)
            + sq(pose.roughness, r.max_step);
        let room = r.ground_clearance - r.min_clearance;
        if room > 0.0 {
            risk += sq((r.ground_clearance - pose.clearance).max(0.0), room);
        }
        risk
    }
}

impl Metric for Traversability {
    fn name(&self) -> &str {
        "traversability"
    }

    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        let length = (b - a).norm();
        let mut total = 0.0;
        let mut count = 0usize;
        let robot = self.robot.prepare();
        // The poses of a segment share its heading, so one frame of sample offsets serves all.
        let mut frame = None;
        for (p, yaw) in Limits::robot_poses(&robot, a, b) {
            let frame = frame.get_or_insert_with(|| robot.pose_frame(field, yaw));
            let pose = robot.pose_unchecked_in(field, p, frame).ok()?;
            total += self.risk(&pose);
            count += 1;
        }
        Some(length * (1.0 + self.weight * total / count.max(1) as f64))
    }

    #[inline]
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        (b.xy() - a.xy()).norm()
    }

    fn lower_bound_is_symmetric(&self) -> bool {
        true
    }

    fn planar_rate(&self) -> f64 {
        1.0
    }

    fn validate(&self) -> Result<(), PlanError> {
        self.robot.validate().map_err(PlanError::from)?;
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return Err(PlanError::invalid(
                "traversability weight",
                self.weight,
                "a finite number >= 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::field_of;
    use roughplan_terrain::Interpolation;

    #[test]
    fn flat_costs_the_distance_and_slopes_cost_by_the_formula() {
        let flat = field_of(|_, _| 0.0, 40, 0.1, [0.0, 0.0], Interpolation::Bicubic);
        let m = Traversability::default();
        let (a, b) = (Point2::new(1.0, 1.0), Point2::new(2.5, 2.0));
        let c = m.segment_cost(&flat, a, b).unwrap();
        assert!((c - (b - a).norm()).abs() < 1e-12, "{c}");
        // Up a 15-degree incline: pitch 15 = half the 30-degree default, risk 1/4.
        let t = 15f64.to_radians().tan();
        let incline = field_of(|x, _| t * x, 40, 0.1, [0.0, 0.0], Interpolation::Bicubic);
        let (a, b) = (Point2::new(1.0, 2.0), Point2::new(3.0, 2.0));
        let r = Robot::default();
        let risk = (15.0f64 / r.max_pitch_up_deg).powi(2);
        let up = m.segment_cost(&incline, a, b).unwrap();
        // (the sampled wheel patch loses a few tenths of a millimetre of clearance on a slope)
        assert!((up - 2.0 * (1.0 + 4.0 * risk)).abs() < 1e-4, "{up}");
        // Down: relative to the pitch-down limit.
        let down = m.segment_cost(&incline, b, a).unwrap();
        let risk = (15.0f64 / r.max_pitch_down_deg).powi(2);
        assert!((down - 2.0 * (1.0 + 4.0 * risk)).abs() < 1e-4, "{down}");
        // Near the border the footprint leaves the terrain: undefined.
        assert_eq!(m.segment_cost(&incline, Point2::new(0.1, 2.0), a), None);
        assert!(Traversability { weight: -1.0, ..m }.validate().is_err());
    }
}
