//! The height-variation metric.

use nalgebra::Point2;
use roughplan_terrain::Heightfield;

use super::{Metric, lerp, pieces};
use crate::PlanError;

/// The smallest sub-sampling step [`HeightRule::Subsampled`] accepts, metres: a smaller one
/// would make a long segment cost millions of samples.
pub const MIN_STEP: f64 = 1e-3;

/// How [`HeightVariation`] approximates the line integral of ‖∇h‖ along a segment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum HeightRule {
    /// The paper's rule, eq. (5): planar length × mean of ‖∇h‖ at the two ends and the
    /// midpoint. Exact on a plane; blind to relief between the three points, so long segments
    /// (RRT*'s) can jump over a bump for free.
    #[default]
    ThreePoint,
    /// The same rule applied on `ceil(length / step)` equal pieces of the segment (a composite
    /// rule), so that no relief wider than about `step` is skipped. `None` uses the
    /// heightfield's resolution. On a grid edge no longer than the step it equals
    /// [`HeightRule::ThreePoint`].
    Subsampled {
        /// Length of the pieces in metres (> 0); `None` for the grid resolution.
        step: Option<f64>,
    },
}

/// The paper's height-variation metric, eq. (3)-(5): the line integral of ‖∇h‖ along the
/// segment, in metres.
///
/// **Planar length, not 3D length.** The integral is taken over the planar segment, `ds` being
/// the planar arc length, so `H = L_planar · mean ‖∇h‖`. On a straight climb of a plane this is
/// exactly the height gained, `|Δh|`, which is what the paper's column "total height (m)" means.
/// The authors' Matlab code multiplies by the 3D length instead, which overweights steep
/// stretches by a further `1/cos θ` and has no such reading; the two agree on flat ground.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeightVariation {
    /// The integration rule.
    pub rule: HeightRule,
}

impl HeightVariation {
    /// The paper's three-point rule.
    pub fn three_point() -> Self {
        HeightVariation {
            rule: HeightRule::ThreePoint,
        }
    }

    /// The composite rule with pieces of about `step` metres (`None`: the grid resolution).
    pub fn subsampled(step: Option<f64>) -> Self {
        HeightVariation {
            rule: HeightRule::Subsampled { step },
        }
    }
}

#[inline]
fn grad_norm(field: &Heightfield, p: Point2<f64>) -> Option<f64> {
    field.sample(p).map(|s| s.gradient.norm())
}

impl Metric for HeightVariation {
    fn name(&self) -> &str {
        "height"
    }

    /// The bound is the default 0 (no better one is known).
    fn lower_bound_is_symmetric(&self) -> bool {
        true
    }

    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        let len = (b - a).norm();
        match self.rule {
            HeightRule::ThreePoint => {
                let ga = grad_norm(field, a)?;
                let gm = grad_norm(field, nalgebra::center(&a, &b))?;
                let gb = grad_norm(field, b)?;
                Some(len * (ga + gm + gb) / 3.0)
            }
            HeightRule::Subsampled { step } => {
                let n = pieces(len, step.unwrap_or(field.resolution()));
                let mut prev = grad_norm(field, a)?;
                let mut sum = 0.0;
                for i in 0..n {
                    let mid = a + (b - a) * ((i as f64 + 0.5) / n as f64);
                    let next = grad_norm(field, lerp(a, b, i + 1, n))?;
                    sum += prev + grad_norm(field, mid)? + next;
                    prev = next;
                }
                Some(len / n as f64 * sum / 3.0)
            }
        }
    }

    fn validate(&self) -> Result<(), PlanError> {
        if let HeightRule::Subsampled { step: Some(s) } = self.rule
            && !(s.is_finite() && s >= MIN_STEP)
        {
            return Err(PlanError::invalid(
                "height step",
                s,
                format!(
                    "a finite number of metres >= {MIN_STEP} (or None for the grid resolution)"
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::{bumpy, field_of};
    use approx::assert_relative_eq;
    use roughplan_terrain::Interpolation;

    #[test]
    fn incline_costs_slope_times_planar_length() {
        let t = 0.4f64;
        // Plane rising along (0.6, 0.8) with gradient norm t.
        let field = field_of(
            |x, y| t * (0.6 * x + 0.8 * y),
            15,
            0.4,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let (a, b) = (Point2::new(0.5, 0.9), Point2::new(4.7, 3.1));
        let len = (b - a).norm();
        for m in [
            HeightVariation::three_point(),
            HeightVariation::subsampled(None),
            HeightVariation::subsampled(Some(0.07)),
        ] {
            assert_relative_eq!(
                m.segment_cost(&field, a, b).unwrap(),
                t * len,
                max_relative = 1e-10
            );
        }
        // Straight uphill, the cost is the height gained.
        let (a, b) = (
            Point2::new(1.0, 1.0),
            Point2::new(1.0 + 0.6 * 3.0, 1.0 + 0.8 * 3.0),
        );
        let dh = field.height(b).unwrap() - field.height(a).unwrap();
        assert_relative_eq!(
            HeightVariation::default()
                .segment_cost(&field, a, b)
                .unwrap(),
            dh,
            max_relative = 1e-10
        );
    }

    #[test]
    fn subsampled_converges_to_the_line_integral_and_matches_three_point_on_short_edges() {
        let field = field_of(bumpy, 41, 0.1, [0.0, 0.0], Interpolation::Bicubic);
        let (a, b) = (Point2::new(0.2, 0.3), Point2::new(3.7, 2.9));
        let fine = HeightVariation::subsampled(Some(1e-3))
            .segment_cost(&field, a, b)
            .unwrap();
        let coarse = HeightVariation::subsampled(Some(0.1))
            .segment_cost(&field, a, b)
            .unwrap();
        let paper = HeightVariation::three_point()
            .segment_cost(&field, a, b)
            .unwrap();
        assert!(
            (coarse - fine).abs() < (paper - fine).abs(),
            "coarse {coarse} paper {paper} fine {fine}"
        );
        assert_relative_eq!(coarse, fine, max_relative = 1e-3);
        // Axis grid edge = one piece: identical to the three-point rule.
        let g = field.grid();
        let p = |ix, iy| {
            let q = g.node_position(ix, iy);
            Point2::new(q[0], q[1])
        };
        let s = HeightVariation::subsampled(None)
            .segment_cost(&field, p(3, 4), p(4, 4))
            .unwrap();
        let t = HeightVariation::three_point()
            .segment_cost(&field, p(3, 4), p(4, 4))
            .unwrap();
        assert_relative_eq!(s, t, max_relative = 1e-14);
    }

    #[test]
    fn invalid_step_is_rejected() {
        for s in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                HeightVariation::subsampled(Some(s)).validate(),
                Err(PlanError::InvalidParameter {
                    name: "height step",
                    ..
                })
            ));
        }
        assert!(HeightVariation::subsampled(None).validate().is_ok());
    }
}
