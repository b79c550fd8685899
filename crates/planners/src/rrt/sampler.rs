//! Sampling of the terrain's free space: uniform over the bounds, goal bias, and the informed
//! ellipse of Gammell et al. (2014).

use nalgebra::{Point2, Vector2};
use rand::RngExt;
use rand_pcg::Pcg64;
use roughplan_terrain::{Bounds, Heightfield};

use crate::PreparedLimits;

/// Attempts per iteration before the sampler gives up (the iteration then adds nothing).
pub(crate) const SAMPLE_ATTEMPTS: usize = 256;

/// The planar ellipse `{x : |x - f1| + |x - f2| <= 2a}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Ellipse {
    pub f1: Point2<f64>,
    pub f2: Point2<f64>,
    /// Semi-major axis.
    pub a: f64,
}

impl Ellipse {
    fn centre(&self) -> Point2<f64> {
        nalgebra::center(&self.f1, &self.f2)
    }

    /// Semi-minor axis.
    fn b(&self) -> f64 {
        let c = 0.5 * (self.f2 - self.f1).norm();
        (self.a * self.a - c * c).max(0.0).sqrt()
    }

    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.a * self.b()
    }

    pub fn contains(&self, p: Point2<f64>) -> bool {
        (p - self.f1).norm() + (p - self.f2).norm() <= 2.0 * self.a * (1.0 + 1e-12)
    }

    /// A uniform point of the ellipse: a uniform point of the unit disk, stretched and rotated.
    fn sample(&self, rng: &mut Pcg64) -> Point2<f64> {
        let axis = self.f2 - self.f1;
        let len = axis.norm();
        let (cos, sin) = if len > 0.0 {
            (axis.x / len, axis.y / len)
        } else {
            (1.0, 0.0)
        };
        let r = rng.random::<f64>().sqrt();
        let t = std::f64::consts::TAU * rng.random::<f64>();
        let (u, v) = (self.a * r * t.cos(), self.b() * r * t.sin());
        self.centre() + Vector2::new(cos * u - sin * v, sin * u + cos * v)
    }
}

/// Draws the samples of one planner run.
#[derive(Debug, Clone)]
pub(crate) struct Sampler {
    pub bounds: Bounds,
    /// Whether a sample must be checked with `Limits::point_allowed` (false when every in-bounds
    /// point is allowed).
    pub check_points: bool,
    pub goal: Point2<f64>,
    pub goal_bias: f64,
}

impl Sampler {
    fn uniform(&self, rng: &mut Pcg64) -> Point2<f64> {
        let b = &self.bounds;
        Point2::new(
            b.min_x + (b.max_x - b.min_x) * rng.random::<f64>(),
            b.min_y + (b.max_y - b.min_y) * rng.random::<f64>(),
        )
    }

    fn in_bounds(&self, p: Point2<f64>) -> bool {
        let b = &self.bounds;
        p.x >= b.min_x && p.x <= b.max_x && p.y >= b.min_y && p.y <= b.max_y
    }

    /// One sample: the goal with probability `goal_bias`, else a uniform allowed point of the
    /// bounds, or of the bounds ∩ `ellipse` when one is given. `None` after
    /// [`SAMPLE_ATTEMPTS`] rejected draws.
    pub fn sample(
        &self,
        rng: &mut Pcg64,
        field: &Heightfield,
        limits: &PreparedLimits,
        ellipse: Option<&Ellipse>,
    ) -> Option<Point2<f64>> {
        if self.goal_bias > 0.0 && rng.random::<f64>() < self.goal_bias {
            return Some(self.goal);
        }
        // Uniform over bounds ∩ ellipse: draw from the smaller of the two and reject by the other.
        let from_ellipse =
            ellipse.filter(|e| e.area() < self.bounds.width() * self.bounds.height());
        for _ in 0..SAMPLE_ATTEMPTS {
            let p = match (from_ellipse, ellipse) {
                (Some(e), _) => {
                    let p = e.sample(rng);
                    if !self.in_bounds(p) {
                        continue;
                    }
                    p
                }
                (None, Some(e)) => {
                    let p = self.uniform(rng);
                    if !e.contains(p) {
                        continue;
                    }
                    p
                }
                (None, None) => self.uniform(rng),
            };
            if !self.check_points || limits.point_allowed(field, p) {
                return Some(p);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Limits;
    use rand::SeedableRng;
    use roughplan_terrain::{ElevationGrid, Interpolation};

    fn flat(w: f64, h: f64) -> Heightfield {
        let r = 0.5;
        let (nx, ny) = ((w / r) as usize + 1, (h / r) as usize + 1);
        Heightfield::new(
            ElevationGrid::from_heights(vec![0.0; nx * ny], nx, ny, r, [0.0, 0.0]).unwrap(),
            Interpolation::Bicubic,
        )
    }

    #[test]
    fn ellipse_samples_are_inside_and_fill_it_uniformly() {
        let e = Ellipse {
            f1: Point2::new(1.0, 2.0),
            f2: Point2::new(4.0, 6.0),
            a: 3.0,
        };
        let mut rng = Pcg64::seed_from_u64(3);
        let n = 40_000;
        let (mut inner, mut mean) = (0usize, Vector2::zeros());
        // The ellipse scaled by 1/2 about its centre holds a quarter of its area.
        let half = |p: Point2<f64>| {
            let c = e.centre();
            let q = c + (p - c) * 2.0;
            e.contains(q)
        };
        for _ in 0..n {
            let p = e.sample(&mut rng);
            assert!(e.contains(p), "{p} outside");
            inner += half(p) as usize;
            mean += p.coords;
        }
        let frac = inner as f64 / n as f64;
        assert!((frac - 0.25).abs() < 0.01, "inner fraction {frac}");
        let mean = mean / n as f64;
        assert!((mean - e.centre().coords).norm() < 0.03, "mean {mean}");
        // Extremes reach the ends of both axes.
        let b = e.b();
        assert!((b - (9.0f64 - 6.25).sqrt()).abs() < 1e-12);
        assert!((e.area() - std::f64::consts::PI * 3.0 * b).abs() < 1e-12);
    }

    #[test]
    fn informed_samples_lie_in_bounds_and_ellipse_whichever_is_drawn_from() {
        let field = flat(10.0, 4.0);
        let limits = Limits::none().prepare().unwrap();
        let s = Sampler {
            bounds: field.bounds(),
            check_points: true,
            goal: Point2::new(9.0, 2.0),
            goal_bias: 0.0,
        };
        let mut rng = Pcg64::seed_from_u64(11);
        // A small ellipse (drawn from directly) and a huge one (bounds drawn, ellipse rejects).
        for a in [4.2, 40.0] {
            let e = Ellipse {
                f1: Point2::new(1.0, 2.0),
                f2: Point2::new(9.0, 2.0),
                a,
            };
            for _ in 0..5000 {
                let p = s.sample(&mut rng, &field, &limits, Some(&e)).unwrap();
                assert!(e.contains(p) && s.in_bounds(p), "{p}");
            }
        }
    }

    #[test]
    fn goal_bias_returns_the_goal_at_the_given_rate() {
        let field = flat(10.0, 4.0);
        let s = Sampler {
            bounds: field.bounds(),
            check_points: false,
            goal: Point2::new(9.0, 2.0),
            goal_bias: 0.2,
        };
        let mut rng = Pcg64::seed_from_u64(5);
        let n = 20_000;
        let hits = (0..n)
            .filter(|_| {
                s.sample(&mut rng, &field, &Limits::none().prepare().unwrap(), None)
                    .unwrap()
                    == s.goal
            })
            .count();
        assert!((hits as f64 / n as f64 - 0.2).abs() < 0.015, "{hits}");
    }
}
