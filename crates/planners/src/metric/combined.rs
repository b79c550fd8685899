//! The combined metric.

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use super::{Distance, HeightRule, HeightVariation, Metric, Slope, SlopeRule, Traversability};
use crate::{Limits, PlanError};

/// The paper's combined metric, eq. (8)-(9), with each term put on one scale:
///
/// `C = β1·D/s1 + β2·H/s2 + β3·S/s3`, with `β_i > 0`, `β1 + β2 + β3 = 1`.
///
/// D, H and S are [`Distance`] (m), [`HeightVariation`] (m) and [`Slope`] (degrees): raw, they
/// live on very different scales (the authors' Matlab code hand-tuned unnormalised weights
/// 6.5, 20 and 1/20). Each term is therefore divided by a scale `s_i`, a typical cost per
/// planar metre of that metric, so that the weights mean what they say: on a terrain like the
/// one the scales came from, a metre of path costs about `β_i` in term `i`.
///
/// * [`Combined::for_terrain`] takes the scales from the terrain: `s_i` = the mean cost per
///   planar metre of metric `i` over all traversable grid edges (sum of the edges' costs over
///   the sum of their planar lengths). A metric that costs nothing anywhere (e.g. H on a flat
///   plane) gets `s_i = 1`.
/// * [`Combined::with_scales`] takes explicit scales (> 0), e.g. to compare terrains.
///
/// The combined cost is dimensionless (per metre of a typical path).
///
/// **A fourth term, the robot's [`Traversability`]** ([`Combined::with_traversability`]):
/// `C = β1·D/s1 + β2·H/s2 + β3·S/s3 + β4·T`, the four weights > 0 summing to 1. `T` costs
/// a metre of flat ground 1 and grows with the poses' risk, so it needs no terrain scale
/// (its scale is 1: a flat metre, like a typical metre of distance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Combined {
    weights: [f64; 3],
    scales: [f64; 3],
    height: HeightVariation,
    slope: Slope,
    /// `weights / scales`.
    k: [f64; 3],
    /// The traversability term and its weight β4.
    traversability: Option<(Traversability, f64)>,
}

fn check_weights(weights: &[f64]) -> Result<(), PlanError> {
    let shown = || {
        let parts: Vec<String> = weights.iter().map(|w| w.to_string()).collect();
        format!("({})", parts.join(", "))
    };
    if weights.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
        let expected = if weights.len() == 4 {
            "four finite weights > 0 (distance, height, slope, traversability) summing to 1"
        } else {
            "three finite weights > 0 (distance, height, slope) summing to 1"
        };
        return Err(PlanError::invalid("weights", shown(), expected));
    }
    let sum: f64 = weights.iter().sum();
    if (sum - 1.0).abs() > 1e-9 {
        return Err(PlanError::invalid(
            "weights",
            shown(),
            format!("weights summing to 1 within 1e-9 (they sum to {sum})"),
        ));
    }
    Ok(())
}

fn check_scales(scales: [f64; 3]) -> Result<(), PlanError> {
    if scales.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(PlanError::invalid(
            "scales",
            format!("({}, {}, {})", scales[0], scales[1], scales[2]),
            "three finite scales > 0 (cost per metre of distance, height, slope)",
        ));
    }
    Ok(())
}

impl Combined {
    /// Combined metric with explicit scales and the default height rule and slope rule.
    pub fn with_scales(weights: [f64; 3], scales: [f64; 3]) -> Result<Self, PlanError> {
        Self::with_parts(
            weights,
            scales,
            HeightVariation::default(),
            Slope::default(),
        )
    }

    /// Combined metric with explicit scales and the given height and slope metrics.
    pub fn with_parts(
        weights: [f64; 3],
        scales: [f64; 3],
        height: HeightVariation,
        slope: Slope,
    ) -> Result<Self, PlanError> {
        check_weights(&weights)?;
        check_scales(scales)?;
        height.validate()?;
        slope.validate()?;
        let k = [
            weights[0] / scales[0],
            weights[1] / scales[1],
            weights[2] / scales[2],
        ];
        Ok(Combined {
            weights,
            scales,
            height,
            slope,
            k,
            traversability: None,
        })
    }

    /// The four-term metric: `weights` are (β1, β2, β3, β4) for distance, height, slope and
    /// `traversability`, all > 0 and summing to 1; `scales` those of the first three (the
    /// traversability term's scale is 1). The height and slope parts keep `self`'s rules; its
    /// weights are replaced.
    ///
    /// ```
    /// use roughplan_planners::{Combined, Traversability};
    ///
    /// let c = Combined::with_scales([0.4, 0.3, 0.3], [1.0, 0.1, 20.0])
    ///     .unwrap()
    ///     .with_traversability([0.4, 0.2, 0.2, 0.2], Traversability::default())
    ///     .unwrap();
    /// assert_eq!(c.traversability().map(|(_, w)| w), Some(0.2));
    /// ```
    pub fn with_traversability(
        self,
        weights: [f64; 4],
        traversability: Traversability,
    ) -> Result<Self, PlanError> {
        check_weights(&weights)?;
        traversability.validate()?;
        let [w1, w2, w3, w4] = weights;
        Ok(Combined {
            weights: [w1, w2, w3],
            k: [
                w1 / self.scales[0],
                w2 / self.scales[1],
                w3 / self.scales[2],
            ],
            traversability: Some((traversability, w4)),
            ..self
        })
    }

    /// Combined metric whose scales are the terrain's mean cost per planar metre of each
    /// metric over all grid edges that `limits` allow (see [`Combined::terrain_scales`]).
    pub fn for_terrain(
        field: &Heightfield,
        weights: [f64; 3],
        limits: &Limits,
    ) -> Result<Self, PlanError> {
        check_weights(&weights)?;
        let (height, slope) = (HeightVariation::default(), Slope::default());
        let scales = Self::terrain_scales(field, limits, &height, &slope)?;
        Self::with_parts(weights, scales, height, slope)
    }

    /// The mean cost per planar metre of [`Distance`], `height` and `slope` over all the grid
    /// edges of `field` that `limits` allow; 1 for a metric whose mean is 0 (or when no edge
    /// is traversable).
    pub fn terrain_scales(
        field: &Heightfield,
        limits: &Limits,
        height: &HeightVariation,
        slope: &Slope,
    ) -> Result<[f64; 3], PlanError> {
        height.validate()?;
        slope.validate()?;
        let graph = crate::grid::graph::Graph::new(field, limits)?;
        let g = field.grid();
        let mut sums = [0.0f64; 3];
        let mut planar = 0.0f64;
        graph.for_each_edge(field, |a, b| {
            let pa = g.node_position(a.0, a.1);
            let pb = g.node_position(b.0, b.1);
            let (pa, pb) = (Point2::new(pa[0], pa[1]), Point2::new(pb[0], pb[1]));
            let costs = [
                Distance.grid_edge_cost(field, a, b),
                height.grid_edge_cost(field, a, b),
                slope.grid_edge_cost(field, a, b),
            ];
            if let [Some(d), Some(h), Some(s)] = costs {
                sums[0] += d;
                sums[1] += h;
                sums[2] += s;
                planar += (pb - pa).norm();
            }
        });
        Ok(sums.map(|s| {
            let mean = s / planar;
            if mean.is_finite() && mean > 0.0 {
                mean
            } else {
                1.0
            }
        }))
    }

    /// The weights `(β1, β2, β3)` of distance, height and slope.
    pub fn weights(&self) -> [f64; 3] {
        self.weights
    }

    /// The traversability term and its weight β4, if the metric has one
    /// ([`Combined::with_traversability`]).
    pub fn traversability(&self) -> Option<(Traversability, f64)> {
        self.traversability
    }

    #[inline]
    fn plus_traversability(
        &self,
        base: f64,
        field: &Heightfield,
        a: Point2<f64>,
        b: Point2<f64>,
    ) -> Option<f64> {
        match &self.traversability {
            None => Some(base),
            Some((t, w)) => Some(base + w * t.segment_cost(field, a, b)?),
        }
    }

    /// The scales `(s1, s2, s3)` the three terms are divided by.
    pub fn scales(&self) -> [f64; 3] {
        self.scales
    }

    /// The height-variation part.
    pub fn height(&self) -> HeightVariation {
        self.height
    }

    /// The slope part.
    pub fn slope(&self) -> Slope {
        self.slope
    }
}

impl Metric for Combined {
    fn name(&self) -> &str {
        "combined"
    }

    #[inline]
    fn segment_cost(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> Option<f64> {
        if self.height.rule == HeightRule::ThreePoint && self.slope.rule == SlopeRule::Analytic {
            // The three parts sample the same three points: sample them once. Bit-identical to
            // the sum of the parts' own segment costs.
            let sa = field.sample(a)?;
            let sm = field.sample(nalgebra::center(&a, &b))?;
            let sb = field.sample(b)?;
            let planar2 = (b - a).norm_squared();
            let dh = sb.height - sa.height;
            let d = (planar2 + dh * dh).sqrt();
            let (ga, gm, gb) = (sa.gradient.norm(), sm.gradient.norm(), sb.gradient.norm());
            let h = planar2.sqrt() * (ga + gm + gb) / 3.0;
            let (ta, tm, tb) = (
                ga.atan().to_degrees(),
                gm.atan().to_degrees(),
                gb.atan().to_degrees(),
            );
            let s = ta + tm + tb + ta.max(tm).max(tb);
            return self.plus_traversability(
                self.k[0] * d + self.k[1] * h + self.k[2] * s,
                field,
                a,
                b,
            );
        }
        let d = Distance.segment_cost(field, a, b)?;
        let h = self.height.segment_cost(field, a, b)?;
        let s = self.slope.segment_cost(field, a, b)?;
        self.plus_traversability(self.k[0] * d + self.k[1] * h + self.k[2] * s, field, a, b)
    }

    /// `β1/s1` times the distance bound (the height and slope parts are bounded by 0), plus
    /// β4 times the traversability part's bound (the planar distance). A sum of admissible,
    /// consistent bounds of the parts is admissible and consistent for the sum.
    #[inline]
    fn lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        let d = self.k[0] * Distance.lower_bound(a, b);
        match &self.traversability {
            None => d,
            Some((t, w)) => d + w * t.lower_bound(a, b),
        }
    }

    /// The same sum, with the distance part from `planar_sq`.
    #[inline]
    fn lower_bound_planar_sq(&self, a: Point3<f64>, b: Point3<f64>, planar_sq: f64) -> f64 {
        let d = self.k[0] * Distance.lower_bound_planar_sq(a, b, planar_sq);
        match &self.traversability {
            None => d,
            Some((t, w)) => d + w * t.lower_bound(a, b),
        }
    }

    /// `β1/s1` times the distance part's grid bound, plus β4 times the traversability part's.
    #[inline]
    fn grid_lower_bound(&self, a: Point3<f64>, b: Point3<f64>) -> f64 {
        let d = self.k[0] * Distance.grid_lower_bound(a, b);
        match &self.traversability {
            None => d,
            Some((t, w)) => d + w * t.grid_lower_bound(a, b),
        }
    }

    fn lower_bound_is_symmetric(&self) -> bool {
        true
    }

    fn planar_rate(&self) -> f64 {
        match &self.traversability {
            None => self.k[0],
            Some((t, w)) => self.k[0] + w * t.planar_rate(),
        }
    }

    fn validate(&self) -> Result<(), PlanError> {
        check_scales(self.scales)?;
        self.height.validate()?;
        self.slope.validate()?;
        match &self.traversability {
            None => check_weights(&self.weights),
            Some((t, w)) => {
                check_weights(&[self.weights[0], self.weights[1], self.weights[2], *w])?;
                t.validate()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::{bumpy, field_of};
    use approx::assert_relative_eq;
    use roughplan_terrain::Interpolation;

    #[test]
    fn weights_and_scales_are_validated() {
        for w in [
            [0.5, 0.5, 0.0],
            [0.5, 0.4, 0.2],
            [f64::NAN, 0.5, 0.5],
            [-0.1, 0.6, 0.5],
        ] {
            assert!(
                matches!(
                    Combined::with_scales(w, [1.0; 3]),
                    Err(PlanError::InvalidParameter {
                        name: "weights",
                        ..
                    })
                ),
                "{w:?}"
            );
        }
        assert!(matches!(
            Combined::with_scales([0.2, 0.3, 0.5], [1.0, 0.0, 1.0]),
            Err(PlanError::InvalidParameter { name: "scales", .. })
        ));
        assert!(Combined::with_scales([0.2, 0.3, 0.5 + 5e-10], [1.0, 2.0, 3.0]).is_ok());
    }

    #[test]
    fn cost_is_the_weighted_sum_of_the_parts() {
        let field = field_of(bumpy, 20, 0.25, [0.0, 0.0], Interpolation::Bicubic);
        let (a, b) = (Point2::new(0.3, 0.4), Point2::new(3.1, 2.2));
        let d = Distance.segment_cost(&field, a, b).unwrap();
        let h = HeightVariation::default()
            .segment_cost(&field, a, b)
            .unwrap();
        let s = Slope::default().segment_cost(&field, a, b).unwrap();
        let c = Combined::with_scales([0.2, 0.3, 0.5], [1.5, 0.25, 40.0]).unwrap();
        assert_relative_eq!(
            c.segment_cost(&field, a, b).unwrap(),
            0.2 * d / 1.5 + 0.3 * h / 0.25 + 0.5 * s / 40.0,
            max_relative = 1e-14
        );
        // The general path (other rules) agrees with the parts too.
        let parts = Combined::with_parts(
            [0.2, 0.3, 0.5],
            [1.5, 0.25, 40.0],
            HeightVariation::subsampled(None),
            Slope::paper(),
        )
        .unwrap();
        let h2 = HeightVariation::subsampled(None)
            .segment_cost(&field, a, b)
            .unwrap();
        let s2 = Slope::paper().segment_cost(&field, a, b).unwrap();
        assert_relative_eq!(
            parts.segment_cost(&field, a, b).unwrap(),
            0.2 * d / 1.5 + 0.3 * h2 / 0.25 + 0.5 * s2 / 40.0,
            max_relative = 1e-14
        );
    }

    #[test]
    fn the_traversability_term_adds_its_weighted_cost() {
        let field = field_of(bumpy, 40, 0.25, [0.0, 0.0], Interpolation::Bicubic);
        let (a, b) = (Point2::new(3.3, 3.4), Point2::new(6.1, 5.2));
        let three = Combined::with_scales([0.2, 0.3, 0.5], [1.5, 0.25, 40.0]).unwrap();
        let t = Traversability::default();
        let four = three.with_traversability([0.1, 0.2, 0.3, 0.4], t).unwrap();
        let d = Distance.segment_cost(&field, a, b).unwrap();
        let h = HeightVariation::default()
            .segment_cost(&field, a, b)
            .unwrap();
        let s = Slope::default().segment_cost(&field, a, b).unwrap();
        let r = t.segment_cost(&field, a, b).unwrap();
        assert!(r > (b - a).norm(), "the bumps carry some risk: {r}");
        assert_relative_eq!(
            four.segment_cost(&field, a, b).unwrap(),
            0.1 * d / 1.5 + 0.2 * h / 0.25 + 0.3 * s / 40.0 + 0.4 * r,
            max_relative = 1e-14
        );
        assert_eq!(four.weights(), [0.1, 0.2, 0.3]);
        assert_eq!(four.scales(), three.scales());
        assert_eq!(four.traversability(), Some((t, 0.4)));
        assert_eq!(three.traversability(), None);
        assert!(four.validate().is_ok());
        // Bounds: the distance part's plus the planar distance's share.
        let lift = |p: Point2<f64>| Point3::new(p.x, p.y, field.height(p).unwrap());
        let lb = four.lower_bound(lift(a), lift(b));
        assert_relative_eq!(
            lb,
            0.1 / 1.5 * Distance.lower_bound(lift(a), lift(b)) + 0.4 * (b - a).norm(),
            max_relative = 1e-14
        );
        assert!(lb <= four.segment_cost(&field, a, b).unwrap());
        assert_relative_eq!(four.planar_rate(), 0.1 / 1.5 + 0.4, max_relative = 1e-14);
        // The footprint leaves the terrain near its border: undefined, like the part.
        let (a, b) = (Point2::new(0.05, 0.05), Point2::new(1.0, 0.05));
        assert_eq!(t.segment_cost(&field, a, b), None);
        assert_eq!(four.segment_cost(&field, a, b), None);
        assert!(three.segment_cost(&field, a, b).is_some());
    }

    #[test]
    fn four_weights_are_validated() {
        let three = Combined::with_scales([0.2, 0.3, 0.5], [1.0; 3]).unwrap();
        let t = Traversability::default();
        for w in [
            [0.25, 0.25, 0.25, 0.0],
            [0.25, 0.25, 0.25, 0.3],
            [0.25, 0.25, f64::NAN, 0.25],
        ] {
            match three.with_traversability(w, t) {
                Err(PlanError::InvalidParameter { name, value, .. }) => {
                    assert_eq!(name, "weights");
                    assert_eq!(value.matches(", ").count(), 3, "all four named: {value}");
                }
                other => panic!("{w:?}: {other:?}"),
            }
        }
        let bad = Traversability { weight: -1.0, ..t };
        assert!(three.with_traversability([0.25; 4], bad).is_err());
    }

    #[test]
    fn terrain_scales_are_mean_costs_per_metre() {
        // On a plane of gradient t: D per planar metre = sqrt(1 + t^2 cos^2) varies by direction,
        // H per metre = t, S per edge = 4θ.
        let t = 0.2f64;
        let field = field_of(|x, _| t * x, 6, 0.5, [0.0, 0.0], Interpolation::Bicubic);
        let c = Combined::for_terrain(&field, [0.4, 0.3, 0.3], &Limits::none()).unwrap();
        let s = c.scales();
        assert_relative_eq!(s[1], t, max_relative = 1e-9);
        assert!(s[0] > 1.0 && s[0] < (1.0 + t * t).sqrt());
        // Mean edge length over 5*6 + 6*5 axis edges of 0.5 m and 2*25 diagonals of 0.5*sqrt(2).
        let mean_len = (60.0 * 0.5 + 50.0 * 0.5 * 2f64.sqrt()) / 110.0;
        assert_relative_eq!(
            s[2],
            4.0 * t.atan().to_degrees() / mean_len,
            max_relative = 1e-9
        );
        // Flat ground: H and S cost nothing, their scales fall back to 1.
        let flat = field_of(|_, _| 1.0, 6, 0.5, [0.0, 0.0], Interpolation::Bicubic);
        let c = Combined::for_terrain(&flat, [0.4, 0.3, 0.3], &Limits::none()).unwrap();
        assert_relative_eq!(c.scales()[0], 1.0, max_relative = 1e-12);
        assert_eq!(&c.scales()[1..], &[1.0, 1.0]);
    }
}
