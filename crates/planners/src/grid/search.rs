//! The search engine shared by Dijkstra, A* and the cost-to-come field.

use nalgebra::Point3;
use roughplan_terrain::{Cancel, Heightfield, mem};

use super::graph::{Graph, NEIGHBOURS};
use super::queue::{Entry, Queue};
use crate::{Metric, PlanError};

/// "No parent".
pub(crate) const NO_PARENT: u32 = u32::MAX;

/// A bit per node.
struct Bitmap(Vec<u64>);

impl Bitmap {
    fn new(n: usize) -> Self {
        Bitmap(mem::filled_vec(n.div_ceil(64), 0))
    }
    #[inline]
    fn get(&self, k: usize) -> bool {
        self.0[k >> 6] >> (k & 63) & 1 != 0
    }
    #[inline]
    fn set(&mut self, k: usize) {
        self.0[k >> 6] |= 1 << (k & 63);
    }
    #[inline]
    fn clear(&mut self, k: usize) {
        self.0[k >> 6] &= !(1 << (k & 63));
    }
}

/// What a search leaves behind.
pub(crate) struct Search {
    /// Cost-to-come per node, infinite where not reached.
    pub costs: Vec<f64>,
    /// Parent per node, [`NO_PARENT`] for the start and unreached nodes.
    pub parents: Vec<u32>,
    /// Nodes taken from the queue and expanded.
    pub expanded: usize,
    /// True when the goal was settled.
    pub reached: bool,
}

/// Where a search starts and what it looks for.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Task<'c> {
    /// The start node.
    pub start: u32,
    /// The start node's cost-to-come (its join segment's cost, or 0).
    pub start_cost: f64,
    /// The node to stop at once settled; `None` settles every reachable node.
    pub goal: Option<u32>,
    /// Order the queue by A*'s key (only with a goal).
    pub astar: bool,
    /// Polled every [`CANCEL_POLL`] expanded nodes.
    pub cancel: Option<&'c Cancel>,
}

/// Best-first search from `task.start` (whose cost-to-come is `task.start_cost`) over the
/// graph.
///
/// Without a goal it settles every reachable node (Dijkstra). With a goal it stops when the
/// goal is settled; `astar` then orders the queue by cost-to-come plus
/// `metric.grid_lower_bound(node, goal)`. A* reopens a settled node when a cheaper way to it
/// turns up, so it stays optimal for admissible bounds that are not consistent (for the
/// consistent built-in bounds this never happens, up to rounding).
///
/// Nodes are settled in ascending order of key, ties to the lower node index, so the costs,
/// the parents (the first of equally cheap ways wins) and the counts do not depend on how the
/// queue is organised.
pub(crate) fn search<M: Metric + ?Sized>(
    graph: &Graph,
    field: &Heightfield,
    metric: &M,
    task: Task<'_>,
) -> Result<Search, PlanError> {
    let Task {
        start,
        start_cost,
        goal,
        astar,
        cancel,
    } = task;
    let args = (graph, field, metric, start, start_cost, goal, cancel);
    match (graph.is_trivial(), astar && goal.is_some()) {
        (true, true) => run::<M, true, true>(args),
        (true, false) => run::<M, true, false>(args),
        (false, true) => run::<M, false, true>(args),
        (false, false) => run::<M, false, false>(args),
    }
}

/// Nodes expanded between two looks at the cancellation flag.
const CANCEL_POLL: usize = 4096;

#[inline(always)]
fn node_point(field: &Heightfield, nx: usize, k: usize) -> Point3<f64> {
    let g = field.grid();
    let (ix, iy) = (k % nx, k / nx);
    let [x, y] = g.node_position(ix, iy);
    Point3::new(x, y, g.heights()[k])
}

/// The state of a search, and the relaxation of one edge.
struct State<'a, M: ?Sized, const TRIVIAL: bool, const ASTAR: bool> {
    graph: &'a Graph<'a>,
    field: &'a Heightfield,
    metric: &'a M,
    costs: Vec<f64>,
    parents: Vec<u32>,
    /// A*'s settled nodes (empty for Dijkstra, which needs no closed set: see `live`).
    closed: Bitmap,
    queue: Queue,
    /// A*'s goal.
    goal_point: Option<Point3<f64>>,
}

impl<M: Metric + ?Sized, const TRIVIAL: bool, const ASTAR: bool> State<'_, M, TRIVIAL, ASTAR> {
    /// The queue key of node `k = (ix, iy)` reached at cost `g`. The caller passes the
    /// node's grid coordinates, which it knows, so that no division is needed to find them.
    #[inline(always)]
    fn key(&self, (k, ix, iy): (usize, usize, usize), g: f64) -> f64 {
        match self.goal_point {
            Some(gp) if ASTAR => {
                let grid = self.field.grid();
                let [x, y] = grid.node_position(ix, iy);
                let p = Point3::new(x, y, grid.heights()[k]);
                g + self.metric.grid_lower_bound(p, gp)
            }
            _ => g,
        }
    }

    /// True unless the entry is stale (Dijkstra only; A* checks `closed`).
    ///
    /// A Dijkstra entry is live exactly when its key is still its node's cost: a node's cost
    /// only drops, each drop pushes one entry, and a settled node cannot drop again (edge
    /// costs are >= 0). The queue also uses this to drop stale entries in bulk.
    #[inline(always)]
    fn live(costs: &[f64], e: Entry) -> bool {
        ASTAR || e == Entry::new(costs[e.node() as usize], e.node())
    }

    /// Relaxes the edge from node `k = (ix, iy)`, of cost-to-come `gk`, to its neighbour
    /// `m = (jx, jy)` (in the grid); `floor` is a lower bound of the edge's cost.
    ///
    /// `field` and `metric` are `self`'s, passed as the search's own arguments: the compiler
    /// then knows that the search's stores leave them alone, keeps the grid's dimensions and
    /// buffers in registers, and drops the metric's range checks of interior nodes (a tenth
    /// fewer instructions than reading them through `self`).
    #[inline(always)]
    fn relax(
        &mut self,
        field: &Heightfield,
        metric: &M,
        (k, ix, iy, gk): (usize, usize, usize, f64),
        (m, jx, jy): (usize, usize, usize),
        floor: f64,
    ) -> Result<(), PlanError> {
        if !TRIVIAL && !self.graph.node_allowed(m) {
            return Ok(());
        }
        // No way through `k` can improve a node that is already as cheap as `k` plus the
        // edge's least possible cost (so Dijkstra never improves a settled node); this also
        // saves computing most edge costs that would not improve anything.
        let cm = self.costs[m];
        if cm <= gk + floor {
            return Ok(());
        }
        if !TRIVIAL && !self.graph.edge_allowed(k, m, (ix, iy), (jx, jy)) {
            return Ok(());
        }
        let Some(c) = metric.grid_edge_cost(field, (ix, iy), (jx, jy)) else {
            return Ok(());
        };
        if c.is_nan() || c < 0.0 {
            return Err(bad_cost(metric, c, (ix, iy), (jx, jy)));
        }
        let gm = gk + c;
        if gm < cm {
            self.costs[m] = gm;
            self.parents[m] = k as u32;
            if ASTAR {
                // Reopen a settled node (only for a bound that is not consistent).
                self.closed.clear(m);
            }
            let key = self.key((m, jx, jy), gm);
            self.queue.push(key, m as u32);
        }
        Ok(())
    }
}

#[cold]
#[inline(never)]
fn bad_cost<M: Metric + ?Sized>(
    metric: &M,
    c: f64,
    (ix, iy): (usize, usize),
    (jx, jy): (usize, usize),
) -> PlanError {
    PlanError::invalid(
        "metric cost",
        format!(
            "{c} on the grid edge ({ix}, {iy}) -> ({jx}, {jy}) of metric {:?}",
            metric.name()
        ),
        "a cost >= 0 (Dijkstra and A* need non-negative edge costs)",
    )
}

/// The arguments of [`run`]: graph, field, metric, start node, its cost, goal node, cancel.
type RunArgs<'a, M> = (
    &'a Graph<'a>,
    &'a Heightfield,
    &'a M,
    u32,
    f64,
    Option<u32>,
    Option<&'a Cancel>,
);

fn run<M: Metric + ?Sized, const TRIVIAL: bool, const ASTAR: bool>(
    (graph, field, metric, start, start_cost, goal, cancel): RunArgs<'_, M>,
) -> Result<Search, PlanError> {
    // The grid's dimensions as the field has them (the same as the graph's), so that the
    // compiler can prove the metric's range checks of interior nodes true.
    let (nx, ny) = (field.grid().nx(), field.grid().ny());
    debug_assert_eq!((nx, ny), (graph.nx(), graph.ny()));
    let n = nx * ny;
    let mut s = State::<M, TRIVIAL, ASTAR> {
        graph,
        field,
        metric,
        // On 2 MiB pages where the system allows (see `mem`): a big search touches every row.
        costs: mem::filled_vec(n, f64::INFINITY),
        parents: mem::filled_vec(n, NO_PARENT),
        closed: Bitmap::new(if ASTAR { n } else { 0 }),
        queue: Queue::new(),
        goal_point: goal.map(|k| node_point(field, nx, k as usize)),
    };
    s.costs[start as usize] = start_cost;
    let su = start as usize;
    let key = s.key((su, su % nx, su / nx), start_cost);
    s.queue.push(key, start);
    let mut expanded = 0usize;
    let mut reached = false;
    // A lower bound of each edge's cost: `planar_rate` times its planar length (0 when the
    // metric has none), for a straight and a diagonal edge.
    let rate = metric.planar_rate();
    let rate = if rate.is_finite() && rate > 0.0 {
        rate
    } else {
        0.0
    };
    let r = field.resolution();
    let floor_straight = rate * r * (1.0 - 1e-12);
    let floor_diagonal = rate * (r * std::f64::consts::SQRT_2) * (1.0 - 1e-12);
    let nx32 = nx as u32;
    loop {
        let costs = &s.costs;
        let Some(entry) = s.queue.pop(|e| State::<M, TRIVIAL, ASTAR>::live(costs, e)) else {
            break;
        };
        let node = entry.node();
        let k = node as usize;
        if ASTAR {
            if s.closed.get(k) {
                continue;
            }
            s.closed.set(k);
        } else if !State::<M, TRIVIAL, ASTAR>::live(costs, entry) {
            continue;
        }
        expanded += 1;
        if expanded.is_multiple_of(CANCEL_POLL) && Cancel::is_set(cancel) {
            return Err(PlanError::Cancelled);
        }
        if goal == Some(node) {
            reached = true;
            break;
        }
        // 32-bit division: the grid has fewer than 2^32 nodes.
        let (ix, iy) = ((node % nx32) as usize, (node / nx32) as usize);
        let from = (k, ix, iy, s.costs[k]);
        if ix > 0 && iy > 0 && ix + 1 < nx && iy + 1 < ny {
            // Interior node (nearly all of them): the 8 neighbours in the order of
            // `NEIGHBOURS`, unrolled, with no range tests.
            let (up, down) = (k + nx, k - nx);
            let (f, me, straight, diagonal) = (field, metric, floor_straight, floor_diagonal);
            s.relax(f, me, from, (k + 1, ix + 1, iy), straight)?;
            s.relax(f, me, from, (k - 1, ix - 1, iy), straight)?;
            s.relax(f, me, from, (up, ix, iy + 1), straight)?;
            s.relax(f, me, from, (down, ix, iy - 1), straight)?;
            s.relax(f, me, from, (up + 1, ix + 1, iy + 1), diagonal)?;
            s.relax(f, me, from, (up - 1, ix - 1, iy + 1), diagonal)?;
            s.relax(f, me, from, (down + 1, ix + 1, iy - 1), diagonal)?;
            s.relax(f, me, from, (down - 1, ix - 1, iy - 1), diagonal)?;
        } else {
            for (dx, dy) in NEIGHBOURS {
                let jx = ix.wrapping_add_signed(dx);
                let jy = iy.wrapping_add_signed(dy);
                if jx < nx && jy < ny {
                    let floor = if dx != 0 && dy != 0 {
                        floor_diagonal
                    } else {
                        floor_straight
                    };
                    s.relax(field, metric, from, (jy * nx + jx, jx, jy), floor)?;
                }
            }
        }
    }
    Ok(Search {
        costs: s.costs,
        parents: s.parents,
        expanded,
        reached,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bitmap_sets_and_clears() {
        let mut b = Bitmap::new(130);
        for k in [0, 63, 64, 129] {
            assert!(!b.get(k));
            b.set(k);
            assert!(b.get(k));
        }
        b.clear(64);
        assert!(!b.get(64) && b.get(63) && b.get(129));
    }
}
