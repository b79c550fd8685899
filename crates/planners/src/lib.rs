//! Planners of roughplan: mobility metrics, hard limits, Dijkstra and A* on the grid, RRT* on
//! the continuous heightfield, and one evaluator that measures any path in every metric.

mod error;
mod limits;
mod metric;
mod result;

pub use error::PlanError;
pub use limits::Limits;
pub use metric::{Distance, Metric};
pub use result::PlanResult;
