//! Path shortcutting: straight segments in place of sub-paths, when they cost less.

use std::time::Instant;

use nalgebra::Point3;
use roughplan_terrain::Heightfield;

use crate::{Limits, Metric, PathPoint, PlanError, PlanResult};

/// How many vertices ahead a pass looks for a shortcut.
pub const SHORTCUT_WINDOW: usize = 64;
/// Most passes over the path.
pub const SHORTCUT_PASSES: usize = 16;

/// Shortens `path` in `metric` by replacing sub-paths with straight segments between its
/// vertices, wherever that lowers the cost and the straight segment passes
/// [`Limits::segment_allowed`] (the check every planner's segments pass).
///
/// Each pass finds, by dynamic programming over the path's vertices, the cheapest path
/// through a subsequence of them in which every segment is either one of the current path's
/// own segments or a traversable straight segment spanning at most [`SHORTCUT_WINDOW`]
/// vertices; a shortcut is taken only when it is strictly cheaper (ties keep the earlier
/// path). Passes repeat on the shortened path, so later shortcuts can span more of the
/// original, until a pass changes nothing or after [`SHORTCUT_PASSES`] passes. The result
/// is deterministic (no randomness, a fixed order), never costs more than the input, and
/// keeps the first and last point; its points lie on the terrain (z = height; any z given
/// is ignored). `nodes_expanded` counts the straight segments tried.
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::{Distance, Limits, dijkstra, shortcut};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
///
/// let grid = synthetic(SyntheticKind::Incline { angle_deg: 10.0 }, [10.0, 10.0], 0.5, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bicubic);
/// let d = dijkstra(&field, (Point2::new(0.2, 0.3), Point2::new(9.0, 6.4)), &Distance, &Limits::none()).unwrap();
/// let s = shortcut(&d.path, &field, &Distance, &Limits::none()).unwrap();
/// assert!(s.cost < d.cost && s.path.len() < d.path.len());
/// assert_eq!(s.path[0], d.path[0]);
/// ```
///
/// Errors: invalid metric parameters or limits; an empty path; a point where the terrain has
/// no height, or a segment of the input that leaves the known area or breaks a limit (naming
/// it: the result keeps within the limits, so the input must too); a negative or NaN cost.
pub fn shortcut<P: PathPoint, M: Metric + ?Sized>(
    path: &[P],
    field: &Heightfield,
    metric: &M,
    limits: &Limits,
) -> Result<PlanResult, PlanError> {
    let clock = Instant::now();
    metric.validate()?;
    let prepared = limits.prepare()?;
    if path.is_empty() {
        return Err(PlanError::invalid("path", "0 points", "at least one point"));
    }
    let mut points: Vec<Point3<f64>> = Vec::with_capacity(path.len());
    for (i, p) in path.iter().enumerate() {
        let q = p.xy();
        let Some(z) = field.height(q) else {
            return Err(PlanError::invalid(
                "path",
                format!("point {i} = ({}, {})", q.x, q.y),
                "points where the terrain has a height (inside the bounds, on a known cell)",
            ));
        };
        // Repeated points are no motion: keep one.
        if points.last().is_none_or(|l: &Point3<f64>| l.xy() != q) {
            points.push(Point3::new(q.x, q.y, z));
        }
    }
    let cost_of = |a: Point3<f64>, b: Point3<f64>| -> Result<Option<f64>, PlanError> {
        match metric.segment_cost_on_terrain(field, a, b) {
            Some(c) if c.is_nan() || c < 0.0 => Err(PlanError::invalid(
                "metric cost",
                format!(
                    "{c} on the segment ({}, {}) -> ({}, {}) of metric {:?}",
                    a.x,
                    a.y,
                    b.x,
                    b.y,
                    metric.name()
                ),
                "a cost >= 0",
            )),
            c => Ok(c),
        }
    };
    // The input's own segments: within the known area and the limits.
    let mut seg = Vec::with_capacity(points.len());
    for (i, w) in points.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let allowed = prepared.segment_allowed(field, a.xy(), b.xy());
        match cost_of(a, b)? {
            Some(c) if allowed => seg.push(c),
            _ => {
                return Err(PlanError::invalid(
                    "path",
                    format!("segment {i} from ({}, {}) to ({}, {})", a.x, a.y, b.x, b.y),
                    "a path whose segments stay in the known area and within the limits",
                ));
            }
        }
    }
    let mut tried = 0usize;
    for _ in 0..SHORTCUT_PASSES {
        let n = points.len();
        // best[j]: the cheapest cost to vertex j; from[j]: its predecessor.
        let mut best = vec![f64::INFINITY; n];
        let mut from = vec![usize::MAX; n];
        let mut via = vec![0.0; n];
        best[0] = 0.0;
        for i in 0..n.saturating_sub(1) {
            let bi = best[i];
            // The path's own segment.
            let own = bi + seg[i];
            if own < best[i + 1] {
                best[i + 1] = own;
                from[i + 1] = i;
                via[i + 1] = seg[i];
            }
            for j in i + 2..n.min(i + 1 + SHORTCUT_WINDOW) {
                tried += 1;
                let (a, b) = (points[i], points[j]);
                let Some(c) = cost_of(a, b)? else {
                    continue;
                };
                if bi + c < best[j] && prepared.segment_allowed(field, a.xy(), b.xy()) {
                    best[j] = bi + c;
                    from[j] = i;
                    via[j] = c;
                }
            }
        }
        let mut chain = vec![n - 1];
        while let Some(&j) = chain.last()
            && j != 0
        {
            chain.push(from[j]);
        }
        chain.reverse();
        if chain.len() == n {
            break;
        }
        let next_seg: Vec<f64> = chain[1..].iter().map(|&j| via[j]).collect();
        points = chain.iter().map(|&j| points[j]).collect();
        seg = next_seg;
    }
    let cost = seg.iter().sum();
    Ok(PlanResult {
        path: points,
        cost,
        found: true,
        nodes_expanded: tried,
        seconds: clock.elapsed().as_secs_f64(),
    })
}
