//! Uniform elevation grids: heights at the nodes of a regular lattice.
//!
//! Node `(ix, iy)` sits at `(origin.x + ix * resolution, origin.y + iy * resolution)`; heights are
//! stored row-major with rows along y (`heights[iy * nx + ix]`), which is the `(ny, nx)` layout a
//! numpy user expects from `heights[iy, ix]`. A node whose height is unknown stores `NaN`; use
//! [`ElevationGrid::height_at_node`] to get an `Option` instead of testing for `NaN`.

use crate::{PointCloud, TerrainError};

/// Default memory guard: at most this many grid nodes (1.2 GB of `f64` heights; about 6.8 GB
/// to plan on at [`crate::PLANNING_BYTES_PER_NODE`]). A 1 km x 1 km area at 0.1 m, 10,001² nodes,
/// fits.
pub const DEFAULT_MAX_CELLS: u64 = 150_000_000;

/// How the points that fall on one grid node are combined into that node's height.
///
/// `Max`, `Mean` and `Min` stream: a node keeps one running value. The robust ones, `Median`
/// and `Percentile`, keep every point's height until the grid is finished (16 bytes per point)
/// and are not moved by a few wild points in a node: a node of 5 points keeps its median
/// whatever 2 of them say.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Aggregation {
    /// The highest point (the paper's choice: the robot rests on the top surface).
    #[default]
    Max,
    /// The mean of the points.
    Mean,
    /// The lowest point.
    Min,
    /// The median of the points (the mean of the two middle ones for an even count).
    Median,
    /// A percentile in `0..=100` of the points, interpolated linearly between the sorted
    /// heights as numpy's default `percentile` does (0 is `Min`, 50 `Median`, 100 `Max`).
    Percentile(f64),
}

const AGGREGATION_FORMS: &str =
    "one of \"max\", \"mean\", \"min\", \"median\" or \"percentile:P\" (P in 0..100)";

impl Aggregation {
    /// True for the aggregations that keep every point's height (`Median`, `Percentile`).
    pub fn is_robust(&self) -> bool {
        matches!(self, Aggregation::Median | Aggregation::Percentile(_))
    }

    /// Checks a percentile's range.
    pub fn check(&self) -> Result<(), TerrainError> {
        if let Aggregation::Percentile(p) = *self
            && !(0.0..=100.0).contains(&p)
        {
            return Err(TerrainError::invalid(
                "aggregation percentile",
                p,
                "a percentile in 0..100",
            ));
        }
        Ok(())
    }

    /// The fraction `q` in `0..=1` at which a robust aggregation reads the sorted heights.
    fn quantile(&self) -> f64 {
        match *self {
            Aggregation::Percentile(p) => p / 100.0,
            _ => 0.5,
        }
    }
}

/// The `q`-quantile (`0..=1`) of sorted values, linear between order statistics.
pub(crate) fn quantile_of_sorted(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    let t = pos - lo as f64;
    if t == 0.0 {
        sorted[lo]
    } else {
        sorted[lo] + t * (sorted[hi] - sorted[lo])
    }
}

impl std::str::FromStr for Aggregation {
    type Err = TerrainError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim().to_ascii_lowercase();
        let bad = || TerrainError::invalid("aggregation", format!("{s:?}"), AGGREGATION_FORMS);
        match t.as_str() {
            "max" => Ok(Aggregation::Max),
            "mean" => Ok(Aggregation::Mean),
            "min" => Ok(Aggregation::Min),
            "median" => Ok(Aggregation::Median),
            _ => {
                let p: f64 = t
                    .strip_prefix("percentile:")
                    .ok_or_else(bad)?
                    .trim()
                    .parse()
                    .map_err(|_| bad())?;
                if !(0.0..=100.0).contains(&p) {
                    return Err(bad());
                }
                Ok(Aggregation::Percentile(p))
            }
        }
    }
}

impl std::fmt::Display for Aggregation {
    /// The [`FromStr`](std::str::FromStr) form.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Aggregation::Max => write!(f, "max"),
            Aggregation::Mean => write!(f, "mean"),
            Aggregation::Min => write!(f, "min"),
            Aggregation::Median => write!(f, "median"),
            Aggregation::Percentile(p) => write!(f, "percentile:{p}"),
        }
    }
}

/// Axis-aligned rectangle covered by a grid's nodes, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Smallest x.
    pub min_x: f64,
    /// Largest x.
    pub max_x: f64,
    /// Smallest y.
    pub min_y: f64,
    /// Largest y.
    pub max_y: f64,
}

impl Bounds {
    /// True when `(x, y)` lies inside or on the border (with a tolerance of a millionth of the
    /// larger side, to absorb rounding of coordinates computed from node indices).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let tol = 1e-9 * (self.width().max(self.height())).max(1.0);
        x >= self.min_x - tol
            && x <= self.max_x + tol
            && y >= self.min_y - tol
            && y <= self.max_y + tol
    }

    /// Extent along x.
    pub fn width(&self) -> f64 {
        self.max_x - self.min_x
    }

    /// Extent along y.
    pub fn height(&self) -> f64 {
        self.max_y - self.min_y
    }

    /// Area in square metres.
    pub fn area(&self) -> f64 {
        self.width() * self.height()
    }
}

/// A uniform elevation grid (a DEM); unknown nodes hold `NaN`.
#[derive(Debug, Clone, PartialEq)]
pub struct ElevationGrid {
    nx: usize,
    ny: usize,
    resolution: f64,
    origin: [f64; 2],
    heights: Vec<f64>,
}

pub(crate) fn check_resolution(resolution: f64) -> Result<(), TerrainError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(TerrainError::invalid(
            "resolution",
            resolution,
            "a finite number of metres > 0",
        ));
    }
    Ok(())
}

/// Largest height magnitude a grid accepts, metres: far beyond any terrain, and small enough
/// that differences and products of heights in the interpolants cannot overflow.
pub const MAX_ABS_HEIGHT: f64 = 1e9;

fn check_heights(heights: &[f64], nx: usize) -> Result<(), TerrainError> {
    if let Some(i) = heights
        .iter()
        .position(|h| !h.is_nan() && !(h.abs() <= MAX_ABS_HEIGHT))
    {
        return Err(TerrainError::invalid(
            "heights",
            format!("{} at row {}, column {}", heights[i], i / nx, i % nx),
            format!(
                "finite heights of at most {MAX_ABS_HEIGHT:e} m in magnitude (NaN marks an unknown cell)"
            ),
        ));
    }
    Ok(())
}

pub(crate) fn check_size(nx: u64, ny: u64, limit: u64) -> Result<(), TerrainError> {
    let cells = nx as u128 * ny as u128;
    if cells > limit as u128 {
        return Err(TerrainError::GridTooLarge {
            nx: nx as f64,
            ny: ny as f64,
            limit,
        });
    }
    Ok(())
}

/// Bins points one at a time onto a grid fixed in advance by the box `lo`..`hi`, so that a
/// reader can stream a file through it chunk by chunk: memory is the grid's, not the file's.
///
/// Node `(0, 0)` sits at `lo`; each point goes to its nearest node (clamped into the grid), and
/// the points of one node are combined by the aggregation. [`ElevationGrid::from_points`] is
/// this with the box of the cloud.
#[derive(Debug, Clone)]
pub struct Binner {
    nx: usize,
    ny: usize,
    lo: [f64; 2],
    resolution: f64,
    aggregation: Aggregation,
    acc: Vec<f64>,
    counts: Vec<u32>,
    /// Robust aggregations: every point as (node, height).
    entries: Vec<(usize, f64)>,
}

/// `v.round() as usize` (half away from zero, negative and NaN to 0, saturating), without the
/// call to libm's `round` that x86-64 without SSE4.1 makes: the truncating cast is one
/// instruction, and for `0 <= v < 2^53` the fraction `v - trunc(v)` is exact.
#[inline]
fn round_index(v: f64) -> usize {
    let i = v as usize;
    // Without a branch: for scattered points the rounding direction is a coin toss, and a
    // mispredicted branch costs more than the add.
    i.saturating_add(usize::from(v - i as f64 >= 0.5))
}

impl Binner {
    /// A binner for the box `lo`..`hi` at `resolution`. Refuses, before allocating, a grid of
    /// more than `max_cells` nodes, and a box narrower than one resolution step in x or y.
    pub fn new(
        lo: [f64; 2],
        hi: [f64; 2],
        resolution: f64,
        aggregation: Aggregation,
        max_cells: u64,
    ) -> Result<Self, TerrainError> {
        check_resolution(resolution)?;
        aggregation.check()?;
        let (nx, ny) = Self::shape_for(lo, hi, resolution, max_cells)?;
        Ok(Binner {
            nx,
            ny,
            lo,
            resolution,
            aggregation,
            acc: if aggregation.is_robust() {
                Vec::new()
            } else {
                vec![f64::NAN; nx * ny]
            },
            counts: if aggregation == Aggregation::Mean {
                vec![0; nx * ny]
            } else {
                Vec::new()
            },
            entries: Vec::new(),
        })
    }

    /// `(nx, ny)` of the grid [`Binner::new`] makes for the box `lo`..`hi`, with its errors (a
    /// grid of more than `max_cells` nodes, a box narrower than one step), without allocating.
    /// `resolution` must already be checked.
    pub(crate) fn shape_for(
        lo: [f64; 2],
        hi: [f64; 2],
        resolution: f64,
        max_cells: u64,
    ) -> Result<(usize, usize), TerrainError> {
        let span_x = ((hi[0] - lo[0]) / resolution).round();
        let span_y = ((hi[1] - lo[1]) / resolution).round();
        if !(span_x.is_finite() && span_y.is_finite()) || span_x > 1e15 || span_y > 1e15 {
            return Err(TerrainError::GridTooLarge {
                nx: span_x + 1.0,
                ny: span_y + 1.0,
                limit: max_cells,
            });
        }
        let (nx, ny) = (span_x.max(0.0) as u64 + 1, span_y.max(0.0) as u64 + 1);
        check_size(nx, ny, max_cells)?;
        if nx < 2 || ny < 2 {
            return Err(TerrainError::NotEnoughPoints {
                message: format!(
                    "span {:.6} m in x and {:.6} m in y, which is {nx} x {ny} node(s) at resolution {resolution} m; \
                     a terrain needs an extent of at least one resolution step in both x and y",
                    hi[0] - lo[0],
                    hi[1] - lo[1]
                ),
            });
        }
        Ok((nx as usize, ny as usize))
    }

    /// The first `nx` x `ny` nodes of this grid (`nx <= self.nx`, `ny <= self.ny`): what a
    /// binner of that shape at the same `lo` would hold, provided no point added so far fell
    /// outside it. A reader that bins into a box taken from a file's header, before it knows
    /// the points' own box, keeps its work this way when the two boxes share `lo`.
    pub(crate) fn crop(self, nx: usize, ny: usize) -> Binner {
        assert!(
            nx <= self.nx && ny <= self.ny,
            "a crop never grows the grid"
        );
        let old_nx = self.nx;
        let rows = |v: Vec<f64>| -> Vec<f64> {
            if v.is_empty() {
                return v;
            }
            v.chunks_exact(old_nx)
                .take(ny)
                .flat_map(|row| &row[..nx])
                .copied()
                .collect()
        };
        let counts = if self.counts.is_empty() {
            Vec::new()
        } else {
            self.counts
                .chunks_exact(old_nx)
                .take(ny)
                .flat_map(|row| &row[..nx])
                .copied()
                .collect()
        };
        let entries = self
            .entries
            .into_iter()
            .map(|(k, z)| {
                let (ix, iy) = (k % old_nx, k / old_nx);
                debug_assert!(ix < nx && iy < ny, "a point outside the crop");
                (iy * nx + ix, z)
            })
            .collect();
        Binner {
            nx,
            ny,
            lo: self.lo,
            resolution: self.resolution,
            aggregation: self.aggregation,
            acc: rows(self.acc),
            counts,
            entries,
        }
    }

    /// Adds one point (a finite one: callers drop non-finite points first).
    #[inline]
    pub fn add(&mut self, p: [f64; 3]) {
        let k = self.cell(&p);
        self.update(k, p[2]);
    }

    /// Adds points in order, with the same result as one [`Binner::add`] per point, bit for
    /// bit. The cells of a block of points are computed first and updated in a tight,
    /// branch-free loop after, so the cache misses of scattered cells overlap instead of
    /// waiting one by one behind the index arithmetic (see `benches/las_read.rs`).
    pub fn add_all(&mut self, points: &[[f64; 3]]) {
        const BLOCK: usize = 512;
        let mut cells = [0usize; BLOCK];
        for block in points.chunks(BLOCK) {
            let cells = &mut cells[..block.len()];
            for (c, p) in cells.iter_mut().zip(block) {
                *c = self.cell(p);
            }
            match self.aggregation {
                Aggregation::Max => {
                    for (&k, p) in cells.iter().zip(block) {
                        let a = &mut self.acc[k];
                        *a = p[2].max(*a);
                    }
                }
                Aggregation::Min => {
                    for (&k, p) in cells.iter().zip(block) {
                        let a = &mut self.acc[k];
                        *a = p[2].min(*a);
                    }
                }
                Aggregation::Mean | Aggregation::Median | Aggregation::Percentile(_) => {
                    for (&k, p) in cells.iter().zip(block) {
                        self.update(k, p[2]);
                    }
                }
            }
        }
    }

    /// The index of the node nearest to `p` (clamped to the grid).
    #[inline]
    fn cell(&self, p: &[f64; 3]) -> usize {
        let ix = round_index((p[0] - self.lo[0]) / self.resolution).min(self.nx - 1);
        let iy = round_index((p[1] - self.lo[1]) / self.resolution).min(self.ny - 1);
        iy * self.nx + ix
    }

    #[inline]
    fn update(&mut self, k: usize, z: f64) {
        if self.aggregation.is_robust() {
            self.entries.push((k, z));
            return;
        }
        let a = &mut self.acc[k];
        // `max` / `min` return the other value when one is NaN (an empty node), without a
        // branch on the node's value that the processor would mispredict on every new node.
        match self.aggregation {
            Aggregation::Max => *a = z.max(*a),
            Aggregation::Min => *a = z.min(*a),
            Aggregation::Mean => {
                *a = if a.is_nan() { z } else { *a + z };
                self.counts[k] += 1;
            }
            Aggregation::Median | Aggregation::Percentile(_) => unreachable!("stored above"),
        }
    }

    /// `(nx, ny)` of the grid being filled.
    pub fn shape(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// The grid: nodes that received no point are unknown. Errors when every node is unknown
    /// or a height exceeds [`MAX_ABS_HEIGHT`].
    pub fn finish(self) -> Result<ElevationGrid, TerrainError> {
        let Binner {
            nx,
            ny,
            lo,
            resolution,
            mut acc,
            counts,
            aggregation,
            mut entries,
        } = self;
        if aggregation.is_robust() {
            acc = vec![f64::NAN; nx * ny];
            entries.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let q = aggregation.quantile();
            let mut zs = Vec::new();
            for group in entries.chunk_by(|a, b| a.0 == b.0) {
                zs.clear();
                zs.extend(group.iter().map(|e| e.1));
                acc[group[0].0] = quantile_of_sorted(&zs, q);
            }
        }
        if aggregation == Aggregation::Mean {
            for (a, &c) in acc.iter_mut().zip(&counts) {
                if c > 0 {
                    *a /= c as f64;
                }
            }
        }
        check_heights(&acc, nx)?;
        if acc.iter().all(|h| h.is_nan()) {
            return Err(TerrainError::AllUnknown { nx, ny });
        }
        Ok(ElevationGrid {
            nx,
            ny,
            resolution,
            origin: lo,
            heights: acc,
        })
    }
}

impl ElevationGrid {
    /// Builds a grid from a ready row-major `(ny, nx)` height array (DEM-style).
    ///
    /// `origin` is the position of node `(0, 0)`. `NaN` marks an unknown node; infinite heights
    /// are rejected. The grid needs at least 2 × 2 nodes and at least one known node.
    pub fn from_heights(
        heights: Vec<f64>,
        nx: usize,
        ny: usize,
        resolution: f64,
        origin: [f64; 2],
    ) -> Result<Self, TerrainError> {
        check_resolution(resolution)?;
        if !(origin[0].is_finite() && origin[1].is_finite()) {
            return Err(TerrainError::invalid(
                "origin",
                format!("({}, {})", origin[0], origin[1]),
                "finite coordinates",
            ));
        }
        if heights.len() != nx * ny {
            return Err(TerrainError::InvalidShape {
                name: "heights",
                got: format!("{} values", heights.len()),
                expected: format!("{ny} rows x {nx} columns = {} values", nx * ny),
            });
        }
        if nx < 2 || ny < 2 {
            return Err(TerrainError::InvalidShape {
                name: "heights",
                got: format!("{ny} x {nx}"),
                expected: "at least 2 x 2 nodes (rows x columns) to interpolate between".into(),
            });
        }
        check_heights(&heights, nx)?;
        if heights.iter().all(|h| h.is_nan()) {
            return Err(TerrainError::AllUnknown { nx, ny });
        }
        Ok(ElevationGrid {
            nx,
            ny,
            resolution,
            origin,
            heights,
        })
    }

    /// Bins points onto a grid of the given resolution covering their x-y bounding box.
    ///
    /// Node `(0, 0)` sits at the smallest x and y of the cloud; each point goes to its nearest
    /// node, and the points of one node are combined by `aggregation`. Nodes that receive no
    /// point are unknown (`NaN`), never 0. Refuses, before allocating, a grid of more than
    /// `max_cells` nodes.
    pub fn from_points(
        cloud: &PointCloud,
        resolution: f64,
        aggregation: Aggregation,
        max_cells: u64,
    ) -> Result<Self, TerrainError> {
        check_resolution(resolution)?;
        let Some((lo, hi)) = cloud.bounds() else {
            let dropped = cloud.dropped_non_finite();
            return Err(TerrainError::NotEnoughPoints {
                message: if dropped > 0 {
                    format!(
                        "the cloud has no finite point ({dropped} dropped for NaN or infinite coordinates)"
                    )
                } else {
                    "the cloud is empty".into()
                },
            });
        };
        let mut binner = Binner::new(
            [lo[0], lo[1]],
            [hi[0], hi[1]],
            resolution,
            aggregation,
            max_cells,
        )
        .map_err(|e| match e {
            TerrainError::NotEnoughPoints { message } => TerrainError::NotEnoughPoints {
                message: format!("{} point(s) {message}", cloud.len()),
            },
            other => other,
        })?;
        binner.add_all(cloud.points());
        binner.finish()
    }

    /// Columns (nodes along x).
    #[inline]
    pub fn nx(&self) -> usize {
        self.nx
    }

    /// Rows (nodes along y).
    #[inline]
    pub fn ny(&self) -> usize {
        self.ny
    }

    /// `(rows, columns)` = `(ny, nx)`, numpy's shape of [`ElevationGrid::heights`].
    pub fn shape(&self) -> (usize, usize) {
        (self.ny, self.nx)
    }

    /// Node spacing in metres.
    #[inline]
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Position of node `(0, 0)`.
    #[inline]
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// Row-major heights, `NaN` where unknown.
    #[inline]
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// Mutable row-major heights, for processing steps inside the crate.
    pub(crate) fn heights_mut(&mut self) -> &mut [f64] {
        &mut self.heights
    }

    /// Consumes the grid, returning its row-major heights.
    pub fn into_heights(self) -> Vec<f64> {
        self.heights
    }

    /// The rectangle spanned by the nodes.
    pub fn bounds(&self) -> Bounds {
        Bounds {
            min_x: self.origin[0],
            max_x: self.origin[0] + (self.nx - 1) as f64 * self.resolution,
            min_y: self.origin[1],
            max_y: self.origin[1] + (self.ny - 1) as f64 * self.resolution,
        }
    }

    /// Row-major index of node `(ix, iy)`.
    #[inline]
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        iy * self.nx + ix
    }

    /// Height of node `(ix, iy)`, or `None` when unknown or out of range.
    #[inline]
    pub fn height_at_node(&self, ix: usize, iy: usize) -> Option<f64> {
        if ix >= self.nx || iy >= self.ny {
            return None;
        }
        let h = self.heights[iy * self.nx + ix];
        (!h.is_nan()).then_some(h)
    }

    /// True when node `(ix, iy)` exists and its height is known.
    #[inline]
    pub fn is_known(&self, ix: usize, iy: usize) -> bool {
        self.height_at_node(ix, iy).is_some()
    }

    /// Position `[x, y]` of node `(ix, iy)`.
    #[inline]
    pub fn node_position(&self, ix: usize, iy: usize) -> [f64; 2] {
        [
            self.origin[0] + ix as f64 * self.resolution,
            self.origin[1] + iy as f64 * self.resolution,
        ]
    }

    /// The node nearest to `(x, y)`, clamped into the grid.
    pub fn nearest_node(&self, x: f64, y: f64) -> (usize, usize) {
        let fx = ((x - self.origin[0]) / self.resolution)
            .round()
            .clamp(0.0, (self.nx - 1) as f64);
        let fy = ((y - self.origin[1]) / self.resolution)
            .round()
            .clamp(0.0, (self.ny - 1) as f64);
        (fx as usize, fy as usize)
    }

    /// Number of nodes with a known height.
    pub fn known_count(&self) -> usize {
        self.heights.iter().filter(|h| !h.is_nan()).count()
    }

    /// Smallest and largest known height.
    pub fn height_range(&self) -> (f64, f64) {
        self.heights
            .iter()
            .filter(|h| !h.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| {
                (lo.min(h), hi.max(h))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_index_is_round_then_saturating_cast() {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            1.5,
            2.5,
            0.49999999999999994,
            0.5000000000000001,
            -0.4,
            -0.5,
            -0.6,
            -1e300,
            4503599627370495.5,
            4503599627370496.0,
            9007199254740993.0,
            1.8446744073709552e19,
            1e30,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            f64::MIN_POSITIVE,
        ];
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            values.push((x >> 11) as f64 / (1u64 << 40) as f64 * 1000.0 - 1.0);
            values.push(((x >> 40) as f64) + 0.5);
        }
        for v in values {
            assert_eq!(round_index(v), v.round() as usize, "{v:e}");
        }
    }

    #[test]
    fn add_all_bins_exactly_as_one_add_per_point() {
        let mut next = crate::test_rng::unit(12345);
        let pts: Vec<[f64; 3]> = (0..5000)
            .map(|_| [next() * 37.0, next() * 23.0, next() * 4.0 - 2.0])
            .collect();
        for aggregation in [Aggregation::Max, Aggregation::Min, Aggregation::Mean] {
            let mut one = Binner::new([0.0, 0.0], [37.0, 23.0], 0.7, aggregation, 1 << 20).unwrap();
            let mut all = Binner::new([0.0, 0.0], [37.0, 23.0], 0.7, aggregation, 1 << 20).unwrap();
            for p in &pts {
                one.add(*p);
            }
            // Blocks of uneven sizes, across the internal block boundary.
            for part in pts.chunks(1234) {
                all.add_all(part);
            }
            let (a, b) = (one.finish().unwrap(), all.finish().unwrap());
            assert_eq!(a.heights().len(), b.heights().len());
            for (u, v) in a.heights().iter().zip(b.heights()) {
                assert!(u.to_bits() == v.to_bits(), "{aggregation:?}: {u} vs {v}");
            }
        }
    }

    #[test]
    fn a_crop_of_a_larger_grid_at_the_same_corner_is_the_smaller_grid() {
        let mut next = crate::test_rng::unit(777);
        // Points inside [0, 37] x [0, 23], with the box's corners among them, and repeated
        // nodes so that the robust aggregations see several heights per node.
        let mut pts: Vec<[f64; 3]> = (0..6000)
            .map(|_| [next() * 37.0, next() * 23.0, next() * 4.0 - 2.0])
            .collect();
        pts.extend([[0.0, 0.0, 1.0], [37.0, 23.0, -1.0]]);
        let lo = [0.0, 0.0];
        for aggregation in [
            Aggregation::Max,
            Aggregation::Min,
            Aggregation::Mean,
            Aggregation::Median,
            Aggregation::Percentile(90.0),
        ] {
            let mut want = Binner::new(lo, [37.0, 23.0], 0.7, aggregation, 1 << 20).unwrap();
            want.add_all(&pts);
            // A box larger by 5 m in x and 0.3 m in y (the header of a file whose writer rounded
            // its maximum up): the points fall on the same nodes, none beyond the crop.
            let mut big = Binner::new(lo, [42.0, 23.3], 0.7, aggregation, 1 << 20).unwrap();
            big.add_all(&pts);
            let (nx, ny) = want.shape();
            assert!(big.shape().0 > nx && big.shape().1 >= ny);
            let (a, b) = (want.finish().unwrap(), big.crop(nx, ny).finish().unwrap());
            assert_eq!((a.nx(), a.ny(), a.origin()), (b.nx(), b.ny(), b.origin()));
            for (u, v) in a.heights().iter().zip(b.heights()) {
                assert!(u.to_bits() == v.to_bits(), "{aggregation:?}: {u} vs {v}");
            }
        }
        assert_eq!(
            Binner::shape_for(lo, [37.0, 23.0], 0.7, 1 << 20).unwrap(),
            (54, 34)
        );
    }

    #[test]
    fn binning_keeps_max_and_marks_empty_nodes_unknown() {
        let cloud = PointCloud::from_points([
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 3.0],
            [1.0, 1.0, 2.0],
            [0.02, 0.96, f64::NAN],
        ]);
        assert_eq!(cloud.dropped_non_finite(), 1);
        let g =
            ElevationGrid::from_points(&cloud, 0.5, Aggregation::Max, DEFAULT_MAX_CELLS).unwrap();
        assert_eq!((g.nx(), g.ny()), (3, 3));
        assert_eq!(g.height_at_node(0, 0), Some(3.0));
        assert_eq!(g.height_at_node(2, 2), Some(2.0));
        assert_eq!(g.height_at_node(1, 1), None);
        assert!(g.heights()[g.index(1, 1)].is_nan());
        let g =
            ElevationGrid::from_points(&cloud, 0.5, Aggregation::Mean, DEFAULT_MAX_CELLS).unwrap();
        assert_eq!(g.height_at_node(0, 0), Some(2.0));
        let g =
            ElevationGrid::from_points(&cloud, 0.5, Aggregation::Min, DEFAULT_MAX_CELLS).unwrap();
        assert_eq!(g.height_at_node(0, 0), Some(1.0));
    }

    #[test]
    fn robust_aggregations_ignore_a_few_wild_points() {
        let mut pts = Vec::new();
        for (ix, iy) in [(0, 0), (1, 1)] {
            for z in [1.0, 2.0, 3.0, 4.0] {
                pts.push([ix as f64, iy as f64, z]);
            }
        }
        pts.push([0.0, 0.0, 1e8]); // node (0, 0): 1, 2, 3, 4, 1e8
        pts.push([1.0, 1.0, -1e8]); // node (1, 1): -1e8, 1, 2, 3, 4
        let cloud = PointCloud::from_points(pts);
        let g = |a| ElevationGrid::from_points(&cloud, 1.0, a, DEFAULT_MAX_CELLS).unwrap();
        let m = g(Aggregation::Median);
        assert_eq!(m.height_at_node(0, 0), Some(3.0));
        assert_eq!(m.height_at_node(1, 1), Some(2.0));
        assert_eq!(m.height_at_node(1, 0), None);
        let p = g(Aggregation::Percentile(25.0));
        assert_eq!(p.height_at_node(0, 0), Some(2.0));
        assert_eq!(p.height_at_node(1, 1), Some(1.0));
        let p = g(Aggregation::Percentile(62.5)); // position 2.5 of 0..4: between 3 and 4
        assert_eq!(p.height_at_node(0, 0), Some(3.5));
        let bits = |g: ElevationGrid| g.heights().iter().map(|h| h.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(g(Aggregation::Percentile(100.0))),
            bits(g(Aggregation::Max))
        );
        assert_eq!(
            bits(g(Aggregation::Percentile(0.0))),
            bits(g(Aggregation::Min))
        );
        // Even count: the mean of the two middle heights.
        let even = PointCloud::from_points([[0.0, 0.0, 1.0], [0.0, 0.0, 4.0], [1.0, 1.0, 0.0]]);
        let e =
            ElevationGrid::from_points(&even, 1.0, Aggregation::Median, DEFAULT_MAX_CELLS).unwrap();
        assert_eq!(e.height_at_node(0, 0), Some(2.5));
        for bad in [-1.0, 100.5, f64::NAN] {
            assert!(matches!(
                ElevationGrid::from_points(
                    &cloud,
                    1.0,
                    Aggregation::Percentile(bad),
                    DEFAULT_MAX_CELLS
                ),
                Err(TerrainError::InvalidParameter { .. })
            ));
        }
        for (text, a) in [
            ("median", Aggregation::Median),
            ("percentile:90", Aggregation::Percentile(90.0)),
            ("max", Aggregation::Max),
        ] {
            assert_eq!(text.parse::<Aggregation>().unwrap(), a);
            assert_eq!(a.to_string(), text);
        }
        for bad in ["percentile", "percentile:x", "percentile:101", "p50", ""] {
            assert!(bad.parse::<Aggregation>().is_err(), "{bad}");
        }
    }

    #[test]
    fn the_default_guard_admits_a_square_kilometre_at_a_decimetre() {
        // Nodes at both ends: 10,001 a side.
        assert!(check_size(10_001, 10_001, DEFAULT_MAX_CELLS).is_ok());
        let err = check_size(12_248, 12_248, DEFAULT_MAX_CELLS).unwrap_err();
        let msg = err.to_string();
        // 12,248² = 150,013,504 nodes: their heights and what planning on them takes.
        let planning = 150_013_504 * crate::PLANNING_BYTES_PER_NODE;
        assert!(msg.contains("limit of 150000000 cells"), "{msg}");
        assert!(msg.contains("1200108032 bytes"), "{msg}");
        assert!(msg.contains(&format!("{planning} bytes")), "{msg}");
    }

    #[test]
    fn refuses_huge_grids_before_allocating() {
        let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1e6, 1e6, 0.0]]);
        let err = ElevationGrid::from_points(&cloud, 0.01, Aggregation::Max, DEFAULT_MAX_CELLS)
            .unwrap_err();
        assert!(matches!(err, TerrainError::GridTooLarge { .. }), "{err}");
    }

    #[test]
    fn rejects_degenerate_inputs() {
        assert!(matches!(
            ElevationGrid::from_points(
                &PointCloud::default(),
                0.1,
                Aggregation::Max,
                DEFAULT_MAX_CELLS
            ),
            Err(TerrainError::NotEnoughPoints { .. })
        ));
        let line = PointCloud::from_points((0..10).map(|i| [i as f64, 0.0, 0.0]));
        assert!(matches!(
            ElevationGrid::from_points(&line, 0.1, Aggregation::Max, DEFAULT_MAX_CELLS),
            Err(TerrainError::NotEnoughPoints { .. })
        ));
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                ElevationGrid::from_heights(vec![0.0; 4], 2, 2, r, [0.0, 0.0]),
                Err(TerrainError::InvalidParameter {
                    name: "resolution",
                    ..
                })
            ));
        }
        assert!(matches!(
            ElevationGrid::from_heights(vec![0.0; 3], 3, 1, 1.0, [0.0, 0.0]),
            Err(TerrainError::InvalidShape { .. })
        ));
        assert_eq!(
            ElevationGrid::from_heights(vec![f64::NAN; 4], 2, 2, 1.0, [0.0, 0.0]),
            Err(TerrainError::AllUnknown { nx: 2, ny: 2 })
        );
    }
}
