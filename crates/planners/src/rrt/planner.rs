//! The RRT* planner of Karaman & Frazzoli (2011), the paper's Algorithm 1, with a bucket-grid
//! near-set index, an incremental kd-tree for nearest queries, lazy choose-parent, subtree cost
//! propagation and optional informed sampling.

use std::time::Instant;

use kiddo::leaf_strategies::VecOfArrays;
use kiddo::{KdTree, SquaredEuclidean};
use nalgebra::{Point2, Point3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use roughplan_terrain::{Bounds, Heightfield};

use super::near::{Entry, Near, NearGrid, NearSet};
use super::sampler::{Ellipse, Sampler};
use super::{RrtStarConfig, RrtStarResult, Tree};
use crate::{Limits, Metric, PlanError, PreparedLimits, Query};

/// Marks "no vertex" in the parent / child / sibling links.
const NONE: u32 = u32::MAX;

/// Points per kd-tree leaf (kiddo's default for mutable trees is 32).
const BUCKET: usize = 32;

/// The kd-tree's stem (inner node) layout.
type Stem = kiddo::EytzingerNoPf;

/// The incremental kd-tree of the vertices' planar positions.
type VertexTree = KdTree<f64, u32, Stem, VecOfArrays<f64, u32, 2, BUCKET>, 2, BUCKET>;

/// Most cells the free-area estimate looks at (coarser strides beyond).
const AREA_SAMPLES: usize = 1 << 18;

/// Everything about a query that does not depend on the seed: validated once, shared by the runs
/// of a batch.
#[derive(Debug, Clone)]
pub(crate) struct Problem {
    start: Point2<f64>,
    goal: Point2<f64>,
    bounds: Bounds,
    pub(crate) eta: f64,
    pub(crate) gamma: f64,
    radius: Option<f64>,
    /// From this vertex count on, `γ (ln n / n)^(1/2)` is below η (it decreases for n >= 3),
    /// so below it the near radius is η and needs no logarithm.
    capped_below: usize,
    /// Segments need `Limits::segment_allowed` (false when the field is fully known and there
    /// are no limits: every in-bounds segment is then allowed).
    check_segments: bool,
    /// Planar rate of the metric when informed sampling is on and possible.
    informed_rate: Option<f64>,
    limits: PreparedLimits,
}

/// Estimated area (m²) of the allowed part of the terrain: known cells whose centre the limits
/// allow, at most [`AREA_SAMPLES`] of them looked at (on a regular stride).
fn free_area(field: &Heightfield, limits: &PreparedLimits, no_limits: bool) -> f64 {
    let b = field.bounds();
    if no_limits && field.is_fully_known() {
        return b.width() * b.height();
    }
    let g = field.grid();
    let (cx, cy) = (g.nx() - 1, g.ny() - 1);
    let stride = ((cx * cy) as f64 / AREA_SAMPLES as f64)
        .sqrt()
        .ceil()
        .max(1.0) as usize;
    let r = g.resolution();
    let (mut looked, mut free) = (0usize, 0usize);
    for iy in (0..cy).step_by(stride) {
        for ix in (0..cx).step_by(stride) {
            looked += 1;
            if !field.cell_is_known(ix, iy) {
                continue;
            }
            let o = g.node_position(ix, iy);
            if no_limits || limits.point_allowed(field, Point2::new(o[0] + 0.5 * r, o[1] + 0.5 * r))
            {
                free += 1;
            }
        }
    }
    let area = (cx * cy) as f64 * r * r * free as f64 / looked.max(1) as f64;
    area.max(r * r)
}

impl Problem {
    pub(crate) fn new<M: Metric + ?Sized>(
        field: &Heightfield,
        Query { start, goal }: Query,
        metric: &M,
        limits: &Limits,
        config: &RrtStarConfig,
    ) -> Result<Self, PlanError> {
        config.validate()?;
        metric.validate()?;
        limits.check_endpoint(field, "start", start)?;
        limits.check_endpoint(field, "goal", goal)?;
        let prepared = limits.prepare()?;
        let bounds = field.bounds();
        let no_limits = limits.is_unlimited();
        let eta = config
            .steer_length
            .unwrap_or_else(|| (bounds.width() * bounds.height()).sqrt() / 20.0);
        let gamma = match config.gamma {
            Some(g) => g,
            None => {
                // γ = 2 (1 + 1/d)^(1/d) (area_free / π)^(1/d), d = 2.
                let area = free_area(field, &prepared, no_limits);
                2.0 * 1.5f64.sqrt() * (area / std::f64::consts::PI).sqrt()
            }
        };
        let k = metric.planar_rate();
        let informed_rate = (config.informed && k.is_finite() && k > 0.0).then_some(k);
        Ok(Problem {
            start,
            goal,
            bounds,
            eta,
            gamma,
            radius: config.radius,
            capped_below: first_uncapped(gamma, eta),
            check_segments: !(no_limits && field.is_fully_known()),
            informed_rate,
            limits: prepared,
        })
    }

    /// The near radius with `n` vertices (the new one included): the override if given, else
    /// `min(γ (ln n / n)^(1/2), η)`.
    #[inline]
    pub(crate) fn near_radius(&self, n: usize) -> f64 {
        match self.radius {
            Some(r) => r,
            None if n >= 3 && n < self.capped_below => self.eta,
            None => shrinking_radius(self.gamma, n).min(self.eta),
        }
    }
}

/// The near radius for uncapped `n`: `γ (ln n / n)^(1/2)`.
fn shrinking_radius(gamma: f64, n: usize) -> f64 {
    let n = n as f64;
    gamma * (n.ln() / n).sqrt()
}

/// The least `n >= 3` with `γ (ln n / n)^(1/2) < η` (the function decreases from n = 3 on),
/// by bisection; `usize::MAX` when there is none.
fn first_uncapped(gamma: f64, eta: f64) -> usize {
    let capped = |n: usize| !(shrinking_radius(gamma, n) < eta);
    if !capped(3) {
        return 3;
    }
    let (mut lo, mut hi) = (3usize, usize::MAX / 2);
    if capped(hi) {
        return usize::MAX;
    }
    // capped(lo) and !capped(hi)
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if capped(mid) { lo = mid } else { hi = mid }
    }
    hi
}

/// A vertex's position on the terrain (fixed once inserted).
#[derive(Debug, Clone, Copy)]
struct Vertex {
    x: f64,
    y: f64,
    z: f64,
}

/// The tree links of a vertex (children as an intrusive doubly linked sibling list). Splitting
/// them into the part the subtree walk reads (edge, first child, next sibling: 16 bytes) and
/// the rest, with the goal flags in an array of their own, was measured at 100k iterations on
/// the flat square: 1.5 % more instructions and 3.5 % more (simulated) L2 misses, as linking
/// and unlinking touch both parts and the walk a third array.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
struct Link {
    /// Cost of the edge parent → this vertex.
    edge: f64,
    parent: u32,
    first_child: u32,
    next_sibling: u32,
    prev_sibling: u32,
    in_goal: bool,
}

impl Vertex {
    #[inline]
    fn xy(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }
    #[inline]
    fn xyz(&self) -> Point3<f64> {
        Point3::new(self.x, self.y, self.z)
    }
}

/// The two smallest choose-parent keys with their vertex and position in the candidate list,
/// ordered by key, then vertex index; an empty slot has key +inf and vertex [`NONE`] (an
/// infinite key never wins the choose-parent loop, whose best total starts at +inf).
#[derive(Debug, Clone, Copy)]
struct Top2 {
    key: [f64; 2],
    vertex: [u32; 2],
    slot: [u32; 2],
}

impl Default for Top2 {
    fn default() -> Self {
        Top2 {
            key: [f64::INFINITY; 2],
            vertex: [NONE; 2],
            slot: [0; 2],
        }
    }
}

impl Top2 {
    #[inline]
    fn offer(&mut self, key: f64, i: u32, j: usize) {
        let before = |k: f64, v: u32| key < k || (key == k && i < v);
        if before(self.key[1], self.vertex[1]) {
            if before(self.key[0], self.vertex[0]) {
                self.key = [key, self.key[0]];
                self.vertex = [i, self.vertex[0]];
                self.slot = [j as u32, self.slot[0]];
            } else {
                self.key[1] = key;
                self.vertex[1] = i;
                self.slot[1] = j as u32;
            }
        }
    }
}

struct Planner<'a, M: Metric + ?Sized> {
    field: &'a Heightfield,
    metric: &'a M,
    problem: &'a Problem,
    goal_radius: f64,
    v: Vec<Vertex>,
    /// Cost-to-come from the root, by vertex: a dense array of its own (8 bytes a vertex, so
    /// that a 100k-vertex tree's costs stay in a core's L2 cache), read for every near vertex
    /// and written along every rewired subtree.
    cost: Vec<f64>,
    links: Vec<Link>,
    /// Filled lazily: only nearest-vertex queries need it, and they become rare once the tree
    /// covers the free space (a vertex is then within the near radius of every sample, and
    /// the near-set scan finds it). Vertices `[0, indexed)` have been offered to it.
    kd: VertexTree,
    indexed: usize,
    /// Vertices the kd-tree refused (kiddo cannot split a full leaf whose points share the
    /// split coordinate): nearest queries scan them linearly, so they are never lost.
    unindexed: Vec<u32>,
    /// The near-set index, up to date with every vertex.
    near: NearGrid,
    /// Reused buffers: the near set with its choose-parent keys, the rewiring candidates, the
    /// subtree walk.
    candidates: NearSet,
    rewire: Vec<(f64, u32)>,
    stack: Vec<u32>,
    best_cost: f64,
    best_vertex: u32,
}

impl<'a, M: Metric + ?Sized> Planner<'a, M> {
    fn new(
        field: &'a Heightfield,
        metric: &'a M,
        problem: &'a Problem,
        config: &RrtStarConfig,
    ) -> Result<Self, PlanError> {
        let s = problem.start;
        let z = field.height(s).ok_or_else(|| PlanError::InvalidEndpoint {
            which: "start",
            x: s.x,
            y: s.y,
            reason: "has no height".into(),
        })?;
        let cap = config.iterations.clamp(1, 1 << 20) + 2;
        let mut planner = Planner {
            field,
            metric,
            problem,
            goal_radius: config.goal_radius,
            v: Vec::with_capacity(cap),
            cost: Vec::with_capacity(cap),
            links: Vec::with_capacity(cap),
            kd: VertexTree::default(),
            indexed: 1,
            unindexed: Vec::new(),
            near: NearGrid::new(
                problem.bounds.min_x,
                problem.bounds.max_x,
                problem.bounds.min_y,
                problem.bounds.max_y,
                problem.radius.unwrap_or(problem.eta),
            ),
            candidates: NearSet::default(),
            rewire: Vec::with_capacity(256),
            stack: Vec::with_capacity(256),
            best_cost: f64::INFINITY,
            best_vertex: NONE,
        };
        planner.kd.add(&[s.x, s.y], 0).map_err(|e| {
            PlanError::invalid("start", format!("({}, {})", s.x, s.y), e.to_string())
        })?;
        planner.push_vertex(s, z, 0.0, 0.0, NONE);
        Ok(planner)
    }

    /// The vertex nearest to `p` and its squared distance (ties: whichever the kd-tree finds
    /// first, deterministically for a given sequence of insertions). Brings the kd-tree up to
    /// date first.
    fn nearest(&mut self, p: Point2<f64>) -> (u32, f64) {
        for i in self.indexed..self.v.len() {
            let u = &self.v[i];
            if self.kd.add(&[u.x, u.y], i as u32).is_err() {
                self.unindexed.push(i as u32);
            }
        }
        self.indexed = self.v.len();
        let nn = self
            .kd
            .query(&[p.x, p.y])
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute();
        let (mut best, mut best_d2) = (nn.item, nn.distance);
        for &i in &self.unindexed {
            let d2 = (self.v[i as usize].xy() - p).norm_squared();
            if d2 < best_d2 {
                (best, best_d2) = (i, d2);
            }
        }
        (best, best_d2)
    }

    fn in_goal(&self, p: Point2<f64>) -> bool {
        (p - self.problem.goal).norm_squared() <= self.goal_radius * self.goal_radius
    }

    /// Appends a vertex (to the tree and the near-set index), links it below `parent` and
    /// updates the best goal vertex.
    fn push_vertex(&mut self, p: Point2<f64>, z: f64, cost: f64, edge: f64, parent: u32) -> u32 {
        let id = self.v.len() as u32;
        let in_goal = self.in_goal(p);
        self.v.push(Vertex { x: p.x, y: p.y, z });
        self.cost.push(cost);
        self.near.insert(Entry {
            x: p.x,
            y: p.y,
            z,
            id,
        });
        self.links.push(Link {
            edge,
            parent: NONE,
            first_child: NONE,
            next_sibling: NONE,
            prev_sibling: NONE,
            in_goal,
        });
        if parent != NONE {
            self.link(parent, id);
        }
        if in_goal && cost < self.best_cost {
            self.best_cost = cost;
            self.best_vertex = id;
        }
        id
    }

    fn link(&mut self, parent: u32, child: u32) {
        let head = self.links[parent as usize].first_child;
        let c = &mut self.links[child as usize];
        c.parent = parent;
        c.prev_sibling = NONE;
        c.next_sibling = head;
        if head != NONE {
            self.links[head as usize].prev_sibling = child;
        }
        self.links[parent as usize].first_child = child;
    }

    fn unlink(&mut self, child: u32) {
        let Link {
            parent,
            prev_sibling: prev,
            next_sibling: next,
            ..
        } = self.links[child as usize];
        if prev != NONE {
            self.links[prev as usize].next_sibling = next;
        } else {
            self.links[parent as usize].first_child = next;
        }
        if next != NONE {
            self.links[next as usize].prev_sibling = prev;
        }
        let c = &mut self.links[child as usize];
        c.parent = NONE;
        c.prev_sibling = NONE;
        c.next_sibling = NONE;
    }

    /// The metric's cost of `a → b` (points on the terrain: tree vertices or the new vertex,
    /// whose heights are cached): `None` when not drivable (no height, or an infinite
    /// cost); an error for a NaN or negative cost, which would break the tree's invariants.
    #[inline]
    fn segment_cost(&self, a: Point3<f64>, b: Point3<f64>) -> Result<Option<f64>, PlanError> {
        match self.metric.segment_cost_on_terrain(self.field, a, b) {
            Some(c) if (0.0..f64::INFINITY).contains(&c) => Ok(Some(c)),
            Some(c) if c == f64::INFINITY => Ok(None),
            Some(c) => Err(PlanError::invalid(
                "segment cost",
                c,
                format!(
                    "a cost >= 0 (or +inf) from the metric {:?} for the segment ({}, {}) -> ({}, {})",
                    self.metric.name(),
                    a.x,
                    a.y,
                    b.x,
                    b.y
                ),
            )),
            None => Ok(None),
        }
    }

    #[inline]
    fn segment_allowed(&self, a: Point2<f64>, b: Point2<f64>) -> bool {
        !self.problem.check_segments || self.problem.limits.segment_allowed(self.field, a, b)
    }

    /// One RRT* extension towards `target`: nearest, steer, choose parent, insert, rewire.
    /// Returns the new vertex, or `None` when nothing was added.
    fn extend(&mut self, target: Point2<f64>) -> Result<Option<u32>, PlanError> {
        let mut rewire = std::mem::take(&mut self.rewire);
        let mut candidates = std::mem::take(&mut self.candidates);
        let result = self.extend_with(target, &mut candidates, &mut rewire);
        self.rewire = rewire;
        self.candidates = candidates;
        result
    }

    /// Gathers the vertices within `r` of `p_new` in the plane (the near set) with their
    /// choose-parent keys (cost-to-come plus the metric's lower bound to `p_new`; a negative
    /// or NaN bound counts as 0, which is always valid for costs >= 0) into `candidates`, the
    /// keys computed as the near-set index reports them, each bound from the squared planar
    /// distance the index computed ([`Metric::lower_bound_planar_sq`]).
    /// Returns the least squared planar distance among them (`None` for an empty near set; the
    /// vertex at that distance, when needed, is [`closest`]'s); `top` gets the two smallest
    /// keys.
    fn gather_near(
        &mut self,
        p_new: Point3<f64>,
        r: f64,
        candidates: &mut NearSet,
        top: &mut Top2,
    ) -> Option<f64> {
        self.near.within(p_new.x, p_new.y, r, candidates);
        let (metric, cost) = (self.metric, &self.cost);
        let mut t = Top2::default();
        // The least distance without a branch (a select the compiler makes one `minsd`).
        let mut closest_d2 = f64::INFINITY;
        for (j, c) in candidates.as_mut_slice().iter_mut().enumerate() {
            let e = &c.e;
            c.cost = cost[e.id as usize];
            // `c.d2` is `dx * dx + dy * dy` from `(e.x - p_new.x, e.y - p_new.y)`.
            c.lb = metric
                .lower_bound_planar_sq(Point3::new(e.x, e.y, e.z), p_new, c.d2)
                .max(0.0);
            c.key = c.cost + c.lb;
            t.offer(c.key, e.id, j);
            closest_d2 = if c.d2 < closest_d2 { c.d2 } else { closest_d2 };
        }
        *top = t;
        // The near set lies within `r`, so its distances are finite.
        (!candidates.as_slice().is_empty()).then_some(closest_d2)
    }

    fn extend_with(
        &mut self,
        target: Point2<f64>,
        candidates: &mut NearSet,
        survivors: &mut Vec<(f64, u32)>,
    ) -> Result<Option<u32>, PlanError> {
        let eta = self.problem.eta;
        let r = self.problem.near_radius(self.v.len() + 1);
        self.near.fit(r);

        // Usually a vertex lies within r <= η of the sample: then the sample itself is the new
        // vertex, its nearest vertex is the closest of its near set, and one near-set scan
        // serves both. Otherwise: nearest vertex, steer by at most η, then the near set.
        let mut found = None;
        let mut top = Top2::default();
        if let Some(z) = self.field.height(target) {
            let p = Point3::new(target.x, target.y, z);
            if let Some(d2) = self.gather_near(p, r, candidates, &mut top)
                && d2 <= eta * eta
            {
                found = Some((d2, target, p));
            }
        }
        // `nearest` is [`NONE`] when segments need no check: then nothing asks which it is.
        let (nearest, x_new, p_new) = match found {
            Some((d2, x, p)) => {
                if d2.is_nan() || d2 <= 0.0 {
                    return Ok(None);
                }
                let i = if self.problem.check_segments {
                    closest(candidates.as_slice())
                } else {
                    NONE
                };
                (i, x, p)
            }
            None => {
                let (nearest, d2) = self.nearest(target);
                let d = d2.sqrt();
                if d.is_nan() || d <= 0.0 {
                    return Ok(None);
                }
                let x_near = self.v[nearest as usize].xy();
                let x_new = if d <= eta {
                    target
                } else {
                    x_near + (target - x_near) * (eta / d)
                };
                let Some(z) = self.field.height(x_new) else {
                    return Ok(None);
                };
                let p_new = Point3::new(x_new.x, x_new.y, z);
                self.gather_near(p_new, r, candidates, &mut top);
                // The near set always holds the nearest vertex.
                if !candidates.as_slice().iter().any(|c| c.e.id == nearest) {
                    let u = self.v[nearest as usize];
                    let cost = self.cost[nearest as usize];
                    let lb = self.metric.lower_bound(u.xyz(), p_new).max(0.0);
                    let key = cost + lb;
                    top.offer(key, nearest, candidates.as_slice().len());
                    candidates.push(Near {
                        e: Entry {
                            x: u.x,
                            y: u.y,
                            z: u.z,
                            id: nearest,
                        },
                        cost,
                        d2: (u.xy() - x_new).norm_squared(),
                        lb,
                        key,
                    });
                }
                (nearest, x_new, p_new)
            }
        };
        if self.problem.check_segments {
            let x_near = self.v[nearest as usize].xy();
            if !self
                .problem
                .limits
                .segment_allowed(self.field, x_near, x_new)
            {
                return Ok(None);
            }
        }

        // Choose parent: candidates by increasing key (ties by index), evaluated with the
        // metric (and the limits) only while a key is below the best total so far. Usually the
        // first one wins: the two smallest keys come from the near-set scan, and the list is
        // scanned only when the second could still win.
        let (mut best, mut parent, mut edge) = (f64::INFINITY, NONE, 0.0);
        while top.key[0] < best {
            let (i, j) = (top.vertex[0], top.slot[0] as usize);
            let next_key = top.key[1];
            candidates.as_mut_slice()[j].key = f64::INFINITY; // evaluated
            let u = self.v[i as usize];
            if let Some(c) = self.segment_cost(u.xyz(), p_new)? {
                let total = self.cost[i as usize] + c;
                if total < best && (i == nearest || self.segment_allowed(u.xy(), x_new)) {
                    (best, parent, edge) = (total, i, c);
                }
            }
            top = Top2::default();
            if next_key < best {
                for (j, c) in candidates.as_slice().iter().enumerate() {
                    if c.key < best {
                        top.offer(c.key, c.e.id, j);
                    }
                }
            }
        }
        if parent == NONE || self.v.len() >= NONE as usize - 1 {
            return Ok(None);
        }
        let id = self.push_vertex(x_new, p_new.z, best, edge, parent);

        // Rewire the near vertices through the new one where that is cheaper, in index order
        // (so that the result does not depend on the near-set index's layout). Costs only decrease
        // while rewiring, so the vertices the lower bound rules out now stay ruled out: sort
        // only the survivors.
        // No rewiring has happened yet, so the candidates' costs are current. The parent and
        // every vertex at most as expensive as the new one fail the test (bounds are >= 0).
        // Every candidate is written, and only the survivors kept: no unpredictable branch.
        let cands = candidates.as_slice();
        if survivors.len() < cands.len() {
            survivors.resize(cands.len(), (0.0, 0));
        }
        // A symmetric bound was computed by the near-set scan already.
        let mut kept = 0;
        if self.metric.lower_bound_is_symmetric() {
            for c in cands {
                survivors[kept] = (c.lb, c.e.id);
                kept += usize::from(best + c.lb < c.cost);
            }
        } else {
            for c in cands {
                let e = &c.e;
                let bound = self
                    .metric
                    .lower_bound(p_new, Point3::new(e.x, e.y, e.z))
                    .max(0.0);
                survivors[kept] = (bound, e.id);
                kept += usize::from(best + bound < c.cost);
            }
        }
        let survivors = &mut survivors[..kept];
        survivors.sort_unstable_by_key(|&(_, i)| i);
        for &(bound, i) in survivors.iter() {
            let (u, cost) = (self.v[i as usize], self.cost[i as usize]);
            if best + bound >= cost {
                continue;
            }
            if let Some(c) = self.segment_cost(p_new, u.xyz())?
                && best + c < cost
                && self.segment_allowed(x_new, u.xy())
            {
                self.rewire(i, id, c);
            }
        }
        Ok(Some(id))
    }

    /// Makes `new_parent` the parent of `child` (edge cost `edge`) and propagates the new
    /// cost-to-come to the whole subtree of `child`, iteratively.
    fn rewire(&mut self, child: u32, new_parent: u32, edge: f64) {
        self.unlink(child);
        self.link(new_parent, child);
        self.links[child as usize].edge = edge;
        self.cost[child as usize] = self.cost[new_parent as usize] + edge;
        let mut stack = std::mem::take(&mut self.stack);
        stack.clear();
        stack.push(child);
        while let Some(u) = stack.pop() {
            let cost = self.cost[u as usize];
            let Link {
                in_goal,
                first_child,
                ..
            } = self.links[u as usize];
            if in_goal && cost < self.best_cost {
                self.best_cost = cost;
                self.best_vertex = u;
            }
            let mut ch = first_child;
            while ch != NONE {
                let l = self.links[ch as usize];
                self.cost[ch as usize] = cost + l.edge;
                stack.push(ch);
                ch = l.next_sibling;
            }
        }
        self.stack = stack;
    }

    /// Verifies the tree (see [`RrtStarConfig::check_invariants`]); panics on a violation.
    fn check_invariants(&self) {
        let n = self.v.len();
        let mut seen = vec![false; n];
        let mut recomputed = vec![0.0; n];
        let mut queue = std::collections::VecDeque::from([0u32]);
        assert_eq!(self.links[0].parent, NONE, "the root has a parent");
        assert_eq!(self.cost[0], 0.0, "the root's cost is not 0");
        seen[0] = true;
        let mut count = 1;
        while let Some(u) = queue.pop_front() {
            let pu = self.v[u as usize];
            let mut ch = self.links[u as usize].first_child;
            let mut prev = NONE;
            while ch != NONE {
                let w = self.v[ch as usize];
                let wl = self.links[ch as usize];
                assert!(
                    !seen[ch as usize],
                    "vertex {ch} reached twice: the tree has a cycle or a shared child"
                );
                seen[ch as usize] = true;
                count += 1;
                assert_eq!(
                    wl.parent, u,
                    "vertex {ch} is a child of {u} but its parent is {}",
                    wl.parent
                );
                assert_eq!(wl.prev_sibling, prev, "sibling links of {ch} are broken");
                let c = self
                    .metric
                    .segment_cost(self.field, pu.xy(), w.xy())
                    .unwrap_or_else(|| panic!("tree edge {u} -> {ch} has no cost"));
                let expected = recomputed[u as usize] + c;
                recomputed[ch as usize] = expected;
                let tol = 1e-9 * expected.abs().max(1.0);
                assert!(
                    (self.cost[ch as usize] - expected).abs() <= tol,
                    "vertex {ch}: stored cost-to-come {} but {} along its parent chain",
                    self.cost[ch as usize],
                    expected
                );
                queue.push_back(ch);
                prev = ch;
                ch = wl.next_sibling;
            }
        }
        assert_eq!(
            count,
            n,
            "{} vertices are not reachable from the root",
            n - count
        );
        let mut in_index = vec![false; n];
        for e in self.near.entries() {
            let i = e.id as usize;
            assert!(
                i < n && !in_index[i],
                "near-set entry {e:?}: unknown or repeated vertex"
            );
            in_index[i] = true;
            let u = self.v[i];
            assert!(
                e.x == u.x && e.y == u.y && e.z == u.z,
                "vertex {i}: near-set entry {e:?} differs from the tree's {u:?}"
            );
        }
        assert!(
            in_index.iter().all(|&b| b),
            "the near-set index misses vertices"
        );
        let mut best = f64::INFINITY;
        for (i, (u, l)) in self.v.iter().zip(&self.links).enumerate() {
            assert_eq!(l.in_goal, self.in_goal(u.xy()), "goal flag of vertex {i}");
            if l.in_goal {
                best = best.min(self.cost[i]);
            }
        }
        assert_eq!(best, self.best_cost, "best goal cost is stale");
        if best.is_finite() {
            assert_eq!(
                self.cost[self.best_vertex as usize], best,
                "best goal vertex is stale"
            );
        }
    }

    fn best_path(&self) -> Vec<Point3<f64>> {
        if self.best_vertex == NONE {
            return Vec::new();
        }
        let mut path = Vec::new();
        let mut u = self.best_vertex;
        while u != NONE {
            path.push(self.v[u as usize].xyz());
            u = self.links[u as usize].parent;
        }
        path.reverse();
        path
    }

    fn tree(&self) -> Tree {
        Tree {
            vertices: self.v.iter().map(Vertex::xyz).collect(),
            parents: self
                .links
                .iter()
                .map(|u| (u.parent != NONE).then_some(u.parent))
                .collect(),
            costs: self.cost.clone(),
        }
    }
}

/// The vertex of a near set nearest to its centre: the least squared distance, ties to the
/// lower index.
fn closest(candidates: &[Near]) -> u32 {
    let (mut closest, mut closest_d2) = (NONE, f64::INFINITY);
    for c in candidates {
        if c.d2 < closest_d2 || (c.d2 == closest_d2 && c.e.id < closest) {
            (closest, closest_d2) = (c.e.id, c.d2);
        }
    }
    closest
}

/// Runs one RRT* query of a prepared problem with the given seed. A [`crate::MetricKind`]
/// runs as the metric it holds, so that the planner's inner loops (a lower bound for every
/// near vertex) call that metric without matching on the kind each time: the same results,
/// 5.5 % fewer instructions on the flat square at 10k iterations.
pub(crate) fn run<M: Metric + ?Sized>(
    problem: &Problem,
    field: &Heightfield,
    metric: &M,
    config: &RrtStarConfig,
    seed: u64,
) -> Result<RrtStarResult, PlanError> {
    let clock = Instant::now();
    crate::metric::on_concrete!(metric, m => run_on(problem, field, m, config, seed, clock))
}

/// [`run`] on the metric itself; `clock` started when the run did.
fn run_on<M: Metric + ?Sized>(
    problem: &Problem,
    field: &Heightfield,
    metric: &M,
    config: &RrtStarConfig,
    seed: u64,
    clock: Instant,
) -> Result<RrtStarResult, PlanError> {
    let mut planner = Planner::new(field, metric, problem, config)?;
    let mut rng = Pcg64::seed_from_u64(seed);
    let sampler = Sampler {
        bounds: problem.bounds,
        check_points: problem.check_segments,
        goal: problem.goal,
        goal_bias: config.goal_bias,
    };
    let every = config.history_every;
    let mut history = Vec::with_capacity(
        config
            .iterations
            .checked_div(every)
            .unwrap_or(0)
            .min(1 << 22),
    );
    let exact_goal = config.goal_radius == 0.0;
    let mut ellipse: Option<Ellipse> = None;
    let mut ellipse_cost = f64::INFINITY;
    let mut iterations = 0usize;
    loop {
        if config.iterations > 0 && iterations >= config.iterations {
            break;
        }
        if let Some(budget) = config.time_budget
            && clock.elapsed().as_secs_f64() >= budget
        {
            break;
        }
        if planner.v.len() >= NONE as usize - 2 {
            break;
        }
        if iterations.is_multiple_of(64)
            && roughplan_terrain::Cancel::is_set(config.cancel.as_ref())
        {
            return Err(PlanError::Cancelled);
        }
        iterations += 1;
        if let Some(k) = problem.informed_rate
            && planner.best_cost < ellipse_cost
        {
            // A path of cost c ending within the goal radius has planar length <= c / k, so a
            // point on a cheaper one satisfies |x - start| + |x - goal| <= c / k + radius.
            ellipse_cost = planner.best_cost;
            ellipse = Some(Ellipse {
                f1: problem.start,
                f2: problem.goal,
                a: 0.5 * (ellipse_cost / k + config.goal_radius),
            });
        }
        if let Some(target) = sampler.sample(&mut rng, field, &problem.limits, ellipse.as_ref())
            && let Some(id) = planner.extend(target)?
        {
            // Exact goal: connect it as soon as a vertex is within one steer length.
            let p = planner.v[id as usize].xy();
            if exact_goal
                && !planner.best_cost.is_finite()
                && (p - problem.goal).norm() <= problem.eta
            {
                planner.extend(problem.goal)?;
            }
        }
        if config.check_invariants {
            planner.check_invariants();
        }
        if every > 0 && iterations.is_multiple_of(every) {
            history.push(planner.best_cost);
        }
    }
    let found = planner.best_cost.is_finite();
    Ok(RrtStarResult {
        path: planner.best_path(),
        cost: planner.best_cost,
        found,
        seconds: clock.elapsed().as_secs_f64(),
        iterations,
        nodes: planner.v.len(),
        cost_history: history,
        informed: problem.informed_rate.is_some(),
        steer_length: problem.eta,
        gamma: problem.gamma,
        tree: config.keep_tree.then(|| planner.tree()),
    })
}

/// Plans a path from `start` to the goal region around `goal` with RRT* on the continuous
/// heightfield, minimising `metric` and never crossing `limits`.
///
/// Errors on an invalid configuration ([`RrtStarConfig::validate`]), an unusable start or goal
/// ([`Limits::check_endpoint`]), or a metric returning a NaN or negative segment cost. An
/// unreached goal is not an error (`found == false`).
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::{Distance, Limits, RrtStarConfig, rrt_star};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
///
/// let grid = synthetic(SyntheticKind::Incline { angle_deg: 10.0 }, [10.0, 10.0], 0.25, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bicubic);
/// let config = RrtStarConfig { iterations: 3_000, seed: 1, ..Default::default() };
/// let (start, goal) = (Point2::new(1.0, 1.0), Point2::new(9.0, 9.0));
/// let result = rrt_star(&field, (start, goal), &Distance, &Limits::none(), &config).unwrap();
/// assert!(result.found);
/// // Not much longer than the straight line over the incline (~ 11.4 m).
/// assert!(result.cost < 1.1 * 11.4);
/// ```
pub fn rrt_star<M: Metric + ?Sized>(
    field: &Heightfield,
    query: impl Into<Query>,
    metric: &M,
    limits: &Limits,
    config: &RrtStarConfig,
) -> Result<RrtStarResult, PlanError> {
    let problem = Problem::new(field, query.into(), metric, limits, config)?;
    run(&problem, field, metric, config, config.seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Distance;
    use roughplan_terrain::{ElevationGrid, Interpolation};

    /// The precomputed cap gives exactly `min(γ (ln n / n)^(1/2), η)` at every vertex count.
    #[test]
    fn near_radius_is_the_capped_formula() {
        for (gamma, eta) in [
            (1.382, 0.05),
            (1.382, 0.5),
            (30.0, 2.0),
            (0.1, 1.0),
            (5.0, 1e-3),
        ] {
            let grid = ElevationGrid::from_heights(vec![0.0; 4], 2, 2, 1.0, [0.0, 0.0]).unwrap();
            let field = Heightfield::new(grid, Interpolation::Bilinear);
            let config = RrtStarConfig {
                gamma: Some(gamma),
                steer_length: Some(eta),
                ..Default::default()
            };
            let (a, b) = (Point2::new(0.1, 0.1), Point2::new(0.9, 0.9));
            let problem = Problem::new(
                &field,
                Query::new(a, b),
                &Distance,
                &Limits::none(),
                &config,
            )
            .unwrap();
            for n in (2..300_000).chain([1 << 30, usize::MAX / 4]) {
                let expected = (gamma * ((n as f64).ln() / n as f64).sqrt()).min(eta);
                assert_eq!(
                    problem.near_radius(n),
                    expected,
                    "γ {gamma}, η {eta}, n {n}"
                );
            }
        }
    }

    /// The nearest query finds the brute-force nearest vertex, also among vertices the
    /// kd-tree cannot hold (80 on one vertical line: kiddo cannot split a leaf of them on x).
    #[test]
    fn nearest_covers_vertices_the_kd_tree_refuses() {
        let grid =
            ElevationGrid::from_heights(vec![0.0; 11 * 11], 11, 11, 0.1, [0.0, 0.0]).unwrap();
        let field = Heightfield::new(grid, Interpolation::Bilinear);
        let config = RrtStarConfig::default();
        let (start, goal) = (Point2::new(0.5, 0.0), Point2::new(0.9, 0.9));
        let problem = Problem::new(
            &field,
            Query::new(start, goal),
            &Distance,
            &Limits::none(),
            &config,
        )
        .unwrap();
        let mut planner = Planner::new(&field, &Distance, &problem, &config).unwrap();
        let mut points = vec![start];
        for i in 1..80 {
            let p = Point2::new(0.5, i as f64 / 80.0);
            planner.push_vertex(p, 0.0, 0.0, 0.0, 0);
            points.push(p);
        }
        for q in [
            (0.3, 0.77),
            (0.5, 0.5),
            (0.9, 0.02),
            (0.1, 0.99),
            (0.51, 0.333),
        ] {
            let q = Point2::new(q.0, q.1);
            let (i, d2) = planner.nearest(q);
            let best = points
                .iter()
                .map(|p| (p - q).norm_squared())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d2, best, "query {q:?}");
            assert_eq!((points[i as usize] - q).norm_squared(), best);
        }
        assert!(
            !planner.unindexed.is_empty(),
            "the test should exercise vertices the kd-tree refused"
        );
        assert_eq!(planner.indexed, 80);
    }
}
