//! Planar polylines: closest points, arc length, tangents.

use nalgebra::{Point2, Point3, Vector2};

use crate::SimError;

/// Consecutive vertices closer than this (metres) are merged.
const MERGE_DISTANCE: f64 = 1e-9;

/// The closest point of a polyline to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Closest {
    /// Segment index `i` (between vertices `i` and `i + 1`).
    pub segment: usize,
    /// Position along the segment, in `[0, 1]`.
    pub t: f64,
    /// The closest point.
    pub point: Point2<f64>,
    /// Arc length from the first vertex to the closest point.
    pub s: f64,
    /// Distance from the query point.
    pub distance: f64,
}

/// A planar polyline with at least one segment of positive length.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Polyline {
    points: Vec<Point2<f64>>,
    /// `cum[i]` = arc length from vertex 0 to vertex `i`.
    cum: Vec<f64>,
}

impl Polyline {
    /// Builds the planar polyline of a path (heights are ignored), merging repeated vertices.
    pub fn from_path(path: &[Point3<f64>]) -> Result<Self, SimError> {
        if path.len() < 2 {
            return Err(SimError::InvalidPath {
                message: format!("{} point(s); a path needs at least 2", path.len()),
            });
        }
        if let Some(i) = path
            .iter()
            .position(|p| !(p.x.is_finite() && p.y.is_finite()))
        {
            let p = path[i];
            return Err(SimError::InvalidPath {
                message: format!(
                    "point {i} is ({}, {}, {}); expected finite x and y",
                    p.x, p.y, p.z
                ),
            });
        }
        Self::new(path.iter().map(|p| Point2::new(p.x, p.y)).collect())
    }

    /// Builds a polyline from planar points (finite), merging repeated vertices.
    pub fn new(raw: Vec<Point2<f64>>) -> Result<Self, SimError> {
        let mut points: Vec<Point2<f64>> = Vec::with_capacity(raw.len());
        for p in raw {
            if points
                .last()
                .is_none_or(|q| (p - q).norm() > MERGE_DISTANCE)
            {
                points.push(p);
            }
        }
        if points.len() < 2 {
            return Err(SimError::InvalidPath {
                message: "all points coincide; a path needs a positive length".into(),
            });
        }
        let mut cum = Vec::with_capacity(points.len());
        cum.push(0.0);
        for w in points.windows(2) {
            let last = *cum.last().unwrap_or(&0.0);
            cum.push(last + (w[1] - w[0]).norm());
        }
        Ok(Polyline { points, cum })
    }

    /// The vertices.
    pub fn points(&self) -> &[Point2<f64>] {
        &self.points
    }

    /// Number of segments.
    pub fn segments(&self) -> usize {
        self.points.len() - 1
    }

    /// Total length.
    pub fn length(&self) -> f64 {
        self.cum[self.cum.len() - 1]
    }

    /// Last vertex.
    pub fn end(&self) -> Point2<f64> {
        self.points[self.points.len() - 1]
    }

    /// The point at arc length `s` (clamped to the polyline).
    pub fn point_at(&self, s: f64) -> Point2<f64> {
        let s = s.clamp(0.0, self.length());
        let i = self.cum[1..]
            .partition_point(|&c| c < s)
            .min(self.segments() - 1);
        self.points[i] + self.direction(i) * (s - self.cum[i])
    }

    /// Unit direction of segment `i`.
    pub fn direction(&self, i: usize) -> Vector2<f64> {
        (self.points[i + 1] - self.points[i]) / (self.cum[i + 1] - self.cum[i])
    }

    /// The same polyline with a straight extension of `length` beyond its last vertex, along the
    /// direction from the point `approach` before the end (along the polyline) to the end: the
    /// final approach, which a short last segment (a grid path's hop onto its goal) does not
    /// turn.
    pub fn extended(&self, length: f64, approach: f64) -> Polyline {
        let mut points = self.points.clone();
        let mut cum = self.cum.clone();
        let chord = self.end() - self.point_at(self.length() - approach);
        let d = if chord.norm() > 1e-9 {
            chord.normalize()
        } else {
            self.direction(self.segments() - 1)
        };
        points.push(self.end() + d * length);
        cum.push(self.length() + length);
        Polyline { points, cum }
    }

    /// The closest point on segment `i`.
    fn closest_on(&self, i: usize, p: Point2<f64>) -> Closest {
        let a = self.points[i];
        let len = self.cum[i + 1] - self.cum[i];
        let d = (self.points[i + 1] - a) / len;
        let along = (p - a).dot(&d).clamp(0.0, len);
        let point = a + d * along;
        Closest {
            segment: i,
            t: along / len,
            point,
            s: self.cum[i] + along,
            distance: (p - point).norm(),
        }
    }

    /// The closest point over all segments (the first one on ties).
    pub fn closest(&self, p: Point2<f64>) -> Closest {
        self.closest_in(p, 0, self.segments())
    }

    /// The closest point over segments `first..last` (clamped to the polyline).
    fn closest_in(&self, p: Point2<f64>, first: usize, last: usize) -> Closest {
        let last = last.min(self.segments()).max(first + 1);
        let mut best = self.closest_on(first, p);
        for i in first + 1..last {
            let c = self.closest_on(i, p);
            if c.distance < best.distance {
                best = c;
            }
        }
        best
    }

    /// The closest point on segment `i` with arc length `>= s_min`.
    fn closest_at_or_after(&self, p: Point2<f64>, i: usize, s_min: f64) -> Closest {
        let mut c = self.closest_on(i, p);
        if c.s < s_min {
            let a = self.points[i];
            let len = self.cum[i + 1] - self.cum[i];
            let along = (s_min - self.cum[i]).clamp(0.0, len);
            let point = a + self.direction(i) * along;
            c = Closest {
                segment: i,
                t: along / len,
                point,
                s: self.cum[i] + along,
                distance: (p - point).norm(),
            };
        }
        c
    }

    /// The closest point with arc length in `[s_from, ∞)` on the segments whose arc-length
    /// range overlaps `[s_from, s_to]`.
    pub fn closest_in_window(&self, p: Point2<f64>, s_from: f64, s_to: f64) -> Closest {
        // First segment whose end lies at or after s_from; last whose start lies at or before s_to.
        let first = self.cum[1..].partition_point(|&c| c < s_from);
        let first = first.min(self.segments() - 1);
        let last = self
            .cum
            .partition_point(|&c| c <= s_to)
            .clamp(first + 1, self.segments());
        let mut best = self.closest_at_or_after(p, first, s_from);
        for i in first + 1..last {
            let c = self.closest_on(i, p);
            if c.distance < best.distance {
                best = c;
            }
        }
        best
    }

    /// The path's unit tangent at a closest point: the segment's direction, or, at a vertex
    /// shared by two segments, the bisector of their directions (so the field turns smoothly
    /// around corners).
    pub fn tangent(&self, c: &Closest) -> Vector2<f64> {
        let d = self.direction(c.segment);
        const AT_VERTEX: f64 = 1e-9;
        let other = if c.t >= 1.0 - AT_VERTEX && c.segment + 1 < self.segments() {
            Some(self.direction(c.segment + 1))
        } else if c.t <= AT_VERTEX && c.segment > 0 {
            Some(self.direction(c.segment - 1))
        } else {
            None
        };
        match other {
            Some(o) => {
                let b = d + o;
                let n = b.norm();
                if n > 1e-9 { b / n } else { d }
            }
            None => d,
        }
    }
}

/// Follows the progress of a moving point along a polyline: the closest point is searched only
/// in a window of arc length around the previous one, so that a path passing near itself is not
/// skipped ahead or back.
#[derive(Debug, Clone)]
pub(crate) struct Tracker {
    s: f64,
    distance: f64,
    started: bool,
    monotone: bool,
}

impl Tracker {
    /// Starts at the beginning of the polyline; the closest point may move back.
    pub fn new() -> Self {
        Tracker {
            s: 0.0,
            distance: 0.0,
            started: false,
            monotone: false,
        }
    }

    /// Starts at the beginning of the polyline; the closest point never moves back.
    pub fn monotone() -> Self {
        Tracker {
            monotone: true,
            ..Tracker::new()
        }
    }

    /// True after the first update (or [`Tracker::start_at`]).
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Starts the search at arc length `s`, as if the last closest point had been there at
    /// `distance`.
    pub fn start_at(&mut self, s: f64, distance: f64) {
        self.s = s;
        self.distance = distance;
        self.started = true;
    }

    /// The closest point to `p` within `2 m + 2 × (last distance)` ahead of the last closest
    /// point and `1 m + 2 × (last distance)` behind it (not behind it at all when monotone).
    /// The first time, the window starts at the beginning of the polyline and is
    /// `2 m + 2 × (distance to the polyline)` long.
    pub fn update(&mut self, line: &Polyline, p: Point2<f64>) -> Closest {
        self.update_until(line, p, f64::INFINITY)
    }

    /// [`Tracker::update`] with the window ending at arc length `limit` at the latest (but
    /// never before the last closest point).
    pub fn update_until(&mut self, line: &Polyline, p: Point2<f64>, limit: f64) -> Closest {
        if !self.started {
            let d = line.closest(p).distance;
            self.start_at(0.0, d);
            let c = line.closest_in_window(p, 0.0, (2.0 + 2.0 * d).min(limit.max(0.0)));
            self.s = c.s;
            self.distance = c.distance;
            return c;
        }
        let w = 2.0 * self.distance;
        let c = {
            let from = if self.monotone {
                self.s
            } else {
                self.s - 1.0 - w
            };
            line.closest_in_window(p, from, self.s + 2.0 + w)
        };
        self.s = c.s;
        self.distance = c.distance;
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn pts(v: &[(f64, f64)]) -> Vec<Point2<f64>> {
        v.iter().map(|&(x, y)| Point2::new(x, y)).collect()
    }

    /// Brute force: the minimum over a dense sampling of the polyline.
    fn brute_distance(line: &Polyline, p: Point2<f64>) -> f64 {
        let mut best = f64::INFINITY;
        for w in line.points().windows(2) {
            for k in 0..=2000 {
                let q = w[0] + (w[1] - w[0]) * (k as f64 / 2000.0);
                best = best.min((p - q).norm());
            }
        }
        best
    }

    #[test]
    fn closest_point_matches_brute_force() {
        let line = Polyline::new(pts(&[(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (-1.0, 4.0)])).unwrap();
        assert_relative_eq!(line.length(), 3.0 + 2.0 + 20f64.sqrt(), epsilon = 1e-12);
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..300 {
            let p = Point2::new(-3.0 + 8.0 * rnd(), -2.0 + 8.0 * rnd());
            let c = line.closest(p);
            let b = brute_distance(&line, p);
            assert!(c.distance <= b + 1e-12, "{} > {}", c.distance, b);
            assert!(c.distance >= b - 2e-3, "{} << {}", c.distance, b);
            assert_relative_eq!((p - c.point).norm(), c.distance, epsilon = 1e-12);
            // s is consistent with the point.
            let seg_start = line.points()[c.segment];
            assert_relative_eq!(
                c.s,
                line.cum[c.segment] + (c.point - seg_start).norm(),
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn repeated_points_are_merged_and_degenerate_paths_rejected() {
        let line = Polyline::new(pts(&[(0.0, 0.0), (0.0, 0.0), (1.0, 0.0), (1.0, 0.0)])).unwrap();
        assert_eq!(line.segments(), 1);
        assert!(matches!(
            Polyline::new(pts(&[(1.0, 1.0), (1.0, 1.0)])),
            Err(SimError::InvalidPath { .. })
        ));
        assert!(matches!(
            Polyline::from_path(&[Point3::new(0.0, 0.0, 0.0)]),
            Err(SimError::InvalidPath { .. })
        ));
        let bad = [Point3::new(0.0, 0.0, 0.0), Point3::new(f64::NAN, 1.0, 0.0)];
        match Polyline::from_path(&bad) {
            Err(SimError::InvalidPath { message }) => assert!(message.contains("point 1")),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn window_keeps_the_tracker_on_the_current_branch() {
        // A hairpin: the return leg passes 0.3 m from the outgoing one.
        let line = Polyline::new(pts(&[(0.0, 0.0), (10.0, 0.0), (10.0, 0.3), (0.0, 0.3)])).unwrap();
        let mut tr = Tracker::new();
        tr.update(&line, Point2::new(0.0, 0.0));
        for k in 0..40 {
            let x = 0.2 * k as f64;
            let c = tr.update(&line, Point2::new(x, 0.16));
            // Slightly closer to the return leg, but the tracker stays on the first one.
            assert_eq!(c.segment, 0, "at x = {x}");
        }
        // The global search would jump.
        assert_eq!(line.closest(Point2::new(2.0, 0.16)).segment, 2);
    }

    #[test]
    fn tangent_is_the_bisector_at_a_corner() {
        let line = Polyline::new(pts(&[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)])).unwrap();
        let c = line.closest(Point2::new(2.5, -0.5));
        assert_relative_eq!(c.point, Point2::new(2.0, 0.0), epsilon = 1e-12);
        let t = line.tangent(&c);
        assert_relative_eq!(t, Vector2::new(1.0, 1.0).normalize(), epsilon = 1e-12);
        let mid = line.closest(Point2::new(1.0, 0.5));
        assert_relative_eq!(line.tangent(&mid), Vector2::new(1.0, 0.0), epsilon = 1e-12);
        assert_relative_eq!(line.point_at(3.0), Point2::new(2.0, 1.0), epsilon = 1e-12);
        assert_relative_eq!(line.point_at(-1.0), Point2::new(0.0, 0.0), epsilon = 1e-12);
        assert_relative_eq!(line.point_at(9.0), Point2::new(2.0, 2.0), epsilon = 1e-12);
        let ext = line.extended(1.0, 0.5);
        assert_relative_eq!(ext.end(), Point2::new(2.0, 3.0), epsilon = 1e-12);
        assert_relative_eq!(ext.length(), 5.0, epsilon = 1e-12);
        // A short hop back at the end does not turn the extension around.
        let hop = Polyline::new(pts(&[(0.0, 0.0), (2.0, 0.0), (1.9, 0.0)])).unwrap();
        let ext = hop.extended(1.0, 1.0);
        assert_relative_eq!(ext.end(), Point2::new(2.9, 0.0), epsilon = 1e-12);
    }
}
