//! Mobility metrics: the cost of driving a straight segment over the heightfield.

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

/// A mobility metric: the cost of the straight segment `a → b` over a heightfield.
///
/// The cost of a path is the sum of the costs of its segments. Metrics only read the
/// heightfield, so every method takes `&self`, and metrics are `Send + Sync` so that batch
/// planners can share one across threads.
///
/// Implement [`Metric::segment_cost`] for a custom metric; override the provided methods to give
/// A* an admissible heuristic and the grid planners a faster edge cost.
pub trait Metric: Send + Sync {
    /// A short name for reports, e.g. `"distance"`.
    fn name(&self) -> &str;

    /// Cost of the straight segment from `a` to `b` (planar points; heights come from `field`).
    /// `None` when the segment leaves the area where the heightfield is defined.
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64>;

    /// A lower bound of the cost of *any* path over the terrain from `a` to `b` (points on the
    /// terrain, z = height). Must never exceed the true cost; 0 when nothing better is known.
    /// A* uses it as its heuristic.
    fn lower_bound(&self, _a: Point3<f64>, _b: Point3<f64>) -> f64 {
        0.0
    }

    /// A rate `k ≥ 0` such that the cost of every path is at least `k` times its planar
    /// length. `k > 0` makes the metric usable by Informed RRT*'s ellipse sampling.
    fn planar_rate(&self) -> f64 {
        0.0
    }

    /// Cost of the grid edge between nodes `a = (ix, iy)` and `b` (8-neighbours).
    ///
    /// Must equal `segment_cost` between the nodes' positions; override it only to compute the
    /// same value faster (e.g. from node heights directly).
    fn grid_edge_cost(&self, field: &Heightfield, a: (usize, usize), b: (usize, usize)) -> Option<f64> {
        let g = field.grid();
        let pa = g.node_position(a.0, a.1);
        let pb = g.node_position(b.0, b.1);
        self.segment_cost(field, Point2::new(pa[0], pa[1]), Point2::new(pb[0], pb[1]))
    }
}

impl<M: Metric + ?Sized> Metric for &M {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        (**self).segment_cost(field, a, b)
    }
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        (**self).lower_bound(a, b)
    }
    fn planar_rate(&self) -> f64 {
        (**self).planar_rate()
    }
    fn grid_edge_cost(&self, field: &Heightfield, a: (usize, usize), b: (usize, usize)) -> Option<f64> {
        (**self).grid_edge_cost(field, a, b)
    }
}

impl<M: Metric + ?Sized> Metric for Box<M> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        (**self).segment_cost(field, a, b)
    }
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        (**self).lower_bound(a, b)
    }
    fn planar_rate(&self) -> f64 {
        (**self).planar_rate()
    }
    fn grid_edge_cost(&self, field: &Heightfield, a: (usize, usize), b: (usize, usize)) -> Option<f64> {
        (**self).grid_edge_cost(field, a, b)
    }
}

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

    /// The 3D straight line: no chain of chords between the two points is shorter.
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        (b - a).norm()
    }

    fn planar_rate(&self) -> f64 {
        1.0
    }

    #[inline]
    fn grid_edge_cost(&self, field: &Heightfield, a: (usize, usize), b: (usize, usize)) -> Option<f64> {
        let g = field.grid();
        let ha = g.height_at_node(a.0, a.1)?;
        let hb = g.height_at_node(b.0, b.1)?;
        let r = g.resolution();
        let dx = (b.0 as f64 - a.0 as f64) * r;
        let dy = (b.1 as f64 - a.1 as f64) * r;
        Some((dx * dx + dy * dy + (hb - ha) * (hb - ha)).sqrt())
    }
}
