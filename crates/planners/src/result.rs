//! What a planner returns.

use nalgebra::Point3;

/// The result of a planning query.
///
/// A goal that cannot be reached is not an error: the result has `found == false`, an empty
/// `path` and an infinite `cost`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult {
    /// The path from the start to the goal, points on the terrain (z = height).
    pub path: Vec<Point3<f64>>,
    /// The path's cost in the planner's metric (sum over its segments).
    pub cost: f64,
    /// Whether a path was found.
    pub found: bool,
    /// Nodes taken from the queue (grid planners) or tree vertices added (RRT*).
    pub nodes_expanded: usize,
    /// Wall-clock seconds spent planning.
    pub seconds: f64,
}
