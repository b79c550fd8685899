//! What every planner is asked: a start and a goal in the plane.

use nalgebra::Point2;

/// A planning query: where the path starts and where it ends, `(x, y)` in the terrain's frame.
///
/// Every planner takes `impl Into<Query>`, so a pair of points or of `[x, y]` arrays will do:
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::{Distance, Limits, Query, dijkstra};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
///
/// let grid = synthetic(SyntheticKind::Flat, [10.0, 10.0], 0.5, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bilinear);
/// let query = Query::new([1.0, 1.0], [8.0, 5.0]);
/// assert_eq!(query, Query::from((Point2::new(1.0, 1.0), Point2::new(8.0, 5.0))));
/// assert_eq!(query.reversed(), Query::from(([8.0, 5.0], [1.0, 1.0])));
///
/// let a = dijkstra(&field, query, &Distance, &Limits::none()).unwrap();
/// let b = dijkstra(&field, ([1.0, 1.0], [8.0, 5.0]), &Distance, &Limits::none()).unwrap();
/// assert_eq!(a.cost, b.cost);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Query {
    /// Where the path starts.
    pub start: Point2<f64>,
    /// Where the path ends.
    pub goal: Point2<f64>,
}

impl Query {
    /// The query from `start` to `goal` (points or `[x, y]` arrays).
    pub fn new(start: impl Into<Point2<f64>>, goal: impl Into<Point2<f64>>) -> Self {
        Query {
            start: start.into(),
            goal: goal.into(),
        }
    }

    /// The same query the other way round, from the goal to the start.
    pub fn reversed(self) -> Self {
        Query {
            start: self.goal,
            goal: self.start,
        }
    }
}

impl<S: Into<Point2<f64>>, G: Into<Point2<f64>>> From<(S, G)> for Query {
    fn from((start, goal): (S, G)) -> Self {
        Query::new(start, goal)
    }
}
