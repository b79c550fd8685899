//! The slope metric.

use nalgebra::Point2;
use roughplan_terrain::{Heightfield, THREE_POINT_DELTA};

use super::Metric;
use crate::PlanError;

/// How [`Slope`] gets the slope angle θ at a point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum SlopeRule {
    /// From the heightfield's analytic normal, `θ = atan ‖∇h‖` (the default: exact for the
    /// interpolant and cheaper).
    #[default]
    Analytic,
    /// The paper's three-point stencil ([`Heightfield::three_point_slope`]) with step `delta`
    /// metres (the paper: [`THREE_POINT_DELTA`] = 1e-3). At the border of the known area, where
    /// the stencil would reach into an unknown cell, the analytic slope is used instead, so the
    /// metric is defined wherever the heightfield is.
    ThreePoint {
        /// Stencil step in metres (> 0).
        delta: f64,
    },
}

/// The paper's slope metric, eq. (6)-(7), in degrees:
/// `S = θ(p1) + θ(p2) + θ(m) + max(θ(p1), θ(p2), θ(m))`, with `m` the midpoint and θ the
/// angle between the terrain's normal and the vertical.
///
/// The cost does not grow with the segment's length (as in the paper): on the grid a diagonal
/// edge costs what an axis edge on the same slope costs, and a plane of angle θ costs 4θ per
/// segment. The max term makes the steepest of the three points count twice, so that steep
/// stretches are avoided.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Slope {
    /// Where θ comes from.
    pub rule: SlopeRule,
}

impl Slope {
    /// The analytic-normal slope (the default).
    pub fn analytic() -> Self {
        Slope {
            rule: SlopeRule::Analytic,
        }
    }

    /// The paper's three-point stencil with Δ = [`THREE_POINT_DELTA`].
    pub fn paper() -> Self {
        Slope {
            rule: SlopeRule::ThreePoint {
                delta: THREE_POINT_DELTA,
            },
        }
    }

    /// The slope angle θ at `p` in degrees, by this metric's rule.
    #[inline]
    pub fn angle_deg(&self, field: &Heightfield, p: Point2<f64>) -> Option<f64> {
        match self.rule {
            SlopeRule::Analytic => field.slope(p).map(f64::to_degrees),
            SlopeRule::ThreePoint { delta } => match field.three_point_slope(p, delta) {
                Some(t) => Some(t.to_degrees()),
                // The stencil reaches into an unknown cell: the point is at the border of the
                // known area, where the analytic normal still exists.
                None => field.slope(p).map(f64::to_degrees),
            },
        }
    }
}

impl Metric for Slope {
    fn name(&self) -> &str {
        "slope"
    }

    /// The bound is the default 0 (no better one is known).
    fn lower_bound_is_symmetric(&self) -> bool {
        true
    }

    #[inline]
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        let ta = self.angle_deg(field, a)?;
        let tm = self.angle_deg(field, nalgebra::center(&a, &b))?;
        let tb = self.angle_deg(field, b)?;
        Some(ta + tm + tb + ta.max(tm).max(tb))
    }

    fn validate(&self) -> Result<(), PlanError> {
        if let SlopeRule::ThreePoint { delta } = self.rule
            && !(delta.is_finite() && delta > 0.0)
        {
            return Err(PlanError::invalid(
                "slope delta",
                delta,
                "a finite stencil step in metres > 0",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::field_of;
    use approx::assert_relative_eq;
    use roughplan_terrain::Interpolation;

    #[test]
    fn plane_costs_four_theta_per_segment() {
        for deg in [0.0f64, 7.0, 25.0, 40.0] {
            let t = deg.to_radians().tan();
            let field = field_of(
                |x, y| t * (0.8 * x - 0.6 * y),
                12,
                0.5,
                [0.0, 0.0],
                Interpolation::Bicubic,
            );
            for (a, b) in [
                (Point2::new(0.3, 0.4), Point2::new(4.1, 5.0)),
                (Point2::new(2.0, 2.0), Point2::new(2.2, 2.0)),
            ] {
                assert_relative_eq!(
                    Slope::analytic().segment_cost(&field, a, b).unwrap(),
                    4.0 * deg,
                    epsilon = 1e-9
                );
                assert_relative_eq!(
                    Slope::paper().segment_cost(&field, a, b).unwrap(),
                    4.0 * deg,
                    epsilon = 1e-5
                );
            }
        }
    }

    #[test]
    fn steepest_point_counts_twice() {
        // A ramp only on x > 2: the end point is steep, the start and midpoint are flat.
        let field = field_of(
            |x, _| {
                if x > 2.0 {
                    0.5 * (x - 2.0) * (x - 2.0)
                } else {
                    0.0
                }
            },
            16,
            0.25,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let (a, b) = (Point2::new(0.5, 1.0), Point2::new(3.0, 1.0));
        let tb = field.slope(b).unwrap().to_degrees();
        let ta = field.slope(a).unwrap().to_degrees();
        let tm = field.slope(Point2::new(1.75, 1.0)).unwrap().to_degrees();
        assert!(tb > 10.0 && ta < 1e-9);
        assert_relative_eq!(
            Slope::default().segment_cost(&field, a, b).unwrap(),
            ta + tm + 2.0 * tb,
            epsilon = 1e-9
        );
    }

    #[test]
    fn invalid_delta_is_rejected() {
        assert!(
            Slope {
                rule: SlopeRule::ThreePoint { delta: 0.0 }
            }
            .validate()
            .is_err()
        );
        assert!(Slope::paper().validate().is_ok());
    }
}
