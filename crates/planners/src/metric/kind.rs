//! A metric picked by name.

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use super::{Combined, Distance, Energy, HeightVariation, Metric, Slope, Traversability};
use crate::{Limits, PlanError};

/// One of the built-in metrics, chosen at run time (by the Python bindings or a command
/// line). It implements [`Metric`] by delegation (a `match`, no dynamic dispatch), so the
/// planners stay monomorphised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetricKind {
    /// [`Distance`].
    Distance(Distance),
    /// [`HeightVariation`].
    Height(HeightVariation),
    /// [`Slope`].
    Slope(Slope),
    /// [`Combined`].
    Combined(Combined),
    /// [`Energy`].
    Energy(Energy),
    /// [`Traversability`].
    Traversability(Traversability),
}

impl MetricKind {
    /// The names [`MetricKind::from_name`] accepts.
    pub const NAMES: [&'static str; 6] = [
        "distance",
        "height",
        "slope",
        "combined",
        "energy",
        "traversability",
    ];

    /// The metric called `name` (case-insensitive, one of [`MetricKind::NAMES`]) with its
    /// default parameters. `"combined"` gets equal weights (1/3 each) and the terrain's scales
    /// ([`Combined::for_terrain`] on `field` under `limits`); the others ignore `field` and
    /// `limits`.
    pub fn from_name(name: &str, field: &Heightfield, limits: &Limits) -> Result<Self, PlanError> {
        Ok(match name.to_ascii_lowercase().as_str() {
            "distance" => MetricKind::Distance(Distance),
            "height" | "height_variation" => MetricKind::Height(HeightVariation::default()),
            "slope" => MetricKind::Slope(Slope::default()),
            "energy" => MetricKind::Energy(Energy::default()),
            "traversability" => MetricKind::Traversability(Traversability::default()),
            "combined" => {
                MetricKind::Combined(Combined::for_terrain(field, [1.0 / 3.0; 3], limits)?)
            }
            _ => {
                return Err(PlanError::invalid(
                    "metric",
                    format!("{name:?}"),
                    "one of \"distance\", \"height\", \"slope\", \"combined\", \"energy\", \"traversability\"",
                ));
            }
        })
    }
}

macro_rules! delegate {
    ($self:ident, $m:ident => $e:expr) => {
        match $self {
            MetricKind::Distance($m) => $e,
            MetricKind::Height($m) => $e,
            MetricKind::Slope($m) => $e,
            MetricKind::Combined($m) => $e,
            MetricKind::Energy($m) => $e,
            MetricKind::Traversability($m) => $e,
        }
    };
}

impl Metric for MetricKind {
    fn name(&self) -> &str {
        delegate!(self, m => m.name())
    }
    #[inline]
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        delegate!(self, m => m.segment_cost(field, a, b))
    }
    #[inline]
    fn segment_cost_on_terrain(
        &self,
        field: &Heightfield,
        a: Point3<f64>,
        b: Point3<f64>,
    ) -> Option<f64> {
        delegate!(self, m => m.segment_cost_on_terrain(field, a, b))
    }
    #[inline]
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        delegate!(self, m => m.lower_bound(a, b))
    }
    #[inline]
    fn lower_bound_planar_sq(&self, a: Point3<f64>, b: Point3<f64>, planar_sq: f64) -> f64 {
        delegate!(self, m => m.lower_bound_planar_sq(a, b, planar_sq))
    }
    #[inline]
    fn grid_lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        delegate!(self, m => m.grid_lower_bound(a, b))
    }
    fn lower_bound_is_symmetric(&self) -> bool {
        delegate!(self, m => m.lower_bound_is_symmetric())
    }
    fn planar_rate(&self) -> f64 {
        delegate!(self, m => m.planar_rate())
    }
    // Always inlined: the grid planners call it for every edge, and a call (with the registers
    // it saves) costs more than a distance edge; inlined, the match is a well-predicted branch
    // in front of the metric's own inlined code (about 6% of a 1000² search, measured).
    #[inline(always)]
    fn grid_edge_cost(
        &self,
        field: &Heightfield,
        a: (usize, usize),
        b: (usize, usize),
    ) -> Option<f64> {
        delegate!(self, m => m.grid_edge_cost(field, a, b))
    }
    fn validate(&self) -> Result<(), PlanError> {
        delegate!(self, m => m.validate())
    }
    fn as_kind(&self) -> Option<&MetricKind> {
        Some(self)
    }
}

/// Evaluates `$body` with `$m` bound to the metric inside `$metric` (a `&M` with
/// `M: Metric + ?Sized`) when that is a [`MetricKind`] ([`Metric::as_kind`]), else to
/// `$metric` itself: one monomorphised copy of `$body` per built-in metric, whose calls of the
/// metric need no `match` on the kind.
macro_rules! on_concrete {
    ($metric:expr, $m:ident => $body:expr) => {
        match $crate::Metric::as_kind($metric) {
            Some($crate::MetricKind::Distance($m)) => $body,
            Some($crate::MetricKind::Height($m)) => $body,
            Some($crate::MetricKind::Slope($m)) => $body,
            Some($crate::MetricKind::Combined($m)) => $body,
            Some($crate::MetricKind::Energy($m)) => $body,
            Some($crate::MetricKind::Traversability($m)) => $body,
            None => {
                let $m = $metric;
                $body
            }
        }
    };
}
pub(crate) use on_concrete;

impl From<Distance> for MetricKind {
    fn from(m: Distance) -> Self {
        MetricKind::Distance(m)
    }
}
impl From<HeightVariation> for MetricKind {
    fn from(m: HeightVariation) -> Self {
        MetricKind::Height(m)
    }
}
impl From<Slope> for MetricKind {
    fn from(m: Slope) -> Self {
        MetricKind::Slope(m)
    }
}
impl From<Combined> for MetricKind {
    fn from(m: Combined) -> Self {
        MetricKind::Combined(m)
    }
}
impl From<Energy> for MetricKind {
    fn from(m: Energy) -> Self {
        MetricKind::Energy(m)
    }
}
impl From<Traversability> for MetricKind {
    fn from(m: Traversability) -> Self {
        MetricKind::Traversability(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::{bumpy, field_of};
    use roughplan_terrain::Interpolation;

    #[test]
    fn names_pick_the_metrics_and_delegate() {
        let field = field_of(bumpy, 10, 0.3, [0.0, 0.0], Interpolation::Bicubic);
        let (a, b) = (Point2::new(0.2, 0.3), Point2::new(1.9, 2.4));
        for name in MetricKind::NAMES {
            let m = MetricKind::from_name(name, &field, &Limits::none()).unwrap();
            assert_eq!(m.name(), name);
            let direct: Box<dyn Metric> = match m {
                MetricKind::Distance(d) => Box::new(d),
                MetricKind::Height(d) => Box::new(d),
                MetricKind::Slope(d) => Box::new(d),
                MetricKind::Combined(d) => Box::new(d),
                MetricKind::Energy(d) => Box::new(d),
                MetricKind::Traversability(d) => Box::new(d),
            };
            assert_eq!(
                m.segment_cost(&field, a, b),
                direct.segment_cost(&field, a, b)
            );
            assert_eq!(
                m.grid_edge_cost(&field, (1, 1), (2, 2)),
                direct.grid_edge_cost(&field, (1, 1), (2, 2))
            );
        }
        assert!(matches!(
            MetricKind::from_name("Distance", &field, &Limits::none()),
            Ok(MetricKind::Distance(_))
        ));
        assert!(matches!(
            MetricKind::from_name("speed", &field, &Limits::none()),
            Err(PlanError::InvalidParameter { name: "metric", .. })
        ));
    }

    /// The metrics that say their lower bound is symmetric really are, to the bit (RRT*
    /// reuses the bound in both directions on that promise); energy's is not (climbing costs,
    /// descending is free), and says so.
    #[test]
    fn symmetric_lower_bounds_are_symmetric_to_the_bit() {
        use rand::{RngExt, SeedableRng};
        let field = field_of(bumpy, 10, 0.3, [0.0, 0.0], Interpolation::Bicubic);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        for name in MetricKind::NAMES {
            let m = MetricKind::from_name(name, &field, &Limits::none()).unwrap();
            let boxed: Box<dyn Metric> = Box::new(m);
            assert_eq!(
                boxed.lower_bound_is_symmetric(),
                m.lower_bound_is_symmetric()
            );
            let mut asymmetric = 0;
            for _ in 0..10_000 {
                let mut p = || {
                    let x = rng.random_range(0.0..2.7);
                    let y = rng.random_range(0.0..2.7);
                    Point3::new(x, y, field.height(Point2::new(x, y)).unwrap())
                };
                let (a, b) = (p(), p());
                let (ab, ba) = (m.lower_bound(a, b), m.lower_bound(b, a));
                if m.lower_bound_is_symmetric() {
                    assert_eq!(ab.to_bits(), ba.to_bits(), "{name}: {a:?} {b:?}");
                } else if ab != ba {
                    asymmetric += 1;
                }
            }
            assert_eq!(m.lower_bound_is_symmetric(), name != "energy", "{name}");
            if name == "energy" {
                assert!(asymmetric > 1000, "energy's bound looked symmetric");
            }
        }
    }

    /// `lower_bound_planar_sq` gives `lower_bound`'s bits for every metric, from the planar
    /// square summed from either direction's differences, also far from the origin (where the
    /// differences round) and through a box; the kind hands RRT* the metric it holds.
    #[test]
    fn planar_square_bounds_equal_the_bounds_to_the_bit() {
        use rand::{RngExt, SeedableRng};
        let field = field_of(bumpy, 10, 0.3, [0.0, 0.0], Interpolation::Bicubic);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(12);
        let mut metrics: Vec<MetricKind> = MetricKind::NAMES
            .iter()
            .map(|name| MetricKind::from_name(name, &field, &Limits::none()).unwrap())
            .collect();
        let with_t = Combined::with_scales([0.4, 0.3, 0.3], [1.0, 0.1, 20.0])
            .unwrap()
            .with_traversability([0.4, 0.2, 0.2, 0.2], Traversability::default())
            .unwrap();
        metrics.push(MetricKind::Combined(with_t));
        let mut differ = 0;
        for m in metrics {
            assert!(std::ptr::eq(m.as_kind().unwrap(), &m));
            // Through the forwarding impl for references too.
            let by_ref: &MetricKind = &m;
            assert!(std::ptr::eq(
                <&MetricKind as Metric>::as_kind(&by_ref).unwrap(),
                &m
            ));
            let boxed: Box<dyn Metric> = Box::new(m);
            for i in 0..20_000 {
                let offset = if i % 2 == 0 { 0.0 } else { 4.0e5 };
                let mut p = || {
                    Point3::new(
                        offset + rng.random_range(-3.0..3.0),
                        -offset + rng.random_range(-3.0..3.0),
                        rng.random_range(-2.0..2.0),
                    )
                };
                let (a, b) = (p(), p());
                let expected = m.lower_bound(a, b).to_bits();
                for (dx, dy) in [(b.x - a.x, b.y - a.y), (a.x - b.x, a.y - b.y)] {
                    let sq = dx * dx + dy * dy;
                    assert_eq!(
                        m.lower_bound_planar_sq(a, b, sq).to_bits(),
                        expected,
                        "{m:?}"
                    );
                    assert_eq!(boxed.lower_bound_planar_sq(a, b, sq).to_bits(), expected);
                }
                // The shortcut really is handed the square: a different one changes the bound.
                let other = m.lower_bound_planar_sq(a, b, 4.0 * (b.xy() - a.xy()).norm_squared());
                differ += usize::from(other != m.lower_bound(a, b));
            }
        }
        assert!(differ > 50_000, "{differ}");
        assert!(Distance.as_kind().is_none());
    }
}
