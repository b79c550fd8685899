//! What RRT* returns.

use nalgebra::Point3;

use crate::PlanResult;

/// The search tree of an RRT* run (returned when
/// [`RrtStarConfig::keep_tree`](crate::RrtStarConfig::keep_tree) is set).
///
/// Vertex 0 is the start, the root.
#[derive(Debug, Clone, PartialEq)]
pub struct Tree {
    /// The vertices, points on the terrain (z = height).
    pub vertices: Vec<Point3<f64>>,
    /// The parent of each vertex; `None` for the root.
    pub parents: Vec<Option<u32>>,
    /// The cost-to-come of each vertex in the planner's metric.
    pub costs: Vec<f64>,
}

impl Tree {
    /// Parent indices as signed integers, `-1` for the root (convenient for numpy).
    pub fn parent_indices(&self) -> Vec<i64> {
        self.parents
            .iter()
            .map(|p| p.map_or(-1, i64::from))
            .collect()
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// True when the tree has no vertex (never the case for a tree returned by the planner).
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }
}

/// The result of one RRT* run.
///
/// A goal that was not reached is not an error: `found == false`, an empty `path` and an
/// infinite `cost`. [`RrtStarResult::as_plan`] gives the fields shared with the grid planners.
#[derive(Debug, Clone, PartialEq)]
pub struct RrtStarResult {
    /// The best path found, from the start to a vertex in the goal region, points on the
    /// terrain (z = height).
    pub path: Vec<Point3<f64>>,
    /// Its cost in the planner's metric: the sum of the metric's segment costs along `path`.
    pub cost: f64,
    /// Whether a vertex reached the goal region.
    pub found: bool,
    /// Wall-clock seconds spent planning.
    pub seconds: f64,
    /// Iterations done (samples drawn, whether or not they added a vertex).
    pub iterations: usize,
    /// Number of tree vertices, the start included.
    pub nodes: usize,
    /// Best cost after iterations `e, 2e, 3e, ...` (`e` =
    /// [`RrtStarConfig::history_every`](crate::RrtStarConfig::history_every)); infinite before the
    /// first solution. Non-increasing. With `e == 1`, entry `i` is the best cost after
    /// iteration `i + 1`.
    pub cost_history: Vec<f64>,
    /// Whether informed sampling was used: requested and the metric has a planar rate `k > 0`.
    pub informed: bool,
    /// The steer length η used, metres.
    pub steer_length: f64,
    /// The rewire-radius constant γ used (ignored when a fixed radius was given).
    pub gamma: f64,
    /// The search tree, when [`RrtStarConfig::keep_tree`](crate::RrtStarConfig::keep_tree) was set.
    pub tree: Option<Tree>,
}

impl RrtStarResult {
    /// The fields shared with the grid planners, as a [`PlanResult`] (`nodes_expanded` = tree
    /// vertices).
    pub fn as_plan(&self) -> PlanResult {
        PlanResult {
            path: self.path.clone(),
            cost: self.cost,
            found: self.found,
            nodes_expanded: self.nodes,
            seconds: self.seconds,
        }
    }
}

impl From<RrtStarResult> for PlanResult {
    fn from(r: RrtStarResult) -> Self {
        PlanResult {
            path: r.path,
            cost: r.cost,
            found: r.found,
            nodes_expanded: r.nodes,
            seconds: r.seconds,
        }
    }
}
