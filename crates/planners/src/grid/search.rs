//! The search engine shared by Dijkstra, A* and the cost-to-come field.

use nalgebra::Point3;
use roughplan_terrain::{Cancel, Heightfield, mem};

use super::graph::{Graph, NEIGHBOURS};
use super::queue::{Dial, Entry, Queue};
use crate::{Metric, PlanError};

/// "No parent".
pub(crate) const NO_PARENT: u32 = u32::MAX;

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
    /// Parent per node, [`NO_PARENT`] for the start and unreached nodes; empty when the task
    /// wanted none.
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
    /// Forces Dijkstra's look-ahead (its batches) on or off (`None`: by the grid's size). The results are
    /// the same either way; tests compare the two.
    pub lookahead: Option<bool>,
    /// Keep the parents. Without them (a cost field whose parents nobody reads) the search
    /// holds 4 bytes per node less, writes none and settles no ties; the costs and counts are
    /// the same.
    pub parents: bool,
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
    let n = graph.nx() * graph.ny();
    // Dijkstra's on 2 MiB pages where the system allows (see `mem`): it touches every row,
    // and the walks of small pages cost it more than the slower first touch of huge ones. A*
    // touches few nodes, and on the 2-core VM writing its arrays on huge pages took it twice
    // as long (docs/benchmarks.md, "Big maps").
    let mut costs = if task.astar && task.goal.is_some() {
        vec![f64::INFINITY; n]
    } else {
        mem::filled_vec(n, f64::INFINITY)
    };
    let mut out = search_in(graph, field, metric, task, &mut costs)?;
    out.costs = costs;
    Ok(out)
}

/// [`search`] with the costs written into `costs` (one per node, row-major), which it first
/// fills with infinity: a caller that searches the same grid again and again reuses its
/// memory instead of touching fresh pages on every call (on a VM that hands freed memory back
/// to its host, a fresh page costs microseconds; docs/benchmarks.md, "Big maps"). The costs,
/// parents and counts are those of [`search`], bit for bit; the returned `costs` is empty.
pub(crate) fn search_into<M: Metric + ?Sized>(
    graph: &Graph,
    field: &Heightfield,
    metric: &M,
    task: Task<'_>,
    costs: &mut [f64],
) -> Result<Search, PlanError> {
    assert_eq!(costs.len(), graph.nx() * graph.ny(), "one cost per node");
    costs.fill(f64::INFINITY);
    search_in(graph, field, metric, task, costs)
}

/// [`search`] on `costs`, all infinite, one per node.
fn search_in<M: Metric + ?Sized>(
    graph: &Graph,
    field: &Heightfield,
    metric: &M,
    task: Task<'_>,
    costs: &mut [f64],
) -> Result<Search, PlanError> {
    debug_assert_eq!(costs.len(), graph.nx() * graph.ny());
    let Task {
        start,
        start_cost,
        goal,
        astar,
        cancel,
        lookahead,
        parents,
    } = task;
    let args = (
        graph, field, metric, start, start_cost, goal, cancel, parents, costs,
    );
    let ahead = look_ahead(graph.nx() * graph.ny(), lookahead);
    match (graph.is_trivial(), astar && goal.is_some(), ahead) {
        (true, true, _) => run::<M, true, true, false>(args),
        (false, true, _) => run::<M, false, true, false>(args),
        (true, false, false) => run::<M, true, false, false>(args),
        (false, false, false) => run::<M, false, false, false>(args),
        (true, false, true) => run::<M, true, false, true>(args),
        (false, false, true) => run::<M, false, false, true>(args),
    }
}

/// Grids of at least this many nodes (512²) are searched with Dijkstra's look-ahead, its
/// batches in node order (see [`run_batches`]): their search state and heights (20 bytes per
/// node, 5 MiB here) outgrow the L2 cache. The threshold was measured for the look-ahead's
/// first form, a window of the next 8 entries (docs/benchmarks.md, "Big maps": 5 % slower at
/// 256², 5 % faster at 512², 12 % at 1024²), and kept for the batches.
pub(crate) const LOOK_AHEAD_MIN_NODES: usize = 1 << 18;

/// Whether a Dijkstra search of `n` nodes looks ahead: by size, unless the task says.
fn look_ahead(n: usize, forced: Option<bool>) -> bool {
    forced.unwrap_or(n >= LOOK_AHEAD_MIN_NODES)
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
///
/// `AHEAD`: Dijkstra with look-ahead (see [`run_batches`]); `next` then holds the queue's first
/// entry, taken out so that the loop can see its key before committing to it.
struct State<'a, M: ?Sized, const TRIVIAL: bool, const ASTAR: bool, const AHEAD: bool> {
    graph: &'a Graph<'a>,
    field: &'a Heightfield,
    metric: &'a M,
    /// The caller's, one per node, all infinite at the start.
    costs: &'a mut [f64],
    parents: Vec<u32>,
    /// A*'s settled nodes (empty for Dijkstra, which needs no closed set: see `live`).
    closed: Bitmap,
    queue: Queue,
    /// With `AHEAD` and a positive floor: Dijkstra's ring of buckets, which takes every key it
    /// can before `queue` (see [`run_batches`]).
    dial: Dial,
    /// A*'s goal.
    goal_point: Option<Point3<f64>>,
    /// With `AHEAD`: the least entry of the queue and `next` together, held out of the queue
    /// (`None` only when the queue is empty).
    next: Option<Entry>,
    /// Nodes expanded so far.
    expanded: usize,
}

impl<M: Metric + ?Sized, const TRIVIAL: bool, const ASTAR: bool, const AHEAD: bool>
    State<'_, M, TRIVIAL, ASTAR, AHEAD>
{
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
    ///
    /// `BATCH`: `k` is expanded as part of a batch in node order (see [`run_batches`]), so
    /// an edge that reaches `m` at exactly its cost makes `k` its parent when `k` comes
    /// before `m`'s parent in the queue's order (what the plain loop does by expanding it
    /// first), and an edge that may tie is not skipped.
    #[inline(always)]
    fn relax<const BATCH: bool>(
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
        // saves computing most edge costs that would not improve anything. In a batch, a way
        // as cheap as the node's cost can still change its parent: only cheaper nodes are
        // skipped.
        let cm = self.costs[m];
        if if BATCH {
            cm < gk + floor
        } else {
            cm <= gk + floor
        } {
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
            if let Some(p) = self.parents.get_mut(m) {
                *p = k as u32;
            }
            if ASTAR {
                // Reopen a settled node (only for a bound that is not consistent).
                self.closed.clear(m);
            }
            let key = self.key((m, jx, jy), gm);
            self.push_from(key, m as u32, cm);
        } else if BATCH && gm == cm && !self.parents.is_empty() {
            self.tie(m, k, gk);
        }
        Ok(())
    }

    /// [`State::relax`] of the 8 edges of the interior node `k = (ix, iy)` of cost `gk`, in a
    /// Dijkstra batch (`BATCH`, not A*), in the order of `NEIGHBOURS`; the same tests, costs,
    /// parents and pushes, in the same order.
    ///
    /// What differs is how the memory is reached: the 3 × 3 block of costs around `k` is read
    /// first, by rows (three range checks instead of eight; each relaxation writes only its
    /// own neighbour, so a value read before the others' relaxations is still that node's
    /// cost when its turn comes), and the arrays are borrowed as slices for the whole node
    /// rather than read through `self` after every store (the compiler cannot tell that a
    /// store into the costs leaves the vector's own pointer and length alone, and reloads
    /// them; this and the rows took 8 % of the instructions off a batch's expansions at
    /// 1000², docs/grid-planners.md).
    #[inline(always)]
    fn relax_around(
        &mut self,
        field: &Heightfield,
        metric: &M,
        (k, ix, iy, gk): (usize, usize, usize, f64),
        (fs, fd): (f64, f64),
    ) -> Result<(), PlanError> {
        debug_assert!(!ASTAR);
        let nx = field.grid().nx();
        let State {
            graph,
            costs,
            parents,
            queue,
            dial,
            next,
            ..
        } = self;
        let (costs, parents): (&mut [f64], &mut [u32]) = (costs, parents);
        let keep_parents = !parents.is_empty();
        let row = |costs: &[f64], r: usize| -> [f64; 3] {
            let mut out = [0.0; 3];
            out.copy_from_slice(&costs[r - 1..r + 2]);
            out
        };
        let (below, at, above) = (row(costs, k - nx), row(costs, k), row(costs, k + nx));
        let (up, down) = (k + nx, k - nx);
        // A macro rather than a closure: the compiler would not inline the closure's 8 calls.
        macro_rules! relax_one {
            (($m:expr, $jx:expr, $jy:expr), $cm:expr, $floor:expr) => {{
                let (m, jx, jy, cm): (usize, usize, usize, f64) = ($m, $jx, $jy, $cm);
                // As in `relax` (the floor test before the node's own: both only skip).
                if cm >= gk + $floor
                    && (TRIVIAL
                        || graph.node_allowed(m) && graph.edge_allowed(k, m, (ix, iy), (jx, jy)))
                    && let Some(c) = metric.grid_edge_cost(field, (ix, iy), (jx, jy))
                {
                    if c.is_nan() || c < 0.0 {
                        return Err(bad_cost(metric, c, (ix, iy), (jx, jy)));
                    }
                    let gm = gk + c;
                    if gm < cm {
                        costs[m] = gm;
                        if keep_parents {
                            parents[m] = k as u32;
                        }
                        if !(AHEAD && dial.is_active() && dial.push(gm, cm, m as u32)) {
                            push_entry::<AHEAD>(queue, next, gm, m as u32);
                        }
                    } else if gm == cm && keep_parents {
                        tie_in(costs, parents, m, k, gk);
                    }
                }
            }};
        }
        relax_one!((k + 1, ix + 1, iy), at[2], fs);
        relax_one!((k - 1, ix - 1, iy), at[0], fs);
        relax_one!((up, ix, iy + 1), above[1], fs);
        relax_one!((down, ix, iy - 1), below[1], fs);
        relax_one!((up + 1, ix + 1, iy + 1), above[2], fd);
        relax_one!((up - 1, ix - 1, iy + 1), above[0], fd);
        relax_one!((down + 1, ix + 1, iy - 1), below[2], fd);
        relax_one!((down - 1, ix - 1, iy - 1), below[0], fd);
        Ok(())
    }

    /// In a batch, `k` (of cost `gk`) reaches `m` at exactly `m`'s cost: `k` becomes `m`'s
    /// parent if the plain loop would have expanded it before `m`'s parent, i.e. if it comes
    /// first in the queue's order (key, then node). Every parent has been expanded, so its
    /// cost is its key.
    #[cold]
    #[inline(never)]
    fn tie(&mut self, m: usize, k: usize, gk: f64) {
        tie_in(self.costs, &mut self.parents, m, k, gk);
    }

    /// Queues node `m`, whose cost was `old`, at `key`: in the ring of buckets while it is
    /// active and the key fits it, else as [`State::push`] does.
    #[inline(always)]
    fn push_from(&mut self, key: f64, m: u32, old: f64) {
        if AHEAD && self.dial.is_active() && self.dial.push(key, old, m) {
            return;
        }
        self.push(key, m);
    }

    /// Queues node `m` at `key`; with `AHEAD`, an entry before `next` takes its place.
    #[inline(always)]
    fn push(&mut self, key: f64, m: u32) {
        push_entry::<AHEAD>(&mut self.queue, &mut self.next, key, m);
    }

    /// Takes the first entry from the queue (and `next`, with `AHEAD`), in order.
    #[inline(always)]
    fn pop(&mut self) -> Option<Entry> {
        let costs = &self.costs;
        let live = |e| Self::live(costs, e);
        let popped = if AHEAD {
            // The entries of a bucket lie all along the front: on a big grid their costs have
            // left the L2 cache by the time the bucket is due, and the stale filter would wait
            // for them one by one. Prefetched together, their misses overlap (at 8192² on a
            // loaded machine, about a fifth less time in `Queue::advance`; no measurable
            // change when idle: docs/benchmarks.md, "Big maps").
            self.queue
                .pop_touching(live, |e| mem::prefetch(costs, e.node() as usize))
        } else {
            self.queue.pop(live)
        };
        if AHEAD {
            std::mem::replace(&mut self.next, popped)
        } else {
            popped
        }
    }

    /// Prefetches the three rows around node `k` of the costs and the heights, which its
    /// expansion is going to read. At the grid's left edge the rows start at the end of the
    /// rows before (a prefetch is a hint: a line too many is harmless), so no coordinates are
    /// needed.
    #[inline(always)]
    fn prefetch(&self, field: &Heightfield, k: usize) {
        let nx = field.grid().nx();
        let Some(first) = k.checked_sub(nx + 1) else {
            return;
        };
        let heights = field.grid().heights();
        for row in [first, k - 1, k + nx - 1] {
            // One range check per row and array (the prefetches inside a row need none).
            if let (Some(c), Some(h)) = (self.costs.get(row..row + 3), heights.get(row..row + 3)) {
                mem::prefetch(c, 0);
                mem::prefetch(c, 2);
                mem::prefetch(h, 0);
                mem::prefetch(h, 2);
            }
        }
    }

    /// Expands node `entry.node() = (ix, iy)` unless its entry is stale (or, for A*, it is
    /// settled already). True when it is the goal (then it is not expanded).
    ///
    /// `BATCH`: the entry is known to be live, and it is expanded as part of a batch (see
    /// [`State::relax`]).
    #[inline(always)]
    fn expand<const BATCH: bool>(
        &mut self,
        field: &Heightfield,
        metric: &M,
        entry: Entry,
        (ix, iy): (usize, usize),
        (goal, cancel): (Option<u32>, Option<&Cancel>),
        (floor_straight, floor_diagonal): (f64, f64),
    ) -> Result<bool, PlanError> {
        let node = entry.node();
        let k = node as usize;
        if ASTAR {
            if self.closed.get(k) {
                return Ok(false);
            }
            self.closed.set(k);
        } else if !BATCH && !Self::live(self.costs, entry) {
            return Ok(false);
        }
        self.expanded += 1;
        if self.expanded.is_multiple_of(CANCEL_POLL) && Cancel::is_set(cancel) {
            return Err(PlanError::Cancelled);
        }
        if goal == Some(node) {
            return Ok(true);
        }
        let (nx, ny) = (field.grid().nx(), field.grid().ny());
        let from = (k, ix, iy, self.costs[k]);
        if ix > 0 && iy > 0 && ix + 1 < nx && iy + 1 < ny {
            if BATCH && !ASTAR {
                self.relax_around(field, metric, from, (floor_straight, floor_diagonal))?;
                return Ok(false);
            }
            // Interior node (nearly all of them): the 8 neighbours in the order of
            // `NEIGHBOURS`, unrolled, with no range tests.
            let (up, down) = (k + nx, k - nx);
            let (f, me, straight, diagonal) = (field, metric, floor_straight, floor_diagonal);
            self.relax::<BATCH>(f, me, from, (k + 1, ix + 1, iy), straight)?;
            self.relax::<BATCH>(f, me, from, (k - 1, ix - 1, iy), straight)?;
            self.relax::<BATCH>(f, me, from, (up, ix, iy + 1), straight)?;
            self.relax::<BATCH>(f, me, from, (down, ix, iy - 1), straight)?;
            self.relax::<BATCH>(f, me, from, (up + 1, ix + 1, iy + 1), diagonal)?;
            self.relax::<BATCH>(f, me, from, (up - 1, ix - 1, iy + 1), diagonal)?;
            self.relax::<BATCH>(f, me, from, (down + 1, ix + 1, iy - 1), diagonal)?;
            self.relax::<BATCH>(f, me, from, (down - 1, ix - 1, iy - 1), diagonal)?;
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
                    self.relax::<BATCH>(field, metric, from, (jy * nx + jx, jx, jy), floor)?;
                }
            }
        }
        Ok(false)
    }
}

/// [`State::tie`] on the arrays themselves.
#[cold]
#[inline(never)]
fn tie_in(costs: &[f64], parents: &mut [u32], m: usize, k: usize, gk: f64) {
    let p = parents[m];
    if p != NO_PARENT && Entry::new(gk, k as u32) > Entry::new(costs[p as usize], p) {
        parents[m] = k as u32;
    }
}

/// [`State::push`] on the queue and `next` themselves.
#[inline(always)]
fn push_entry<const AHEAD: bool>(queue: &mut Queue, next: &mut Option<Entry>, key: f64, m: u32) {
    if AHEAD {
        let e = Entry::new(key, m);
        // `BinaryHeap` order: the greater entry is the first to pop. No `next` means an
        // empty queue.
        match *next {
            None => {
                *next = Some(e);
                return;
            }
            Some(n) if e > n => {
                *next = Some(e);
                queue.push(n.key(), n.node());
                return;
            }
            Some(_) => {}
        }
    }
    queue.push(key, m);
}

/// Dijkstra's batches: the entries of the queue whose keys lie below the first one's key
/// plus `floor`, a lower bound of every edge's cost (`floor > 0`), taken out together and
/// expanded in the order of their nodes (row-major), the rows each will read prefetched a few
/// expansions ahead.
///
/// On a big grid consecutive entries in the queue's order lie all along the front, rows
/// apart, and each expansion reads three rows of costs and heights that have left the caches
/// since the front last passed; in node order, one expansion's rows are mostly the previous
/// one's. A batch is about one layer of the front (the keys of queued nodes span an edge's
/// cost or so).
///
/// The order within a batch changes no cost, parent or count. Expanding a node of key `g`
/// only reaches nodes at `>= g + floor` (rounding is monotone), which is above every key in
/// the batch: it cannot lower the cost of any node of the batch (a node's cost is at most its
/// entry's key), so an entry live when the batch is taken stays live, and what each
/// expansion pushes comes after the whole batch, as in the plain loop, which expands exactly
/// the batch's live entries next, in the queue's order. Each node outside the batch ends up
/// with the least of the ways offered to it, whatever their order; of equally cheap ways the
/// plain loop keeps the first one expanded, and [`State::relax`] keeps the one whose node
/// comes first in the queue's order (which is the same node: nodes are expanded in that
/// order, each at a key equal to its final cost). The goal, when the batch holds it, is
/// expanded last, after exactly the entries before it in the queue's order. The queue may
/// hold other stale entries than the plain loop's; it pops the live ones in the same order
/// whatever else it holds. A unit test compares the two loops bit for bit.
///
/// Where the batches come from: first from the ring of buckets ([`Dial`]), a bucket (of width
/// just under `floor`) per batch, while the keys fit it; the argument above holds for any set
/// of entries whose keys differ by less than `floor` and that holds every live entry below
/// its greatest key, which a bucket is once the buckets before it are done (its width's
/// margin for rounding is in [`Dial`]). A bucket needs no order, no keys and no stale filter
/// beyond reading each node's cost, so the search's queue work is a vector push per
/// improvement and a pass over each bucket. Keys past the ring (a cost of 2^30 least edge
/// costs or more) wait in the exact queue, after every key of the ring, and are taken out as
/// above, the first entry's key plus `floor` bounding each batch. A unit test compares the
/// ring with a binary-heap Dijkstra bit for bit and shows that too wide a bucket is caught.
fn run_batches<M: Metric + ?Sized, const TRIVIAL: bool, const ASTAR: bool, const AHEAD: bool>(
    s: &mut State<'_, M, TRIVIAL, ASTAR, AHEAD>,
    (field, metric): (&Heightfield, &M),
    (goal, cancel): (Option<u32>, Option<&Cancel>),
    floors: (f64, f64),
) -> Result<bool, PlanError> {
    let nx = field.grid().nx();
    let by_row = RowDivider::new(nx);
    let coords = |node: u32| by_row.coords(node);
    // `s.next` holds the queue's first entry only with `AHEAD`.
    debug_assert!(AHEAD && !ASTAR);
    let mut batch: Vec<u32> = Vec::new();
    let mut order = NodeOrder::new(field.grid().nx() * field.grid().ny());
    let mut expand_batch = |s: &mut State<'_, M, TRIVIAL, ASTAR, AHEAD>, batch: &mut Vec<u32>| {
        expand_batch(
            s,
            field,
            metric,
            (batch, &mut order, by_row),
            (goal, cancel),
            floors,
        )
    };
    // First the ring of buckets (`Dial`), while the keys fit it: each bucket is a batch, all
    // of its live entries final. The search has only pushed its start, held in `next`.
    if let Some(first) = s.next {
        debug_assert!(s.queue.pop(|_| true).is_none());
        if s.dial.activate(floors.0, first.key(), dial_widen()) {
            s.next = None;
            let taken = s.dial.push(first.key(), f64::INFINITY, first.node());
            debug_assert!(taken);
        }
    }
    while s.dial.is_active() {
        batch.clear();
        if s.dial.next_bucket(s.costs, &mut batch).is_none() {
            break;
        }
        // The goal, when this bucket holds it, after exactly the entries before it in the
        // queue's order (key, then node).
        let mut goal_entry = None;
        if let Some(g) = goal
            && batch.contains(&g)
        {
            let ge = Entry::new(s.costs[g as usize], g);
            batch.retain(|&n| Entry::new(s.costs[n as usize], n) > ge);
            goal_entry = Some(ge);
        }
        expand_batch(s, &mut batch)?;
        if let Some(e) = goal_entry {
            return s.expand::<true>(field, metric, e, coords(e.node()), (goal, cancel), floors);
        }
    }
    // Then the far keys (if any), from the exact queue: batches of the entries below the
    // first one's key plus the floor.
    while let Some(first) = s.next {
        let limit = first.key() + floors.0;
        let mut goal_entry = None;
        batch.clear();
        s.pop();
        let mut e = first;
        loop {
            if State::<M, TRIVIAL, ASTAR, AHEAD>::live(s.costs, e) {
                if goal == Some(e.node()) {
                    goal_entry = Some(e);
                    break;
                }
                batch.push(e.node());
            }
            match s.next {
                Some(n) if n.key() < limit => {
                    s.pop();
                    e = n;
                }
                _ => break,
            }
        }
        #[cfg(test)]
        tests::FAR_BATCHES.with(|w| w.set(w.get() + 1));
        expand_batch(s, &mut batch)?;
        if let Some(e) = goal_entry {
            return s.expand::<true>(field, metric, e, coords(e.node()), (goal, cancel), floors);
        }
    }
    Ok(false)
}

/// Expands a batch (see [`run_batches`]) in node order, prefetching the rows of the node
/// [`PREFETCH_AHEAD`] places ahead.
///
/// A function rather than a closure of `run_batches`: the field and the metric come in as its
/// own reference arguments, so the compiler knows that the search's stores leave them alone
/// (see [`State::relax`]) and keeps the grid's dimensions and buffers out of memory, and the
/// metric's range checks of interior nodes go. Not inlined, for the same reason (once per
/// batch).
#[inline(never)]
fn expand_batch<M: Metric + ?Sized, const TRIVIAL: bool, const ASTAR: bool, const AHEAD: bool>(
    s: &mut State<'_, M, TRIVIAL, ASTAR, AHEAD>,
    field: &Heightfield,
    metric: &M,
    (batch, order, by_row): (&mut Vec<u32>, &mut NodeOrder, RowDivider),
    (goal, cancel): (Option<u32>, Option<&Cancel>),
    floors: (f64, f64),
) -> Result<(), PlanError> {
    #[cfg(test)]
    tests::LONGEST_BATCH.with(|w| w.set(w.get().max(batch.len())));
    order.sort(batch);
    let prefetch = |s: &State<'_, M, TRIVIAL, ASTAR, AHEAD>, node: u32| {
        s.prefetch(field, node as usize);
    };
    for &node in batch.iter().take(PREFETCH_AHEAD) {
        prefetch(s, node);
    }
    for i in 0..batch.len() {
        if let Some(&ahead) = batch.get(i + PREFETCH_AHEAD) {
            prefetch(s, ahead);
        }
        let node = batch[i];
        let entry = Entry::new(s.costs[node as usize], node);
        let at = by_row.coords(node);
        s.expand::<true>(field, metric, entry, at, (goal, cancel), floors)?;
    }
    Ok(())
}

/// Node index to grid coordinates `(node % nx, node / nx)` by a multiplication instead of a
/// division (a 32-bit division takes tens of cycles, and a batch's expansion needs two per
/// node: its own coordinates and those of the node it prefetches for).
///
/// With `c = ⌊(2^64 - 1) / nx⌋`, `q = ⌊c · node / 2^64⌋` is `⌊node / nx⌋` or one less: `c · node
/// / 2^64` lies in `(node / nx - 2^-31, node / nx]` for `node < 2^32`. The remainder
/// `node - q · nx` tells which (it is `>= nx` exactly when `q` is one short).
#[derive(Debug, Clone, Copy)]
struct RowDivider {
    nx: u32,
    c: u64,
}

impl RowDivider {
    /// For a grid of `nx >= 1` nodes a row (and fewer than 2^32 nodes).
    fn new(nx: usize) -> Self {
        let nx = u32::try_from(nx.max(1)).unwrap_or(u32::MAX);
        RowDivider {
            nx,
            c: u64::MAX / u64::from(nx),
        }
    }

    /// `(node % nx, node / nx)`.
    #[inline(always)]
    fn coords(self, node: u32) -> (usize, usize) {
        let q = ((u128::from(self.c) * u128::from(node)) >> 64) as u32;
        let r = node - q * self.nx;
        let short = r >= self.nx;
        let (ix, iy) = if short { (r - self.nx, q + 1) } else { (r, q) };
        (ix as usize, iy as usize)
    }
}

/// Puts a batch's nodes in ascending order of `node >> shift`, the band of `2^shift`
/// consecutive nodes (at most [`BUCKETS`] bands over the grid: a row or a few rows on a big
/// grid) they lie in. The order within a band does not matter for the caches (a band's
/// nodes, with the rows above and below, fit in them), and no order matters for the results.
///
/// A counting sort, one pass: a batch holds up to a front's length of nodes (about 1400 on
/// average at 1024², 5700 at 4096²), and a comparison sort took 122 instructions per node at
/// 4096² (cachegrind), a quarter of an expansion's; this pass takes 26–30.
struct NodeOrder {
    shift: u32,
    scratch: Vec<u32>,
    counts: Vec<u32>,
}

/// The most bands [`NodeOrder`] sorts into (their counts fill 8 KiB).
const BUCKETS: usize = 1 << 11;

/// Batches shorter than this are sorted by comparisons.
const MIN_COUNTING: usize = 128;

impl NodeOrder {
    /// For batches of nodes below `n`.
    fn new(n: usize) -> Self {
        let bits = usize::BITS - n.saturating_sub(1).leading_zeros();
        NodeOrder {
            shift: bits.saturating_sub(BUCKETS.trailing_zeros()),
            scratch: Vec::new(),
            counts: vec![0; BUCKETS],
        }
    }

    fn sort(&mut self, batch: &mut Vec<u32>) {
        let shift = self.shift;
        if batch.len() < MIN_COUNTING {
            batch.sort_unstable_by_key(|&node| node >> shift);
            return;
        }
        let counts = &mut self.counts;
        counts.fill(0);
        for &node in batch.iter() {
            counts[(node >> shift) as usize % BUCKETS] += 1;
        }
        // Each band's first place.
        let mut at = 0;
        for c in counts.iter_mut() {
            (*c, at) = (at, at + *c);
        }
        self.scratch.resize(batch.len(), 0);
        for &node in batch.iter() {
            let slot = &mut counts[(node >> shift) as usize % BUCKETS];
            self.scratch[*slot as usize] = node;
            *slot += 1;
        }
        std::mem::swap(batch, &mut self.scratch);
    }
}

/// The ring of buckets' width factor: its sound value, or what a test sets.
fn dial_widen() -> f64 {
    #[cfg(test)]
    if let Some(w) = tests::DIAL_WIDEN.with(|w| w.get()) {
        return w;
    }
    Dial::widen()
}

/// How many expansions ahead a batch prefetches the rows of a node.
const PREFETCH_AHEAD: usize = 8;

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

/// The arguments of [`run`]: graph, field, metric, start node, its cost, goal node, cancel,
/// whether to keep the parents, the costs (all infinite).
type RunArgs<'a, M> = (
    &'a Graph<'a>,
    &'a Heightfield,
    &'a M,
    u32,
    f64,
    Option<u32>,
    Option<&'a Cancel>,
    bool,
    &'a mut [f64],
);

fn run<M: Metric + ?Sized, const TRIVIAL: bool, const ASTAR: bool, const AHEAD: bool>(
    (graph, field, metric, start, start_cost, goal, cancel, keep_parents, costs): RunArgs<'_, M>,
) -> Result<Search, PlanError> {
    // The grid's dimensions as the field has them (the same as the graph's), so that the
    // compiler can prove the metric's range checks of interior nodes true.
    let (nx, ny) = (field.grid().nx(), field.grid().ny());
    debug_assert_eq!((nx, ny), (graph.nx(), graph.ny()));
    let n = nx * ny;
    let mut s = State::<M, TRIVIAL, ASTAR, AHEAD> {
        graph,
        field,
        metric,
        costs,
        // On 2 MiB pages for Dijkstra, as its costs (see `search`).
        parents: if !keep_parents {
            Vec::new()
        } else if ASTAR {
            vec![NO_PARENT; n]
        } else {
            mem::filled_vec(n, NO_PARENT)
        },
        closed: Bitmap::new(if ASTAR { n } else { 0 }),
        queue: Queue::new(),
        dial: Dial::inactive(),
        goal_point: goal.map(|k| node_point(field, nx, k as usize)),
        next: None,
        expanded: 0,
    };
    s.costs[start as usize] = start_cost;
    let su = start as usize;
    let key = s.key((su, su % nx, su / nx), start_cost);
    s.push(key, start);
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
    let floors = (floor_straight, floor_diagonal);
    // The grid has fewer than 2^32 nodes.
    let by_row = RowDivider::new(nx);
    if AHEAD && floor_straight > 0.0 {
        reached = run_batches(&mut s, (field, metric), (goal, cancel), floors)?;
    } else {
        while let Some(entry) = s.pop() {
            let at = by_row.coords(entry.node());
            if s.expand::<false>(field, metric, entry, at, (goal, cancel), floors)? {
                reached = true;
                break;
            }
        }
    }
    Ok(Search {
        costs: Vec::new(),
        parents: s.parents,
        expanded: s.expanded,
        reached,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metric::test_support::bumpy;
    use crate::{Distance, Energy, Limits, Slope};
    use roughplan_terrain::{ElevationGrid, Interpolation};
    use std::cell::Cell;

    thread_local! {
        /// The most live entries a batch has held (on this thread).
        pub(super) static LONGEST_BATCH: Cell<usize> = const { Cell::new(0) };
        /// Batches taken from the exact queue by Dijkstra's look-ahead (on this thread).
        pub(super) static FAR_BATCHES: Cell<usize> = const { Cell::new(0) };
        /// Overrides the ring of buckets' width factor (a broken margin, to show it is caught).
        pub(super) static DIAL_WIDEN: Cell<Option<f64>> = const { Cell::new(None) };
    }

    /// Searches with and without look-ahead; returns the longest batch seen.
    fn same_with_and_without_look_ahead<M: Metric + ?Sized>(
        field: &Heightfield,
        metric: &M,
        limits: &Limits,
        start: u32,
        goal: Option<u32>,
    ) -> usize {
        let graph = Graph::new(field, limits).unwrap();
        let run = |lookahead, parents| {
            let task = Task {
                start,
                start_cost: 0.25,
                goal,
                astar: false,
                cancel: None,
                lookahead: Some(lookahead),
                parents,
            };
            search(&graph, field, metric, task).unwrap()
        };
        let what = format!("{} from {start} to {goal:?}, {limits:?}", metric.name());
        let bits = |c: &[f64]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        // Without parents: the same costs and counts, no parents held.
        for lookahead in [false, true] {
            let (with, without) = (run(lookahead, true), run(lookahead, false));
            assert_eq!(bits(&with.costs), bits(&without.costs), "costs, {what}");
            assert_eq!(with.expanded, without.expanded, "expanded, {what}");
            assert_eq!(with.reached, without.reached, "reached, {what}");
            assert!(without.parents.is_empty() && with.parents.len() == with.costs.len());
        }
        let plain = run(false, true);
        LONGEST_BATCH.with(|w| w.set(0));
        let ahead = run(true, true);
        assert_eq!(bits(&plain.costs), bits(&ahead.costs), "costs, {what}");
        assert_eq!(plain.parents, ahead.parents, "parents, {what}");
        assert_eq!(plain.expanded, ahead.expanded, "expanded, {what}");
        assert_eq!(plain.reached, ahead.reached, "reached, {what}");
        let reached = plain.costs.iter().filter(|c| c.is_finite()).count();
        assert!(
            reached > if goal.is_some() { 4 } else { 1000 },
            "{what}: {reached}"
        );
        LONGEST_BATCH.with(|w| w.get())
    }

    fn field(nx: usize, ny: usize, r: f64, h: impl Fn(f64, f64) -> f64) -> Heightfield {
        let heights = (0..nx * ny)
            .map(|k| h((k % nx) as f64 * r, (k / nx) as f64 * r))
            .collect();
        let grid = ElevationGrid::from_heights(heights, nx, ny, r, [0.0, 0.0]).unwrap();
        Heightfield::new(grid, Interpolation::Bicubic)
    }

    #[test]
    fn look_ahead_changes_no_cost_parent_or_count() {
        let (nx, ny) = (61, 47);
        // Flat ground ties many keys exactly (the ties go to the lower node); the bumpy
        // terrain has a slope limit, so the graph is not trivial.
        let flat = field(nx, ny, 0.5, |_, _| 0.0);
        let hilly = field(nx, ny, 0.1, bumpy);
        let slope_limit = Limits::new(Some(36.0), vec![]).unwrap();
        let none = Limits::none();
        let centre = (ny / 2 * nx + nx / 2) as u32;
        let far = (nx * ny - 2) as u32;
        let mut longest = 0;
        for (f, limits) in [(&flat, &none), (&hilly, &none), (&hilly, &slope_limit)] {
            for (start, goal) in [
                (nx as u32 + 1, None),
                (centre, None),
                (centre, Some(far)),
                (7, Some(3)),
            ] {
                for metric in [&Distance as &dyn Metric, &Energy::default()] {
                    let w = same_with_and_without_look_ahead(f, metric, limits, start, goal);
                    longest = longest.max(w);
                }
                // No planar rate: no batches, and still the same.
                let w = same_with_and_without_look_ahead(f, &Slope::default(), limits, start, goal);
                assert_eq!(w, 0, "a batch without a floor");
            }
        }
        // Batches of more than the prefetch distance, so the prefetches ahead are exercised.
        assert!(longest > 4 * PREFETCH_AHEAD, "the longest batch: {longest}");
    }

    /// Textbook Dijkstra on a binary heap of [`Entry`] values (lazy deletion, the first of
    /// equally cheap ways kept): the oracle of the ring of buckets.
    fn heap_dijkstra<M: Metric + ?Sized>(
        graph: &Graph,
        field: &Heightfield,
        metric: &M,
        (start, start_cost, goal): (u32, f64, Option<u32>),
    ) -> Search {
        let (nx, ny) = (field.grid().nx(), field.grid().ny());
        let mut costs = vec![f64::INFINITY; nx * ny];
        let mut parents = vec![NO_PARENT; nx * ny];
        let mut heap = std::collections::BinaryHeap::new();
        costs[start as usize] = start_cost;
        heap.push(Entry::new(start_cost, start));
        let (mut expanded, mut reached) = (0, false);
        while let Some(e) = heap.pop() {
            let k = e.node() as usize;
            if e.key().to_bits() != costs[k].to_bits() {
                continue;
            }
            expanded += 1;
            if goal == Some(e.node()) {
                reached = true;
                break;
            }
            let (ix, iy) = (k % nx, k / nx);
            for (dx, dy) in NEIGHBOURS {
                let (jx, jy) = (ix.wrapping_add_signed(dx), iy.wrapping_add_signed(dy));
                if jx >= nx || jy >= ny {
                    continue;
                }
                let m = jy * nx + jx;
                if !graph.node_allowed(m) || !graph.edge_allowed(k, m, (ix, iy), (jx, jy)) {
                    continue;
                }
                let Some(c) = metric.grid_edge_cost(field, (ix, iy), (jx, jy)) else {
                    continue;
                };
                let g = costs[k] + c;
                if g < costs[m] {
                    costs[m] = g;
                    parents[m] = k as u32;
                    heap.push(Entry::new(g, m as u32));
                }
            }
        }
        Search {
            costs,
            parents,
            expanded,
            reached,
        }
    }

    /// Whether the searches with Dijkstra's ring of buckets (look-ahead forced on) give the
    /// heap's costs, parents and counts bit for bit on random terrains, flat ties among them.
    fn ring_matches_the_heap(widen: Option<f64>) -> Result<(usize, usize), String> {
        let mut state = 99u64;
        let mut unit = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (nx, ny) = (53, 41);
        let mut fields = vec![field(nx, ny, 0.5, |_, _| 0.0), field(nx, ny, 0.3, bumpy)];
        for r in [1.0, 0.25] {
            // Uniform random heights, and heights on a few levels (many exact ties).
            let h: Vec<f64> = (0..nx * ny).map(|_| unit()).collect();
            let levels: Vec<f64> = (0..nx * ny).map(|_| (unit() * 3.0).floor() * r).collect();
            for hs in [h, levels] {
                let grid = ElevationGrid::from_heights(hs, nx, ny, r, [0.0, 0.0]).unwrap();
                fields.push(Heightfield::new(grid, Interpolation::Bicubic));
            }
        }
        let slope_limit = Limits::new(Some(30.0), vec![]).unwrap();
        let none = Limits::none();
        let centre = (ny / 2 * nx + nx / 2) as u32;
        DIAL_WIDEN.with(|w| w.set(widen));
        let (mut cases, mut nontrivial) = (0, 0);
        let mut outcome = Ok(());
        'all: for f in &fields {
            for limits in [&none, &slope_limit] {
                let graph = Graph::new(f, limits).unwrap();
                for (start, start_cost, goal) in [
                    (0, 0.0, None),
                    (centre, 0.25, None),
                    (centre, 1e3, Some((nx * ny - 2) as u32)),
                    (7, 0.0, Some(3 + 2 * nx as u32)),
                    // Keys that start in the ring and leave it for the exact queue.
                    (centre, -1.0, None),
                ] {
                    // Default energy: climbs of up to about 40 least edge costs; a slight
                    // rolling resistance: thousands, past the ring's window (its overflow).
                    let slight = Energy::new(50.0, 9.81, 1e-4).unwrap();
                    for metric in [&Distance as &dyn Metric, &Energy::default(), &slight] {
                        let start_cost = if start_cost < 0.0 {
                            let floor = metric.planar_rate() * f.resolution();
                            (Dial::LIMIT - 1100.0) * floor
                        } else {
                            start_cost
                        };
                        let want = heap_dijkstra(&graph, f, metric, (start, start_cost, goal));
                        let task = Task {
                            start,
                            start_cost,
                            goal,
                            astar: false,
                            cancel: None,
                            lookahead: Some(true),
                            parents: true,
                        };
                        let got = search(&graph, f, metric, task).unwrap();
                        let what = format!("{} from {start} to {goal:?}", metric.name());
                        let bits = |c: &[f64]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        if bits(&got.costs) != bits(&want.costs) {
                            outcome = Err(format!("costs, {what}"));
                        } else if got.parents != want.parents {
                            outcome = Err(format!("parents, {what}"));
                        } else if (got.expanded, got.reached) != (want.expanded, want.reached) {
                            outcome = Err(format!("count, {what}"));
                        }
                        if outcome.is_err() {
                            break 'all;
                        }
                        // Steep levels under the slope limit wall some starts in.
                        cases += 1;
                        if want.expanded > 100 {
                            nontrivial += 1;
                        }
                    }
                }
            }
        }
        DIAL_WIDEN.with(|w| w.set(None));
        outcome.map(|()| (cases, nontrivial))
    }

    #[test]
    fn ring_of_buckets_gives_the_heaps_costs_parents_and_counts() {
        let respreads = super::super::queue::RESPREADS.with(|r| r.get());
        let far = FAR_BATCHES.with(|w| w.get());
        let (cases, nontrivial) = ring_matches_the_heap(None).unwrap();
        // The ring's overflow and the exact queue after it were both used.
        assert!(super::super::queue::RESPREADS.with(|r| r.get()) > respreads + 10);
        assert!(FAR_BATCHES.with(|w| w.get()) > far + 100);
        assert_eq!(cases, 6 * 2 * 5 * 3);
        assert!(nontrivial > cases / 2, "{nontrivial} of {cases}");
    }

    #[test]
    fn a_ring_of_buckets_wider_than_the_least_edge_cost_is_caught() {
        // Buckets 1.25 and 2 times the least edge cost hold entries that are not final yet.
        for widen in [0.8, 0.5] {
            assert!(ring_matches_the_heap(Some(widen)).is_err(), "{widen}");
        }
    }

    #[test]
    fn look_ahead_is_chosen_by_size_unless_forced() {
        assert!(!look_ahead(LOOK_AHEAD_MIN_NODES - 1, None));
        assert!(look_ahead(LOOK_AHEAD_MIN_NODES, None));
        assert!(look_ahead(4, Some(true)) && !look_ahead(1 << 30, Some(false)));
    }

    #[test]
    fn node_order_sorts_by_band_and_keeps_the_nodes() {
        let mut state = 12345u64;
        let mut next = |n: u64| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            ((state >> 33) % n) as u32
        };
        for (n, len) in [
            (100usize, 50),
            (5000, 300),
            (1 << 20, 5000),
            (1 << 26, 3000),
            (u32::MAX as usize, 999),
        ] {
            let mut order = NodeOrder::new(n);
            assert!((n as u64 - 1) >> order.shift < BUCKETS as u64, "{n}");
            for round in 0..3 {
                let mut batch: Vec<u32> = (0..len + round).map(|_| next(n as u64)).collect();
                let mut want = batch.clone();
                order.sort(&mut batch);
                let shift = order.shift;
                assert!(
                    batch.windows(2).all(|w| w[0] >> shift <= w[1] >> shift),
                    "{n} {len}"
                );
                batch.sort_unstable();
                want.sort_unstable();
                assert_eq!(batch, want, "{n} {len}: the same nodes");
            }
        }
    }

    #[test]
    fn row_divider_divides_exactly() {
        let mut state = 777u64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 32) as u32
        };
        let widths = [
            1u32,
            2,
            3,
            7,
            64,
            999,
            1000,
            1024,
            4097,
            65_535,
            65_536,
            1 << 31,
        ];
        let random: Vec<u32> = (0..200).map(|_| next() % 100_000 + 1).collect();
        for nx in widths.into_iter().chain(random) {
            let d = RowDivider::new(nx as usize);
            let mut nodes = vec![0, 1, nx - 1, nx, u32::MAX, u32::MAX - 1];
            // Around multiples of nx (where the estimate is one short), and random nodes.
            for _ in 0..300 {
                let m = (next() / nx.max(1)).saturating_mul(nx);
                nodes.extend([m, m.saturating_sub(1), m.saturating_add(1), next()]);
            }
            for node in nodes {
                let want = ((node % nx) as usize, (node / nx) as usize);
                assert_eq!(d.coords(node), want, "{node} by {nx}");
            }
        }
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
