//! The energy metric (the paper's future work).

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use super::{Metric, lerp, pieces};
use crate::PlanError;

/// Mechanical energy to drive a segment, in joules: work against gravity on climbs plus
/// rolling resistance,
///
/// `E = m·g·Σ max(h(p_{i+1}) − h(p_i), 0) + m·g·C_rr·L_planar`,
///
/// the sum running over the `ceil(L_planar / resolution)` equal sub-steps of the segment (so
/// that a bump between the ends is paid for). Rolling resistance on a slope of angle θ is
/// `m·g·C_rr·cos θ` per metre of 3D length, i.e. `m·g·C_rr` per planar metre. Descents give
/// nothing back (no regenerative braking: the motors brake).
///
/// Defaults model the EspeleoRobô: `mass_kg = 30` (the paper's robot, about 30 kg),
/// `gravity = 9.81`, `rolling_resistance = 0.1`. The rolling coefficient is an assumption:
/// rubber wheels on firm soil or dirt are usually quoted at 0.05-0.15 in the off-road vehicle
/// literature (e.g. Wong, *Theory of Ground Vehicles*); skid-steer turning losses are ignored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// Robot mass, kg (> 0).
    pub mass_kg: f64,
    /// Gravitational acceleration, m/s² (> 0).
    pub gravity: f64,
    /// Rolling-resistance coefficient C_rr (≥ 0), dimensionless.
    pub rolling_resistance: f64,
}

impl Default for Energy {
    fn default() -> Self {
        Energy {
            mass_kg: 30.0,
            gravity: 9.81,
            rolling_resistance: 0.1,
        }
    }
}

impl Energy {
    /// A validated energy metric.
    pub fn new(mass_kg: f64, gravity: f64, rolling_resistance: f64) -> Result<Self, PlanError> {
        let e = Energy {
            mass_kg,
            gravity,
            rolling_resistance,
        };
        e.validate()?;
        Ok(e)
    }

    /// The weight `m·g`, newtons.
    #[inline]
    pub fn weight(&self) -> f64 {
        self.mass_kg * self.gravity
    }
}

impl Metric for Energy {
    fn name(&self) -> &str {
        "energy"
    }

    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        let len = (b - a).norm();
        let n = pieces(len, field.resolution());
        let mut prev = field.height(a)?;
        let mut climb = 0.0;
        for i in 1..=n {
            let h = field.height(lerp(a, b, i, n))?;
            climb += (h - prev).max(0.0);
            prev = h;
        }
        Some(self.weight() * (climb + self.rolling_resistance * len))
    }

    /// `m·g·(max(Δz, 0) + C_rr · planar distance)`. Admissible for any chain of segments: the
    /// sub-steps of all segments share their end points, so their climbs sum to at least the
    /// net climb `Δz` (a telescoping sum of `max(Δh_i, 0) ≥ Δh_i`) and to at least 0, and the
    /// planar lengths sum to at least the planar distance. The same two inequalities make the
    /// bound consistent.
    #[inline]
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        let planar = ((b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y)).sqrt();
        self.weight() * ((b.z - a.z).max(0.0) + self.rolling_resistance * planar)
    }

    /// The same expression, with the planar distance the square root of `planar_sq`.
    #[inline]
    fn lower_bound_planar_sq(&self, a: Point3<f64>, b: Point3<f64>, planar_sq: f64) -> f64 {
        let planar = planar_sq.sqrt();
        self.weight() * ((b.z - a.z).max(0.0) + self.rolling_resistance * planar)
    }

    /// `m·g·(max(Δz, 0) + C_rr · octile(Δx, Δy))`: the argument of
    /// [`Energy::lower_bound`] with the planar distance replaced by the octile distance, which
    /// a grid path's planar length cannot beat (each edge's planar length is its octile
    /// length, and the octile distance is a norm). Consistent by the same two inequalities,
    /// per edge. Not a bound for any-angle paths.
    #[inline]
    fn grid_lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        let planar = super::octile(b.x - a.x, b.y - a.y);
        self.weight() * ((b.z - a.z).max(0.0) + self.rolling_resistance * planar)
    }

    fn planar_rate(&self) -> f64 {
        self.weight() * self.rolling_resistance
    }

    #[inline]
    fn grid_edge_cost(
        &self,
        field: &Heightfield,
        a: (usize, usize),
        b: (usize, usize),
    ) -> Option<f64> {
        let g = field.grid();
        let ha = g.height_at_node(a.0, a.1)?;
        let hb = g.height_at_node(b.0, b.1)?;
        let r = g.resolution();
        let climb = if a.0 == b.0 || a.1 == b.1 {
            // An axis edge is one sub-step.
            (hb - ha).max(0.0)
        } else {
            // A diagonal is two: through the cell's centre.
            let pa = g.node_position(a.0, a.1);
            let pb = g.node_position(b.0, b.1);
            let (pa, pb) = (Point2::new(pa[0], pa[1]), Point2::new(pb[0], pb[1]));
            let hm = field.height(pa + (pb - pa) * 0.5)?;
            (hm - ha).max(0.0) + (hb - hm).max(0.0)
        };
        let len = if a.0 == b.0 || a.1 == b.1 {
            r
        } else {
            r * std::f64::consts::SQRT_2
        };
        Some(self.weight() * (climb + self.rolling_resistance * len))
    }

    fn validate(&self) -> Result<(), PlanError> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(PlanError::invalid(
                "mass_kg",
                self.mass_kg,
                "a finite mass in kg > 0",
            ));
        }
        if !(self.gravity.is_finite() && self.gravity > 0.0) {
            return Err(PlanError::invalid(
                "gravity",
                self.gravity,
                "a finite acceleration in m/s^2 > 0",
            ));
        }
        if !(self.rolling_resistance.is_finite() && self.rolling_resistance >= 0.0) {
            return Err(PlanError::invalid(
                "rolling_resistance",
                self.rolling_resistance,
                "a finite coefficient >= 0",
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
    fn uphill_pays_climb_and_rolling_downhill_only_rolling() {
        let t = 0.3;
        let field = field_of(|x, _| t * x, 12, 0.5, [0.0, 0.0], Interpolation::Bicubic);
        let e = Energy::default();
        let (a, b) = (Point2::new(0.5, 1.0), Point2::new(4.5, 4.0));
        let (mg, len) = (30.0 * 9.81, 5.0);
        assert_relative_eq!(
            e.segment_cost(&field, a, b).unwrap(),
            mg * t * 4.0 + mg * 0.1 * len,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            e.segment_cost(&field, b, a).unwrap(),
            mg * 0.1 * len,
            max_relative = 1e-12
        );
    }

    #[test]
    fn a_bump_between_the_ends_is_paid_for() {
        let field = field_of(
            |x, _| (-(x - 2.0) * (x - 2.0) * 4.0).exp(),
            41,
            0.1,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let e = Energy {
            rolling_resistance: 0.0,
            ..Energy::default()
        };
        let c = e
            .segment_cost(&field, Point2::new(0.5, 1.0), Point2::new(3.5, 1.0))
            .unwrap();
        assert!(c > 0.95 * e.weight(), "{c}");
    }

    #[test]
    fn grid_edges_equal_segment_costs() {
        let field = field_of(bumpy, 9, 0.3, [0.0, 0.0], Interpolation::Bicubic);
        let g = field.grid();
        let e = Energy::default();
        for (a, b) in [
            ((2, 3), (3, 3)),
            ((2, 3), (3, 4)),
            ((4, 4), (3, 5)),
            ((5, 5), (4, 4)),
            ((0, 1), (0, 0)),
        ] {
            let pa = g.node_position(a.0, a.1);
            let pb = g.node_position(b.0, b.1);
            let s = e
                .segment_cost(&field, Point2::new(pa[0], pa[1]), Point2::new(pb[0], pb[1]))
                .unwrap();
            assert_relative_eq!(
                e.grid_edge_cost(&field, a, b).unwrap(),
                s,
                max_relative = 1e-12
            );
        }
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(matches!(
            Energy::new(0.0, 9.81, 0.1),
            Err(PlanError::InvalidParameter {
                name: "mass_kg",
                ..
            })
        ));
        assert!(matches!(
            Energy::new(30.0, f64::NAN, 0.1),
            Err(PlanError::InvalidParameter {
                name: "gravity",
                ..
            })
        ));
        assert!(matches!(
            Energy::new(30.0, 9.81, -0.1),
            Err(PlanError::InvalidParameter {
                name: "rolling_resistance",
                ..
            })
        ));
        assert!(Energy::new(30.0, 9.81, 0.0).is_ok());
    }
}
