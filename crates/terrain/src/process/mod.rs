//! Grid processing: hole filling, smoothing, decimation and resampling, and the paper's
//! preprocessing pipeline ([`GridOptions`]).
//!
//! ```
//! use roughplan_terrain::process::GridOptions;
//! use roughplan_terrain::{ElevationGrid, PointCloud};
//!
//! // A tilted plane sampled every 0.1 m, with a 1 m x 1 m gap in the middle.
//! let mut cloud = PointCloud::default();
//! for i in 0..=100 {
//!     for j in 0..=80 {
//!         let (x, y) = (i as f64 * 0.1, j as f64 * 0.1);
//!         if (x - 5.0).abs() >= 0.5 || (y - 4.0).abs() >= 0.5 {
//!             cloud.push([x, y, 0.2 * x]);
//!         }
//!     }
//! }
//! let grid = ElevationGrid::from_points_with(&cloud, &GridOptions::paper()).unwrap();
//! assert!((grid.resolution() - 0.3).abs() < 1e-12); // 0.1 m decimated by 3
//! assert_eq!((grid.nx(), grid.ny()), (34, 27));
//! assert_eq!(grid.known_count(), grid.nx() * grid.ny()); // the gap was filled
//! ```

mod butterworth;
mod density;
mod fill;
mod outliers;
mod smooth;
mod spec;

pub use butterworth::{IirFilter, MAX_BUTTERWORTH_ORDER};
pub use density::{
    AUTO_COVERAGE, AutoResolution, DENSITY_NEIGHBOURS, DENSITY_SAMPLES, Resolution,
    auto_resolution, point_density,
};
pub use fill::HoleFill;
pub use outliers::OutlierRemoval;
pub use smooth::Smoothing;

use crate::grid::{check_resolution, check_size};
use crate::{
    Aggregation, DEFAULT_MAX_CELLS, ElevationGrid, Heightfield, Interpolation, PointCloud,
    TerrainError,
};

/// The steps that turn a point cloud into a planning grid, in order: outlier removal,
/// binning at `resolution` with `aggregation`, hole filling, smoothing, decimation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridOptions {
    /// Binning step (before decimation): metres, or chosen from the point density.
    pub resolution: Resolution,
    /// Statistical outlier removal of the points before binning, if any.
    pub outliers: Option<OutlierRemoval>,
    /// How the points of one node are combined.
    pub aggregation: Aggregation,
    /// Hole filling after binning, if any.
    pub fill: Option<HoleFill>,
    /// Smoothing after hole filling.
    pub smoothing: Smoothing,
    /// Keep every `decimate`-th node (1 = keep all); the final resolution is
    /// `resolution · decimate`.
    pub decimate: usize,
    /// Memory guard: the binned grid may have at most this many nodes.
    pub max_cells: u64,
}

impl Default for GridOptions {
    /// 0.1 m, maximum height per node, no filling, no smoothing, no decimation.
    fn default() -> Self {
        GridOptions {
            resolution: Resolution::Fixed(0.1),
            outliers: None,
            aggregation: Aggregation::Max,
            fill: None,
            smoothing: Smoothing::None,
            decimate: 1,
            max_cells: DEFAULT_MAX_CELLS,
        }
    }
}

impl GridOptions {
    /// The steps after binning, in order: hole filling, smoothing, decimation (for a grid that
    /// was binned elsewhere, e.g. streamed from a LAS file, or read as a DEM).
    pub fn process(&self, mut grid: ElevationGrid) -> Result<ElevationGrid, TerrainError> {
        if self.decimate == 0 {
            return Err(TerrainError::invalid(
                "decimate",
                0,
                "an integer factor >= 1",
            ));
        }
        if let Some(fill) = self.fill {
            grid = grid.fill_holes(fill)?;
        }
        grid = grid.smooth(self.smoothing)?;
        if self.decimate > 1 {
            grid = grid.decimate(self.decimate)?;
        }
        Ok(grid)
    }

    /// The paper's preprocessing: 0.1 m grid of maximum heights, harmonic filling of the
    /// interior holes, Butterworth smoothing (order 3, cutoff 0.8), decimation by 3 (0.3 m).
    ///
    /// Unlike the reference code, which set the nodes outside the data's convex hull to 0,
    /// nodes outside the scanned area stay unknown.
    pub fn paper() -> Self {
        GridOptions {
            fill: Some(HoleFill::Harmonic {
                max_hole_cells: None,
            }),
            smoothing: Smoothing::paper(),
            decimate: 3,
            ..GridOptions::default()
        }
    }

    /// For real clouds, sparse and noisy: statistical outlier removal ([`OutlierRemoval`]'s
    /// defaults), the resolution chosen from the point density ([`Resolution::Auto`]), the
    /// median per node, the bounded fill ([`HoleFill::bounded`]) and the paper's Butterworth
    /// smoothing; no decimation.
    pub fn clean() -> Self {
        GridOptions {
            resolution: Resolution::Auto,
            outliers: Some(OutlierRemoval::default()),
            aggregation: Aggregation::Median,
            fill: Some(HoleFill::bounded()),
            smoothing: Smoothing::paper(),
            decimate: 1,
            max_cells: DEFAULT_MAX_CELLS,
        }
    }

    /// The binning step for `cloud`: the fixed one, or the automatic one (see
    /// [`auto_resolution`]) with what it measured.
    pub fn binning_resolution(
        &self,
        cloud: &PointCloud,
    ) -> Result<(f64, Option<AutoResolution>), TerrainError> {
        match self.resolution {
            Resolution::Fixed(r) => {
                check_resolution(r)?;
                Ok((r, None))
            }
            Resolution::Auto => {
                let auto = auto_resolution(cloud)?;
                Ok((auto.resolution, Some(auto)))
            }
        }
    }
}

/// What building a grid from points decided and found (see
/// [`ElevationGrid::from_points_reported`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BinningReport {
    /// The binning step used, metres (before decimation).
    pub resolution: f64,
    /// With [`Resolution::Auto`]: the density measured and the step chosen.
    pub auto: Option<AutoResolution>,
    /// Points removed as outliers.
    pub outliers_removed: usize,
    /// Points binned.
    pub points_binned: usize,
}

impl ElevationGrid {
    /// Builds a grid from a point cloud through the steps of `options` (see [`GridOptions`]).
    pub fn from_points_with(
        cloud: &PointCloud,
        options: &GridOptions,
    ) -> Result<ElevationGrid, TerrainError> {
        Ok(Self::from_points_reported(cloud, options)?.0)
    }

    /// [`ElevationGrid::from_points_with`], also saying which resolution was used and how many
    /// outliers were removed.
    pub fn from_points_reported(
        cloud: &PointCloud,
        options: &GridOptions,
    ) -> Result<(ElevationGrid, BinningReport), TerrainError> {
        let grid_and_report = Self::bin_reported(cloud, options)?;
        Ok((options.process(grid_and_report.0)?, grid_and_report.1))
    }

    /// The binning steps of `options` only (outlier removal, binning), before
    /// [`GridOptions::process`].
    pub(crate) fn bin_reported(
        cloud: &PointCloud,
        options: &GridOptions,
    ) -> Result<(ElevationGrid, BinningReport), TerrainError> {
        if options.decimate == 0 {
            return Err(TerrainError::invalid(
                "decimate",
                0,
                "an integer factor >= 1",
            ));
        }
        options.aggregation.check()?;
        let filtered;
        let (cloud, outliers_removed) = match &options.outliers {
            Some(sor) => {
                let (kept, removed) = sor.apply(cloud)?;
                filtered = kept;
                (&filtered, removed)
            }
            None => (cloud, 0),
        };
        let (resolution, auto) = options.binning_resolution(cloud)?;
        let grid =
            ElevationGrid::from_points(cloud, resolution, options.aggregation, options.max_cells)?;
        Ok((
            grid,
            BinningReport {
                resolution,
                auto,
                outliers_removed,
                points_binned: cloud.len(),
            },
        ))
    }

    /// Keeps every `factor`-th node along both axes, starting at node 0 (Matlab's
    /// `Z(1:k:end, 1:k:end)`): same origin, resolution × `factor`.
    pub fn decimate(&self, factor: usize) -> Result<ElevationGrid, TerrainError> {
        if factor == 0 {
            return Err(TerrainError::invalid(
                "decimation factor",
                0,
                "an integer >= 1",
            ));
        }
        let (nx, ny) = (self.nx(), self.ny());
        let (mx, my) = ((nx - 1) / factor + 1, (ny - 1) / factor + 1);
        if mx < 2 || my < 2 {
            return Err(TerrainError::invalid(
                "decimation factor",
                factor,
                format!(
                    "at most {} so that the {ny} x {nx} grid keeps at least 2 x 2 nodes",
                    (nx - 1).min(ny - 1)
                ),
            ));
        }
        let h = self.heights();
        let mut out = Vec::with_capacity(mx * my);
        for iy in (0..ny).step_by(factor) {
            out.extend((0..nx).step_by(factor).map(|ix| h[iy * nx + ix]));
        }
        ElevationGrid::from_heights(
            out,
            mx,
            my,
            self.resolution() * factor as f64,
            self.origin(),
        )
    }

    /// Resamples the grid at another `resolution` (coarser or finer) by evaluating the
    /// [`Heightfield`] with `interpolation` at the new nodes. The new grid has the same origin
    /// and as many nodes as fit in the old bounds; a new node where the heightfield has no
    /// height is unknown. Refuses a grid of more than `max_cells` nodes before allocating.
    pub fn resample(
        &self,
        resolution: f64,
        interpolation: Interpolation,
        max_cells: u64,
    ) -> Result<ElevationGrid, TerrainError> {
        check_resolution(resolution)?;
        let b = self.bounds();
        let span_x = (b.width() / resolution + 1e-9).floor();
        let span_y = (b.height() / resolution + 1e-9).floor();
        if !(span_x < 1e15 && span_y < 1e15) {
            return Err(TerrainError::GridTooLarge {
                nx: span_x + 1.0,
                ny: span_y + 1.0,
                limit: max_cells,
            });
        }
        let (mx, my) = (span_x as u64 + 1, span_y as u64 + 1);
        check_size(mx, my, max_cells)?;
        if mx < 2 || my < 2 {
            return Err(TerrainError::invalid(
                "resolution",
                resolution,
                format!(
                    "at most {} m so that the {:.6} m x {:.6} m grid keeps 2 x 2 nodes",
                    b.width().min(b.height()),
                    b.width(),
                    b.height()
                ),
            ));
        }
        let (mx, my) = (mx as usize, my as usize);
        let field = Heightfield::new(self.clone(), interpolation);
        let o = self.origin();
        let mut out = Vec::with_capacity(mx * my);
        for iy in 0..my {
            let y = o[1] + iy as f64 * resolution;
            for ix in 0..mx {
                let x = o[0] + ix as f64 * resolution;
                out.push(
                    field
                        .height(nalgebra::Point2::new(x, y))
                        .unwrap_or(f64::NAN),
                );
            }
        }
        ElevationGrid::from_heights(out, mx, my, resolution, o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane_grid(nx: usize, ny: usize, r: f64) -> ElevationGrid {
        let o = [-2.0, 1.0];
        let h = (0..nx * ny)
            .map(|k| {
                let (x, y) = (o[0] + (k % nx) as f64 * r, o[1] + (k / nx) as f64 * r);
                0.3 * x - 0.8 * y + 1.5
            })
            .collect();
        ElevationGrid::from_heights(h, nx, ny, r, o).unwrap()
    }

    #[test]
    fn decimate_picks_exact_nodes() {
        let (nx, ny) = (11, 8);
        let h: Vec<f64> = (0..nx * ny).map(|k| k as f64).collect();
        let g = ElevationGrid::from_heights(h, nx, ny, 0.1, [1.0, 2.0]).unwrap();
        let d = g.decimate(3).unwrap();
        assert_eq!((d.nx(), d.ny()), (4, 3));
        assert!((d.resolution() - 0.3).abs() < 1e-15);
        assert_eq!(d.origin(), [1.0, 2.0]);
        for iy in 0..3 {
            for ix in 0..4 {
                assert_eq!(d.height_at_node(ix, iy), g.height_at_node(3 * ix, 3 * iy));
            }
        }
        assert_eq!(g.decimate(1).unwrap(), g);
        assert!(matches!(
            g.decimate(0),
            Err(TerrainError::InvalidParameter { .. })
        ));
        assert!(matches!(
            g.decimate(8),
            Err(TerrainError::InvalidParameter { .. })
        ));
        assert!(g.decimate(7).is_ok());
    }

    #[test]
    fn resampling_a_plane_is_exact() {
        let g = plane_grid(21, 15, 0.2);
        for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
            for r in [0.07, 0.2, 0.35, 1.1] {
                let s = g.resample(r, interp, DEFAULT_MAX_CELLS).unwrap();
                assert_eq!(s.nx(), (4.0 / r + 1e-9).floor() as usize + 1);
                assert_eq!(s.ny(), (2.8 / r + 1e-9).floor() as usize + 1);
                assert_eq!(s.known_count(), s.nx() * s.ny());
                for iy in 0..s.ny() {
                    for ix in 0..s.nx() {
                        let [x, y] = s.node_position(ix, iy);
                        assert!(
                            (s.height_at_node(ix, iy).unwrap() - (0.3 * x - 0.8 * y + 1.5)).abs()
                                < 1e-12
                        );
                    }
                }
            }
        }
        assert!(matches!(
            g.resample(0.001, Interpolation::Bicubic, 1000),
            Err(TerrainError::GridTooLarge { .. })
        ));
        assert!(matches!(
            g.resample(0.0, Interpolation::Bicubic, 1000),
            Err(TerrainError::InvalidParameter { .. })
        ));
        assert!(matches!(
            g.resample(3.0, Interpolation::Bicubic, 1000),
            Err(TerrainError::InvalidParameter { .. })
        ));
    }

    #[test]
    fn resampling_keeps_unknown_areas_unknown() {
        let mut h = plane_grid(21, 15, 0.2).into_heights();
        h[7 * 21 + 10] = f64::NAN;
        let g = ElevationGrid::from_heights(h, 21, 15, 0.2, [-2.0, 1.0]).unwrap();
        let s = g
            .resample(0.1, Interpolation::Bicubic, DEFAULT_MAX_CELLS)
            .unwrap();
        // The four cells around the unknown node have no height, except on their outer edges.
        assert!(s.height_at_node(20, 14).is_none());
        assert!(s.height_at_node(19, 13).is_none());
        assert!(s.height_at_node(18, 14).is_some());
        assert_eq!(s.known_count(), 41 * 29 - 9);
    }

    #[test]
    fn pipeline_runs_the_steps_in_order() {
        let mut pts = Vec::new();
        for i in 0..=60 {
            for j in 0..=45 {
                let (x, y) = (i as f64 * 0.1, j as f64 * 0.1);
                if (x - 3.0).powi(2) + (y - 2.0).powi(2) > 0.25 {
                    pts.push([x, y, 0.5 * x + 0.25 * y]);
                    pts.push([x, y, 0.5 * x + 0.25 * y - 1.0]);
                }
            }
        }
        let cloud = PointCloud::from_points(pts);
        let raw = ElevationGrid::from_points_with(&cloud, &GridOptions::default()).unwrap();
        assert_eq!((raw.nx(), raw.ny()), (61, 46));
        assert!(raw.known_count() < 61 * 46);
        let paper = ElevationGrid::from_points_with(&cloud, &GridOptions::paper()).unwrap();
        assert_eq!((paper.nx(), paper.ny()), (21, 16));
        assert!((paper.resolution() - 0.3).abs() < 1e-12);
        // The same as running the steps by hand.
        let by_hand = raw
            .fill_holes(HoleFill::Harmonic {
                max_hole_cells: None,
            })
            .unwrap()
            .smooth(Smoothing::paper())
            .unwrap()
            .decimate(3)
            .unwrap();
        assert_eq!(paper, by_hand);
        // Filling and zero-phase smoothing keep a plane (max aggregation) away from the edges,
        // where filtfilt's start-up transient bends it slightly.
        for iy in 0..16 {
            for ix in 0..21 {
                let [x, y] = paper.node_position(ix, iy);
                let err = (paper.height_at_node(ix, iy).unwrap() - (0.5 * x + 0.25 * y)).abs();
                let interior = (5..=15).contains(&ix) && (5..=10).contains(&iy);
                assert!(
                    err < if interior { 1e-5 } else { 1e-3 },
                    "({ix}, {iy}): {err}"
                );
            }
        }
        let bad = GridOptions {
            decimate: 0,
            ..GridOptions::paper()
        };
        assert!(matches!(
            ElevationGrid::from_points_with(&cloud, &bad),
            Err(TerrainError::InvalidParameter { .. })
        ));
    }
}

#[cfg(test)]
mod clean_tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn sparse(seed: u64) -> Vec<[f64; 3]> {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        (0..25 * 30 * 30)
            .map(|_| {
                let (x, y) = (rng.random::<f64>() * 30.0, rng.random::<f64>() * 30.0);
                [x, y, 0.5 * (x / 5.0).sin() + 0.02 * y]
            })
            .collect()
    }

    #[test]
    fn a_wild_point_does_not_ring_under_clean_but_does_under_the_paper() {
        let mut pts = sparse(3);
        pts.push([15.0, 15.0, 1e8]);
        let cloud = PointCloud::from_points(pts);
        let (grid, report) =
            ElevationGrid::from_points_reported(&cloud, &GridOptions::clean()).unwrap();
        assert_eq!(report.resolution, 0.35);
        assert!(report.outliers_removed >= 1);
        let (lo, hi) = grid.height_range();
        assert!(lo > -0.6 && hi < 1.2, "{lo}..{hi}");
        let paper = ElevationGrid::from_points_with(&cloud, &GridOptions::paper()).unwrap();
        assert!(paper.height_range().1 > 1e6);
    }

    #[test]
    fn clean_is_blind_to_a_datum_of_1e8() {
        let pts = sparse(4);
        let a = PointCloud::from_points(pts.clone());
        let b = PointCloud::from_points(pts.iter().map(|p| [p[0], p[1], p[2] + 1e8]));
        let ga = ElevationGrid::from_points_with(&a, &GridOptions::clean()).unwrap();
        let gb = ElevationGrid::from_points_with(&b, &GridOptions::clean()).unwrap();
        assert_eq!(ga.shape(), gb.shape());
        for (x, y) in ga.heights().iter().zip(gb.heights()) {
            assert_eq!(x.is_nan(), y.is_nan());
            assert!(x.is_nan() || (y - 1e8 - x).abs() < 1e-6, "{x} vs {y}");
        }
    }
}

#[cfg(test)]
mod field_tests {
    use super::*;

    const FIELD: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/campinhoremaster3.pcd"
    );

    #[test]
    fn paper_pipeline_on_the_motocross_field() {
        if !std::path::Path::new(FIELD).exists() {
            println!("skipping: ../shared/data/campinhoremaster3.pcd not found");
            return;
        }
        let cloud = crate::read_point_cloud(FIELD).unwrap();
        let raw =
            ElevationGrid::from_points(&cloud, 0.1, Aggregation::Max, DEFAULT_MAX_CELLS).unwrap();
        let grid = ElevationGrid::from_points_with(&cloud, &GridOptions::paper()).unwrap();
        // x -18.25..20.05, y -15.75..11.35 at 0.1 m, decimated by 3.
        assert_eq!((raw.nx(), raw.ny()), (384, 272));
        assert_eq!((grid.nx(), grid.ny()), (128, 91));
        assert_eq!(grid.origin(), raw.origin());
        // Filling adds nodes, decimation keeps a ninth; the border region stays unknown.
        let filled = raw
            .fill_holes(HoleFill::Harmonic {
                max_hole_cells: None,
            })
            .unwrap();
        assert!(filled.known_count() > raw.known_count());
        assert!(filled.known_count() < raw.nx() * raw.ny());
        assert!(grid.known_count() > grid.nx() * grid.ny() / 2);
        println!(
            "raw {} known of {}, filled {}, planning grid {} of {}",
            raw.known_count(),
            raw.nx() * raw.ny(),
            filled.known_count(),
            grid.known_count(),
            grid.nx() * grid.ny()
        );
        // Points span -2.45..1.45 m; filtfilt may overshoot a little at steep edges.
        let (lo, hi) = grid.height_range();
        assert!(lo > -3.0 && hi < 1.8, "{lo}..{hi}");
        // The paper's start and goal have a height on the planning grid.
        let field = Heightfield::new(grid, Interpolation::Bicubic);
        assert!(field.height(nalgebra::Point2::new(13.8, -4.1)).is_some());
        assert!(field.height(nalgebra::Point2::new(-15.0, 1.25)).is_some());
    }
}
