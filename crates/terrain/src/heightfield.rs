//! The continuous heightfield h(x, y) over an elevation grid.
//!
//! Two interpolants are offered:
//!
//! * [`Interpolation::Bilinear`]: continuous (C⁰); its gradient jumps across cell borders.
//! * [`Interpolation::Bicubic`]: bicubic Hermite patches whose node derivatives `∂h/∂x`,
//!   `∂h/∂y` and `∂²h/∂x∂y` are estimated by central differences (second-order one-sided ones at
//!   the border of the known data). Neighbouring patches share value and first derivatives on
//!   their common edge, so the surface is C¹; it reproduces polynomials up to degree 2 exactly.
//!
//! The height function is defined on the union of the closed cells whose four corner nodes are
//! known. A query outside the grid's bounds, or in a cell with an unknown corner, returns `None`
//! (or an error from the `try_` methods): never a made-up height.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, Ordering};

use nalgebra::{Point2, Vector2, Vector3};

use crate::{Bounds, ElevationGrid, TerrainError};

mod segment;

pub use segment::SlopePoint;

/// Which interpolant the heightfield uses between nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Bilinear, C⁰.
    Bilinear,
    /// Bicubic Hermite, C¹ (the default).
    #[default]
    Bicubic,
}

impl std::str::FromStr for Interpolation {
    type Err = TerrainError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.to_ascii_lowercase().as_str() {
            "bilinear" | "linear" => Ok(Interpolation::Bilinear),
            "bicubic" | "cubic" => Ok(Interpolation::Bicubic),
            _ => Err(TerrainError::invalid(
                "interpolation",
                format!("{s:?}"),
                "\"bilinear\" or \"bicubic\"",
            )),
        }
    }
}

/// Height and gradient of the heightfield at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// h(x, y) in metres.
    pub height: f64,
    /// ∇h = (∂h/∂x, ∂h/∂y), dimensionless.
    pub gradient: Vector2<f64>,
}

impl Sample {
    /// Upward unit normal `(-hx, -hy, 1) / ‖·‖`.
    pub fn normal(&self) -> Vector3<f64> {
        Vector3::new(-self.gradient.x, -self.gradient.y, 1.0).normalize()
    }

    /// Angle between the normal and the vertical, in radians: `atan(‖∇h‖)`.
    pub fn slope(&self) -> f64 {
        self.gradient.norm().atan()
    }
}

/// The paper's default step of the three-point slope stencil, in metres.
pub const THREE_POINT_DELTA: f64 = 1e-3;

/// A point located in the grid: the known cell `(ix, iy)` in which its height is evaluated and
/// its local coordinates `(u, v)` there, both in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Located {
    pub ix: usize,
    pub iy: usize,
    pub u: f64,
    pub v: f64,
}

/// `floor(x)` as an integer, for `|x| < 2^62` (a cast and a compare: `f64::floor` is a library
/// call on baseline x86-64).
#[inline(always)]
pub(crate) fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - i64::from((t as f64) > x)
}

/// [`floor_i64`] for `|x| < 2^51`, with the floor also as a float (the same integer): adding
/// and subtracting 1.5 · 2^52 rounds `x` to an integer exactly (the sum's unit in the last
/// place is 1), whose bits hold that integer; one less where it exceeds `x`. No conversion
/// between integers and floats (each a few instructions for a checked cast).
#[inline(always)]
pub(crate) fn floor_small(x: f64) -> (i64, f64) {
    const M: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    let t = x + M;
    let nearest = t - M;
    let above = nearest > x;
    let j = (t.to_bits() as i64).wrapping_sub(M.to_bits() as i64) - i64::from(above);
    (j, if above { nearest - 1.0 } else { nearest })
}

/// A continuous heightfield over an [`ElevationGrid`].
#[derive(Debug, Clone)]
pub struct Heightfield {
    grid: ElevationGrid,
    interpolation: Interpolation,
    /// Per cell `(ix, iy)` (row-major over `(ny-1) x (nx-1)`), one bit: all four corners known.
    cell_known: CellMask,
    all_known: bool,
    /// Bicubic only: per node, the derivatives of the height in index units (per node step).
    /// The height itself is read from the grid, which already holds it: keeping it here too
    /// would cost 8 more bytes per node.
    derivatives: Vec<NodeDerivatives>,
    /// Per cell, an upper bound of the gradient norm anywhere in it, built by tiles on demand.
    gradient_bounds: CellBounds,
    /// Per cell, an upper bound of the height anywhere in it (the robot's poses), built by
    /// tiles on demand.
    height_bounds: CellBounds,
    /// Counts of unknown cells over the rectangles of cells from the grid's corner (a
    /// summed-area table, 4 bytes per cell), built on the first
    /// [`Heightfield::unknown_cells_in`] on a field with unknown cells.
    unknown_sums: OnceLock<Box<[u32]>>,
    /// The robots' region certificates built on this field (see
    /// [`Heightfield::robot_certificate`]), and whether they may certify.
    pub(crate) certificates: crate::robot::CertificateCache,
}

/// A node's `[∂h/∂i, ∂h/∂j, ∂²h/∂i∂j]` (index units): 24 bytes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct NodeDerivatives([f64; 3]);

/// One bit per cell, set when the cell's four corners are known.
#[derive(Debug, Clone)]
struct CellMask(Vec<u64>);

impl CellMask {
    fn new(cells: usize) -> Self {
        CellMask(vec![0; cells.div_ceil(64)])
    }

    #[inline]
    fn set(&mut self, k: usize) {
        self.0[k >> 6] |= 1 << (k & 63);
    }

    #[inline]
    fn get(&self, k: usize) -> bool {
        (self.0[k >> 6] >> (k & 63)) & 1 != 0
    }
}

/// Derivative along one lattice line at position `i` of `n`, in index units, from the values
/// `get(k)` (None = unknown). Central where possible, else second-order one-sided, else first
/// order, else 0.
#[inline]
fn line_derivative(i: usize, n: usize, get: impl Fn(usize) -> Option<f64>) -> f64 {
    let c = match get(i) {
        Some(c) => c,
        None => return 0.0,
    };
    let prev = if i >= 1 { get(i - 1) } else { None };
    let next = if i + 1 < n { get(i + 1) } else { None };
    match (prev, next) {
        (Some(p), Some(q)) => 0.5 * (q - p),
        (None, Some(q)) => match if i + 2 < n { get(i + 2) } else { None } {
            Some(r) => 0.5 * (-3.0 * c + 4.0 * q - r),
            None => q - c,
        },
        (Some(p), None) => match if i >= 2 { get(i - 2) } else { None } {
            Some(r) => 0.5 * (3.0 * c - 4.0 * p + r),
            None => c - p,
        },
        (None, None) => 0.0,
    }
}

/// Side, in cells, of the tiles in which the gradient bounds are built.
const TILE: usize = 16;

/// Marks a cell whose gradient bound is not built yet (a NaN: built bounds never are).
const UNBUILT: u32 = 0x7fc0_0001;

/// Per cell (row-major), an upper bound (rounded up) of a quantity anywhere in the cell, as
/// evaluated (the gradient norm; the height); +inf for unknown cells. Built a tile of [`TILE`] x [`TILE`] cells at a time
/// when first needed, so a query over a small part of a large terrain pays only for that part;
/// a cell holds [`UNBUILT`] until then.
struct CellBounds {
    cx: usize,
    cy: usize,
    /// Allocated on first use, so a heightfield that never checks a slope limit pays nothing.
    store: OnceLock<BoundStore>,
}

struct BoundStore {
    cells: Box<[AtomicU32]>,
    /// Set once a tile's cells are all stored.
    tiles: Box<[OnceLock<()>]>,
}

impl CellBounds {
    fn new(cx: usize, cy: usize) -> Self {
        CellBounds {
            cx,
            cy,
            store: OnceLock::new(),
        }
    }

    #[inline]
    fn store(&self) -> &BoundStore {
        self.store.get_or_init(|| BoundStore {
            cells: (0..self.cx * self.cy)
                .map(|_| AtomicU32::new(UNBUILT))
                .collect(),
            tiles: (0..self.cx.div_ceil(TILE) * self.cy.div_ceil(TILE))
                .map(|_| OnceLock::new())
                .collect(),
        })
    }
}

impl Clone for CellBounds {
    /// Copies the tiles' flags first, then the cells: a tile flagged in the copy has all its
    /// cells stored (a tile being built meanwhile is just built again, to the same values).
    fn clone(&self) -> Self {
        let store = OnceLock::new();
        if let Some(st) = self.store.get() {
            let tiles = st.tiles.clone();
            let cells = st
                .cells
                .iter()
                .map(|c| AtomicU32::new(c.load(Ordering::Relaxed)))
                .collect();
            let _ = store.set(BoundStore { cells, tiles });
        }
        CellBounds {
            cx: self.cx,
            cy: self.cy,
            store,
        }
    }
}

impl std::fmt::Debug for CellBounds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (built, tiles) = match self.store.get() {
            Some(st) => (
                st.tiles.iter().filter(|t| t.get().is_some()).count(),
                st.tiles.len(),
            ),
            None => (0, self.cx.div_ceil(TILE) * self.cy.div_ceil(TILE)),
        };
        write!(
            f,
            "CellBounds {{ {} x {} cells, {built}/{tiles} tiles built }}",
            self.cx, self.cy
        )
    }
}

/// The bytes a [`Heightfield`] holds, part by part (see [`Heightfield::memory`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HeightfieldMemory {
    /// The grid's heights: 8 bytes (f64) per node.
    pub heights: usize,
    /// Bicubic only: the node derivatives ∂h/∂x, ∂h/∂y, ∂²h/∂x∂y, 24 bytes (3 f64) per node;
    /// 0 for bilinear.
    pub derivatives: usize,
    /// Which cells have four known corners: one bit per cell; plus, once
    /// [`Heightfield::unknown_cells_in`] was asked on a field with unknown cells (Lazy
    /// Theta*'s line-of-sight checks ask it), their summed-area table, 4 bytes per node.
    pub known_cells: usize,
    /// The per-cell gradient bounds of the slope-limit checks (4 bytes, an f32 rounded up,
    /// per cell) and their tiles' flags: 0 until a slope limit is first checked.
    pub slope_bounds: usize,
    /// The per-cell height bounds of the robot's poses (4 bytes, an f32 rounded up, per cell)
    /// and their tiles' flags: 0 until a robot's pose is first computed.
    pub height_bounds: usize,
}

impl HeightfieldMemory {
    /// The sum of the parts.
    pub fn total(&self) -> usize {
        self.heights + self.derivatives + self.known_cells + self.slope_bounds + self.height_bounds
    }
}

/// A slope limit in degrees, prepared for [`Heightfield::slope_within`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeLimit {
    max_deg: f64,
    /// A gradient norm at most this has a slope within the limit, rounding included.
    fast_below: f64,
}

impl SlopeLimit {
    /// The limit `slope <= max_deg` degrees (any value: NaN or negative allow nothing, 90 and
    /// more allow every point that has a height).
    pub fn new(max_deg: f64) -> Self {
        // Finite, so that an unknown cell's infinite bound never passes.
        let fast_below = if max_deg >= 90.0 {
            f64::MAX
        } else if max_deg > 0.0 {
            // A millionth below tan(max): far more than the rounding of tan, atan and the
            // degree conversion, so atan(g) in degrees stays within the limit.
            max_deg.to_radians().tan() * (1.0 - 1e-6)
        } else {
            -1.0
        };
        SlopeLimit {
            max_deg,
            fast_below,
        }
    }

    /// The limit in degrees.
    pub fn max_deg(&self) -> f64 {
        self.max_deg
    }
}

/// The least `f32` at least `x` (+inf for NaN).
fn round_up_f32(x: f64) -> f32 {
    if x.is_nan() {
        return f32::INFINITY;
    }
    let f = x as f32;
    if f64::from(f) < x { f.next_up() } else { f }
}

/// Cubic Hermite basis values at t: (A0, A1, B0, B1).
#[inline]
fn hermite_values(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        2.0 * t3 - 3.0 * t2 + 1.0,
        -2.0 * t3 + 3.0 * t2,
        t3 - 2.0 * t2 + t,
        t3 - t2,
    ]
}

/// Cubic Hermite basis values and derivatives at t: (A0, A1, B0, B1), (A0', A1', B0', B1').
#[inline]
fn hermite(t: f64) -> ([f64; 4], [f64; 4]) {
    let t2 = t * t;
    (
        hermite_values(t),
        [
            6.0 * t2 - 6.0 * t,
            -6.0 * t2 + 6.0 * t,
            3.0 * t2 - 4.0 * t + 1.0,
            3.0 * t2 - 2.0 * t,
        ],
    )
}

/// Grid coordinates (in node steps) within this distance of an integer are put on it by
/// [`Heightfield::sample`]: such points are evaluated on the grid line, in the cell `sample` picks
/// there. The certified segment checks cut segments at the edges of these bands.
pub(crate) const SNAP_TOL: f64 = 1e-9;

impl Heightfield {
    /// Builds the heightfield over `grid` with the chosen interpolant.
    pub fn new(grid: ElevationGrid, interpolation: Interpolation) -> Self {
        let (nx, ny) = (grid.nx(), grid.ny());
        // The heights are read at random by every query and along a wavefront by the grid
        // searches: on 2 MiB pages where the system allows (see `mem`), the derivatives too.
        crate::mem::advise_huge_pages(grid.heights());
        let mut cell_known = CellMask::new((nx - 1) * (ny - 1));
        for iy in 0..ny - 1 {
            for ix in 0..nx - 1 {
                if grid.is_known(ix, iy)
                    && grid.is_known(ix + 1, iy)
                    && grid.is_known(ix, iy + 1)
                    && grid.is_known(ix + 1, iy + 1)
                {
                    cell_known.set(iy * (nx - 1) + ix);
                }
            }
        }
        let all_known = grid.known_count() == nx * ny;
        let mut derivatives = Vec::new();
        if interpolation == Interpolation::Bicubic {
            derivatives = crate::mem::filled_vec(nx * ny, NodeDerivatives::default());
            for iy in 0..ny {
                for ix in 0..nx {
                    let d = &mut derivatives[iy * nx + ix].0;
                    d[0] = line_derivative(ix, nx, |j| grid.height_at_node(j, iy));
                    d[1] = line_derivative(iy, ny, |j| grid.height_at_node(ix, j));
                }
            }
            // The cross derivative differences ∂h/∂j along the row: one row's worth of
            // scratch, not a third array over the grid.
            let mut row = vec![0.0; nx];
            for iy in 0..ny {
                let line = &derivatives[iy * nx..(iy + 1) * nx];
                for (ix, r) in row.iter_mut().enumerate() {
                    let known = |j: usize| grid.is_known(j, iy).then(|| line[j].0[1]);
                    *r = line_derivative(ix, nx, known);
                }
                for (d, &r) in derivatives[iy * nx..(iy + 1) * nx].iter_mut().zip(&row) {
                    d.0[2] = r;
                }
            }
        }
        Heightfield {
            grid,
            interpolation,
            cell_known,
            all_known,
            derivatives,
            gradient_bounds: CellBounds::new(nx - 1, ny - 1),
            height_bounds: CellBounds::new(nx - 1, ny - 1),
            unknown_sums: OnceLock::new(),
            certificates: crate::robot::CertificateCache::default(),
        }
    }

    /// Bicubic only: node `k`'s `[h, ∂h/∂i, ∂h/∂j, ∂²h/∂i∂j]` (index units).
    #[inline]
    fn hermite_node(&self, k: usize) -> [f64; 4] {
        let [dx, dy, dxy] = self.derivatives[k].0;
        [self.grid.heights()[k], dx, dy, dxy]
    }

    /// The underlying grid.
    #[inline]
    pub fn grid(&self) -> &ElevationGrid {
        &self.grid
    }

    /// The interpolant in use.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Node spacing in metres.
    #[inline]
    pub fn resolution(&self) -> f64 {
        self.grid.resolution()
    }

    /// The rectangle covered by the grid's nodes.
    pub fn bounds(&self) -> Bounds {
        self.grid.bounds()
    }

    /// The bytes held by the heightfield's arrays, part by part (the few fixed-size fields
    /// aside). Heights are stored once, in the grid; the bicubic patches are formed from them
    /// and the stored derivatives at each query.
    pub fn memory(&self) -> HeightfieldMemory {
        use std::mem::size_of;
        let bytes = |b: &CellBounds| {
            b.store.get().map_or(0, |st| {
                st.cells.len() * size_of::<AtomicU32>() + st.tiles.len() * size_of::<OnceLock<()>>()
            })
        };
        HeightfieldMemory {
            heights: size_of_val(self.grid.heights()),
            derivatives: self.derivatives.capacity() * size_of::<NodeDerivatives>(),
            known_cells: self.cell_known.0.capacity() * size_of::<u64>()
                + self.unknown_sums.get().map_or(0, |t| size_of_val(&**t)),
            slope_bounds: bytes(&self.gradient_bounds),
            height_bounds: bytes(&self.height_bounds),
        }
    }

    /// True when every node is known, so every in-bounds point has a height.
    pub fn is_fully_known(&self) -> bool {
        self.all_known
    }

    /// How many of the cells `(ix, iy)` with `ix0 <= ix < ix1` and `iy0 <= iy < iy1` are not
    /// fully known (a corner unknown); the range is clipped to the grid's cells. O(1): the
    /// first call on a field with unknown cells builds a summed-area table of them (4 bytes
    /// per cell, kept with the field and counted in [`HeightfieldMemory::known_cells`]); a
    /// fully known field needs none.
    pub fn unknown_cells_in(&self, ix0: usize, iy0: usize, ix1: usize, iy1: usize) -> u64 {
        let (cx, cy) = (self.grid.nx() - 1, self.grid.ny() - 1);
        let (ix1, iy1) = (ix1.min(cx), iy1.min(cy));
        if self.all_known || ix0 >= ix1 || iy0 >= iy1 {
            return 0;
        }
        let w = cx + 1;
        let sums = self.unknown_sums.get_or_init(|| {
            // sums[iy * w + ix]: unknown cells among cells (0..ix, 0..iy).
            let mut sums = vec![0u32; w * (cy + 1)].into_boxed_slice();
            for iy in 0..cy {
                let mut row = 0u32;
                for ix in 0..cx {
                    row += !self.cell_known.get(iy * cx + ix) as u32;
                    sums[(iy + 1) * w + ix + 1] = sums[iy * w + ix + 1] + row;
                }
            }
            sums
        });
        let s = |ix: usize, iy: usize| u64::from(sums[iy * w + ix]);
        s(ix1, iy1) + s(ix0, iy0) - s(ix0, iy1) - s(ix1, iy0)
    }

    /// True when all four corners of cell `(ix, iy)` (between nodes `ix..=ix+1`, `iy..=iy+1`) are known.
    #[inline]
    pub fn cell_is_known(&self, ix: usize, iy: usize) -> bool {
        ix + 1 < self.grid.nx()
            && iy + 1 < self.grid.ny()
            && self.cell_known.get(iy * (self.grid.nx() - 1) + ix)
    }

    /// Finds a fully known cell containing `p` and the local coordinates in it.
    ///
    /// Most points lie well inside a known cell: then no snapping to a grid line applies, the
    /// point is in bounds and the cell is the one it lies in, so the answer is the cell and the
    /// fractional parts of the grid coordinates, the same bits [`Heightfield::locate_general`]
    /// gives (it computes the same quotients; snapping moves only coordinates within
    /// `SNAP_TOL` of an integer, and the margin here is ten times that).
    #[inline(always)]
    fn locate(&self, p: Point2<f64>) -> Result<(usize, usize, f64, f64), TerrainError> {
        let [fx, fy] = self.grid_coordinates(p);
        match self.locate_inside(fx, fy) {
            Some(cell) => Ok(cell),
            None => self.locate_general(p),
        }
    }

    /// The grid coordinates of `p` (in node steps from the origin), as every lookup computes
    /// them.
    #[inline(always)]
    fn grid_coordinates(&self, p: Point2<f64>) -> [f64; 2] {
        let o = self.grid.origin();
        let r = self.grid.resolution();
        [(p.x - o[0]) / r, (p.y - o[1]) / r]
    }

    /// [`Heightfield::locate`]'s fast path, from the grid coordinates of the point: the cell
    /// and local coordinates when the point lies well inside a known cell, `None` when the
    /// general search must decide.
    #[inline(always)]
    fn locate_inside(&self, fx: f64, fy: f64) -> Option<(usize, usize, f64, f64)> {
        const INSIDE: f64 = 1e-8;
        let g = &self.grid;
        // NaN fails the comparisons; a huge coordinate saturates the cast and fails the bound.
        // Through `i64` (the same integers for 0 <= f < 2^63, a saturated one beyond, which
        // fails the bound as `usize`'s would): one instruction each way on x86-64, where
        // `usize` needs a dozen.
        if fx >= 0.0 && fy >= 0.0 {
            let (jx, jy) = (fx as i64, fy as i64);
            let (u, v) = (fx - jx as f64, fy - jy as f64);
            let (ix, iy) = (jx as usize, jy as usize);
            let nx = g.nx();
            if ix < nx - 1
                && iy < g.ny() - 1
                && u > INSIDE
                && u < 1.0 - INSIDE
                && v > INSIDE
                && v < 1.0 - INSIDE
                && (self.all_known || self.cell_known.get(iy * (nx - 1) + ix))
            {
                return Some((ix, iy, u, v));
            }
        }
        None
    }

    /// [`Heightfield::locate`] for any point: snapping to grid lines, bounds, and the
    /// neighbouring cells of a point on a cell border.
    #[inline(never)]
    fn locate_general(&self, p: Point2<f64>) -> Result<(usize, usize, f64, f64), TerrainError> {
        let g = &self.grid;
        let (nx, ny) = (g.nx(), g.ny());
        const TOL: f64 = SNAP_TOL;
        let Some((ix, iy, u, v)) = self.snapped(self.grid_coordinates(p)) else {
            return Err(self.out_of_bounds(p));
        };
        if self.all_known || self.cell_known.get(iy * (nx - 1) + ix) {
            return Ok((ix, iy, u, v));
        }
        // On a cell border the point also belongs to the neighbouring cell(s).
        let xs: &[(usize, f64)] = &[(ix, u), (ix.wrapping_sub(1), u + 1.0), (ix + 1, u - 1.0)];
        let ys: &[(usize, f64)] = &[(iy, v), (iy.wrapping_sub(1), v + 1.0), (iy + 1, v - 1.0)];
        for &(cx, cu) in xs {
            if !(-TOL..=1.0 + TOL).contains(&cu) || cx >= nx - 1 {
                continue;
            }
            for &(cy, cv) in ys {
                if !(-TOL..=1.0 + TOL).contains(&cv) || cy >= ny - 1 {
                    continue;
                }
                if self.cell_known.get(cy * (nx - 1) + cx) {
                    return Ok((cx, cy, cu.clamp(0.0, 1.0), cv.clamp(0.0, 1.0)));
                }
            }
        }
        Err(TerrainError::UnknownCell { x: p.x, y: p.y })
    }

    /// The error for `p` outside the grid.
    #[cold]
    pub(crate) fn out_of_bounds(&self, p: Point2<f64>) -> TerrainError {
        let b = self.grid.bounds();
        TerrainError::OutOfBounds {
            x: p.x,
            y: p.y,
            min_x: b.min_x,
            max_x: b.max_x,
            min_y: b.min_y,
            max_y: b.max_y,
        }
    }

    /// The first step of [`Heightfield::locate_general`], from the grid coordinates `[fx, fy]`
    /// of a point: coordinates within a billionth of a cell of a grid line are put on it, and
    /// the cell is the one the point lies in, clamped into the grid (a point on the last grid
    /// line is in the cell before it), with the local coordinates there. `None` when the point
    /// is out of bounds. The cell need not be known.
    #[inline(always)]
    fn snapped(&self, [fx, fy]: [f64; 2]) -> Option<(usize, usize, f64, f64)> {
        let g = &self.grid;
        let (nx, ny) = (g.nx(), g.ny());
        const TOL: f64 = SNAP_TOL;
        // A point within a billionth of a cell of a grid line is put on it, so that a node's
        // position (origin + index · resolution, rounded) gives back exactly the node's height.
        // (`f + 0.5` truncated is the nearest integer wherever snapping matters: from -0.5 on;
        // further out the point is out of bounds either way. It avoids a libm call.)
        let snap = |f: f64| {
            let k = (f + 0.5) as i64 as f64;
            if (f - k).abs() < TOL { k } else { f }
        };
        let (fx, fy) = (snap(fx), snap(fy));
        if !(fx >= -TOL && fx <= (nx - 1) as f64 + TOL && fy >= -TOL && fy <= (ny - 1) as f64 + TOL)
        {
            return None;
        }
        let fx = fx.clamp(0.0, (nx - 1) as f64);
        let fy = fy.clamp(0.0, (ny - 1) as f64);
        // Truncation is floor here (fx, fy >= 0); through `i64`, as in `locate_inside`.
        let jx = (fx as i64).min(nx as i64 - 2);
        let jy = (fy as i64).min(ny as i64 - 2);
        Some((jx as usize, jy as usize, fx - jx as f64, fy - jy as f64))
    }

    /// True when `p` has a height.
    pub fn contains(&self, p: Point2<f64>) -> bool {
        self.locate(p).is_ok()
    }

    /// Height and gradient at `p`, or why there is none.
    pub fn try_sample(&self, p: Point2<f64>) -> Result<Sample, TerrainError> {
        let (ix, iy, u, v) = self.locate(p)?;
        Ok(self.eval(ix, iy, u, v))
    }

    /// Height and gradient at `p`, or `None` outside the known area.
    #[inline]
    pub fn sample(&self, p: Point2<f64>) -> Option<Sample> {
        self.try_sample(p).ok()
    }

    /// h(p), or `None` outside the known area.
    #[inline]
    pub fn height(&self, p: Point2<f64>) -> Option<f64> {
        let (ix, iy, u, v) = self.locate(p).ok()?;
        Some(self.eval_height(ix, iy, u, v))
    }

    /// The heights at `points` written to `out`: `out[i]` is bit for bit
    /// `self.height(points[i])`. False when a point has no height (then `out` is partly
    /// written) or when `out` is not as long as `points`.
    ///
    /// For a batch of points (a segment's resampling) this is faster than a call of
    /// [`Heightfield::height`] per point: the points' grid coordinates are computed first, a
    /// few at a time, so that their divisions do not wait on one another, and then each point
    /// is located and evaluated.
    pub fn heights_at(&self, points: &[Point2<f64>], out: &mut [f64]) -> bool {
        self.located_map(points, out, Self::height_located)
    }

    /// `eval` of each of `points`, located a few at a time by [`Heightfield::locate_batch`],
    /// written to `out`; false when a point has no height (then `out` is partly written) or
    /// the lengths differ.
    #[inline(always)]
    fn located_map(
        &self,
        points: &[Point2<f64>],
        out: &mut [f64],
        eval: impl Fn(&Self, Located) -> f64,
    ) -> bool {
        const CHUNK: usize = 8;
        if out.len() != points.len() {
            return false;
        }
        for (ps, hs) in points.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
            let mut cells = [Located::default(); CHUNK];
            if !self.locate_batch(ps, &mut cells[..ps.len()]) {
                return false;
            }
            for (&cell, h) in cells.iter().zip(hs.iter_mut()) {
                *h = eval(self, cell);
            }
        }
        true
    }

    /// Locates each of `points` as [`Heightfield::height`] does (the cell it evaluates in and
    /// the local coordinates there), into `cells`; false when a point has no height (then
    /// `cells` is partly written) or the lengths differ. The grid coordinates are computed
    /// first, a few at a time, so that their divisions do not wait on one another.
    #[inline]
    pub(crate) fn locate_batch(&self, points: &[Point2<f64>], cells: &mut [Located]) -> bool {
        const CHUNK: usize = 8;
        if cells.len() != points.len() {
            return false;
        }
        for (ps, cs) in points.chunks(CHUNK).zip(cells.chunks_mut(CHUNK)) {
            let mut coords = [[0.0; 2]; CHUNK];
            for (c, &p) in coords.iter_mut().zip(ps) {
                *c = self.grid_coordinates(p);
            }
            for ((&[fx, fy], &p), cell) in coords.iter().zip(ps).zip(cs.iter_mut()) {
                let (ix, iy, u, v) = match self.locate_inside(fx, fy) {
                    Some(cell) => cell,
                    // On a grid line (a segment between nodes often runs along one or through
                    // nodes): `locate_general`'s common case inline, its answer when the cell
                    // the point snaps into is known.
                    None => match self.snapped([fx, fy]).filter(|&(ix, iy, _, _)| {
                        self.all_known || self.cell_known.get(iy * (self.grid.nx() - 1) + ix)
                    }) {
                        Some(cell) => cell,
                        None => match self.locate_general(p) {
                            Ok(cell) => cell,
                            Err(_) => return false,
                        },
                    },
                };
                *cell = Located { ix, iy, u, v };
            }
        }
        true
    }

    /// The height at a point located by [`Heightfield::locate_batch`]: bit for bit
    /// [`Heightfield::height`] of the point.
    #[inline(always)]
    pub(crate) fn height_located(&self, c: Located) -> f64 {
        self.eval_height(c.ix, c.iy, c.u, c.v)
    }

    /// The bilinear interpolant of the cell's four node heights at a located point, whatever
    /// the field's interpolation: the surface a robot's pose rests on (see
    /// [`crate::RobotPose`]). Bit for bit [`Heightfield::height_located`] on a bilinear field;
    /// on a bicubic one it never exceeds the cell's largest node, which the Hermite patch
    /// between nodes can. At most [`Heightfield::cell_height_bound`] (the bound is at least the
    /// largest corner either way, with a margin above this sum's rounding).
    #[inline(always)]
    pub(crate) fn node_bilinear_located(&self, c: Located) -> f64 {
        let nx = self.grid.nx();
        let h = self.grid.heights();
        let k00 = c.iy * nx + c.ix;
        let (h00, h10, h01, h11) = (h[k00], h[k00 + 1], h[k00 + nx], h[k00 + nx + 1]);
        let a = (1.0 - c.u) * h00 + c.u * h10;
        let b = (1.0 - c.u) * h01 + c.u * h11;
        (1.0 - c.v) * a + c.v * b
    }

    /// The grid coordinates of a pose's centre `p`, snapped to a grid line within
    /// [`SNAP_TOL`] as every lookup snaps them, split into the integer part and the remainder
    /// in `[0, 1)`: `([ix, iy], [rx, ry])`. At a node (its position as
    /// [`ElevationGrid::node_position`] gives it) the remainder is exactly zero. `None` for a
    /// non-finite or absurdly distant point.
    #[inline(always)]
    pub(crate) fn centre_split(&self, p: Point2<f64>) -> Option<([i64; 2], [f64; 2])> {
        let [fx, fy] = self.grid_coordinates(p);
        // Beyond 2^52 node steps no sample can be on the grid; this also rejects NaN.
        const FAR: f64 = 4.0e15;
        if !(fx.abs() < FAR && fy.abs() < FAR) {
            return None;
        }
        let snap = |f: f64| {
            let k = floor_i64(f + 0.5) as f64;
            if (f - k).abs() < SNAP_TOL { k } else { f }
        };
        let (fx, fy) = (snap(fx), snap(fy));
        let (ix, iy) = (floor_i64(fx), floor_i64(fy));
        Some(([ix, iy], [fx - ix as f64, fy - iy as f64]))
    }

    /// Locates a pose's sample at the offset `d` (grid steps) from the centre split by
    /// [`Heightfield::centre_split`] into `(base, r)`: the sample's coordinate `x = r + d`
    /// (per axis), its cell `base + floor(x)` and fraction `x − floor(x)`, the sample
    /// convention of every pose. When that cell is outside the grid or unknown, a cell beside
    /// it within [`SNAP_TOL`] of the point (the point on their common border, as
    /// `locate_general` finds one), its fraction clamped to the border. `Err(true)` when the
    /// point is outside the grid, `Err(false)` when it lies on unknown cells only.
    #[inline(always)]
    pub(crate) fn locate_offset(
        &self,
        base: [i64; 2],
        r: [f64; 2],
        d: [f64; 2],
    ) -> Result<Located, bool> {
        let (x, y) = (r[0] + d[0], r[1] + d[1]);
        let (jx, jy) = (floor_i64(x), floor_i64(y));
        let (u, v) = (x - jx as f64, y - jy as f64);
        let (cx, cy) = (base[0].wrapping_add(jx), base[1].wrapping_add(jy));
        let (nx, ny) = (self.grid.nx(), self.grid.ny());
        // Negative indices wrap to huge ones and fail the bounds.
        let (ix, iy) = (cx as usize, cy as usize);
        if ix < nx - 1 && iy < ny - 1 && (self.all_known || self.cell_known.get(iy * (nx - 1) + ix))
        {
            return Ok(Located { ix, iy, u, v });
        }
        self.locate_offset_general(cx, u, cy, v)
    }

    /// True when every offset `d` with `reach[0] <= d <= reach[1]` (per axis) from the centre
    /// split into `(base, r)` by [`Heightfield::centre_split`] lands in a cell inside the grid
    /// and fully known: then [`Heightfield::locate_offset`] of each such offset is its first
    /// answer, the cell `base + floor(r + d)` and the fraction `r + d − floor(r + d)`, with no
    /// neighbour searched ([`Heightfield::locate_offset_inside`] computes just that). The
    /// sample's cell is monotone in `d` (a rounded sum and `floor` both are), so the cells of
    /// the two extreme offsets bound them all; one summed-area count
    /// ([`Heightfield::unknown_cells_in`]) covers that range.
    #[inline(always)]
    pub(crate) fn offsets_inside(&self, base: [i64; 2], r: [f64; 2], reach: [[f64; 2]; 2]) -> bool {
        let (nx, ny) = (self.grid.nx() as i64, self.grid.ny() as i64);
        let cell =
            |axis: usize, end: usize| base[axis].checked_add(floor_i64(r[axis] + reach[end][axis]));
        let (Some(x0), Some(x1), Some(y0), Some(y1)) =
            (cell(0, 0), cell(0, 1), cell(1, 0), cell(1, 1))
        else {
            return false;
        };
        // `floor_small`'s range (the sample coordinates lie between those of the extremes).
        const SMALL: f64 = (1u64 << 50) as f64;
        let small = |v: f64| v.abs() < SMALL;
        small(r[0] + reach[0][0])
            && small(r[0] + reach[1][0])
            && small(r[1] + reach[0][1])
            && small(r[1] + reach[1][1])
            && x0 >= 0
            && y0 >= 0
            && x1 < nx - 1
            && y1 < ny - 1
            && (self.all_known
                || self.unknown_cells_in(
                    x0 as usize,
                    y0 as usize,
                    x1 as usize + 1,
                    y1 as usize + 1,
                ) == 0)
    }

    /// [`Heightfield::locate_offset`] of an offset that [`Heightfield::offsets_inside`] has
    /// shown lands in a known cell inside the grid: the same cell and fractions, by the same
    /// operations, without the checks.
    #[inline(always)]
    pub(crate) fn locate_offset_inside(base: [i64; 2], r: [f64; 2], d: [f64; 2]) -> Located {
        let (x, y) = (r[0] + d[0], r[1] + d[1]);
        let ((jx, fx), (jy, fy)) = (floor_small(x), floor_small(y));
        let (u, v) = (x - fx, y - fy);
        let (cx, cy) = (base[0].wrapping_add(jx), base[1].wrapping_add(jy));
        Located {
            ix: cx as usize,
            iy: cy as usize,
            u,
            v,
        }
    }

    /// [`Heightfield::locate_offset`] where its cell is outside the grid or unknown.
    #[inline(never)]
    fn locate_offset_general(&self, cx: i64, u: f64, cy: i64, v: f64) -> Result<Located, bool> {
        let (nx, ny) = (self.grid.nx() as i64, self.grid.ny() as i64);
        // The cell and those beside it whose border the point is within `SNAP_TOL` of.
        let candidates = |c: i64, f: f64, n: i64| {
            let all = [
                (c, f, true),
                (c.wrapping_sub(1), 1.0, f < SNAP_TOL),
                (c.wrapping_add(1), 0.0, f > 1.0 - SNAP_TOL),
            ];
            all.map(|(c, f, ok)| (c, f, ok && c >= 0 && c < n - 1))
        };
        let (xs, ys) = (candidates(cx, u, nx), candidates(cy, v, ny));
        if !xs.iter().any(|c| c.2) || !ys.iter().any(|c| c.2) {
            return Err(true);
        }
        for &(ix, u, okx) in &xs {
            for &(iy, v, oky) in &ys {
                if okx && oky {
                    let (ix, iy) = (ix as usize, iy as usize);
                    if self.all_known || self.cell_known.get(iy * (self.grid.nx() - 1) + ix) {
                        return Ok(Located { ix, iy, u, v });
                    }
                }
            }
        }
        Err(false)
    }

    /// ∇h(p), or `None` outside the known area.
    pub fn gradient(&self, p: Point2<f64>) -> Option<Vector2<f64>> {
        self.sample(p).map(|s| s.gradient)
    }

    /// Upward unit normal at `p`.
    pub fn normal(&self, p: Point2<f64>) -> Option<Vector3<f64>> {
        self.sample(p).map(|s| s.normal())
    }

    /// Slope angle at `p` (normal against the vertical), radians, from the analytic gradient.
    pub fn slope(&self, p: Point2<f64>) -> Option<f64> {
        self.sample(p).map(|s| s.slope())
    }

    /// Whether the slope at `p` is within `limit`: exactly
    /// `self.sample(p).map(|s| s.slope().to_degrees() <= limit.max_deg())`, `None` where there
    /// is no height, but faster. Every cell has an upper bound of the gradient anywhere in it
    /// (see [`Heightfield::cell_slope_bound`]); where that bound is within the limit the answer
    /// needs no evaluation of the interpolant.
    #[inline]
    pub fn slope_within(&self, p: Point2<f64>, limit: &SlopeLimit) -> Option<bool> {
        // Most points lie well inside a cell: then that cell is the one `locate` picks (no
        // snapping to a grid line, no search among neighbours), and a cell whose bound is
        // within the limit answers without the full lookup. The margin far exceeds `locate`'s
        // snapping tolerance and the rounding of its division.
        const INSIDE: f64 = 1e-8;
        let g = &self.grid;
        let o = g.origin();
        let inv_r = 1.0 / g.resolution();
        let (fx, fy) = ((p.x - o[0]) * inv_r, (p.y - o[1]) * inv_r);
        if fx >= 0.0 && fy >= 0.0 {
            let (ix, iy) = (fx as usize, fy as usize);
            let (u, v) = (fx - ix as f64, fy - iy as f64);
            if ix + 1 < g.nx()
                && iy + 1 < g.ny()
                && u > INSIDE
                && u < 1.0 - INSIDE
                && v > INSIDE
                && v < 1.0 - INSIDE
                && f64::from(self.gradient_bound(ix, iy)) <= limit.fast_below
            {
                return Some(true);
            }
        }
        let (ix, iy, u, v) = self.locate(p).ok()?;
        if f64::from(self.gradient_bound(ix, iy)) <= limit.fast_below {
            return Some(true);
        }
        Some(self.eval(ix, iy, u, v).slope().to_degrees() <= limit.max_deg)
    }

    /// An upper bound, in degrees, of the slope at every point of cell `(ix, iy)` (between
    /// nodes `ix..=ix+1`, `iy..=iy+1`) as [`Heightfield::sample`] computes it, rounding
    /// included; `+inf` for an unknown or out-of-range cell.
    ///
    /// Bilinear: each partial derivative is linear along the cell, so it is bounded by its
    /// values on the cell's edges. Bicubic: the patch is written in Bernstein form (its 4 x 4
    /// Bézier control net follows from the corners' values and derivatives), and each partial
    /// derivative lies within the convex hull of its differenced control net.
    pub fn cell_slope_bound(&self, ix: usize, iy: usize) -> f64 {
        if !self.cell_is_known(ix, iy) {
            return f64::INFINITY;
        }
        f64::from(self.gradient_bound(ix, iy)).atan().to_degrees() + 1e-9
    }

    /// The gradient bound of a cell (its tile built now if needed).
    #[inline]
    fn gradient_bound(&self, ix: usize, iy: usize) -> f32 {
        self.cell_bound(&self.gradient_bounds, ix, iy, Self::compute_gradient_bound)
    }

    /// An upper bound of every height [`Heightfield::height`] (or
    /// [`Heightfield::height_located`]) evaluates in cell `(ix, iy)`, rounding included; +inf
    /// for an unknown cell. Built a tile at a time on first use (4 bytes per cell, counted in
    /// [`HeightfieldMemory::height_bounds`]).
    ///
    /// Bilinear: the largest corner. Bicubic: the largest coefficient of the patch in
    /// Bernstein form (the 4 x 4 control net [`Heightfield::cell_slope_bound`] uses), which the
    /// patch does not exceed over the cell. Both plus a margin for the evaluation's rounding.
    #[inline]
    pub(crate) fn cell_height_bound(&self, ix: usize, iy: usize) -> f64 {
        f64::from(self.cell_bound(&self.height_bounds, ix, iy, Self::compute_height_bound))
    }

    /// Cell `(ix, iy)`'s entry in `bounds` (its tile built now by `compute` if needed).
    #[inline(always)]
    fn cell_bound(
        &self,
        bounds: &CellBounds,
        ix: usize,
        iy: usize,
        compute: fn(&Self, usize, usize) -> f64,
    ) -> f32 {
        let st = bounds.store();
        let k = iy * bounds.cx + ix;
        let bits = st.cells[k].load(Ordering::Relaxed);
        if bits != UNBUILT {
            return f32::from_bits(bits);
        }
        self.build_tile(bounds, ix / TILE, iy / TILE, compute);
        match st.cells[k].load(Ordering::Relaxed) {
            UNBUILT => f32::INFINITY,
            bits => f32::from_bits(bits),
        }
    }

    /// Computes the bounds of tile `(tx, ty)` once (other threads wait for it).
    #[cold]
    #[inline(never)]
    fn build_tile(
        &self,
        bounds: &CellBounds,
        tx: usize,
        ty: usize,
        compute: fn(&Self, usize, usize) -> f64,
    ) {
        let st = bounds.store();
        st.tiles[ty * bounds.cx.div_ceil(TILE) + tx].get_or_init(|| {
            for jy in ty * TILE..((ty + 1) * TILE).min(bounds.cy) {
                for jx in tx * TILE..((tx + 1) * TILE).min(bounds.cx) {
                    let b = if self.cell_known.get(jy * bounds.cx + jx) {
                        round_up_f32(compute(self, jx, jy))
                    } else {
                        f32::INFINITY
                    };
                    st.cells[jy * bounds.cx + jx].store(b.to_bits(), Ordering::Relaxed);
                }
            }
        });
    }

    /// The bicubic patch of a known cell in Bernstein form: control point `(i, j)`, `i` along
    /// the cell's x, is the value of corner `(i >= 2, j >= 2)` plus or minus a third of its
    /// derivatives (index units) and a ninth of its cross derivative (Hermite to Bernstein).
    fn bernstein_net(&self, ix: usize, iy: usize) -> [[f64; 4]; 4] {
        let nx = self.grid.nx();
        let k00 = iy * nx + ix;
        let corners = [k00, k00 + 1, k00 + nx, k00 + nx + 1];
        let node = |a: usize, b: usize| self.hermite_node(corners[a + 2 * b]);
        const SIGN: [f64; 4] = [0.0, 1.0, -1.0, 0.0];
        let mut c = [[0.0; 4]; 4];
        for (i, row) in c.iter_mut().enumerate() {
            for (j, cij) in row.iter_mut().enumerate() {
                let [val, du, dv, duv] = node(usize::from(i >= 2), usize::from(j >= 2));
                let (su, sv) = (SIGN[i], SIGN[j]);
                *cij = val + su * du / 3.0 + sv * dv / 3.0 + su * sv * duv / 9.0;
            }
        }
        c
    }

    /// An upper bound of the evaluated height over a known cell (see
    /// [`Heightfield::cell_height_bound`]); NaN or +inf when none is finite.
    fn compute_height_bound(&self, ix: usize, iy: usize) -> f64 {
        let nx = self.grid.nx();
        let k00 = iy * nx + ix;
        let corners = [k00, k00 + 1, k00 + nx, k00 + nx + 1];
        let (top, scale) = match self.interpolation {
            Interpolation::Bilinear => {
                let h = self.grid.heights();
                let vals = corners.map(|k| h[k]);
                (
                    vals.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    vals.iter().map(|x| x.abs()).sum::<f64>(),
                )
            }
            Interpolation::Bicubic => {
                let c = self.bernstein_net(ix, iy);
                let top = c
                    .iter()
                    .flatten()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                let scale: f64 = corners
                    .iter()
                    .map(|&k| self.hermite_node(k).iter().map(|x| x.abs()).sum::<f64>())
                    .sum();
                (top, 1.5 * scale)
            }
        };
        // The evaluation sums 16 products (bilinear: 3 blends) of the nodes' values and
        // derivatives with basis values of magnitude at most 1, each basis value and product
        // within a few ulps: its rounding is at most a few dozen ulps of `scale`, and that of
        // the control net's own arithmetic less; the margin is larger than both.
        // (The sum's own rounding takes at most an ulp of it, far less than the margin.)
        let b = top + 64.0 * f64::EPSILON * scale;
        if b.is_nan() { f64::INFINITY } else { b }
    }

    /// An upper bound of the evaluated gradient norm over a known cell.
    fn compute_gradient_bound(&self, ix: usize, iy: usize) -> f64 {
        let nx = self.grid.nx();
        let k00 = iy * nx + ix;
        let corners = [k00, k00 + 1, k00 + nx, k00 + nx + 1];
        // Largest |∂h/∂u| and |∂h/∂v| over the cell (index units), and the magnitude of what
        // the evaluation sums (for its rounding error).
        let (mu, mv, scale) = match self.interpolation {
            Interpolation::Bilinear => {
                let h = self.grid.heights();
                let [h00, h10, h01, h11] = corners.map(|k| h[k]);
                let mu = (h10 - h00).abs().max((h11 - h01).abs());
                let mv = (h01 - h00).abs().max((h11 - h10).abs());
                (mu, mv, h00.abs() + h10.abs() + h01.abs() + h11.abs())
            }
            Interpolation::Bicubic => {
                let c = self.bernstein_net(ix, iy);
                let (mut mu, mut mv) = (0.0f64, 0.0f64);
                for i in 0..4 {
                    for j in 0..4 {
                        if i < 3 {
                            mu = mu.max((3.0 * (c[i + 1][j] - c[i][j])).abs());
                        }
                        if j < 3 {
                            mv = mv.max((3.0 * (c[i][j + 1] - c[i][j])).abs());
                        }
                    }
                }
                let scale: f64 = corners
                    .iter()
                    .map(|&k| self.hermite_node(k).iter().map(|x| x.abs()).sum::<f64>())
                    .sum();
                (mu, mv, 1.5 * scale)
            }
        };
        // The evaluation's rounding (a few dozen operations on terms of at most `scale`), and
        // the bound's own, are far below this margin.
        let margin = 64.0 * f64::EPSILON * scale;
        let inv_r = 1.0 / self.grid.resolution();
        let g = ((mu + margin).powi(2) + (mv + margin).powi(2)).sqrt() * inv_r * (1.0 + 1e-12);
        if g.is_nan() { f64::INFINITY } else { g }
    }

    /// The paper's three-point slope: the normal of the triangle `Pa = (x, y+Δ)`,
    /// `Pb = (x+Δ, y−Δ)`, `Pc = (x−Δ, y−Δ)` lifted onto h, against the vertical, in radians.
    ///
    /// Near the border the stencil is shifted inwards so that it stays in bounds; returns
    /// `None` when a stencil point has no height.
    pub fn three_point_slope(&self, p: Point2<f64>, delta: f64) -> Option<f64> {
        let b = self.bounds();
        if !b.contains(p.x, p.y) || !(delta > 0.0) {
            return None;
        }
        let x =
            p.x.clamp(b.min_x + delta, (b.max_x - delta).max(b.min_x + delta));
        let y =
            p.y.clamp(b.min_y + delta, (b.max_y - delta).max(b.min_y + delta));
        let lift = |px: f64, py: f64| {
            self.height(Point2::new(px, py))
                .map(|h| Vector3::new(px, py, h))
        };
        let pa = lift(x, y + delta)?;
        let pb = lift(x + delta, y - delta)?;
        let pc = lift(x - delta, y - delta)?;
        let n = (pa - pb).cross(&(pa - pc));
        Some((n.z.abs() / n.norm()).clamp(-1.0, 1.0).acos())
    }

    /// The value of [`Heightfield::eval`] alone, without the gradient: the same expressions in
    /// the same order, so the same bits as `eval(..).height`.
    #[inline(always)]
    fn eval_height(&self, ix: usize, iy: usize, u: f64, v: f64) -> f64 {
        let g = &self.grid;
        let nx = g.nx();
        let h = g.heights();
        let k00 = iy * nx + ix;
        let (k10, k01, k11) = (k00 + 1, k00 + nx, k00 + nx + 1);
        match self.interpolation {
            Interpolation::Bilinear => {
                let (h00, h10, h01, h11) = (h[k00], h[k10], h[k01], h[k11]);
                let a = (1.0 - u) * h00 + u * h10;
                let b = (1.0 - u) * h01 + u * h11;
                (1.0 - v) * a + v * b
            }
            Interpolation::Bicubic => {
                let bu = hermite_values(u);
                let bv = hermite_values(v);
                // The cell's two rows of nodes as slices: two range checks per array instead
                // of one per corner. The corners' values are `hermite_node`'s.
                let (h0, h1) = (&h[k00..k10 + 1], &h[k01..k11 + 1]);
                let d = &self.derivatives;
                let (d0, d1) = (&d[k00..k10 + 1], &d[k01..k11 + 1]);
                let corners = [
                    (h0[0], &d0[0], 0, 0),
                    (h0[1], &d0[1], 1, 0),
                    (h1[0], &d1[0], 0, 1),
                    (h1[1], &d1[1], 1, 1),
                ];
                let mut f = 0.0;
                for (val, node, a, b) in corners {
                    let [ddx, ddy, ddxy] = node.0;
                    let (au, bu_) = (bu[a], bu[2 + a]);
                    let (av, bv_) = (bv[b], bv[2 + b]);
                    f += val * au * av + ddx * bu_ * av + ddy * au * bv_ + ddxy * bu_ * bv_;
                }
                f
            }
        }
    }

    #[inline]
    fn eval(&self, ix: usize, iy: usize, u: f64, v: f64) -> Sample {
        let g = &self.grid;
        let nx = g.nx();
        let h = g.heights();
        let k00 = iy * nx + ix;
        let (k10, k01, k11) = (k00 + 1, k00 + nx, k00 + nx + 1);
        let inv_r = 1.0 / g.resolution();
        match self.interpolation {
            Interpolation::Bilinear => {
                let (h00, h10, h01, h11) = (h[k00], h[k10], h[k01], h[k11]);
                // Weighted form: exact at u, v in {0, 1}.
                let a = (1.0 - u) * h00 + u * h10;
                let b = (1.0 - u) * h01 + u * h11;
                let height = (1.0 - v) * a + v * b;
                let du = (h10 - h00) + v * ((h11 - h01) - (h10 - h00));
                let dv = b - a;
                Sample {
                    height,
                    gradient: Vector2::new(du * inv_r, dv * inv_r),
                }
            }
            Interpolation::Bicubic => {
                let (bu, dbu) = hermite(u);
                let (bv, dbv) = hermite(v);
                // Per corner (a, b) in {0,1}²: value, d/du, d/dv, d²/dudv.
                let corners = [(k00, 0, 0), (k10, 1, 0), (k01, 0, 1), (k11, 1, 1)];
                let (mut f, mut fu, mut fv) = (0.0, 0.0, 0.0);
                for (k, a, b) in corners {
                    let [val, ddx, ddy, ddxy] = self.hermite_node(k);
                    // A_a, B_a along u; A_b, B_b along v.
                    let (au, bu_) = (bu[a], bu[2 + a]);
                    let (av, bv_) = (bv[b], bv[2 + b]);
                    let (dau, dbu_) = (dbu[a], dbu[2 + a]);
                    let (dav, dbv_) = (dbv[b], dbv[2 + b]);
                    f += val * au * av + ddx * bu_ * av + ddy * au * bv_ + ddxy * bu_ * bv_;
                    fu += val * dau * av + ddx * dbu_ * av + ddy * dau * bv_ + ddxy * dbu_ * bv_;
                    fv += val * au * dav + ddx * bu_ * dav + ddy * au * dbv_ + ddxy * bu_ * dbv_;
                }
                Sample {
                    height: f,
                    gradient: Vector2::new(fu * inv_r, fv * inv_r),
                }
            }
        }
    }
}

/// An affine function close to the heightfield over a rectangle of cells (see
/// [`Heightfield::affine_fit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AffineFit {
    /// The affine function's gradient, `[∂/∂x, ∂/∂y]`.
    pub gradient: [f64; 2],
    /// Every height the field evaluates in the rectangle lies within `delta` of the affine
    /// function (for one choice of its offset), metres; rounding of the evaluation included.
    pub delta: f64,
    /// An upper bound of `|h|` over the rectangle, metres.
    pub max_abs_height: f64,
}

impl Heightfield {
    /// An affine function `A` and a bound `delta` with `|h(q) − A(q)| ≤ delta` at every point
    /// `q` of the cells `(ix, iy)`, `ix0 <= ix < ix1`, `iy0 <= iy < iy1`, as
    /// [`Heightfield::height`] evaluates `h` there; `None` unless all those cells exist and are
    /// known, or (to give up early) when `delta` would exceed `cap`.
    ///
    /// The gradient of `A` is the least-squares slope of the nodes' heights. The bound is
    /// rigorous: on a cell, `h − A` is a polynomial patch (bilinear, or bicubic) whose
    /// coefficients in Bernstein form are those of `h` minus the values of `A` at their
    /// control points (`A` is affine), and the patch lies within the range of its coefficients.
    /// Bilinear: the coefficients are the corner heights. Bicubic: each node contributes the 9
    /// coefficients `h ± ∂h/∂i / 3 ± ∂h/∂j / 3 ± ∂²h/∂i∂j / 9` (index units) at a third of a
    /// cell around it to its four cells, and their range over the four sign choices holds the
    /// others. `delta` is half the range over every node of the rectangle (its offset the
    /// middle), plus a margin for the rounding of the evaluation.
    pub(crate) fn affine_fit(
        &self,
        ix0: usize,
        iy0: usize,
        ix1: usize,
        iy1: usize,
        cap: f64,
    ) -> Option<AffineFit> {
        let g = &self.grid;
        let (nx, ny) = (g.nx(), g.ny());
        if ix0 >= ix1 || iy0 >= iy1 || ix1 > nx - 1 || iy1 > ny - 1 {
            return None;
        }
        if self.unknown_cells_in(ix0, iy0, ix1, iy1) != 0 {
            return None;
        }
        let h = g.heights();
        // Local index coordinates centred on the rectangle: the least-squares slopes of a
        // regular lattice decouple.
        let (ci, cj) = (0.5 * (ix0 + ix1) as f64, 0.5 * (iy0 + iy1) as f64);
        let (mut shi, mut shj, mut sii, mut sjj) = (0.0, 0.0, 0.0, 0.0);
        for iy in iy0..=iy1 {
            let j = iy as f64 - cj;
            for ix in ix0..=ix1 {
                let i = ix as f64 - ci;
                let z = h[iy * nx + ix];
                shi += z * i;
                shj += z * j;
                sii += i * i;
                sjj += j * j;
            }
        }
        let (si, sj) = (shi / sii, shj / sjj);
        if !(si.is_finite() && sj.is_finite()) {
            return None;
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        // Largest |h| bound, and the largest magnitude the evaluation sums (its rounding).
        let (mut habs, mut scale) = (0.0f64, 0.0f64);
        let (ei, ej) = (0.5 * (ix1 - ix0) as f64, 0.5 * (iy1 - iy0) as f64);
        let bicubic = self.interpolation == Interpolation::Bicubic;
        for iy in iy0..=iy1 {
            let j = iy as f64 - cj;
            for ix in ix0..=ix1 {
                let i = ix as f64 - ci;
                let k = iy * nx + ix;
                let z = h[k];
                let d0 = z - si * i - sj * j;
                if bicubic {
                    let [du, dv, duv] = self.derivatives[k].0;
                    let (x, y, w) = ((du - si) / 3.0, (dv - sj) / 3.0, duv / 9.0);
                    for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                        let c = d0 + a * x + b * y + a * b * w;
                        lo = lo.min(c);
                        hi = hi.max(c);
                    }
                    habs = habs.max(z.abs() + (du.abs() + dv.abs()) / 3.0 + duv.abs() / 9.0);
                    scale = scale.max(z.abs() + du.abs() + dv.abs() + duv.abs());
                } else {
                    lo = lo.min(d0);
                    hi = hi.max(d0);
                    habs = habs.max(z.abs());
                    scale = scale.max(z.abs());
                }
            }
            // `delta` is at least half the spread so far.
            if 0.5 * (hi - lo) > cap {
                return None;
            }
        }
        // The evaluation sums at most 16 terms of at most 1.5 `scale` each (the Hermite basis
        // is at most 1 in magnitude, its derivative-weights at most 0.15); the coefficients'
        // own rounding involves terms of at most `scale` + the slopes times the half-extent.
        let terms = scale + (si.abs() * ei + sj.abs() * ej);
        let margin = 256.0 * f64::EPSILON * (6.0 * scale + 4.0 * terms);
        let delta = 0.5 * (hi - lo) * (1.0 + 1e-12) + margin;
        if !delta.is_finite() {
            return None;
        }
        let inv_r = 1.0 / g.resolution();
        Some(AffineFit {
            gradient: [si * inv_r, sj * inv_r],
            delta,
            max_abs_height: habs + margin,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn grid_of(
        f: impl Fn(f64, f64) -> f64,
        nx: usize,
        ny: usize,
        r: f64,
        o: [f64; 2],
    ) -> ElevationGrid {
        let mut h = Vec::with_capacity(nx * ny);
        for iy in 0..ny {
            for ix in 0..nx {
                h.push(f(o[0] + ix as f64 * r, o[1] + iy as f64 * r));
            }
        }
        ElevationGrid::from_heights(h, nx, ny, r, o).unwrap()
    }

    #[test]
    fn floor_small_is_floor_i64_in_its_range() {
        let mut xs = vec![
            0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 1.0, -1.0, 1e-300, -1e-300,
        ];
        for e in [
            1.0f64,
            3.0,
            1e3,
            1e9,
            (1u64 << 50) as f64,
            2.0f64.powi(51) - 1.0,
        ] {
            for x in [
                e,
                e + 0.5,
                e - 0.5,
                e * (1.0 + f64::EPSILON),
                e * (1.0 - f64::EPSILON),
            ] {
                xs.extend([x, -x]);
            }
        }
        let mut rnd = crate::test_rng::unit(77);
        for _ in 0..100_000 {
            let scale = 10f64.powf(16.0 * rnd() - 8.0);
            xs.push(scale * (2.0 * rnd() - 1.0));
            // Near integers and halves.
            let k = (2000.0 * rnd() - 1000.0).round();
            xs.push(k + [0.0, 0.5, 1e-12, -1e-12, 0.5 + 1e-12][(5.0 * rnd()) as usize]);
        }
        for x in xs {
            if x.abs() >= 2.0f64.powi(51) {
                continue;
            }
            let (j, f) = floor_small(x);
            assert_eq!(j, floor_i64(x), "{x:e}");
            assert_eq!(f.to_bits(), (floor_i64(x) as f64).to_bits(), "{x:e}");
        }
    }

    #[test]
    fn unknown_cells_in_counts_like_a_brute_force() {
        let (nx, ny) = (23, 17);
        let mut h: Vec<f64> = (0..nx * ny).map(|k| (k as f64 * 0.37).sin()).collect();
        // A hole, a ragged unknown border and scattered unknown nodes.
        for (k, z) in h.iter_mut().enumerate() {
            let (ix, iy) = (k % nx, k / nx);
            if (8..12).contains(&ix) && (5..9).contains(&iy) || ix + iy < 4 || k % 41 == 7 {
                *z = f64::NAN;
            }
        }
        let g = ElevationGrid::from_heights(h, nx, ny, 0.5, [0.0, 0.0]).unwrap();
        let f = Heightfield::new(g, Interpolation::Bilinear);
        let before = f.memory().known_cells;
        let (cx, cy) = (nx - 1, ny - 1);
        for ix0 in 0..=cx {
            for ix1 in ix0..=cx + 2 {
                for (iy0, iy1) in [(0, cy), (3, 9), (5, 6), (0, 1), (7, cy + 3), (4, 4)] {
                    let brute = (iy0..iy1.min(cy))
                        .flat_map(|iy| (ix0..ix1.min(cx)).map(move |ix| (ix, iy)))
                        .filter(|&(ix, iy)| !f.cell_is_known(ix, iy))
                        .count() as u64;
                    assert_eq!(
                        f.unknown_cells_in(ix0, iy0, ix1, iy1),
                        brute,
                        "cells {ix0}..{ix1} x {iy0}..{iy1}"
                    );
                }
            }
        }
        // The table is kept with the field and counted: 4 bytes per cell plus a row and a column.
        assert_eq!(f.memory().known_cells, before + 4 * nx * ny);
        // A fully known field needs no table.
        let full = Heightfield::new(
            grid_of(|x, y| x + y, 5, 4, 1.0, [0.0, 0.0]),
            Interpolation::Bicubic,
        );
        assert_eq!(full.unknown_cells_in(0, 0, 9, 9), 0);
        assert_eq!(full.memory().known_cells, 8);
    }

    #[test]
    fn memory_counts_each_part_once() {
        let (nx, ny) = (100, 80);
        let g = grid_of(
            |x, y| (0.3 * x).sin() + 0.1 * y * y,
            nx,
            ny,
            0.5,
            [1.0, -2.0],
        );
        let bicubic = Heightfield::new(g.clone(), Interpolation::Bicubic);
        let m = bicubic.memory();
        let cells = (nx - 1) * (ny - 1);
        assert_eq!(m.heights, 8 * nx * ny);
        assert_eq!(m.derivatives, 24 * nx * ny);
        assert_eq!(m.known_cells, 8 * cells.div_ceil(64));
        assert_eq!(m.slope_bounds, 0, "no slope limit checked yet");
        assert_eq!(m.height_bounds, 0, "no robot's pose decided yet");
        assert_eq!(m.total(), m.heights + m.derivatives + m.known_cells);
        // About 32 bytes a node: heights once, three derivatives, a bit per cell.
        assert!((m.total() as f64 / (nx * ny) as f64) < 32.2, "{m:?}");
        // The first slope check allocates the bounds: 4 bytes per cell and the tiles' flags.
        assert!(
            bicubic
                .slope_within(Point2::new(10.0, 5.0), &SlopeLimit::new(30.0))
                .is_some()
        );
        let after = bicubic.memory();
        assert!(
            after.slope_bounds >= 4 * cells && after.slope_bounds < 5 * cells,
            "{after:?}"
        );
        // The first bounded pose allocates the height bounds: 4 bytes per cell and the flags.
        let robot = crate::Robot::default();
        assert!(
            robot
                .pose_keeps_limits(&bicubic, Point2::new(20.0, 0.0), 0.0)
                .is_ok()
        );
        let posed = bicubic.memory();
        assert!(
            posed.height_bounds >= 4 * cells && posed.height_bounds < 5 * cells,
            "{posed:?}"
        );
        assert_eq!(posed.total(), after.total() + posed.height_bounds);
        let bilinear = Heightfield::new(g, Interpolation::Bilinear).memory();
        assert_eq!(bilinear.derivatives, 0);
        assert_eq!(bilinear.heights, m.heights);
    }

    /// `heights_at` gives `height`'s bits at every point: inside cells, on grid lines and
    /// nodes (exactly and within the snapping band), beside unknown nodes, on the border and
    /// out of bounds; a batch with a point without height is refused.
    #[test]
    fn heights_at_gives_the_bits_of_height() {
        let (nx, ny, r, o) = (23, 17, 0.3000000000000001, [-2.5, 1.25]);
        let unknown = [(5, 5), (6, 5), (12, 9), (0, 16), (22, 3)];
        let h = (0..nx * ny)
            .map(|k| {
                let (ix, iy) = (k % nx, k / nx);
                let (x, y) = (o[0] + ix as f64 * r, o[1] + iy as f64 * r);
                if unknown.contains(&(ix, iy)) {
                    f64::NAN
                } else {
                    (1.3 * x).sin() * (0.7 * y).cos() + 0.05 * x * y
                }
            })
            .collect();
        let g = ElevationGrid::from_heights(h, nx, ny, r, o).unwrap();
        let mut unit = crate::test_rng::unit(99);
        for interp in [Interpolation::Bicubic, Interpolation::Bilinear] {
            let hf = Heightfield::new(g.clone(), interp);
            let mut points = Vec::new();
            for _ in 0..4000 {
                // Grid coordinates: in cells, on lines, on nodes, near them, and beyond.
                let coord = |u: f64, w: f64, n: usize| match (w * 6.0) as u32 {
                    0 => (u * n as f64).round(),
                    1 => (u * n as f64).round() + (w - 0.25) * 4e-9,
                    2 => (u * n as f64).round() + (w - 0.25) * 1e-7,
                    _ => u * (n as f64 + 1.0) - 0.5,
                };
                let (fx, fy) = (coord(unit(), unit(), nx - 1), coord(unit(), unit(), ny - 1));
                points.push(Point2::new(o[0] + fx * r, o[1] + fy * r));
            }
            let mut out = vec![0.0; points.len()];
            // One point at a time, and in batches of every length up to a few chunks.
            let mut missing = 0;
            for (p, h) in points.iter().zip(out.iter_mut()) {
                let want = hf.height(*p);
                assert_eq!(
                    hf.heights_at(&[*p], std::slice::from_mut(h)),
                    want.is_some()
                );
                match want {
                    Some(w) => assert_eq!(h.to_bits(), w.to_bits(), "{p}"),
                    None => missing += 1,
                }
            }
            assert!(missing > 100 && missing < 3000, "{missing}");
            let known: Vec<Point2<f64>> =
                points.iter().copied().filter(|&p| hf.contains(p)).collect();
            for len in [1, 7, 8, 9, 16, 17, 40] {
                for batch in known.chunks(len) {
                    let mut hs = vec![0.0; batch.len()];
                    assert!(hf.heights_at(batch, &mut hs));
                    for (p, h) in batch.iter().zip(&hs) {
                        assert_eq!(h.to_bits(), hf.height(*p).unwrap().to_bits(), "{p}");
                    }
                }
            }
            let off = Point2::new(o[0] - 1.0, o[1]);
            let mut hs = vec![0.0; 3];
            assert!(!hf.heights_at(&[known[0], off, known[1]], &mut hs));
            assert!(!hf.heights_at(&known[..2], &mut hs), "lengths differ");
        }
    }

    fn probe_points() -> Vec<Point2<f64>> {
        let mut pts = Vec::new();
        for i in 0..23 {
            for j in 0..19 {
                pts.push(Point2::new(
                    -1.0 + 3.0 * i as f64 / 22.0,
                    0.5 + 2.0 * j as f64 / 18.0,
                ));
            }
        }
        pts
    }

    #[test]
    fn both_interpolants_reproduce_a_plane_and_its_gradient_exactly() {
        let plane = |x: f64, y: f64| 0.3 * x - 0.7 * y + 2.0;
        for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let hf = Heightfield::new(grid_of(plane, 16, 11, 0.2, [-1.0, 0.5]), interp);
            for p in probe_points() {
                let s = hf.sample(p).unwrap();
                assert_relative_eq!(s.height, plane(p.x, p.y), epsilon = 1e-12);
                assert_relative_eq!(s.gradient.x, 0.3, epsilon = 1e-11);
                assert_relative_eq!(s.gradient.y, -0.7, epsilon = 1e-11);
            }
        }
    }

    #[test]
    fn bicubic_reproduces_a_quadratic_and_bilinear_is_close() {
        let q = |x: f64, y: f64| 0.5 * x * x - 0.2 * x * y + 0.3 * y * y + x;
        let g = grid_of(q, 31, 21, 0.1, [-1.0, 0.5]);
        let cubic = Heightfield::new(g.clone(), Interpolation::Bicubic);
        let linear = Heightfield::new(g, Interpolation::Bilinear);
        for p in probe_points() {
            assert_relative_eq!(cubic.height(p).unwrap(), q(p.x, p.y), epsilon = 1e-10);
            // Bilinear reproduces x·y exactly; its error is at most r²/8 · (|h_xx| + |h_yy|).
            assert!((linear.height(p).unwrap() - q(p.x, p.y)).abs() <= 0.01 / 8.0 * 1.6 + 1e-12);
        }
    }

    #[test]
    fn nodes_are_reproduced_exactly() {
        let f = |x: f64, y: f64| (3.0 * x).sin() * (2.0 * y).cos();
        let g = grid_of(f, 12, 9, 0.25, [0.0, 0.0]);
        for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let hf = Heightfield::new(g.clone(), interp);
            for iy in 0..9 {
                for ix in 0..12 {
                    let [x, y] = g.node_position(ix, iy);
                    assert_eq!(
                        hf.height(Point2::new(x, y)).unwrap(),
                        g.height_at_node(ix, iy).unwrap()
                    );
                }
            }
        }
    }

    #[test]
    fn gradients_match_central_differences() {
        let f = |x: f64, y: f64| (1.3 * x).sin() + 0.4 * (2.1 * y).cos() * x;
        let g = grid_of(f, 30, 25, 0.1, [0.0, 0.0]);
        for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let hf = Heightfield::new(g.clone(), interp);
            let e = 1e-6;
            for i in 0..40 {
                // Off-node points, away from cell borders (bilinear's gradient jumps there).
                let p = Point2::new(0.23 + 0.061 * i as f64, 0.17 + 0.052 * i as f64);
                let s = hf.sample(p).unwrap();
                let hx = (hf.height(Point2::new(p.x + e, p.y)).unwrap()
                    - hf.height(Point2::new(p.x - e, p.y)).unwrap())
                    / (2.0 * e);
                let hy = (hf.height(Point2::new(p.x, p.y + e)).unwrap()
                    - hf.height(Point2::new(p.x, p.y - e)).unwrap())
                    / (2.0 * e);
                assert_relative_eq!(s.gradient.x, hx, epsilon = 1e-6);
                assert_relative_eq!(s.gradient.y, hy, epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn bicubic_gradient_is_continuous_across_cell_borders() {
        let f = |x: f64, y: f64| (2.0 * x).sin() * (1.5 * y).cos() + 0.1 * x * y * y;
        let hf = Heightfield::new(grid_of(f, 20, 20, 0.1, [0.0, 0.0]), Interpolation::Bicubic);
        let e = 1e-9;
        for k in 3..15 {
            let xb = k as f64 * 0.1;
            for j in 0..10 {
                let y = 0.13 + 0.11 * j as f64;
                let l = hf.sample(Point2::new(xb - e, y)).unwrap();
                let r = hf.sample(Point2::new(xb + e, y)).unwrap();
                assert!((l.gradient - r.gradient).norm() < 1e-6, "jump at x = {xb}");
                let d = hf.sample(Point2::new(y, xb - e)).unwrap();
                let u = hf.sample(Point2::new(y, xb + e)).unwrap();
                assert!((d.gradient - u.gradient).norm() < 1e-6, "jump at y = {xb}");
            }
        }
    }

    #[test]
    fn inclined_plane_slope_equals_its_angle_and_three_point_agrees() {
        for deg in [0.0f64, 5.0, 20.0, 35.0, 60.0] {
            let t = deg.to_radians().tan();
            let (c, s) = (0.6f64, 0.8f64); // downhill direction (0.6, 0.8)
            let g = grid_of(|x, y| t * (c * x + s * y), 20, 20, 0.3, [-3.0, -3.0]);
            for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let hf = Heightfield::new(g.clone(), interp);
                for p in [
                    Point2::new(0.1, 0.2),
                    Point2::new(-2.99, 2.6),
                    Point2::new(2.7, -3.0),
                ] {
                    assert_relative_eq!(hf.slope(p).unwrap(), deg.to_radians(), epsilon = 1e-10);
                    assert_relative_eq!(
                        hf.three_point_slope(p, THREE_POINT_DELTA).unwrap(),
                        deg.to_radians(),
                        epsilon = 1e-7
                    );
                    let n = hf.normal(p).unwrap();
                    assert_relative_eq!(n.z, deg.to_radians().cos(), epsilon = 1e-10);
                }
            }
        }
    }

    #[test]
    fn outside_and_unknown_queries_have_no_height() {
        let mut h = vec![1.0; 25];
        h[12] = f64::NAN; // centre node of a 5 x 5 grid
        let hf = Heightfield::new(
            ElevationGrid::from_heights(h, 5, 5, 1.0, [0.0, 0.0]).unwrap(),
            Interpolation::Bicubic,
        );
        assert!(matches!(
            hf.try_sample(Point2::new(-0.1, 2.0)),
            Err(TerrainError::OutOfBounds { .. })
        ));
        assert!(matches!(
            hf.try_sample(Point2::new(2.0, 4.5)),
            Err(TerrainError::OutOfBounds { .. })
        ));
        assert!(matches!(
            hf.try_sample(Point2::new(2.5, 2.5)),
            Err(TerrainError::UnknownCell { .. })
        ));
        assert!(matches!(
            hf.try_sample(Point2::new(1.5, 1.5)),
            Err(TerrainError::UnknownCell { .. })
        ));
        assert_eq!(hf.height(Point2::new(0.5, 0.5)), Some(1.0));
        // Node (1, 0) is shared by known cells; (2, 2) itself is unknown.
        assert_eq!(hf.height(Point2::new(1.0, 0.0)), Some(1.0));
        assert_eq!(hf.height(Point2::new(2.0, 2.0)), None);
        // On the border between a known and an unknown cell.
        assert_eq!(hf.height(Point2::new(1.0, 0.5)), Some(1.0));
        assert_eq!(hf.height(Point2::new(4.0, 4.0)), Some(1.0));
    }
}

#[cfg(test)]
mod properties {
    use super::*;
    use proptest::prelude::*;

    fn random_grid(nx: usize, ny: usize, seed: u64, res: f64) -> ElevationGrid {
        // A small deterministic generator, so that the grid follows from the proptest inputs.
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
        };
        let h: Vec<f64> = (0..nx * ny).map(|_| next()).collect();
        ElevationGrid::from_heights(h, nx, ny, res, [-1.0, 2.0]).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn nodes_are_reproduced_exactly_on_random_grids(nx in 2usize..12, ny in 2usize..12, seed: u64, res in 0.05f64..3.0) {
            let g = random_grid(nx, ny, seed, res);
            for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let hf = Heightfield::new(g.clone(), interp);
                for iy in 0..ny {
                    for ix in 0..nx {
                        let [x, y] = g.node_position(ix, iy);
                        prop_assert_eq!(hf.height(Point2::new(x, y)), g.height_at_node(ix, iy));
                    }
                }
            }
        }

        #[test]
        fn height_equals_the_sampled_height_bit_for_bit(
            nx in 2usize..12, ny in 2usize..12, seed: u64, res in 0.05f64..3.0,
            fx in -0.1f64..1.1, fy in -0.1f64..1.1, node: bool,
        ) {
            let g = random_grid(nx, ny, seed, res);
            for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let hf = Heightfield::new(g.clone(), interp);
                let b = hf.bounds();
                // Anywhere (also slightly outside), or exactly on a node or cell border.
                let (mut x, mut y) = (b.min_x + fx * b.width(), b.min_y + fy * b.height());
                if node {
                    x = b.min_x + ((x - b.min_x) / res).round() * res;
                    y = b.min_y + ((y - b.min_y) / res).round() * res;
                }
                let p = Point2::new(x, y);
                prop_assert_eq!(
                    hf.height(p).map(f64::to_bits),
                    hf.sample(p).map(|s| s.height.to_bits())
                );
            }
        }

        #[test]
        fn bicubic_value_and_gradient_are_continuous_across_random_borders(
            nx in 3usize..10, ny in 3usize..10, seed: u64, k in 1usize..8, t in 0.0f64..1.0, vertical: bool,
        ) {
            let res = 0.5;
            let g = random_grid(nx, ny, seed, res);
            let hf = Heightfield::new(g, Interpolation::Bicubic);
            let b = hf.bounds();
            let e = 1e-9;
            // A point on an interior cell border (x = const if vertical, else y = const).
            let (p, step) = if vertical {
                let kx = 1 + k % (nx - 2);
                (Point2::new(b.min_x + kx as f64 * res, b.min_y + t * b.height()), nalgebra::Vector2::new(e, 0.0))
            } else {
                let ky = 1 + k % (ny - 2);
                (Point2::new(b.min_x + t * b.width(), b.min_y + ky as f64 * res), nalgebra::Vector2::new(0.0, e))
            };
            let a = hf.sample(p - step).unwrap();
            let c = hf.sample(p + step).unwrap();
            prop_assert!((a.height - c.height).abs() < 1e-7);
            prop_assert!((a.gradient - c.gradient).norm() < 1e-6, "gradient jump {} at {:?}", (a.gradient - c.gradient).norm(), p);
        }
    }

    /// A random grid for the slope-bound tests: rough heights around `offset`, some nodes
    /// unknown (NaN) when `holes`.
    fn slope_test_grid(seed: u64, offset: f64, holes: bool) -> ElevationGrid {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let (nx, ny) = (rng.random_range(2..10), rng.random_range(2..10));
        let r = rng.random_range(0.05..2.0);
        let amp = rng.random_range(0.0..3.0) * r;
        let h = (0..nx * ny)
            .map(|_| {
                if holes && rng.random_bool(0.1) {
                    f64::NAN
                } else {
                    offset + amp * rng.random_range(-1.0..1.0)
                }
            })
            .collect();
        ElevationGrid::from_heights(h, nx, ny, r, [rng.random_range(-50.0..50.0), 3.0]).unwrap()
    }

    proptest::proptest! {
        /// `slope_within` gives exactly the answer of evaluating the slope, for limits around
        /// the slopes that occur (the evaluated slope itself included), both interpolants,
        /// heights near 0 and far from it, holes, points on grid lines and out of bounds.
        #[test]
        fn slope_within_equals_the_evaluated_slope(
            seed in proptest::prelude::any::<u64>(),
            offset in proptest::prop_oneof![proptest::strategy::Just(0.0), -3000.0..3000.0f64],
            holes in proptest::prelude::any::<bool>(),
        ) {
            use rand::{RngExt, SeedableRng};
            let grid = slope_test_grid(seed, offset, holes);
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x5eed);
            let b = grid.bounds();
            for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let field = Heightfield::new(grid.clone(), interpolation);
                for k in 0..300 {
                    let mut x = rng.random_range(b.min_x - 0.1..b.max_x + 0.1);
                    let mut y = rng.random_range(b.min_y - 0.1..b.max_y + 0.1);
                    if k % 5 == 0 {
                        // On a grid line.
                        let i = rng.random_range(0..grid.nx());
                        x = grid.node_position(i, 0)[0];
                    }
                    if k % 7 == 0 {
                        let j = rng.random_range(0..grid.ny());
                        y = grid.node_position(0, j)[1];
                    }
                    let p = Point2::new(x, y);
                    let exact = |max: f64| field.sample(p).map(|s| s.slope().to_degrees() <= max);
                    let at = field.sample(p).map(|s| s.slope().to_degrees());
                    let mut limits = vec![-1.0, 0.0, 1e-9, 1.0, 10.0, 45.0, 89.0, 89.999_999, 90.0, 120.0, f64::NAN];
                    limits.push(rng.random_range(0.0..90.0));
                    if let Some(d) = at {
                        limits.extend([d, d.next_down(), d.next_up()]);
                    }
                    for max in limits {
                        proptest::prop_assert_eq!(field.slope_within(p, &SlopeLimit::new(max)), exact(max), "{:?} at {:?}, limit {}", interpolation, p, max);
                    }
                }
            }
        }

        /// The cell bound is at least the slope at every evaluated point of the cell: random
        /// interior points, corners and edges.
        #[test]
        fn cell_slope_bound_bounds_every_point(
            seed in proptest::prelude::any::<u64>(),
            offset in proptest::prop_oneof![proptest::strategy::Just(0.0), -3000.0..3000.0f64],
        ) {
            use rand::{RngExt, SeedableRng};
            let grid = slope_test_grid(seed, offset, true);
            let mut rng = rand_pcg::Pcg64::seed_from_u64(!seed);
            for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let field = Heightfield::new(grid.clone(), interpolation);
                for iy in 0..grid.ny() - 1 {
                    for ix in 0..grid.nx() - 1 {
                        let bound = field.cell_slope_bound(ix, iy);
                        if !field.cell_is_known(ix, iy) {
                            proptest::prop_assert_eq!(bound, f64::INFINITY);
                            continue;
                        }
                        let mut uv: Vec<(f64, f64)> = (0..60)
                            .map(|_| (rng.random_range(0.0..=1.0), rng.random_range(0.0..=1.0)))
                            .collect();
                        uv.extend([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.0), (0.0, 0.5)]);
                        for (u, v) in uv {
                            let d = field.eval(ix, iy, u, v).slope().to_degrees();
                        let g = field.eval(ix, iy, u, v).gradient.norm();
                        proptest::prop_assert!(g <= f64::from(field.gradient_bound(ix, iy)));
                            proptest::prop_assert!(d <= bound, "{:?} cell ({}, {}) at ({}, {}): slope {} > bound {}", interpolation, ix, iy, u, v, d, bound);
                        }
                    }
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

        /// The cell's height bound is at least the evaluated height at every point of the cell
        /// (random interior points, corners, edges, and points that rounding puts within an
        /// ulp of them), and no more than the f32 rounding above the largest of the patch's
        /// Bernstein coefficients (which the evaluated heights approach).
        #[test]
        fn cell_height_bound_bounds_every_point_brute_force(
            seed in proptest::prelude::any::<u64>(),
            offset in proptest::prop_oneof![proptest::strategy::Just(0.0), -3000.0..3000.0f64],
        ) {
            use rand::{RngExt, SeedableRng};
            let grid = slope_test_grid(seed, offset, true);
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0xb0b);
            for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
                let field = Heightfield::new(grid.clone(), interpolation);
                for iy in 0..grid.ny() - 1 {
                    for ix in 0..grid.nx() - 1 {
                        let bound = field.cell_height_bound(ix, iy);
                        if !field.cell_is_known(ix, iy) {
                            proptest::prop_assert_eq!(bound, f64::INFINITY);
                            continue;
                        }
                        let mut uv: Vec<(f64, f64)> = (0..200)
                            .map(|_| (rng.random_range(0.0..=1.0), rng.random_range(0.0..=1.0)))
                            .collect();
                        for a in [0.0, 1e-300, 0.5, 1.0f64.next_down(), 1.0] {
                            for b in [0.0, 0.25, 1.0f64.next_down(), 1.0] {
                                uv.extend([(a, b), (b, a)]);
                            }
                        }
                        let mut top = f64::NEG_INFINITY;
                        for (u, v) in uv {
                            let h = field.eval_height(ix, iy, u, v);
                            top = top.max(h);
                            proptest::prop_assert!(h <= bound, "{:?} cell ({}, {}) at ({}, {}): height {} > bound {}", interpolation, ix, iy, u, v, h, bound);
                        }
                        let net = match interpolation {
                            Interpolation::Bicubic => field.bernstein_net(ix, iy).concat(),
                            Interpolation::Bilinear => {
                                let nx = grid.nx();
                                let k = iy * nx + ix;
                                [k, k + 1, k + nx, k + nx + 1].map(|k| grid.heights()[k]).to_vec()
                            }
                        };
                        let lo = net.iter().copied().fold(f64::INFINITY, f64::min);
                        let hi = net.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        // The net's top, rounded up to an f32 (a relative 2^-24), with the
                        // rounding margin.
                        let slack = 1.2e-7 * hi.abs() + 1e-9 * (1.0 + hi - lo);
                        proptest::prop_assert!(top <= hi + slack && lo <= top);
                        proptest::prop_assert!(bound <= hi + slack, "{:?} cell ({}, {}): bound {} above the net's top {}", interpolation, ix, iy, bound, hi);
                    }
                }
            }
        }
    }

    /// On a plane both interpolants are the plane, and the bound is its slope (to 1e-6
    /// degrees), so the fast answer is the usual one.
    #[test]
    fn cell_slope_bound_is_tight_on_a_plane() {
        let t = 10f64.to_radians().tan();
        let (nx, ny, r, o) = (9, 7, 0.3, [2.0, -1.0]);
        let h = (0..nx * ny)
            .map(|k| {
                let (x, y) = (o[0] + (k % nx) as f64 * r, o[1] + (k / nx) as f64 * r);
                700.0 + t * (0.6 * x + 0.8 * y)
            })
            .collect();
        let grid = ElevationGrid::from_heights(h, nx, ny, r, o).unwrap();
        for interpolation in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let field = Heightfield::new(grid.clone(), interpolation);
            for iy in 0..6 {
                for ix in 0..8 {
                    let bound = field.cell_slope_bound(ix, iy);
                    assert!(
                        (10.0 - 1e-9..=10.0 + 1e-6).contains(&bound),
                        "{interpolation:?}: {bound}"
                    );
                }
            }
            let p = Point2::new(3.1, 0.2);
            assert_eq!(field.slope_within(p, &SlopeLimit::new(10.001)), Some(true));
            assert_eq!(field.slope_within(p, &SlopeLimit::new(9.999)), Some(false));
            assert_eq!(
                field.slope_within(Point2::new(-5.0, 0.0), &SlopeLimit::new(45.0)),
                None
            );
        }
    }

    /// Threads building the tiles concurrently, and a clone taken half-way, give the same
    /// answers as evaluating the slope.
    #[test]
    fn slope_bounds_built_concurrently_and_cloned_agree() {
        use rand::{RngExt, SeedableRng};
        let grid = slope_test_grid(7, 250.0, true);
        let grid = ElevationGrid::from_heights(
            (0..97 * 83)
                .map(|k| grid.heights()[k % grid.heights().len()])
                .collect(),
            97,
            83,
            0.2,
            [0.0, 0.0],
        )
        .unwrap();
        let field = Heightfield::new(grid, Interpolation::Bicubic);
        let limit = SlopeLimit::new(30.0);
        let b = field.bounds();
        let check = |f: &Heightfield, seed: u64| {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
            for _ in 0..20_000 {
                let p = Point2::new(
                    rng.random_range(b.min_x..b.max_x),
                    rng.random_range(b.min_y..b.max_y),
                );
                let exact = f.sample(p).map(|s| s.slope().to_degrees() <= 30.0);
                assert_eq!(f.slope_within(p, &limit), exact, "at {p:?}");
            }
        };
        check(&field, 1);
        let copy = field.clone();
        std::thread::scope(|s| {
            for t in 0..4 {
                let (field, copy) = (&field, &copy);
                s.spawn(move || {
                    check(field, 10 + t);
                    check(copy, 20 + t);
                });
            }
        });
    }
}
