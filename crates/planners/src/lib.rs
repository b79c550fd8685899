//! Planners of roughplan: mobility metrics, hard limits, Dijkstra and A* on the grid, RRT* on
//! the continuous heightfield, and one evaluator that measures any path in every metric.

mod error;
mod evaluate;
mod grid;
mod limits;
mod metric;
mod result;
mod rrt;

pub use error::PlanError;
pub use evaluate::{Evaluation, PathPoint, evaluate, evaluate_with, path_cost};
pub use grid::{CostField, astar, cost_to_come, dijkstra};
pub use limits::{Limits, PreparedLimits};
pub use metric::{
    Combined, Distance, Energy, HeightRule, HeightVariation, Metric, MetricKind, Slope, SlopeRule,
};
pub use result::PlanResult;
pub use rrt::{
    BatchSummary, Quartiles, RrtStarConfig, RrtStarResult, Tree, rrt_star, rrt_star_batch,
};
