//! The search engine shared by Dijkstra, A* and the cost-to-come field.

use std::collections::BinaryHeap;

use nalgebra::Point3;
use roughplan_terrain::Heightfield;

use super::graph::{Graph, NEIGHBOURS};
use crate::{Metric, PlanError};

/// "No parent".
pub(crate) const NO_PARENT: u32 = u32::MAX;

/// A queue entry: a node and its key (cost-to-come, plus the heuristic for A*), packed into
/// one integer so that the heap compares a single `u128`.
///
/// The key's bits are mapped to a `u64` that orders exactly as [`f64::total_cmp`] (flip the
/// sign bit of non-negative values, all bits of negative ones), the node fills the low 32 bits
/// (ties go to the lower node), and the whole is inverted because `BinaryHeap` is a max-heap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Entry(u128);

impl Entry {
    #[inline(always)]
    fn new(key: f64, node: u32) -> Self {
        let b = key.to_bits();
        let ordered = if b >> 63 == 0 { b | (1 << 63) } else { !b };
        Entry(!(((ordered as u128) << 32) | node as u128))
    }

    #[inline(always)]
    fn node(self) -> u32 {
        !self.0 as u32
    }
}

/// A bit per node.
struct Bitmap(Vec<u64>);

impl Bitmap {
    fn new(n: usize) -> Self {
        Bitmap(vec![0; n.div_ceil(64)])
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

/// Best-first search from `start` (whose cost-to-come is `start_cost`) over the graph.
///
/// Without a goal it settles every reachable node (Dijkstra). With a goal it stops when the
/// goal is settled; `astar` then orders the queue by cost-to-come plus
/// `metric.lower_bound(node, goal)`. A* reopens a settled node when a cheaper way to it
/// turns up, so it stays optimal for admissible bounds that are not consistent (for the
/// consistent built-in bounds this never happens, up to rounding).
pub(crate) fn search<M: Metric + ?Sized>(
    graph: &Graph,
    field: &Heightfield,
    metric: &M,
    start: u32,
    start_cost: f64,
    goal: Option<u32>,
    astar: bool,
) -> Result<Search, PlanError> {
    match (graph.is_trivial(), astar && goal.is_some()) {
        (true, true) => run::<M, true, true>(graph, field, metric, start, start_cost, goal),
        (true, false) => run::<M, true, false>(graph, field, metric, start, start_cost, goal),
        (false, true) => run::<M, false, true>(graph, field, metric, start, start_cost, goal),
        (false, false) => run::<M, false, false>(graph, field, metric, start, start_cost, goal),
    }
}

#[inline(always)]
fn node_point(field: &Heightfield, nx: usize, k: usize) -> Point3<f64> {
    let g = field.grid();
    let (ix, iy) = (k % nx, k / nx);
    let [x, y] = g.node_position(ix, iy);
    Point3::new(x, y, g.heights()[k])
}

fn run<M: Metric + ?Sized, const TRIVIAL: bool, const ASTAR: bool>(
    graph: &Graph,
    field: &Heightfield,
    metric: &M,
    start: u32,
    start_cost: f64,
    goal: Option<u32>,
) -> Result<Search, PlanError> {
    let (nx, ny) = (graph.nx(), graph.ny());
    let n = nx * ny;
    let mut costs = vec![f64::INFINITY; n];
    let mut parents = vec![NO_PARENT; n];
    let mut closed = Bitmap::new(n);
    let mut heap = BinaryHeap::with_capacity(1024.min(n));
    let goal_point = goal.map(|k| node_point(field, nx, k as usize));
    let heuristic = |k: usize| -> f64 {
        match goal_point {
            Some(gp) if ASTAR => metric.lower_bound(node_point(field, nx, k), gp),
            _ => 0.0,
        }
    };
    costs[start as usize] = start_cost;
    heap.push(Entry::new(start_cost + heuristic(start as usize), start));
    let mut expanded = 0usize;
    let mut reached = false;
    // Index offsets of the neighbours, in the order of `NEIGHBOURS`, and a lower bound of
    // each edge's cost: `planar_rate` times its planar length (0 when the metric has none).
    let offsets = NEIGHBOURS.map(|(dx, dy)| dy * nx as isize + dx);
    let nx32 = nx as u32;
    let rate = metric.planar_rate();
    let rate = if rate.is_finite() && rate > 0.0 {
        rate
    } else {
        0.0
    };
    let r = field.resolution();
    let edge_floor = NEIGHBOURS.map(|(dx, dy)| {
        rate * if dx != 0 && dy != 0 {
            r * std::f64::consts::SQRT_2
        } else {
            r
        } * (1.0 - 1e-12)
    });
    while let Some(entry) = heap.pop() {
        let node = entry.node();
        let k = node as usize;
        if closed.get(k) {
            continue;
        }
        closed.set(k);
        expanded += 1;
        if goal == Some(node) {
            reached = true;
            break;
        }
        let gk = costs[k];
        // 32-bit division: the grid has fewer than 2^32 nodes.
        let (ix, iy) = ((node % nx32) as usize, (node / nx32) as usize);
        let interior = ix > 0 && iy > 0 && ix + 1 < nx && iy + 1 < ny;
        for (d, (dx, dy)) in NEIGHBOURS.into_iter().enumerate() {
            let jx = ix.wrapping_add_signed(dx);
            let jy = iy.wrapping_add_signed(dy);
            if !interior && (jx >= nx || jy >= ny) {
                continue;
            }
            let m = k.wrapping_add_signed(offsets[d]);
            if !TRIVIAL && !graph.node_allowed(m) {
                continue;
            }
            // No way through `k` can improve a node that is already as cheap as `k` plus the
            // edge's least possible cost (so Dijkstra never improves a settled node); this
            // also saves computing most edge costs that would not improve anything.
            if costs[m] <= gk + edge_floor[d] {
                continue;
            }
            if !TRIVIAL && !graph.edge_allowed(k, m, (ix, iy), (jx, jy)) {
                continue;
            }
            let Some(c) = metric.grid_edge_cost(field, (ix, iy), (jx, jy)) else {
                continue;
            };
            if c.is_nan() || c < 0.0 {
                return Err(PlanError::invalid(
                    "metric cost",
                    format!(
                        "{c} on the grid edge ({ix}, {iy}) -> ({jx}, {jy}) of metric {:?}",
                        metric.name()
                    ),
                    "a cost >= 0 (Dijkstra and A* need non-negative edge costs)",
                ));
            }
            let gm = gk + c;
            if gm < costs[m] {
                costs[m] = gm;
                parents[m] = node;
                if ASTAR {
                    // Reopen a settled node (only for a bound that is not consistent).
                    closed.clear(m);
                }
                heap.push(Entry::new(gm + heuristic(m), m as u32));
            }
        }
    }
    Ok(Search {
        costs,
        parents,
        expanded,
        reached,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_pop_smallest_key_first_and_nan_last() {
        let mut heap = BinaryHeap::new();
        for (key, node) in [
            (3.0, 1),
            (f64::NAN, 9),
            (1.0, 2),
            (1.0, 0),
            (2.5, 7),
            (0.0, 4),
        ] {
            heap.push(Entry::new(key, node));
        }
        let order: Vec<u32> = std::iter::from_fn(|| heap.pop().map(|e| e.node())).collect();
        assert_eq!(order, vec![4, 0, 2, 7, 1, 9]);
    }

    #[test]
    fn entries_order_as_total_cmp_then_node() {
        let keys = [
            -f64::INFINITY,
            -3.5,
            -1e-300,
            -0.0,
            0.0,
            1e-310,
            1e-300,
            0.1,
            0.30000000000000004,
            0.3,
            7.0,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        for &a in &keys {
            for &b in &keys {
                for (na, nb) in [(0u32, 0u32), (1, 2), (u32::MAX - 1, 3)] {
                    let want = a.total_cmp(&b).then(na.cmp(&nb)).reverse();
                    assert_eq!(
                        Entry::new(a, na).cmp(&Entry::new(b, nb)),
                        want,
                        "{a} {na} vs {b} {nb}"
                    );
                }
            }
        }
        assert_eq!(Entry::new(2.5, 123_456).node(), 123_456);
    }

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
