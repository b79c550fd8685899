//! Mobility metrics: the cost of driving a straight segment over the heightfield.
//!
//! Every metric implements [`Metric`]; the cost of a path is the sum of the costs of its
//! segments. The built-in metrics follow the paper (§2 of the specification):
//!
//! | metric | cost of a segment `p1 → p2` | unit |
//! |---|---|---|
//! | [`Distance`] | 3D chord length | m |
//! | [`HeightVariation`] | planar length × mean ‖∇h‖ (line integral of ‖∇h‖) | m |
//! | [`Slope`] | θ(p1) + θ(m) + θ(p2) + max(θ…) | degrees |
//! | [`Combined`] | β1·D/s1 + β2·H/s2 + β3·S/s3 | dimensionless |
//! | [`Energy`] | m·g·(climb + C_rr · planar length) | J |
//! | [`Traversability`] | planar length × (1 + w · mean pose risk vs the robot's limits) | m |
//!
//! [`MetricKind`] picks one of them by name (for the Python bindings and the command line).

mod combined;
mod distance;
mod energy;
mod height;
mod kind;
mod slope;
mod traversability;

pub use combined::Combined;
pub use distance::Distance;
pub use energy::Energy;
pub use height::{HeightRule, HeightVariation};
pub use kind::MetricKind;
pub(crate) use kind::on_concrete;
pub use slope::{Slope, SlopeRule};
pub use traversability::Traversability;

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use crate::PlanError;

/// A mobility metric: the cost of the straight segment `a → b` over a heightfield.
///
/// The cost of a path is the sum of the costs of its segments. Metrics only read the
/// heightfield, so every method takes `&self`, and metrics are `Send + Sync` so that batch
/// planners can share one across threads.
///
/// Implement [`Metric::segment_cost`] for a custom metric; override the provided methods to give
/// A* an admissible heuristic and the grid planners a faster edge cost.
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::Metric;
/// use roughplan_terrain::Heightfield;
///
/// /// Planar length only: ignores the relief.
/// struct Planar;
///
/// impl Metric for Planar {
///     fn name(&self) -> &str {
///         "planar"
///     }
///     fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
///         field.height(a)?;
///         field.height(b)?;
///         Some((b - a).norm())
///     }
/// }
/// ```
pub trait Metric: Send + Sync {
    /// A short name for reports, e.g. `"distance"`.
    fn name(&self) -> &str;

    /// Cost of the straight segment from `a` to `b` (planar points; heights come from `field`).
    /// `None` when the segment leaves the area where the heightfield is defined.
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64>;

    /// Cost of the straight segment from `a` to `b` given as points *on* the terrain: their `z`
    /// is `field.height(a.xy())` (resp. `b`), already known to the caller (planners cache the
    /// heights of their vertices).
    ///
    /// Must return exactly (bit for bit) what [`Metric::segment_cost`] returns for `a.xy()` and
    /// `b.xy()`; override it only to compute the same value faster by reusing the given heights.
    /// The default ignores them and calls `segment_cost`.
    fn segment_cost_on_terrain(
        &self,
        field: &Heightfield,
        a: Point3<f64>,
        b: Point3<f64>,
    ) -> Option<f64> {
        self.segment_cost(field, a.xy(), b.xy())
    }

    /// A lower bound of the cost of *any* path over the terrain from `a` to `b` (points on the
    /// terrain, z = height). Must never exceed the true cost; 0 when nothing better is known.
    /// A* uses it as its heuristic.
    ///
    /// A* returns optimal paths for any such (admissible) bound; it is fastest when the bound
    /// is also consistent, `lower_bound(a, c) ≤ segment_cost(a, b) + lower_bound(b, c)`, which
    /// every built-in metric's bound is.
    fn lower_bound(&self, _a: Point3<f64>, _b: Point3<f64>) -> f64 {
        0.0
    }

    /// [`Metric::lower_bound`]`(a, b)`, to the bit, given `planar_sq`, the squared planar
    /// distance computed as `dx * dx + dy * dy` from `(dx, dy) = (b.x - a.x, b.y - a.y)` or
    /// from its negation (the same bits). RRT* has it for every near vertex from its near-set
    /// query; a metric whose bound starts from that sum (distance, energy, combined) reuses it
    /// instead of computing it again. The default ignores it.
    #[inline]
    fn lower_bound_planar_sq(&self, a: Point3<f64>, b: Point3<f64>, planar_sq: f64) -> f64 {
        let _ = planar_sq;
        self.lower_bound(a, b)
    }

    /// A lower bound of the cost of any *8-connected grid path* from node `a` to node `b`
    /// (points on the terrain at grid nodes): the path's segments are grid edges (axis steps
    /// of one resolution, diagonals of √2 resolutions) costed by [`Metric::grid_edge_cost`].
    /// Dijkstra's and A*'s graph has only such paths, so the bound can be much tighter than
    /// [`Metric::lower_bound`], which must hold for paths of any direction (RRT*, Theta*).
    ///
    /// A* uses it as its heuristic. The default is [`Metric::lower_bound`] (a bound for all
    /// paths holds for grid paths); the built-in metrics use the octile distance (see
    /// [`octile`]), consistent for grid edges.
    #[inline]
    fn grid_lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        self.lower_bound(a, b)
    }

    /// Whether `lower_bound(a, b)` equals `lower_bound(b, a)` for all points, to the bit.
    /// RRT* then reuses the bound it computed towards a new vertex (choosing its parent) for
    /// the way back (rewiring its neighbours), instead of computing it again. `false` (the
    /// default) is always safe.
    fn lower_bound_is_symmetric(&self) -> bool {
        false
    }

    /// A rate `k ≥ 0` such that the cost of every path is at least `k` times its planar
    /// length. `k > 0` makes the metric usable by Informed RRT*'s ellipse sampling, and lets the
    /// grid planners skip computing edge costs that cannot improve a node (so a rate that is
    /// too high gives wrong paths; 0 is always safe).
    fn planar_rate(&self) -> f64 {
        0.0
    }

    /// Cost of the grid edge between nodes `a = (ix, iy)` and `b` (8-neighbours).
    ///
    /// Must equal `segment_cost` between the nodes' positions; override it only to compute the
    /// same value faster (e.g. from node heights directly).
    fn grid_edge_cost(
        &self,
        field: &Heightfield,
        a: (usize, usize),
        b: (usize, usize),
    ) -> Option<f64> {
        let g = field.grid();
        let pa = g.node_position(a.0, a.1);
        let pb = g.node_position(b.0, b.1);
        self.segment_cost(field, Point2::new(pa[0], pa[1]), Point2::new(pb[0], pb[1]))
    }

    /// Checks the metric's parameters; planners call it before they start, so that a bad
    /// parameter is reported as an error instead of producing meaningless costs.
    fn validate(&self) -> Result<(), PlanError> {
        Ok(())
    }

    /// This metric as a [`MetricKind`], when it is one; `None` (the default) for every other
    /// metric. RRT* then runs on the metric inside the kind, so that its inner loops call
    /// that metric directly instead of matching on the kind at every call (the results are
    /// the same bits: [`MetricKind`] delegates every method to the metric it holds).
    fn as_kind(&self) -> Option<&MetricKind> {
        None
    }
}

/// Forwards every method of [`Metric`] through a pointer type, so `&M` and `Box<M>` are
/// metrics whenever `M` is.
macro_rules! forward_metric {
    ($($ptr:ty),*) => {$(
        impl<M: Metric + ?Sized> Metric for $ptr {
            fn name(&self) -> &str {
                (**self).name()
            }
            #[inline]
            fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
                (**self).segment_cost(field, a, b)
            }
            #[inline]
            fn segment_cost_on_terrain(
                &self,
                field: &Heightfield,
                a: Point3<f64>,
                b: Point3<f64>,
            ) -> Option<f64> {
                (**self).segment_cost_on_terrain(field, a, b)
            }
            #[inline]
            fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
                (**self).lower_bound(a, b)
            }
            #[inline]
            fn lower_bound_planar_sq(&self, a: Point3<f64>, b: Point3<f64>, planar_sq: f64) -> f64 {
                (**self).lower_bound_planar_sq(a, b, planar_sq)
            }
            #[inline]
            fn grid_lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
                (**self).grid_lower_bound(a, b)
            }
            fn lower_bound_is_symmetric(&self) -> bool {
                (**self).lower_bound_is_symmetric()
            }
            fn planar_rate(&self) -> f64 {
                (**self).planar_rate()
            }
            #[inline]
            fn grid_edge_cost(
                &self,
                field: &Heightfield,
                a: (usize, usize),
                b: (usize, usize),
            ) -> Option<f64> {
                (**self).grid_edge_cost(field, a, b)
            }
            fn validate(&self) -> Result<(), PlanError> {
                (**self).validate()
            }
            fn as_kind(&self) -> Option<&MetricKind> {
                (**self).as_kind()
            }
        }
    )*};
}

forward_metric!(&M, Box<M>);

/// The octile distance `max(|dx|, |dy|) + (√2 − 1)·min(|dx|, |dy|)`: the planar length of
/// the shortest 8-connected grid path over the displacement `(dx, dy)` when it is a whole
/// number of resolutions. It is a norm of the plane (its unit ball is the regular octagon
/// whose vertices are the eight grid directions' unit vectors: convex and symmetric), and it
/// equals the Euclidean length of each grid edge (an axis step or a diagonal).
#[inline]
pub fn octile(dx: f64, dy: f64) -> f64 {
    let (ax, ay) = (dx.abs(), dy.abs());
    ax.max(ay) + (std::f64::consts::SQRT_2 - 1.0) * ax.min(ay)
}

/// Number of equal pieces a segment of length `len` is cut into so that none is longer than
/// `step`: `ceil(len / step)`, at least 1. A relative slack of 1e-9 absorbs rounding, so that a
/// grid edge of exactly one step is one piece whichever way its length was computed.
#[inline]
pub(crate) fn pieces(len: f64, step: f64) -> usize {
    let n = (len / step * (1.0 - 1e-9)).ceil();
    if n.is_finite() && n >= 1.0 {
        n.min(1e9) as usize
    } else {
        1
    }
}

/// The point at fraction `t` of `a → b`; exactly `b` at `t = 1`.
#[inline]
pub(crate) fn lerp(a: Point2<f64>, b: Point2<f64>, i: usize, n: usize) -> Point2<f64> {
    if i == n {
        b
    } else {
        a + (b - a) * (i as f64 / n as f64)
    }
}

#[cfg(test)]
pub(crate) mod test_support {
    use roughplan_terrain::{ElevationGrid, Heightfield, Interpolation};

    /// A metric behind a reference, forwarding every method but the planners' two shortcuts
    /// (`as_kind`, `lower_bound_planar_sq`): they then run exactly as before the shortcuts
    /// existed, matching on a kind at every call and computing every bound from the points.
    pub struct Opaque<'a>(pub &'a dyn super::Metric);
    impl super::Metric for Opaque<'_> {
        fn name(&self) -> &str {
            self.0.name()
        }
        fn segment_cost(
            &self,
            field: &Heightfield,
            a: nalgebra::Point2<f64>,
            b: nalgebra::Point2<f64>,
        ) -> Option<f64> {
            self.0.segment_cost(field, a, b)
        }
        fn segment_cost_on_terrain(
            &self,
            field: &Heightfield,
            a: nalgebra::Point3<f64>,
            b: nalgebra::Point3<f64>,
        ) -> Option<f64> {
            self.0.segment_cost_on_terrain(field, a, b)
        }
        fn lower_bound(&self, a: nalgebra::Point3<f64>, b: nalgebra::Point3<f64>) -> f64 {
            self.0.lower_bound(a, b)
        }
        fn grid_lower_bound(&self, a: nalgebra::Point3<f64>, b: nalgebra::Point3<f64>) -> f64 {
            self.0.grid_lower_bound(a, b)
        }
        fn lower_bound_is_symmetric(&self) -> bool {
            self.0.lower_bound_is_symmetric()
        }
        fn planar_rate(&self) -> f64 {
            self.0.planar_rate()
        }
        fn grid_edge_cost(
            &self,
            field: &Heightfield,
            a: (usize, usize),
            b: (usize, usize),
        ) -> Option<f64> {
            self.0.grid_edge_cost(field, a, b)
        }
        fn validate(&self) -> Result<(), crate::PlanError> {
            self.0.validate()
        }
    }

    /// A heightfield sampled from `f` on an `n × n` grid of resolution `r` from `origin`.
    pub fn field_of(
        f: impl Fn(f64, f64) -> f64,
        n: usize,
        r: f64,
        origin: [f64; 2],
        interp: Interpolation,
    ) -> Heightfield {
        let mut h = Vec::with_capacity(n * n);
        for iy in 0..n {
            for ix in 0..n {
                h.push(f(origin[0] + ix as f64 * r, origin[1] + iy as f64 * r));
            }
        }
        Heightfield::new(
            ElevationGrid::from_heights(h, n, n, r, origin).unwrap(),
            interp,
        )
    }

    /// A bumpy test terrain.
    pub fn bumpy(x: f64, y: f64) -> f64 {
        0.4 * (1.3 * x).sin() * (0.9 * y).cos() + 0.15 * x - 0.05 * y * y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Limits;
    use rand::{RngExt, SeedableRng};
    use roughplan_terrain::{Interpolation, SyntheticKind, synthetic};

    #[test]
    fn segment_cost_on_terrain_equals_segment_cost_bit_for_bit() {
        for interp in [Interpolation::Bicubic, Interpolation::Bilinear] {
            let grid = synthetic(SyntheticKind::Ridges, [12.0, 9.0], 0.25, 7).unwrap();
            let field = Heightfield::new(grid, interp);
            let b = field.bounds();
            let mut rng = rand_pcg::Pcg64::seed_from_u64(42);
            let point = |rng: &mut rand_pcg::Pcg64| {
                let p = Point2::new(
                    b.min_x + b.width() * rng.random::<f64>(),
                    b.min_y + b.height() * rng.random::<f64>(),
                );
                Point3::new(p.x, p.y, field.height(p).unwrap())
            };
            for name in MetricKind::NAMES {
                let m = MetricKind::from_name(name, &field, &Limits::none()).unwrap();
                let boxed: Box<dyn Metric> = Box::new(m);
                for k in 0..500 {
                    let a = point(&mut rng);
                    // Long and short segments, and degenerate ones.
                    let b = match k % 4 {
                        0 => a,
                        1 => {
                            let q = Point2::new(a.x + 0.03, a.y - 0.02);
                            match field.height(q) {
                                Some(z) => Point3::new(q.x, q.y, z),
                                None => point(&mut rng),
                            }
                        }
                        _ => point(&mut rng),
                    };
                    let expected = m.segment_cost(&field, a.xy(), b.xy()).map(f64::to_bits);
                    let got = m.segment_cost_on_terrain(&field, a, b).map(f64::to_bits);
                    assert_eq!(got, expected, "{name}: {a} -> {b}");
                    let by_ref =
                        <&MetricKind as Metric>::segment_cost_on_terrain(&&m, &field, a, b)
                            .map(f64::to_bits);
                    assert_eq!(by_ref, expected, "{name} by reference");
                    let by_box = boxed
                        .segment_cost_on_terrain(&field, a, b)
                        .map(f64::to_bits);
                    assert_eq!(by_box, expected, "{name} boxed");
                }
            }
            // The metrics directly too (not only through MetricKind's delegation).
            for _ in 0..500 {
                let (a, b) = (point(&mut rng), point(&mut rng));
                assert_eq!(
                    Distance
                        .segment_cost_on_terrain(&field, a, b)
                        .map(f64::to_bits),
                    Distance
                        .segment_cost(&field, a.xy(), b.xy())
                        .map(f64::to_bits)
                );
            }
        }
    }

    #[test]
    fn pieces_cover_the_step_and_absorb_rounding() {
        assert_eq!(pieces(0.0, 0.3), 1);
        assert_eq!(pieces(0.3, 0.3), 1);
        assert_eq!(pieces(0.3 * (1.0 + 1e-14), 0.3), 1);
        assert_eq!(pieces(0.3 * 2f64.sqrt(), 0.3), 2);
        assert_eq!(pieces(1.0, 0.3), 4);
        assert_eq!(pieces(f64::NAN, 0.3), 1);
        let (a, b) = (Point2::new(0.1, 0.7), Point2::new(0.3, -0.2));
        assert_eq!(lerp(a, b, 0, 3), a);
        assert_eq!(lerp(a, b, 3, 3), b);
    }
}
