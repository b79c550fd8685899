//! RRT* on the continuous heightfield (Karaman & Frazzoli 2011, the paper's Algorithm 1),
//! Informed RRT* (Gammell et al. 2014) and parallel batch runs.
//!
//! Each iteration samples a point of the terrain's bounds (uniformly, rejecting points the
//! [`Limits`](crate::Limits) forbid; the goal with probability
//! [`goal_bias`](RrtStarConfig::goal_bias)), finds the nearest tree vertex, steers towards the
//! sample by at most η, and, if that segment is allowed, gathers the near set within
//! `r = min(γ (ln n / n)^(1/2), η)`. The new vertex takes the parent with
//! the least cost-to-come among the near vertices whose segment is allowed, then every near
//! vertex that becomes cheaper through the new vertex is rewired to it, and the cost change is
//! propagated to its whole subtree (so goal vertices deep in a rewired subtree improve too).
//!
//! Near sets come from a uniform bucket grid sized to the shrinking radius (one branchless
//! scan of about 3 x 3 cells a query). When some vertex lies within `r` of the sample (almost
//! every iteration once the tree covers the free space), the closest of the near set is the
//! nearest vertex and one scan serves both queries; otherwise the nearest vertex comes from an
//! incremental kd-tree (kiddo), which is brought up to date only when such a query needs it.
//!
//! Costs are those of any [`Metric`](crate::Metric), which need not be symmetric: the edge of
//! parent `a` to child `b` costs `segment_cost(a, b)`. The metric's
//! [`lower_bound`](crate::Metric::lower_bound) prunes candidates before their cost is computed,
//! so a tight bound (the 3D chord for [`Distance`](crate::Distance)) saves most metric calls.
//!
//! **Informed RRT\***: once a path of cost `c` exists, samples are drawn from the planar
//! ellipse with foci start and goal and major axis `c / k + goal_radius`, where
//! `k = metric.planar_rate()`: every path of cost `c` has a planar length of at most `c / k`,
//! so no point outside the ellipse can lie on a cheaper path. It needs `k > 0`: the distance
//! metric (`k = 1`) and metrics that contain a positive multiple of it (energy, combined with a
//! distance weight) qualify; height variation and slope do not (a flat detour costs them
//! nothing), and for them the planner samples the whole terrain and reports
//! [`RrtStarResult::informed`] `== false`.

mod batch;
mod config;
mod near;
mod planner;
mod result;
mod sampler;

pub use batch::{Batch, BatchSummary, Quartiles, rrt_star_batch};
pub use config::RrtStarConfig;
pub use planner::rrt_star;
pub use result::{RrtStarResult, Tree};

#[cfg(test)]
mod tests;
