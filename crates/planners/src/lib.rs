//! Planners of roughplan: mobility metrics, hard limits, Dijkstra and A* on the grid, RRT* on
//! the continuous heightfield, and one evaluator that measures any path in every metric.
//!
//! ```
//! use roughplan_planners::{
//!     astar, dijkstra, evaluate, rrt_star, Distance, Limits, Metric, Query, RrtStarConfig, Slope,
//! };
//! use roughplan_terrain::{synthetic, Heightfield, Interpolation, SyntheticKind};
//!
//! // The built-in motocross-like field at 0.3 m, the paper's start and goal.
//! let grid = synthetic(SyntheticKind::Motocross, [38.0, 27.0], 0.3, 0).unwrap();
//! let field = Heightfield::new(grid, Interpolation::Bicubic);
//! let query = Query::new([13.8, -4.1], [-15.0, 1.25]);
//! let limits = Limits::new(Some(35.0), vec![]).unwrap();
//!
//! // Every planner takes the query (or a (start, goal) pair), a metric and the limits.
//! let d = dijkstra(&field, query, &Distance, &limits).unwrap();
//! let a = astar(&field, query, &Distance, &limits).unwrap();
//! assert!(d.found && (d.cost - a.cost).abs() <= 1e-9 * d.cost);
//! assert!(a.nodes_expanded <= d.nodes_expanded);
//!
//! let config = RrtStarConfig { iterations: 5_000, seed: 1, ..Default::default() };
//! let r = rrt_star(&field, query, &Slope::default(), &limits, &config).unwrap();
//! assert!(r.found);
//!
//! // One evaluator for every path: with the planner's own sampling it gives the planner's cost.
//! let own = evaluate(&d.path, &field, None).unwrap();
//! assert!((own.distance - d.cost).abs() <= 1e-9 * d.cost);
//! let fine = evaluate(&r.path, &field, Some(0.1)).unwrap();
//! assert!(fine.max_slope_deg < 45.0 && Slope::default().name() == "slope");
//! ```

mod error;
mod evaluate;
mod grid;
mod limits;
mod metric;
mod query;
mod result;
mod rrt;

pub use error::PlanError;
pub use evaluate::{Evaluation, PathPoint, evaluate, evaluate_with, path_cost};
pub use grid::{
    CostField, SHORTCUT_PASSES, SHORTCUT_WINDOW, SearchConfig, astar, astar_with, cost_to_come,
    cost_to_come_costs_into, cost_to_come_costs_with, cost_to_come_with, dijkstra, dijkstra_with,
    shortcut, theta_star,
};
pub use limits::{Limits, PreparedLimits, Violation};
pub use metric::{
    Combined, Distance, Energy, HeightRule, HeightVariation, Metric, MetricKind, Slope, SlopeRule,
    Traversability, octile,
};
pub use query::Query;
pub use result::PlanResult;
pub use rrt::{
    Batch, BatchSummary, Quartiles, RrtStarConfig, RrtStarResult, Tree, rrt_star, rrt_star_batch,
};
