//! The near-set index: a uniform bucket grid of the tree vertices, answering "every vertex
//! within `r` of a point" by scanning only the cells the disc touches.
//!
//! RRT*'s near radius `r = min(γ (ln n / n)^(1/2), η)` is known before every query and only
//! shrinks, so a grid whose cells are a little wider than `r` answers a query from a block of
//! about 3 x 3 cells (rows away from the centre scan only the disc's chord), with no tree
//! descent. The scan tests every vertex of those cells without a branch, so scanning some
//! vertices outside the disc is cheap; reading few separate cells is what counts (each ends
//! with a mispredicted loop exit, so a query first gathers its cells, letting their loads
//! overlap, then scans them).
//!
//! The grid is rebuilt with smaller cells each time `r` has shrunk by a quarter (amortised
//! O(1) per vertex: the rebuilds' sizes grow geometrically), and never has more than about
//! two cells per vertex, so a tiny radius override on a large terrain cannot blow up its
//! memory.
//!
//! Each entry carries the vertex's position and height (fixed once inserted), so a query reads
//! a few contiguous runs of memory; the planner reads the costs-to-come, which change with
//! rewiring, from its own dense array.
//!
//! Nearest-neighbour queries (when no vertex is within `r` of a sample) go to the kd-tree;
//! this index only serves the fixed-radius queries, which are most of RRT*'s work.
//!
//! The designs measured against this one, and why they were not kept, are in the
//! repository's `docs/architecture.md`.

/// Wanted cell side, in near radii: smaller cells scan less area outside the disc, but visit
/// more cells.
const CELL_IN_RADII: f64 = 1.4;

/// Rebuild when the wanted cell side has fallen below this fraction of the current one.
const REBUILD_BELOW: f64 = 0.75;

/// Cells allowed per vertex (at least [`MIN_CELLS`] in all).
const CELLS_PER_VERTEX: usize = 2;

/// Cells always allowed, whatever the vertex count.
const MIN_CELLS: usize = 1024;

/// A vertex in a cell: what a near-set query reads of it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Entry {
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) z: f64,
    pub(crate) id: u32,
}

/// A vertex of a near set: its entry, its squared planar distance to the query point, and
/// three fields for the caller (the planner's cost-to-come, lower bound to the new vertex and
/// choose-parent key).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Near {
    pub(crate) e: Entry,
    pub(crate) d2: f64,
    pub(crate) cost: f64,
    pub(crate) lb: f64,
    pub(crate) key: f64,
}

/// A reusable near-set buffer: `len` valid elements at the front of `buf`, whose tail is
/// scratch space that a query may overwrite (so that it can write every scanned vertex and
/// advance only past the ones inside the disc, without a branch).
#[derive(Debug, Clone, Default)]
pub(crate) struct NearSet {
    buf: Vec<Near>,
    len: usize,
}

impl NearSet {
    pub(crate) fn clear(&mut self) {
        self.len = 0;
    }

    pub(crate) fn as_slice(&self) -> &[Near] {
        &self.buf[..self.len]
    }

    pub(crate) fn as_mut_slice(&mut self) -> &mut [Near] {
        &mut self.buf[..self.len]
    }

    pub(crate) fn push(&mut self, n: Near) {
        self.reserve(1);
        self.buf[self.len] = n;
        self.len += 1;
    }

    /// Makes room for `extra` more elements after the valid ones.
    #[inline]
    fn reserve(&mut self, extra: usize) {
        if self.buf.len() < self.len + extra {
            self.buf.resize(self.len + extra, Near::default());
        }
    }
}

/// Uniform bucket grid over a rectangle; points outside it go to the nearest border cell, so
/// every point can be stored and found.
#[derive(Debug, Clone)]
pub(crate) struct NearGrid {
    min_x: f64,
    min_y: f64,
    width: f64,
    height: f64,
    cell: f64,
    inv: f64,
    nx: usize,
    ny: usize,
    /// Added to the scanned range so that rounding in the cell arithmetic never drops a cell.
    pad: f64,
    cells: Vec<Vec<Entry>>,
    len: usize,
}

impl NearGrid {
    /// An empty grid over `[min_x, max_x] x [min_y, max_y]` sized for queries of radius `r`.
    pub(crate) fn new(min_x: f64, max_x: f64, min_y: f64, max_y: f64, r: f64) -> Self {
        let width = (max_x - min_x).max(f64::MIN_POSITIVE);
        let height = (max_y - min_y).max(f64::MIN_POSITIVE);
        let scale = min_x.abs() + min_y.abs() + width + height;
        let mut grid = NearGrid {
            min_x,
            min_y,
            width,
            height,
            cell: f64::INFINITY,
            inv: 0.0,
            nx: 1,
            ny: 1,
            pad: 1e-12 * scale,
            cells: Vec::new(),
            len: 0,
        };
        grid.lay_out(grid.wanted_cell(r, 1));
        grid.cells = vec![Vec::new(); grid.nx * grid.ny];
        grid
    }

    /// Number of stored points.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Every stored entry, in no particular order.
    pub(crate) fn entries(&self) -> impl Iterator<Item = &Entry> {
        self.cells.iter().flatten()
    }

    /// The cell side wanted for radius `r` with `n` points stored.
    fn wanted_cell(&self, r: f64, n: usize) -> f64 {
        let cap = (CELLS_PER_VERTEX * n).max(MIN_CELLS) as f64;
        let floor = (self.width * self.height / cap).sqrt();
        let c = r * CELL_IN_RADII;
        if c.is_finite() && c > floor { c } else { floor }
    }

    /// Sets the cell side and the grid's dimensions (the cells themselves are not touched).
    fn lay_out(&mut self, cell: f64) {
        self.cell = cell;
        self.inv = 1.0 / cell;
        self.nx = ((self.width / cell).ceil() as usize).max(1);
        self.ny = ((self.height / cell).ceil() as usize).max(1);
    }

    /// Rebuilds with smaller cells when the radius has shrunk enough. Each new cell gets room
    /// for twice its entries, so the inserts until the next rebuild rarely reallocate.
    pub(crate) fn fit(&mut self, r: f64) {
        let wanted = self.wanted_cell(r, self.len());
        if wanted >= REBUILD_BELOW * self.cell {
            return;
        }
        self.lay_out(wanted);
        let old = std::mem::take(&mut self.cells);
        let mut counts = vec![0usize; self.nx * self.ny];
        for e in old.iter().flatten() {
            counts[self.cell_of(e.x, e.y)] += 1;
        }
        self.cells = counts
            .iter()
            .map(|&c| Vec::with_capacity(if c > 0 { 2 * c + 2 } else { 0 }))
            .collect();
        for e in old.into_iter().flatten() {
            let k = self.cell_of(e.x, e.y);
            self.cells[k].push(e);
        }
    }

    #[inline]
    fn cell_of(&self, x: f64, y: f64) -> usize {
        self.row(y) * self.nx + self.column(x)
    }

    #[inline]
    fn column(&self, x: f64) -> usize {
        clamp_index((x - self.min_x) * self.inv, self.nx)
    }

    #[inline]
    fn row(&self, y: f64) -> usize {
        clamp_index((y - self.min_y) * self.inv, self.ny)
    }

    /// Stores a vertex.
    pub(crate) fn insert(&mut self, e: Entry) {
        let k = self.cell_of(e.x, e.y);
        self.cells[k].push(e);
        self.len += 1;
    }

    /// Puts every stored vertex within `r` of `(cx, cy)` (squared distance `<= r * r`) into
    /// `out` (cleared first), in no particular order; `cost` and `key` are left to the caller.
    #[inline]
    pub(crate) fn within(&self, cx: f64, cy: f64, r: f64, out: &mut NearSet) {
        out.clear();
        let r2 = r * r;
        let rp = r + self.pad + 1e-9 * r;
        let (row0, row1) = (self.row(cy - rp), self.row(cy + rp));
        // The cells are gathered first, then scanned: their addresses are independent, so
        // their loads overlap instead of each waiting behind the previous cell's scan (whose
        // end is a mispredicted branch).
        let mut batch: [&[Entry]; BATCH] = [&[]; BATCH];
        let mut k = 0;
        for row in row0..=row1 {
            // Rows away from the centre need only the chord of the disc at their nearest edge.
            // The border rows also hold the points beyond the border: they reach to infinity.
            let lo = if row == 0 {
                f64::NEG_INFINITY
            } else {
                self.min_y + row as f64 * self.cell
            };
            let hi = if row + 1 == self.ny {
                f64::INFINITY
            } else {
                self.min_y + (row + 1) as f64 * self.cell
            };
            let dy = ((lo - cy).max(cy - hi) - self.pad).max(0.0);
            let half = if dy > 0.0 {
                (rp * rp - dy * dy).max(0.0).sqrt() + self.pad
            } else {
                rp
            };
            let base = row * self.nx;
            let (c0, c1) = (self.column(cx - half), self.column(cx + half));
            for cell in &self.cells[base + c0..=base + c1] {
                if k == BATCH {
                    scan(&batch, cx, cy, r2, out);
                    k = 0;
                }
                batch[k] = cell;
                k += 1;
            }
        }
        scan(&batch[..k], cx, cy, r2, out);
    }
}

/// `floor(f)` clamped to `[0, n - 1]` (NaN gives 0). Converting to `i64` (saturating, NaN to 0)
/// and clamping as integers takes fewer instructions than clamping the float first and
/// converting to `usize`; below 0, truncation rounds towards 0, which the clamp makes 0 anyway.
#[inline]
fn clamp_index(f: f64, n: usize) -> usize {
    (f as i64).clamp(0, n as i64 - 1) as usize
}

/// Cells gathered before a scan.
const BATCH: usize = 16;

/// Appends the entries of `cells` within squared distance `r2` of `(cx, cy)` to `out`.
#[inline]
fn scan(cells: &[&[Entry]], cx: f64, cy: f64, r2: f64, out: &mut NearSet) {
    out.reserve(cells.iter().map(|c| c.len()).sum());
    let mut n = out.len;
    for cell in cells {
        for e in *cell {
            let (dx, dy) = (e.x - cx, e.y - cy);
            let d2 = dx * dx + dy * dy;
            let slot = &mut out.buf[n];
            (slot.e, slot.d2) = (*e, d2);
            n += usize::from(d2 <= r2);
        }
    }
    out.len = n;
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};
    use rand_pcg::Pcg64;

    fn brute(points: &[(f64, f64)], cx: f64, cy: f64, r: f64) -> Vec<(u32, f64)> {
        let mut hits: Vec<(u32, f64)> = points
            .iter()
            .enumerate()
            .filter_map(|(i, &(x, y))| {
                let d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
                (d2 <= r * r).then_some((i as u32, d2))
            })
            .collect();
        hits.sort_by_key(|h| h.0);
        hits
    }

    fn entry(x: f64, y: f64, id: usize) -> Entry {
        Entry {
            x,
            y,
            z: -(id as f64),
            id: id as u32,
        }
    }

    fn query(g: &NearGrid, cx: f64, cy: f64, r: f64) -> Vec<(u32, f64)> {
        let mut set = NearSet::default();
        g.within(cx, cy, r, &mut set);
        let mut hits: Vec<(u32, f64)> = set.as_slice().iter().map(|n| (n.e.id, n.d2)).collect();
        hits.sort_by_key(|h| h.0);
        hits
    }

    proptest! {
        /// Every query, through every rebuild, returns exactly the brute-force
        /// set, with the same squared distances, for points inside, on and outside the bounds
        /// (far-away origins included, where the cell arithmetic rounds).
        #[test]
        fn within_equals_brute_force(
            seed in any::<u64>(),
            ox in prop_oneof![Just(0.0), -1e3..1e3, Just(5.0e6)],
            w in 0.01f64..100.0,
            aspect in 0.05f64..20.0,
            n in 1usize..1500,
        ) {
            let h = w * aspect;
            let mut rng = Pcg64::seed_from_u64(seed);
            let r0 = rng.random_range(0.001..1.0) * w.max(h);
            let mut g = NearGrid::new(ox, ox + w, -ox, -ox + h, r0);
            let mut points = Vec::new();
            for i in 0..n {
                // Mostly inside, some on the border or a little outside.
                let (x, y) = match rng.random_range(0..10) {
                    0 => (ox + w, -ox + rng.random_range(0.0..h)),
                    1 => (ox - 0.1 * w, -ox + 1.1 * h),
                    _ => (ox + rng.random_range(0.0..w), -ox + rng.random_range(0.0..h)),
                };
                points.push((x, y));
                g.insert(entry(x, y, i));
                // Shrinking radius, as RRT*'s.
                let r = r0 * ((i + 2) as f64).ln().sqrt() / ((i + 2) as f64).sqrt();
                g.fit(r);
                prop_assert_eq!(g.len(), points.len());
                if i % 7 == 0 {
                    let (cx, cy) = if rng.random_bool(0.5) {
                        points[rng.random_range(0..points.len())]
                    } else {
                        (ox + rng.random_range(-0.2..1.2) * w, -ox + rng.random_range(-0.2..1.2) * h)
                    };
                    let rq = if rng.random_bool(0.8) { r } else { rng.random_range(0.0..2.0) * w };
                    prop_assert_eq!(query(&g, cx, cy, rq), brute(&points, cx, cy, rq));
                }
            }
            // Every entry survived the rebuilds once, with its position and height.
            let mut stored: Vec<Entry> = g.entries().copied().collect();
            stored.sort_by_key(|e| e.id);
            let expected: Vec<Entry> =
                points.iter().enumerate().map(|(i, &(x, y))| entry(x, y, i)).collect();
            prop_assert_eq!(stored, expected);
        }
    }

    /// A point exactly at distance r is in the near set (`<=`, as the kd-tree's `within`).
    #[test]
    fn boundary_is_inclusive() {
        let mut g = NearGrid::new(0.0, 1.0, 0.0, 1.0, 0.1);
        g.insert(entry(0.5, 0.5, 0));
        g.insert(entry(0.75, 0.5, 1));
        g.insert(entry(0.5, 0.25, 2));
        assert_eq!(query(&g, 0.5, 0.5, 0.25).len(), 3);
        assert_eq!(query(&g, 0.5, 0.5, 0.2499).len(), 1);
    }

    /// The cell count stays bounded by the vertex count, whatever the radius.
    #[test]
    fn tiny_radius_keeps_memory_bounded() {
        let mut g = NearGrid::new(0.0, 1000.0, 0.0, 1000.0, 1e-9);
        assert!(g.cells.len() <= 2 * MIN_CELLS);
        let points: Vec<(f64, f64)> = (0..5000).map(|i| (i as f64 * 0.2, 500.0)).collect();
        for (i, &(x, y)) in points.iter().enumerate() {
            g.insert(entry(x, y, i));
        }
        g.fit(1e-9);
        assert!(
            g.cells.len() <= 2 * CELLS_PER_VERTEX * 5000,
            "{} cells",
            g.cells.len()
        );
        assert_eq!(query(&g, 100.0, 500.0, 0.1), vec![(500, 0.0)]);
        assert_eq!(query(&g, 100.0, 500.0, 0.25).len(), 3);
    }
}
