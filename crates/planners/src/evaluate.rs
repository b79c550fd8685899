//! One evaluator that measures any path in every metric, the same way for every planner.

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use crate::metric::{lerp, pieces};
use crate::{Distance, Energy, HeightVariation, Metric, PlanError, Slope};

/// Anything that has a planar position: a path vertex. Heights are always re-read from the
/// heightfield, so a `Point3`'s z is ignored.
pub trait PathPoint {
    /// The planar position.
    fn xy(&self) -> Point2<f64>;
}

impl PathPoint for Point2<f64> {
    fn xy(&self) -> Point2<f64> {
        *self
    }
}
impl PathPoint for Point3<f64> {
    fn xy(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }
}
impl PathPoint for [f64; 2] {
    fn xy(&self) -> Point2<f64> {
        Point2::new(self[0], self[1])
    }
}
impl PathPoint for [f64; 3] {
    fn xy(&self) -> Point2<f64> {
        Point2::new(self[0], self[1])
    }
}

/// The paper's Table 1 columns for one path, plus energy and any extra metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Total 3D distance ([`Distance`]), metres.
    pub distance: f64,
    /// Total planar length, metres.
    pub planar_length: f64,
    /// Total height variation ([`HeightVariation`], three-point rule, planar length), metres.
    pub height_variation: f64,
    /// Total inclination: the [`Slope`] metric summed over the segments, degrees.
    pub inclination_deg: f64,
    /// The largest slope angle along the path, degrees: the exact maximum over every point of
    /// every segment ([`Heightfield::max_slope_along`], to 1e-9 degrees), not over samples.
    pub max_slope_deg: f64,
    /// Energy ([`Energy::default`]), joules.
    pub energy_j: f64,
    /// Number of path points after resampling.
    pub samples: usize,
    /// `(name, total cost)` of each extra metric passed to [`evaluate_with`], in order.
    pub metrics: Vec<(String, f64)>,
}

/// Evaluates `path` on `field`: see [`evaluate_with`].
pub fn evaluate<P: PathPoint>(
    path: &[P],
    field: &Heightfield,
    step: Option<f64>,
) -> Result<Evaluation, PlanError> {
    evaluate_with(path, field, step, &[])
}

/// Evaluates `path` (a polyline; heights re-read from `field`) in the paper's Table 1 columns,
/// energy, and each metric of `metrics`.
///
/// With `step = Some(s)` every segment is cut into `ceil(length / s)` equal pieces first, so
/// that paths from different planners are measured at one sampling density (the height and
/// inclination totals depend on it). With `None` the vertices are used as they are: the
/// planner's own sampling, so a planner's reported cost equals this evaluator's cost of its
/// path in the same metric. Repeated consecutive points are skipped (they are no motion).
///
/// Errors: an empty path, a non-positive step, a vertex where the terrain has no height
/// (naming its index), a segment that leaves the known area (naming it).
pub fn evaluate_with<P: PathPoint>(
    path: &[P],
    field: &Heightfield,
    step: Option<f64>,
    metrics: &[&dyn Metric],
) -> Result<Evaluation, PlanError> {
    let points = resample(path, field, step)?;
    let slope = Slope::default();
    let builtin: [&dyn Metric; 4] = [
        &Distance,
        &HeightVariation::three_point(),
        &slope,
        &Energy::default(),
    ];
    let mut totals = vec![0.0; builtin.len() + metrics.len()];
    let mut planar_length = 0.0;
    let mut max_slope_deg = field.slope(points[0].0).map_or(f64::NAN, f64::to_degrees);
    for w in points.windows(2) {
        let ((a, _), (b, seg)) = (w[0], w[1]);
        let leaves = || {
            PlanError::invalid(
                "path",
                format!("segment {seg} from point {seg} to point {}", seg + 1),
                "a path inside the known area of the terrain",
            )
        };
        for (total, m) in totals.iter_mut().zip(builtin.iter().chain(metrics)) {
            *total += m.segment_cost(field, a, b).ok_or_else(leaves)?;
        }
        planar_length += (b - a).norm();
    }
    // The exact maximum along each input segment (the resampled pieces cover the same points).
    for w in path.windows(2) {
        let (a, b) = (w[0].xy(), w[1].xy());
        if a != b {
            let at = field.max_slope_along(a, b).map_err(|_| {
                PlanError::invalid(
                    "path",
                    "a segment that leaves the known area",
                    "a path inside the known area of the terrain",
                )
            })?;
            max_slope_deg = max_slope_deg.max(at.slope_deg);
        }
    }
    Ok(Evaluation {
        distance: totals[0],
        planar_length,
        height_variation: totals[1],
        inclination_deg: totals[2],
        max_slope_deg,
        energy_j: totals[3],
        samples: points.len(),
        metrics: metrics
            .iter()
            .zip(&totals[builtin.len()..])
            .map(|(m, &c)| (m.name().to_string(), c))
            .collect(),
    })
}

/// The total cost of `path` in `metric`, resampled as in [`evaluate_with`].
pub fn path_cost<P: PathPoint, M: Metric + ?Sized>(
    path: &[P],
    field: &Heightfield,
    step: Option<f64>,
    metric: &M,
) -> Result<f64, PlanError> {
    metric.validate()?;
    let points = resample(path, field, step)?;
    let mut total = 0.0;
    for w in points.windows(2) {
        let ((a, _), (b, seg)) = (w[0], w[1]);
        total += metric.segment_cost(field, a, b).ok_or_else(|| {
            PlanError::invalid(
                "path",
                format!("segment {seg} from point {seg} to point {}", seg + 1),
                "a path inside the known area of the terrain",
            )
        })?;
    }
    Ok(total)
}

/// The resampled points, each with the index of the input segment it ends (0 for the first).
/// Most samples the evaluator makes of one path (a guard against a step that is too small).
pub const MAX_SAMPLES: usize = 20_000_000;

fn resample<P: PathPoint>(
    path: &[P],
    field: &Heightfield,
    step: Option<f64>,
) -> Result<Vec<(Point2<f64>, usize)>, PlanError> {
    if path.is_empty() {
        return Err(PlanError::invalid("path", "0 points", "at least one point"));
    }
    if let Some(s) = step
        && !(s.is_finite() && s > 0.0)
    {
        return Err(PlanError::invalid(
            "step",
            s,
            "a finite resampling step in metres > 0, or None for the path's own vertices",
        ));
    }
    for (i, p) in path.iter().enumerate() {
        let q = p.xy();
        if field.height(q).is_none() {
            return Err(PlanError::invalid(
                "path",
                format!("point {i} = ({}, {})", q.x, q.y),
                "points where the terrain has a height (inside the bounds, on a known cell)",
            ));
        }
    }
    if let Some(s) = step {
        let total: f64 = path
            .windows(2)
            .map(|w| pieces((w[1].xy() - w[0].xy()).norm(), s) as f64)
            .sum();
        if total > MAX_SAMPLES as f64 {
            return Err(PlanError::invalid(
                "step",
                s,
                format!(
                    "a step that cuts the path into at most {MAX_SAMPLES} samples (this one gives {total:.0}); use a larger step"
                ),
            ));
        }
    }
    let mut out = vec![(path[0].xy(), 0)];
    for (i, w) in path.windows(2).enumerate() {
        let (a, b) = (w[0].xy(), w[1].xy());
        if a == b {
            continue;
        }
        let n = step.map_or(1, |s| pieces((b - a).norm(), s));
        out.extend((1..=n).map(|j| (lerp(a, b, j, n), i)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::field_of;
    use approx::assert_relative_eq;
    use roughplan_terrain::{ElevationGrid, Interpolation};

    #[test]
    fn a_straight_climb_on_a_plane_has_the_closed_form_columns() {
        let t = 0.25f64;
        let field = field_of(|x, _| t * x, 21, 0.5, [0.0, 0.0], Interpolation::Bicubic);
        let path = [
            Point2::new(1.0, 2.0),
            Point2::new(5.0, 2.0),
            Point2::new(5.0, 7.0),
        ];
        let deg = t.atan().to_degrees();
        for step in [None, Some(0.3), Some(2.0)] {
            let e = evaluate(&path, &field, step).unwrap();
            assert_relative_eq!(e.planar_length, 9.0, max_relative = 1e-12);
            assert_relative_eq!(
                e.distance,
                4.0 * (1.0 + t * t).sqrt() + 5.0,
                max_relative = 1e-12
            );
            assert_relative_eq!(e.height_variation, t * 9.0, max_relative = 1e-10);
            assert_relative_eq!(e.max_slope_deg, deg, max_relative = 1e-10);
            let segments = (e.samples - 1) as f64;
            assert_relative_eq!(
                e.inclination_deg,
                4.0 * deg * segments,
                max_relative = 1e-10
            );
            assert_relative_eq!(
                e.energy_j,
                30.0 * 9.81 * (t * 4.0 + 0.1 * 9.0),
                max_relative = 1e-10
            );
        }
        assert_eq!(evaluate(&path, &field, None).unwrap().samples, 3);
        assert_eq!(
            evaluate(&path, &field, Some(0.3)).unwrap().samples,
            1 + 14 + 17
        );
    }

    #[test]
    fn extra_metrics_and_point_types() {
        let field = field_of(
            |x, y| 0.1 * x * y,
            11,
            0.5,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let p3 = [
            Point3::new(0.5, 0.5, 99.0),
            Point3::new(3.0, 4.0, -5.0),
            Point3::new(3.0, 4.0, 0.0),
        ];
        let arr = [[0.5, 0.5], [3.0, 4.0]];
        let e3 = evaluate_with(&p3, &field, Some(0.2), &[&Distance, &Slope::paper()]).unwrap();
        let e2 = evaluate_with(&arr, &field, Some(0.2), &[&Distance, &Slope::paper()]).unwrap();
        assert_eq!(e3, e2, "z is ignored and repeated points are skipped");
        assert_eq!(e3.metrics[0], ("distance".to_string(), e3.distance));
        assert_eq!(e3.metrics[1].0, "slope");
        // The paper's stencil is off-centre: close to the analytic slope, not equal.
        assert_relative_eq!(e3.metrics[1].1, e3.inclination_deg, max_relative = 1e-3);
        assert_eq!(
            path_cost(&arr, &field, Some(0.2), &Distance).unwrap(),
            e3.distance
        );
        let one = evaluate(&[[1.0, 1.0]], &field, None).unwrap();
        assert_eq!((one.distance, one.samples), (0.0, 1));
    }

    /// The maximum slope is the exact one along the path: at least the slope sampled every
    /// 1e-4 of each segment, and attained (within 1e-4 degrees of the best sample, which lies
    /// within 1e-4 of a segment of the maximum on this smooth terrain), whatever the step.
    #[test]
    fn max_slope_is_the_maximum_along_the_path_not_over_samples() {
        let field = field_of(
            |x, y| 0.6 * (1.7 * x).sin() * (1.3 * y).cos() + 0.2 * (3.1 * y + x).sin(),
            21,
            0.5,
            [0.0, 0.0],
            Interpolation::Bicubic,
        );
        let path = [[0.3, 0.4], [6.2, 2.9], [7.7, 9.1], [1.1, 8.8]];
        let mut sampled = 0.0f64;
        for w in path.windows(2) {
            let (a, b) = (w[0].xy(), w[1].xy());
            for i in 0..=10_000 {
                let p = a + (b - a) * (i as f64 / 10_000.0);
                sampled = sampled.max(field.slope(p).unwrap().to_degrees());
            }
        }
        for step in [None, Some(0.5), Some(0.05)] {
            let e = evaluate(&path, &field, step).unwrap();
            assert!(
                e.max_slope_deg >= sampled - 1e-9,
                "{step:?}: {} vs {sampled}",
                e.max_slope_deg
            );
            assert!(
                e.max_slope_deg <= sampled + 1e-4,
                "{step:?}: {} vs {sampled}",
                e.max_slope_deg
            );
        }
        // The vertices alone (the former midpoint-and-ends sampling) see less.
        let coarse = path
            .iter()
            .map(|p| field.slope(p.xy()).unwrap().to_degrees())
            .fold(0.0, f64::max);
        assert!(coarse < sampled - 1.0, "{coarse} {sampled}");
    }

    #[test]
    fn errors_name_the_point_or_segment() {
        let mut h = vec![0.0; 36];
        h[3 * 6 + 3] = f64::NAN;
        let field = Heightfield::new(
            ElevationGrid::from_heights(h, 6, 6, 1.0, [0.0, 0.0]).unwrap(),
            Interpolation::Bicubic,
        );
        let err = evaluate(&[[0.5, 0.5], [1.0, 1.0], [9.0, 1.0]], &field, None).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid path = point 2 = (9, 1): expected points where the terrain has a height (inside the bounds, on a known cell)"
        );
        let err = evaluate(&[[0.5, 0.5], [1.0, 1.0], [3.5, 3.5]], &field, None).unwrap_err();
        assert!(err.to_string().contains("point 2"), "{err}");
        let err = evaluate(
            &[[0.5, 0.5], [1.0, 1.0], [1.0, 3.0], [5.0, 3.0], [5.0, 1.0]],
            &field,
            Some(0.5),
        )
        .unwrap_err();
        assert!(
            err.to_string()
                .contains("segment 2 from point 2 to point 3"),
            "{err}"
        );
        assert!(matches!(
            evaluate::<[f64; 2]>(&[], &field, None),
            Err(PlanError::InvalidParameter { name: "path", .. })
        ));
        assert!(matches!(
            evaluate(&[[0.5, 0.5]], &field, Some(0.0)),
            Err(PlanError::InvalidParameter { name: "step", .. })
        ));
    }
}
