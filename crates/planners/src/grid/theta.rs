//! Lazy Theta*: any-angle paths over the heightfield whose vertices are grid nodes.
//!
//! Lazy Theta* (Nash, Koenig and Tovey, AAAI 2010) is A* on the grid graph in which a node may
//! take its parent's parent as its own parent, joined by one straight segment, so paths are
//! not bound to the grid's eight directions. It is lazy about line of sight: when a node `v`
//! is reached from an expanded node `u`, it is given `u`'s parent `p` and the cost of the
//! straight segment `p → v` on trust; the segment is checked only when `v` is taken from the
//! queue, and if it fails, `v` falls back to its cheapest expanded 8-neighbour (an ordinary
//! grid edge). That is one line-of-sight check per expansion instead of one per relaxation.
//!
//! Here a segment is costed by the metric's own [`Metric::segment_cost`] on the continuous
//! heightfield, summed over pieces no longer than a grid diagonal (so a long segment is
//! measured at the grid's scale, not by its end points alone), and must pass
//! [`PreparedLimits::segment_allowed`], the same check that RRT*'s
//! segments pass, so the any-angle path obeys every hard limit. Because terrain metrics are
//! not all shortest along straight lines (energy's segment pays for every bump under it), a
//! relaxation keeps the cheaper of the segment from `u`'s parent and the grid edge from `u`.
//! The heuristic is [`Metric::lower_bound`], the bound for paths of any direction
//! (the octile grid bound of A* is not one: a straight segment beats its octile length).

use std::time::Instant;

use nalgebra::{Point2, Point3};
use roughplan_terrain::Heightfield;

use super::graph::{Graph, NEIGHBOURS};
use super::queue::Queue;
use super::{Endpoints, endpoints, join_cost, on_terrain};
use crate::limits::covered;
use crate::metric::{lerp, pieces};
use crate::{Limits, Metric, PlanError, PlanResult, Query};

const NONE: u32 = u32::MAX;

/// The vertices of the search: the grid nodes `0..n`, then the start and the goal when they
/// are not on a node (each joined to its snapped node only).
struct Vertices<'a> {
    field: &'a Heightfield,
    nx: usize,
    ny: usize,
    /// The start's vertex and, when it is off the grid, the node it joins.
    start: u32,
    start_join: Option<u32>,
    /// The goal's vertex and, when it is off the grid, the node it joins.
    goal: u32,
    goal_join: Option<u32>,
    start_point: Point3<f64>,
    goal_point: Point3<f64>,
}

impl Vertices<'_> {
    fn n(&self) -> usize {
        self.nx * self.ny
    }

    #[inline]
    fn point(&self, v: u32) -> Point3<f64> {
        let n = self.n() as u32;
        if v < n {
            let g = self.field.grid();
            let k = v as usize;
            // 32-bit division: the vertices are numbered in a u32.
            let nx = self.nx as u32;
            let [x, y] = g.node_position((v % nx) as usize, (v / nx) as usize);
            Point3::new(x, y, g.heights()[k])
        } else if v == self.start {
            self.start_point
        } else {
            self.goal_point
        }
    }

    /// Calls `f(w)` for every neighbour `w` of `v` joined to it by a traversable grid edge
    /// or join: the edge `v → w`, or `w → v` when `incoming` (with a robot's pitch limits an
    /// edge can be traversable one way only), in a fixed order, passing over the neighbours
    /// `skip` names before their edge is checked.
    fn for_each_neighbour(
        &self,
        graph: &Graph,
        v: u32,
        incoming: bool,
        skip: impl Fn(u32) -> bool,
        mut f: impl FnMut(u32),
    ) {
        let n = self.n() as u32;
        if v < n {
            let k = v as usize;
            let (ix, iy) = (k % self.nx, k / self.nx);
            for (dx, dy) in NEIGHBOURS {
                let (jx, jy) = (ix.wrapping_add_signed(dx), iy.wrapping_add_signed(dy));
                if jx < self.nx && jy < self.ny {
                    let m = jy * self.nx + jx;
                    if !skip(m as u32)
                        && graph.node_allowed(m)
                        && if incoming {
                            graph.edge_allowed(m, k, (jx, jy), (ix, iy))
                        } else {
                            graph.edge_allowed(k, m, (ix, iy), (jx, jy))
                        }
                    {
                        f(m as u32);
                    }
                }
            }
            if self.start_join == Some(v) && !skip(self.start) {
                f(self.start);
            }
            if self.goal_join == Some(v) && !skip(self.goal) {
                f(self.goal);
            }
        } else {
            let w = if v == self.start {
                self.start_join.expect("an off-grid start has a join")
            } else {
                self.goal_join.expect("an off-grid goal has a join")
            };
            if !skip(w) {
                f(w);
            }
        }
    }
}

/// Lazy Theta* from `start` to `goal`: an any-angle path whose vertices are grid nodes (and
/// the start and goal), joined by straight segments over the continuous heightfield.
///
/// Each segment is costed by [`Metric::segment_cost`] summed over equal pieces no longer
/// than a grid diagonal (√2 resolutions; grid edges are one piece) and checked with
/// [`Limits::segment_allowed`] (the check RRT* uses), so the path respects every hard limit;
/// `cost` is the sum of its segments' costs. Start and goal are joined to the grid as for
/// [`super::dijkstra`], but the path may leave them in any direction. The heuristic is
/// [`Metric::lower_bound`], valid for paths of any direction. Lazy Theta* is not optimal
/// (no grid-based any-angle planner is), but on terrain metrics that are shortest along
/// straight lines its paths are close to the true shortest path: on flat ground the straight
/// line, up to the last grid step. `nodes_expanded` counts vertices taken from the queue.
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::{Distance, Limits, astar, theta_star};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
///
/// let grid = synthetic(SyntheticKind::Incline { angle_deg: 10.0 }, [10.0, 10.0], 0.5, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bicubic);
/// let (start, goal) = (Point2::new(0.2, 0.3), Point2::new(9.0, 6.4));
/// let a = astar(&field, (start, goal), &Distance, &Limits::none()).unwrap();
/// let t = theta_star(&field, (start, goal), &Distance, &Limits::none()).unwrap();
/// assert!(t.found && t.cost < a.cost);
/// assert!(t.path.len() < a.path.len());
/// ```
///
/// Errors as [`super::dijkstra`]. An unreachable goal is not an error (`found == false`).
pub fn theta_star<M: Metric + ?Sized>(
    field: &Heightfield,
    query: impl Into<Query>,
    metric: &M,
    limits: &Limits,
) -> Result<PlanResult, PlanError> {
    let clock = Instant::now();
    let query = query.into();
    // A `MetricKind` runs as the metric it holds: the piece costs and bounds of the search
    // then call it without a `match` on the kind each time (the same bits).
    crate::metric::on_concrete!(metric, m => theta_star_on(field, query, m, limits, clock))
}

/// [`theta_star`] on the metric itself; `clock` started with the call.
fn theta_star_on<M: Metric + ?Sized>(
    field: &Heightfield,
    query: Query,
    metric: &M,
    limits: &Limits,
    clock: Instant,
) -> Result<PlanResult, PlanError> {
    let Query { start, goal } = query;
    let (graph, s, t) = match endpoints(field, query, metric, limits, clock)? {
        Endpoints::Same(result) => return Ok(result),
        Endpoints::Snapped(graph, s, t) => (graph, s, t),
    };
    let g = field.grid();
    let n = g.nx() * g.ny();
    let mut verts = Vertices {
        field,
        nx: g.nx(),
        ny: g.ny(),
        start: s.node,
        start_join: None,
        goal: t.node,
        goal_join: None,
        start_point: on_terrain(field, start),
        goal_point: on_terrain(field, goal),
    };
    let mut extra = n as u32;
    let (mut start_join_cost, mut goal_join_cost) = (0.0, 0.0);
    // A join is costed like every other segment: over pieces no longer than a grid diagonal.
    // (The snapped node is the nearest one whose join keeps the limits, so a join can be
    // longer than a diagonal when nearer nodes are refused.)
    let piece = std::f64::consts::SQRT_2 * g.resolution();
    let join_cost = |which: &'static str, p: Point2<f64>, a: Point2<f64>, b: Point2<f64>| {
        let whole = join_cost(field, metric, which, p, a, b)?;
        if pieces((b - a).norm(), piece) == 1 {
            return Ok(whole);
        }
        surface_cost(metric, field, on_terrain(field, a), on_terrain(field, b), piece).ok_or_else(|| {
            PlanError::InvalidEndpoint {
                which,
                x: p.x,
                y: p.y,
                reason: format!(
                    "cannot be joined to the grid: metric {:?} gives no cost for a piece of the segment ({}, {}) -> ({}, {})",
                    metric.name(),
                    a.x,
                    a.y,
                    b.x,
                    b.y
                ),
            }
        })
    };
    if !s.exact {
        start_join_cost = join_cost("start", start, start, s.at)?;
        verts.start = extra;
        verts.start_join = Some(s.node);
        extra += 1;
    }
    if !t.exact {
        goal_join_cost = join_cost("goal", goal, t.at, goal)?;
        verts.goal = extra;
        verts.goal_join = Some(t.node);
        extra += 1;
    }
    if verts.start == verts.goal {
        // Both ends on the same node.
        return Ok(PlanResult {
            path: vec![verts.start_point],
            cost: 0.0,
            found: true,
            nodes_expanded: 0,
            seconds: clock.elapsed().as_secs_f64(),
        });
    }
    let mut search = Search {
        graph: &graph,
        verts: &verts,
        metric,
        start_join_cost,
        goal_join_cost,
        cost: vec![f64::INFINITY; extra as usize],
        parent: vec![NONE; extra as usize],
        // Whether the segment from a vertex's parent is known to be traversable (a grid edge
        // or join, or a checked segment).
        verified: vec![false; extra as usize],
        closed: vec![false; extra as usize],
        known: KnownCells::new(field),
    };
    let out = search.run()?;
    let cost = search.cost[verts.goal as usize];
    if !out.reached || !cost.is_finite() {
        return Ok(PlanResult {
            path: Vec::new(),
            cost: f64::INFINITY,
            found: false,
            nodes_expanded: out.expanded,
            seconds: clock.elapsed().as_secs_f64(),
        });
    }
    let mut path = Vec::new();
    let mut v = verts.goal;
    while v != NONE {
        path.push(verts.point(v));
        v = search.parent[v as usize];
    }
    path.reverse();
    Ok(PlanResult {
        path,
        cost,
        found: true,
        nodes_expanded: out.expanded,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// The cost of the straight segment `a → b` (points on the terrain) as the sum of
/// [`Metric::segment_cost`] over equal pieces no longer than `piece`: the same pieces, bit
/// for bit, as the evaluator's resampling at step `piece` (`path_cost(path, field,
/// Some(piece), metric)`). The terrain under a long segment is then measured at the grid's
/// own scale, as a grid path's edges measure it: metrics that cost a segment by its end
/// points alone (the paper's distance, eq. (1)-(2), is the 3D chord) would otherwise price a
/// long segment over a bump at its chord and let Theta* cut across terrain it never
/// measured. A segment no longer than `piece` is one piece. `None` when a piece has no cost.
pub(crate) fn surface_cost<M: Metric + ?Sized>(
    metric: &M,
    field: &Heightfield,
    a: Point3<f64>,
    b: Point3<f64>,
    piece: f64,
) -> Option<f64> {
    let n = pieces((b.xy() - a.xy()).norm(), piece);
    if n == 1 {
        return metric.segment_cost_on_terrain(field, a, b);
    }
    // Each piece's end is evaluated once and handed on (`segment_cost_on_terrain` returns
    // `segment_cost`'s bits given the heights). The inner ends' heights are looked up a batch
    // at a time (`heights_at`: the same bits as `height`, with the lookups' divisions side by
    // side), and the pieces summed in order, so the sum has the bits of a piece-by-piece loop;
    // it is `None` exactly when that loop's would be (some end or piece has no value).
    const BATCH: usize = 16;
    let mut points = [Point2::origin(); BATCH];
    let mut heights = [0.0; BATCH];
    let mut total = 0.0;
    let mut from = a;
    let mut i = 1;
    while i < n {
        let m = (n - i).min(BATCH);
        for (j, q) in points[..m].iter_mut().enumerate() {
            *q = lerp(a.xy(), b.xy(), i + j, n);
        }
        if !field.heights_at(&points[..m], &mut heights[..m]) {
            return None;
        }
        for (q, &h) in points[..m].iter().zip(&heights[..m]) {
            let to = Point3::new(q.x, q.y, h);
            total += metric.segment_cost_on_terrain(field, from, to)?;
            from = to;
        }
        i += m;
    }
    total += metric.segment_cost_on_terrain(field, from, b)?;
    Some(total)
}

struct Outcome {
    reached: bool,
    expanded: usize,
}

struct Search<'a, M: ?Sized> {
    graph: &'a Graph<'a>,
    verts: &'a Vertices<'a>,
    metric: &'a M,
    start_join_cost: f64,
    goal_join_cost: f64,
    cost: Vec<f64>,
    parent: Vec<u32>,
    verified: Vec<bool>,
    closed: Vec<bool>,
    known: KnownCells<'a>,
}

/// The known-area test by rectangles of cells: a segment whose surrounding rectangle of
/// cells is all known (counted in O(1) by the field's summed-area table of unknown cells,
/// built once per field, [`Heightfield::unknown_cells_in`]) passes without walking its cells.
/// Not asked when the field is fully known.
struct KnownCells<'a> {
    field: Option<&'a Heightfield>,
    cells: (usize, usize),
    origin: [f64; 2],
    resolution: f64,
}

impl<'a> KnownCells<'a> {
    fn new(field: &'a Heightfield) -> Self {
        let g = field.grid();
        KnownCells {
            field: (!field.is_fully_known()).then_some(field),
            cells: (g.nx() - 1, g.ny() - 1),
            origin: g.origin(),
            resolution: g.resolution(),
        }
    }

    /// True when every cell within one cell of the segment `a → b`'s bounding box is known
    /// and the box lies in the grid: the segment then lies in the known area, the answer
    /// of `covered(field, a, b)`. False means "not shown here".
    fn all_known_around(&self, a: Point2<f64>, b: Point2<f64>) -> bool {
        let Some(field) = self.field else {
            return false;
        };
        let (cx, cy) = self.cells;
        let (cells_x, cells_y) = (cx as f64, cy as f64);
        let r = self.resolution;
        let fx = [(a.x - self.origin[0]) / r, (b.x - self.origin[0]) / r];
        let fy = [(a.y - self.origin[1]) / r, (b.y - self.origin[1]) / r];
        let (x0, x1) = (fx[0].min(fx[1]), fx[0].max(fx[1]));
        let (y0, y1) = (fy[0].min(fy[1]), fy[0].max(fy[1]));
        // Inside the grid (NaN fails too).
        if !(x0 >= 0.0 && y0 >= 0.0 && x1 <= cells_x && y1 <= cells_y) {
            return false;
        }
        // Cells `lo..hi` in each direction: those the box touches, and one more each side.
        let lo = |f: f64| (f as usize).saturating_sub(1);
        let hi = |f: f64, n: usize| ((f as usize) + 2).min(n);
        let (ix0, ix1) = (lo(x0), hi(x1, cx));
        let (iy0, iy1) = (lo(y0), hi(y1, cy));
        field.unknown_cells_in(ix0, iy0, ix1, iy1) == 0
    }
}

impl<M: Metric + ?Sized> Search<'_, M> {
    fn bad(&self, c: f64, a: Point3<f64>, b: Point3<f64>) -> PlanError {
        PlanError::invalid(
            "metric cost",
            format!(
                "{c} on the segment ({}, {}) -> ({}, {}) of metric {:?}",
                a.x,
                a.y,
                b.x,
                b.y,
                self.metric.name()
            ),
            "a cost >= 0 (Theta* needs non-negative segment costs)",
        )
    }

    /// The cost of the grid edge or join `w → v` (neighbours), `None` when the metric has
    /// none.
    fn edge_cost(&self, w: u32, v: u32) -> Result<Option<f64>, PlanError> {
        let verts = self.verts;
        if w == verts.start && verts.start_join.is_some() {
            return Ok(Some(self.start_join_cost));
        }
        if v == verts.goal && verts.goal_join.is_some() {
            return Ok(Some(self.goal_join_cost));
        }
        let n = verts.n() as u32;
        let c = if w < n && v < n {
            let nx = verts.nx;
            let (a, b) = (w as usize, v as usize);
            self.metric
                .grid_edge_cost(verts.field, (a % nx, a / nx), (b % nx, b / nx))
        } else {
            // An edge back towards the start or out of the goal: never on an optimal path,
            // but costed honestly.
            self.metric
                .segment_cost_on_terrain(verts.field, verts.point(w), verts.point(v))
        };
        match c {
            Some(c) if c.is_nan() || c < 0.0 => Err(self.bad(c, verts.point(w), verts.point(v))),
            c => Ok(c),
        }
    }

    /// The cost of the straight segment `p → v` when it is traversable, `None` when not:
    /// the sum of the metric's segment costs over equal pieces of the segment no longer than
    /// a grid diagonal (see [`surface_cost`]).
    fn segment(&self, a: Point3<f64>, b: Point3<f64>) -> Result<Option<f64>, PlanError> {
        let piece = std::f64::consts::SQRT_2 * self.verts.field.grid().resolution();
        match surface_cost(self.metric, self.verts.field, a, b, piece) {
            Some(c) if c.is_nan() || c < 0.0 => Err(self.bad(c, a, b)),
            c => Ok(c),
        }
    }

    fn line_of_sight(&self, p: u32, v: u32) -> bool {
        let (a, b) = (self.verts.point(p), self.verts.point(v));
        let (a, b) = (a.xy(), b.xy());
        let field = self.verts.field;
        self.graph.limits().segment_allowed_with(field, a, b, || {
            self.known.all_known_around(a, b) || covered(field, a, b)
        })
    }

    fn key(&self, v: u32) -> f64 {
        self.key_at(v, self.verts.point(v))
    }

    /// [`Search::key`] of `v`, at `at == self.verts.point(v)`.
    fn key_at(&self, v: u32, at: Point3<f64>) -> f64 {
        self.cost[v as usize] + self.metric.lower_bound(at, self.verts.goal_point)
    }

    /// Lazy Theta*'s `SetVertex`: when the segment from `v`'s parent fails the check, `v`
    /// takes its cheapest expanded neighbour instead (ties to the lower vertex).
    fn set_vertex(&mut self, v: u32) -> Result<(), PlanError> {
        let vi = v as usize;
        if self.verified[vi] || self.line_of_sight(self.parent[vi], v) {
            self.verified[vi] = true;
            return Ok(());
        }
        let mut best: Option<(f64, u32)> = None;
        let mut err = None;
        // Only expanded neighbours can be parents: the others are passed over before their
        // edge is checked.
        let closed = &self.closed;
        self.verts.for_each_neighbour(
            self.graph,
            v,
            true,
            |w| !closed[w as usize],
            |w| {
                if err.is_some() {
                    return;
                }
                match self.edge_cost(w, v) {
                    Ok(Some(c)) => {
                        let total = self.cost[w as usize] + c;
                        if best.is_none_or(|(b, _)| total < b) {
                            best = Some((total, w));
                        }
                    }
                    Ok(None) => {}
                    Err(e) => err = Some(e),
                }
            },
        );
        if let Some(e) = err {
            return Err(e);
        }
        match best {
            Some((c, w)) => {
                self.cost[vi] = c;
                self.parent[vi] = w;
            }
            None => {
                // Cannot happen (the vertex was reached from an expanded neighbour over a
                // traversable edge), but never keep an unchecked segment.
                self.cost[vi] = f64::INFINITY;
                self.parent[vi] = NONE;
            }
        }
        self.verified[vi] = true;
        Ok(())
    }

    fn run(&mut self) -> Result<Outcome, PlanError> {
        let (start, goal) = (self.verts.start, self.verts.goal);
        let mut queue = Queue::new();
        self.cost[start as usize] = 0.0;
        self.verified[start as usize] = true;
        queue.push(self.key(start), start);
        let mut expanded = 0;
        let mut neighbours = Vec::with_capacity(10);
        while let Some(entry) = queue.pop(|_| true) {
            let u = entry.node();
            let ui = u as usize;
            if self.closed[ui] {
                continue;
            }
            self.set_vertex(u)?;
            if !self.cost[ui].is_finite() {
                continue;
            }
            // A vertex whose cost rose in `set_vertex` goes back into the queue, so that
            // vertices are expanded in order of their true key.
            let key = self.key(u);
            if key > entry.key() {
                queue.push(key, u);
                // Checked now: it stays verified.
                continue;
            }
            self.closed[ui] = true;
            expanded += 1;
            if u == goal {
                return Ok(Outcome {
                    reached: true,
                    expanded,
                });
            }
            let gu = self.cost[ui];
            let p = self.parent[ui];
            // The parent's point and cost, the same for every neighbour.
            let (pp, gp) = if p == NONE {
                (self.verts.start_point, f64::INFINITY)
            } else {
                (self.verts.point(p), self.cost[p as usize])
            };
            neighbours.clear();
            // Expanded neighbours are passed over (before their edge is checked).
            let closed = &self.closed;
            self.verts.for_each_neighbour(
                self.graph,
                u,
                false,
                |w| closed[w as usize],
                |w| neighbours.push(w),
            );
            for &v in &neighbours {
                let vi = v as usize;
                if self.closed[vi] {
                    continue;
                }
                // Through `u` by its grid edge (known traversable)...
                let mut best = self.edge_cost(u, v)?.map(|c| (gu + c, u, true));
                // ...or straight from `u`'s parent, on trust. The segment's cost (a sum over
                // its pieces) is computed only when the metric's any-angle lower bound says it
                // could win; the slack keeps rounding in the bound from hiding a tie.
                //
                // When `v` already hangs from `p` by an unchecked segment, that segment was
                // costed from the same two points, so costing it again would give the same
                // bits: `cost[p] + c == cost[v]` (a parent is an expanded vertex, whose cost
                // no longer changes), which cannot improve `v` whichever of it and the grid
                // edge wins. Skipping it is exact, and saves about a third of Theta*'s time
                // on the paper's field (vertices expanded side by side share their parent,
                // so each would cost the same segments to their common neighbours again).
                let bar = best.map_or(self.cost[vi], |(b, _, _)| b.min(self.cost[vi]));
                let same_segment = self.parent[vi] == p && !self.verified[vi];
                let pv = self.verts.point(v);
                if p != NONE
                    && !same_segment
                    && (gp + self.metric.lower_bound(pp, pv)) * (1.0 - 1e-9) < bar
                    && let Some(c) = self.segment(pp, pv)?
                {
                    let via = gp + c;
                    if best.is_none_or(|(b, _, _)| via < b) {
                        best = Some((via, p, false));
                    }
                }
                if let Some((c, from, verified)) = best
                    && c < self.cost[vi]
                {
                    self.cost[vi] = c;
                    self.parent[vi] = from;
                    self.verified[vi] = verified;
                    queue.push(self.key_at(v, pv), v);
                }
            }
        }
        Ok(Outcome {
            reached: false,
            expanded,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use roughplan_terrain::{ElevationGrid, Interpolation};

    /// The summed-area shortcut only ever says "covered" where the cell walk says so too, and
    /// says it often enough to matter.
    #[test]
    fn known_cells_shortcut_agrees_with_the_cell_walk() {
        let (nx, ny, r) = (23usize, 19usize, 0.4);
        let mut state = 12_345u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            state >> 33
        };
        let h: Vec<f64> = (0..nx * ny)
            .map(|k| {
                let (ix, iy) = (k % nx, k / nx);
                // A hole and a ragged unknown border.
                let hole = (8..11).contains(&ix) && (6..9).contains(&iy);
                if hole || (ix + iy < 4) || next() % 37 == 0 {
                    f64::NAN
                } else {
                    0.1 * (ix as f64).sin() + 0.05 * iy as f64
                }
            })
            .collect();
        let field = Heightfield::new(
            ElevationGrid::from_heights(h, nx, ny, r, [-3.0, 1.5]).unwrap(),
            Interpolation::Bicubic,
        );
        assert!(!field.is_fully_known());
        let known = KnownCells::new(&field);
        let g = field.grid();
        let (mut shown, mut walked) = (0, 0);
        for _ in 0..20_000 {
            let (ax, ay) = ((next() as usize) % nx, (next() as usize) % ny);
            let (bx, by) = ((next() as usize) % nx, (next() as usize) % ny);
            let [x0, y0] = g.node_position(ax, ay);
            let [x1, y1] = g.node_position(bx, by);
            let (a, b) = (Point2::new(x0, y0), Point2::new(x1, y1));
            let fast = known.all_known_around(a, b);
            let exact = covered(&field, a, b);
            assert!(!fast || exact, "{a} -> {b}");
            shown += fast as usize;
            walked += exact as usize;
        }
        // Points off the grid are never shown covered.
        assert!(!known.all_known_around(Point2::new(-10.0, 2.0), Point2::new(0.0, 3.0)));
        assert!(!known.all_known_around(Point2::new(f64::NAN, 2.0), Point2::new(0.0, 3.0)));
        assert!(shown > 500 && walked > shown, "{shown} {walked}");
    }
}
