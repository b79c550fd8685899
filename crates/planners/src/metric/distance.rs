//! The distance metric.

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use super::Metric;

/// The paper's distance metric, eq. (1)-(2): the 3D length `√(Δx² + Δy² + Δh²)` of the chord
/// between the segment's end points on the terrain.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Distance;

impl Metric for Distance {
    fn name(&self) -> &str {
        "distance"
    }

    #[inline]
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        let ha = field.height(a)?;
        let hb = field.height(b)?;
        Some(((b - a).norm_squared() + (hb - ha) * (hb - ha)).sqrt())
    }

    /// The chord from the given heights (the same expression as `segment_cost`, so the same
    /// bits), without evaluating the heightfield.
    #[inline]
    fn segment_cost_on_terrain(
        &self,
        _field: &Heightfield,
        a: Point3<f64>,
        b: Point3<f64>,
    ) -> Option<f64> {
        let dz = b.z - a.z;
        Some(((b.xy() - a.xy()).norm_squared() + dz * dz).sqrt())
    }

    /// The 3D straight line: a chain of chords between terrain points is at least as long as
    /// the straight line between its ends (triangle inequality), and the same inequality
    /// makes the bound consistent.
    #[inline]
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        (b - a).norm()
    }

    /// `(b - a).norm()` is `√((dx² + dy²) + dz²)`, summed in that order, and the square of a
    /// difference does not depend on its sign.
    #[inline]
    fn lower_bound_planar_sq(&self, a: Point3<f64>, b: Point3<f64>, planar_sq: f64) -> f64 {
        let dz = b.z - a.z;
        (planar_sq + dz * dz).sqrt()
    }

    /// `√(octile(Δx, Δy)² + Δz²)`. It is a norm of the displacement (the Euclidean norm of
    /// the pair of norms (octile, |Δz|)), so it obeys the triangle inequality, and on a grid
    /// edge it equals the edge's cost (the octile length of an edge is its planar length).
    /// Summed over the edges of a grid path, the triangle inequality makes it a lower bound
    /// of the path's cost, and the same inequality for one edge makes it consistent. Not a
    /// bound for any-angle paths (a straight segment at 22.5° is shorter than its octile
    /// length).
    #[inline]
    fn grid_lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        let o = super::octile(b.x - a.x, b.y - a.y);
        let dz = b.z - a.z;
        (o * o + dz * dz).sqrt()
    }

    /// `a - b` is exactly `-(b - a)` in floating point, so the norms are the same bits.
    fn lower_bound_is_symmetric(&self) -> bool {
        true
    }

    fn planar_rate(&self) -> f64 {
        1.0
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
        let dx = (b.0 as isize - a.0 as isize) as f64 * r;
        let dy = (b.1 as isize - a.1 as isize) as f64 * r;
        Some((dx * dx + dy * dy + (hb - ha) * (hb - ha)).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::{bumpy, field_of};
    use approx::assert_relative_eq;
    use roughplan_terrain::Interpolation;

    #[test]
    fn distance_on_an_incline_is_the_exact_3d_length() {
        let t = 0.35f64;
        let field = field_of(
            |x, y| t * x + 0.2 * y,
            12,
            0.5,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let (a, b) = (Point2::new(0.7, 1.1), Point2::new(4.3, 3.9));
        let (dx, dy) = (3.6, 2.8);
        let dz: f64 = t * dx + 0.2 * dy;
        assert_relative_eq!(
            Distance.segment_cost(&field, a, b).unwrap(),
            (dx * dx + dy * dy + dz * dz).sqrt(),
            max_relative = 1e-12
        );
    }

    #[test]
    fn grid_edges_equal_segment_costs() {
        let field = field_of(bumpy, 9, 0.3, [-1.0, 2.0], Interpolation::Bicubic);
        let g = field.grid();
        for (a, b) in [
            ((2, 3), (3, 3)),
            ((2, 3), (3, 4)),
            ((4, 4), (3, 5)),
            ((0, 0), (0, 1)),
        ] {
            let pa = g.node_position(a.0, a.1);
            let pb = g.node_position(b.0, b.1);
            let s = Distance
                .segment_cost(&field, Point2::new(pa[0], pa[1]), Point2::new(pb[0], pb[1]))
                .unwrap();
            assert_relative_eq!(
                Distance.grid_edge_cost(&field, a, b).unwrap(),
                s,
                max_relative = 1e-12
            );
        }
    }
}
