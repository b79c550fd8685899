//! Dijkstra and A* on the implicit 8-connected graph of the grid, and the cost-to-come field.
//!
//! The graph has one node per grid node whose position is traversable under the [`Limits`],
//! and an edge between two such 8-neighbours when the straight segment between them is
//! traversable; the edge costs [`Metric::grid_edge_cost`]. Nothing is stored per edge: memory
//! is O(N) (an `f64` cost-to-come and a `u32` parent per node, a flag byte per node under
//! limits or unknown cells, a bit per node for A*, plus the queue), where the paper's
//! reference code held dense N × N matrices. The queue (`queue.rs`) is a ring of buckets that
//! pops in exactly a binary heap's order, so results do not depend on it.
//!
//! Start and goal may lie anywhere in the known, allowed area: each is joined by a straight
//! segment to the nearest traversable node that the segment can reach within the limits, and
//! the joins' costs are part of the path's cost. A goal that cannot be reached is not an
//! error: the result says `found: false`.
//!
//! ```
//! use nalgebra::Point2;
//! use roughplan_planners::{Distance, Limits, astar, dijkstra};
//! use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
//!
//! let grid = synthetic(SyntheticKind::Incline { angle_deg: 10.0 }, [10.0, 10.0], 0.5, 0).unwrap();
//! let field = Heightfield::new(grid, Interpolation::Bicubic);
//! let (start, goal) = (Point2::new(0.2, 0.3), Point2::new(9.0, 8.4));
//! let d = dijkstra(&field, (start, goal), &Distance, &Limits::none()).unwrap();
//! let a = astar(&field, (start, goal), &Distance, &Limits::none()).unwrap();
//! assert!(d.found && (d.cost - a.cost).abs() < 1e-9 * d.cost);
//! assert!(a.nodes_expanded <= d.nodes_expanded);
//! assert_eq!((d.path[0].x, d.path[0].y), (start.x, start.y));
//! ```

pub(crate) mod graph;
mod queue;
mod search;
mod shortcut;
mod theta;

pub use shortcut::{SHORTCUT_PASSES, SHORTCUT_WINDOW, shortcut};
pub use theta::theta_star;

use std::time::Instant;

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use crate::{Limits, Metric, PlanError, PlanResult, Query};
use graph::Graph;
use search::{NO_PARENT, Task, search, search_into};

/// Where an endpoint joins the grid.
#[derive(Debug, Clone, Copy)]
struct Snap {
    node: u32,
    /// The node's position.
    at: Point2<f64>,
    /// The endpoint is exactly on the node: no join segment.
    exact: bool,
}

fn node_pos(field: &Heightfield, ix: usize, iy: usize) -> Point2<f64> {
    let [x, y] = field.grid().node_position(ix, iy);
    Point2::new(x, y)
}

/// The nearest traversable node that the straight segment from `p` (to `p` for the goal)
/// reaches within the limits.
///
/// Nodes are visited in square rings around the node nearest to `p`; a node in ring `k` is at
/// least `(k - 1/2)` resolutions away, so the search stops once the best candidate is nearer
/// than the next ring can be. Ties go to the lower node index.
fn snap(
    graph: &Graph,
    field: &Heightfield,
    which: &'static str,
    p: Point2<f64>,
) -> Result<Snap, PlanError> {
    let g = field.grid();
    let (nx, ny) = (g.nx(), g.ny());
    let r = g.resolution();
    let (cx, cy) = g.nearest_node(p.x, p.y);
    let mut best: Option<(f64, usize)> = None;
    let mut ring: Vec<(f64, usize)> = Vec::new();
    for k in 0..nx.max(ny) {
        ring.clear();
        let (x0, x1) = (cx as isize - k as isize, cx as isize + k as isize);
        let (y0, y1) = (cy as isize - k as isize, cy as isize + k as isize);
        let mut visit = |ix: isize, iy: isize| {
            if ix >= 0 && iy >= 0 && (ix as usize) < nx && (iy as usize) < ny {
                let (ux, uy) = (ix as usize, iy as usize);
                let idx = g.index(ux, uy);
                if graph.node_allowed(idx) {
                    ring.push(((node_pos(field, ux, uy) - p).norm_squared(), idx));
                }
            }
        };
        for iy in y0.max(0)..=y1.min(ny as isize - 1) {
            if iy == y0 || iy == y1 {
                for ix in x0.max(0)..=x1.min(nx as isize - 1) {
                    visit(ix, iy);
                }
            } else {
                // Inner rows of the ring: only its two end columns.
                visit(x0, iy);
                visit(x1, iy);
            }
        }
        ring.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(d2, idx) in &ring {
            if best.is_some_and(|(bd, bi)| (bd, bi) <= (d2, idx)) {
                break;
            }
            let at = node_pos(field, idx % nx, idx / nx);
            // The robot drives from the start to its node and from the goal's node to the
            // goal (its pitch limits depend on the direction). Without a robot the check is
            // made from `p`, as it always was: the certified slope check can differ by rounding
            // between the two directions, and the planners' answers stay as they were.
            let robot = graph.limits().robot().is_some();
            let (from, to) = if which == "goal" && robot {
                (at, p)
            } else {
                (p, at)
            };
            if at == p || graph.limits().segment_allowed(field, from, to) {
                best = Some((d2, idx));
                break;
            }
        }
        if let Some((bd, _)) = best {
            let next = (k as f64 + 0.5) * r;
            if bd <= next * next {
                break;
            }
        }
    }
    let Some((_, idx)) = best else {
        return Err(PlanError::InvalidEndpoint {
            which,
            x: p.x,
            y: p.y,
            reason: "cannot be joined to any traversable grid node by a straight segment within the limits".into(),
        });
    };
    let at = node_pos(field, idx % nx, idx / nx);
    Ok(Snap {
        node: idx as u32,
        at,
        exact: at == p,
    })
}

/// Cost of a join segment, with a clear error when the metric gives none.
fn join_cost<M: Metric + ?Sized>(
    field: &Heightfield,
    metric: &M,
    which: &'static str,
    p: Point2<f64>,
    a: Point2<f64>,
    b: Point2<f64>,
) -> Result<f64, PlanError> {
    match metric.segment_cost(field, a, b) {
        Some(c) if c >= 0.0 => Ok(c),
        other => Err(PlanError::InvalidEndpoint {
            which,
            x: p.x,
            y: p.y,
            reason: format!(
                "cannot be joined to the grid: metric {:?} gives {other:?} for the segment ({}, {}) -> ({}, {}), expected a cost >= 0",
                metric.name(),
                a.x,
                a.y,
                b.x,
                b.y
            ),
        }),
    }
}

fn on_terrain(field: &Heightfield, p: Point2<f64>) -> Point3<f64> {
    Point3::new(p.x, p.y, field.height(p).unwrap_or(f64::NAN))
}

/// The nodes from the search's start to `node`, as points on the terrain.
fn node_chain(field: &Heightfield, parents: &[u32], node: u32) -> Vec<Point3<f64>> {
    let g = field.grid();
    let nx = g.nx();
    let mut chain = Vec::new();
    let mut k = node;
    while k != NO_PARENT {
        let (ix, iy) = (k as usize % nx, k as usize / nx);
        let [x, y] = g.node_position(ix, iy);
        chain.push(Point3::new(x, y, g.heights()[k as usize]));
        k = parents[k as usize];
    }
    chain.reverse();
    chain
}

/// Where a grid planner starts: the one-point answer when start and goal coincide, else the
/// grid graph with the start and goal snapped to its nodes.
enum Endpoints<'a> {
    Same(PlanResult),
    Snapped(Graph<'a>, Snap, Snap),
}

/// The checks and set-up every grid planner (Dijkstra, A*, Lazy Theta*) does before it
/// searches: the metric and both endpoints validated, then the graph built and the endpoints
/// snapped.
fn endpoints<'a, M: Metric + ?Sized>(
    field: &'a Heightfield,
    Query { start, goal }: Query,
    metric: &M,
    limits: &Limits,
    clock: Instant,
) -> Result<Endpoints<'a>, PlanError> {
    metric.validate()?;
    limits.check_endpoint(field, "start", start)?;
    limits.check_endpoint(field, "goal", goal)?;
    if start == goal {
        return Ok(Endpoints::Same(PlanResult {
            path: vec![on_terrain(field, start)],
            cost: 0.0,
            found: true,
            nodes_expanded: 0,
            seconds: clock.elapsed().as_secs_f64(),
        }));
    }
    let graph = Graph::new(field, limits)?;
    let s = snap(&graph, field, "start", start)?;
    let t = snap(&graph, field, "goal", goal)?;
    Ok(Endpoints::Snapped(graph, s, t))
}

fn plan<M: Metric + ?Sized>(
    field: &Heightfield,
    query: Query,
    metric: &M,
    limits: &Limits,
    astar: bool,
    config: &SearchConfig,
) -> Result<PlanResult, PlanError> {
    let clock = Instant::now();
    let Query { start, goal } = query;
    let (graph, s, t) = match endpoints(field, query, metric, limits, clock)? {
        Endpoints::Same(result) => return Ok(result),
        Endpoints::Snapped(graph, s, t) => (graph, s, t),
    };
    let start_join = if s.exact {
        0.0
    } else {
        join_cost(field, metric, "start", start, start, s.at)?
    };
    let goal_join = if t.exact {
        0.0
    } else {
        join_cost(field, metric, "goal", goal, t.at, goal)?
    };
    let task = Task {
        start: s.node,
        start_cost: 0.0,
        goal: Some(t.node),
        astar,
        cancel: config.cancel.as_ref(),
        lookahead: None,
        parents: true,
    };
    let out = search(&graph, field, metric, task)?;
    if !out.reached {
        return Ok(PlanResult {
            path: Vec::new(),
            cost: f64::INFINITY,
            found: false,
            nodes_expanded: out.expanded,
            seconds: clock.elapsed().as_secs_f64(),
        });
    }
    let mut path = Vec::new();
    if !s.exact {
        path.push(on_terrain(field, start));
    }
    path.extend(node_chain(field, &out.parents, t.node));
    if !t.exact {
        path.push(on_terrain(field, goal));
    }
    let cost = start_join + out.costs[t.node as usize] + goal_join;
    Ok(PlanResult {
        path,
        cost,
        found: true,
        nodes_expanded: out.expanded,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// Dijkstra's algorithm from `start` to `goal` on the grid graph, stopping when the goal's
/// node is settled.
///
/// The graph has one node per grid node whose position is traversable under `limits`, and
/// an edge between two such 8-neighbours when the straight segment between them is
/// ([`Limits::segment_allowed`]); the edge costs [`Metric::grid_edge_cost`] in the direction of
/// travel. Nothing is stored per edge: memory is O(N). `start` and `goal` may lie anywhere in
/// the known, allowed area: each is joined by a straight segment to the nearest traversable
/// node that such a segment reaches within the limits (skipped when the point is exactly on a
/// node), and the joins' costs are part of `cost`. `start == goal` gives a one-point path of
/// cost 0. The path's points lie on the terrain (z = height).
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::{Distance, Limits, astar, dijkstra};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
///
/// let grid = synthetic(SyntheticKind::Incline { angle_deg: 10.0 }, [10.0, 10.0], 0.5, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bicubic);
/// let (start, goal) = (Point2::new(0.2, 0.3), Point2::new(9.0, 8.4));
/// let d = dijkstra(&field, (start, goal), &Distance, &Limits::none()).unwrap();
/// let a = astar(&field, (start, goal), &Distance, &Limits::none()).unwrap();
/// assert!(d.found && (d.cost - a.cost).abs() < 1e-9 * d.cost);
/// assert!(a.nodes_expanded <= d.nodes_expanded);
/// assert_eq!((d.path[0].x, d.path[0].y), (start.x, start.y));
/// ```
///
/// Errors: invalid metric parameters or limits; a start or goal outside the terrain, on an
/// unknown cell, beyond the slope limit, in a no-go zone, or that no straight segment joins
/// to a traversable node ([`PlanError::InvalidEndpoint`] naming it); a metric that returns a
/// negative or NaN edge cost. An unreachable goal is not an error (`found == false`).
pub fn dijkstra<M: Metric + ?Sized>(
    field: &Heightfield,
    query: impl Into<Query>,
    metric: &M,
    limits: &Limits,
) -> Result<PlanResult, PlanError> {
    plan(
        field,
        query.into(),
        metric,
        limits,
        false,
        &SearchConfig::default(),
    )
}

/// Settings of the grid searches ([`dijkstra_with`], [`astar_with`], [`cost_to_come_with`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SearchConfig {
    /// A handle to stop the search from another thread: polled every 4096 expanded nodes; a
    /// cancelled search returns [`PlanError::Cancelled`]. `None` by default.
    pub cancel: Option<roughplan_terrain::Cancel>,
}

/// [`dijkstra`] with settings (a cancellation handle).
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::{Distance, Limits, PlanError, SearchConfig, dijkstra_with};
/// use roughplan_terrain::{Cancel, Heightfield, Interpolation, SyntheticKind, synthetic};
///
/// let grid = synthetic(SyntheticKind::Flat, [100.0, 100.0], 0.5, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bilinear);
/// let config = SearchConfig { cancel: Some(Cancel::new()) };
/// let (a, b) = (Point2::new(1.0, 1.0), Point2::new(99.0, 99.0)); // Flat covers 0..100 m
/// assert!(dijkstra_with(&field, (a, b), &Distance, &Limits::none(), &config).unwrap().found);
/// config.cancel.as_ref().unwrap().cancel(); // e.g. from another thread
/// assert_eq!(
///     dijkstra_with(&field, (a, b), &Distance, &Limits::none(), &config),
///     Err(PlanError::Cancelled)
/// );
/// ```
pub fn dijkstra_with<M: Metric + ?Sized>(
    field: &Heightfield,
    query: impl Into<Query>,
    metric: &M,
    limits: &Limits,
    config: &SearchConfig,
) -> Result<PlanResult, PlanError> {
    plan(field, query.into(), metric, limits, false, config)
}

/// [`astar`] with settings (a cancellation handle).
pub fn astar_with<M: Metric + ?Sized>(
    field: &Heightfield,
    query: impl Into<Query>,
    metric: &M,
    limits: &Limits,
    config: &SearchConfig,
) -> Result<PlanResult, PlanError> {
    plan(field, query.into(), metric, limits, true, config)
}

/// A* from `start` to `goal` on the grid graph, with [`Metric::grid_lower_bound`] (to the
/// goal's node) as its heuristic. It returns a path of the same cost as [`dijkstra`] (an
/// optimal one) and usually expands fewer nodes; with a bound of 0 it is Dijkstra.
///
/// The built-in bounds are consistent for grid edges: the octile distance with the height
/// difference for distance and the distance part of combined (a norm of the displacement that
/// equals each edge's cost); the net climb plus the octile planar distance for energy; 0 for
/// height and slope (proofs in the grid planners' documentation). Settled nodes are reopened
/// when a cheaper way to them turns up, so
/// a custom metric needs only an admissible bound. Errors as [`dijkstra`].
pub fn astar<M: Metric + ?Sized>(
    field: &Heightfield,
    query: impl Into<Query>,
    metric: &M,
    limits: &Limits,
) -> Result<PlanResult, PlanError> {
    plan(
        field,
        query.into(),
        metric,
        limits,
        true,
        &SearchConfig::default(),
    )
}

/// The cost-to-come of every grid node from `start`: Dijkstra's algorithm run to the end.
///
/// Costs include the start's join segment. Errors as [`dijkstra`].
pub fn cost_to_come<M: Metric + ?Sized>(
    field: &Heightfield,
    start: impl Into<Point2<f64>>,
    metric: &M,
    limits: &Limits,
) -> Result<CostField, PlanError> {
    cost_to_come_with(field, start, metric, limits, &SearchConfig::default())
}

/// [`cost_to_come`] with settings (a cancellation handle).
pub fn cost_to_come_with<M: Metric + ?Sized>(
    field: &Heightfield,
    start: impl Into<Point2<f64>>,
    metric: &M,
    limits: &Limits,
    config: &SearchConfig,
) -> Result<CostField, PlanError> {
    let clock = Instant::now();
    let start = start.into();
    let (out, s) = full_search(field, start, metric, limits, config, true, None)?;
    let g = field.grid();
    Ok(CostField {
        nx: g.nx(),
        ny: g.ny(),
        costs: out.costs,
        parents: out.parents,
        start: on_terrain(field, start),
        start_node: (s.node as usize % g.nx(), s.node as usize / g.nx()),
        start_exact: s.exact,
        nodes_expanded: out.expanded,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// The costs of [`cost_to_come_with`] alone, row-major (`costs[iy * nx + ix]`, infinite where
/// unreachable), bit for bit the same: the search keeps no parents, so it holds 4 bytes per
/// node less and writes none (for callers that only read the field, such as Python's
/// `cost_to_come`).
pub fn cost_to_come_costs_with<M: Metric + ?Sized>(
    field: &Heightfield,
    start: impl Into<Point2<f64>>,
    metric: &M,
    limits: &Limits,
    config: &SearchConfig,
) -> Result<Vec<f64>, PlanError> {
    Ok(
        full_search(field, start.into(), metric, limits, config, false, None)?
            .0
            .costs,
    )
}

/// [`cost_to_come_costs_with`] written into `costs` (`nx * ny` values, row-major, whatever
/// they held before), bit for bit the same. A caller that computes many fields of one grid
/// reuses its buffer instead of touching fresh memory on every call: at 8192² that is 512 MiB,
/// which on a VM that hands freed memory back to its host can cost seconds
/// (docs/benchmarks.md, "Big maps").
///
/// Errors as [`cost_to_come_costs_with`], and [`PlanError::InvalidParameter`] when `costs` does
/// not hold one value per node. A query refused (a bad start, metric or limits) leaves the
/// buffer as it was; a cancelled search leaves it partly written.
pub fn cost_to_come_costs_into<M: Metric + ?Sized>(
    field: &Heightfield,
    start: impl Into<Point2<f64>>,
    metric: &M,
    limits: &Limits,
    config: &SearchConfig,
    costs: &mut [f64],
) -> Result<(), PlanError> {
    let g = field.grid();
    let (nx, ny) = (g.nx(), g.ny());
    if costs.len() != nx * ny {
        return Err(PlanError::invalid(
            "costs buffer",
            format!("{} values", costs.len()),
            format!("{} values, one per node of the {nx} x {ny} grid", nx * ny),
        ));
    }
    full_search(
        field,
        start.into(),
        metric,
        limits,
        config,
        false,
        Some(costs),
    )?;
    Ok(())
}

/// Dijkstra from `start` to the end (and where the start was snapped to); the costs in `into`
/// when given (one per node; the result's costs are then empty).
fn full_search<M: Metric + ?Sized>(
    field: &Heightfield,
    start: Point2<f64>,
    metric: &M,
    limits: &Limits,
    config: &SearchConfig,
    parents: bool,
    into: Option<&mut [f64]>,
) -> Result<(search::Search, Snap), PlanError> {
    metric.validate()?;
    limits.check_endpoint(field, "start", start)?;
    let graph = Graph::new(field, limits)?;
    let s = snap(&graph, field, "start", start)?;
    let start_join = if s.exact {
        0.0
    } else {
        join_cost(field, metric, "start", start, start, s.at)?
    };
    let task = Task {
        start: s.node,
        start_cost: start_join,
        goal: None,
        astar: false,
        cancel: config.cancel.as_ref(),
        lookahead: None,
        parents,
    };
    let out = match into {
        Some(costs) => search_into(&graph, field, metric, task, costs)?,
        None => search(&graph, field, metric, task)?,
    };
    Ok((out, s))
}

/// The cost-to-come of every grid node from one start, with the tree of optimal paths.
#[derive(Debug, Clone, PartialEq)]
pub struct CostField {
    nx: usize,
    ny: usize,
    costs: Vec<f64>,
    parents: Vec<u32>,
    start: Point3<f64>,
    start_node: (usize, usize),
    start_exact: bool,
    /// Nodes settled.
    pub nodes_expanded: usize,
    /// Wall-clock seconds spent.
    pub seconds: f64,
}

impl CostField {
    /// Columns of the grid.
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Rows of the grid.
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// `(rows, columns)` = `(ny, nx)`, the shape of [`CostField::costs`] as an array.
    pub fn shape(&self) -> (usize, usize) {
        (self.ny, self.nx)
    }

    /// Row-major cost-to-come per node (`costs[iy * nx + ix]`), infinite where unreachable.
    pub fn costs(&self) -> &[f64] {
        &self.costs
    }

    /// The row-major costs by value (as [`CostField::costs`]), without copying them.
    pub fn into_costs(self) -> Vec<f64> {
        self.costs
    }

    /// Row-major parent index per node (`iy * nx + ix` of the previous node on the optimal
    /// path), `u32::MAX` for the start node and unreachable nodes.
    pub fn parents(&self) -> &[u32] {
        &self.parents
    }

    /// Cost-to-come of node `(ix, iy)`: infinite when unreachable, `None` out of range.
    pub fn cost(&self, ix: usize, iy: usize) -> Option<f64> {
        (ix < self.nx && iy < self.ny).then(|| self.costs[iy * self.nx + ix])
    }

    /// The start point, on the terrain.
    pub fn start(&self) -> Point3<f64> {
        self.start
    }

    /// The grid node the start was joined to.
    pub fn start_node(&self) -> (usize, usize) {
        self.start_node
    }

    /// The optimal path from the start to node `(ix, iy)` (the start's join segment first,
    /// when the start is not on a node); `None` when the node is unreachable or out of range.
    /// `field` must be the heightfield the costs were computed on (it gives the heights).
    pub fn path_to_node(
        &self,
        field: &Heightfield,
        ix: usize,
        iy: usize,
    ) -> Option<Vec<Point3<f64>>> {
        let g = field.grid();
        if ix >= self.nx || iy >= self.ny || g.nx() != self.nx || g.ny() != self.ny {
            return None;
        }
        let k = iy * self.nx + ix;
        if !self.costs[k].is_finite() {
            return None;
        }
        let mut path = Vec::new();
        if !self.start_exact {
            path.push(self.start);
        }
        path.extend(node_chain(field, &self.parents, k as u32));
        Some(path)
    }
}

#[cfg(test)]
mod tests;
