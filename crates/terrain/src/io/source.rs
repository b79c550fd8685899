//! One entry from any supported file to a planning grid: [`read_grid`].

use std::path::Path;

use super::{
    DEFAULT_MAX_READ_BYTES, FileFormat, LasFilter, detect_format, read_geotiff, read_las_grid,
    read_point_cloud_with_limit,
};
use crate::process::{BinningReport, Resolution};
use crate::{Crs, ElevationGrid, GridOptions, Interpolation, TerrainError};

/// How to read a file into a grid, beyond the [`GridOptions`].
#[derive(Debug, Clone, PartialEq)]
pub struct SourceOptions {
    /// Which LAS/LAZ points to keep (ignored for other formats).
    pub las: LasFilter,
    /// The CRS to record when the file carries none. A file's own CRS that differs is an
    /// error (roughplan does not reproject).
    pub crs: Option<Crs>,
    /// For a DEM: resample to this resolution (bilinear) instead of keeping the file's own.
    /// For point clouds the binning resolution is [`GridOptions::resolution`]; a DEM ignores
    /// it (and [`Resolution::Auto`] keeps the DEM's pixel grid).
    pub dem_resolution: Option<f64>,
    /// Memory guard of reading a point-cloud file into memory (see
    /// [`read_point_cloud_with_limit`]); LAS/LAZ and DEMs stream into the grid instead.
    pub max_read_bytes: u64,
}

impl Default for SourceOptions {
    fn default() -> Self {
        SourceOptions {
            las: LasFilter::all(),
            crs: None,
            dem_resolution: None,
            max_read_bytes: DEFAULT_MAX_READ_BYTES,
        }
    }
}

/// What [`read_grid`] found besides the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceInfo {
    /// The file's format, as recognised.
    pub format: FileFormat,
    /// The CRS: the file's, else the one given.
    pub crs: Option<Crs>,
    /// Points read (after the LAS filter); `None` for a DEM.
    pub points: Option<u64>,
    /// Points dropped for a NaN or infinite coordinate.
    pub dropped_non_finite: usize,
    /// For a point cloud: the binning resolution used (chosen, with [`Resolution::Auto`])
    /// and the outliers removed; `None` for a DEM.
    pub binning: Option<BinningReport>,
}

/// Reads a point cloud (PCD, PLY, XYZ/CSV, LAS/LAZ) or a GeoTIFF DEM into a planning grid.
///
/// Point clouds are binned at `options.resolution` with `options.aggregation` (LAS/LAZ
/// streamed into the grid chunk by chunk, filtered by `source.las`, unless outlier removal
/// or the automatic resolution needs every point in memory: then it is read whole, under
/// `source.max_read_bytes`); a DEM keeps its own pixel grid (or is resampled to
/// `source.dem_resolution`). Then the grid goes through the rest of `options`: hole filling,
/// smoothing, decimation.
pub fn read_grid(
    path: impl AsRef<Path>,
    options: &GridOptions,
    source: &SourceOptions,
) -> Result<(ElevationGrid, SourceInfo), TerrainError> {
    let path = path.as_ref();
    let format = detect_format(path)?;
    let (grid, crs, points, dropped, binning) = match format {
        FileFormat::Las => match options.resolution {
            Resolution::Fixed(resolution) if options.outliers.is_none() => {
                let (grid, info) = read_las_grid(
                    path,
                    &source.las,
                    resolution,
                    options.aggregation,
                    options.max_cells,
                )?;
                let report = BinningReport {
                    resolution,
                    auto: None,
                    outliers_removed: 0,
                    points_binned: info.points_kept as usize,
                };
                (grid, info.crs, Some(info.points_kept), 0, Some(report))
            }
            _ => {
                let (cloud, info) =
                    super::las::read_las_within(path, &source.las, source.max_read_bytes)?;
                let (grid, report) = ElevationGrid::bin_reported(&cloud, options)?;
                (grid, info.crs, Some(info.points_kept), 0, Some(report))
            }
        },
        FileFormat::Tiff => {
            let (mut grid, info) = read_geotiff(path, options.max_cells)?;
            if let Some(r) = source.dem_resolution
                && r != grid.resolution()
            {
                grid = grid.resample(r, Interpolation::Bilinear, options.max_cells)?;
            }
            (grid, info.crs, None, 0, None)
        }
        _ => {
            let cloud = read_point_cloud_with_limit(path, source.max_read_bytes)?;
            let (grid, report) = ElevationGrid::bin_reported(&cloud, options)?;
            (
                grid,
                None,
                Some(cloud.len() as u64),
                cloud.dropped_non_finite(),
                Some(report),
            )
        }
    };
    let crs = match (crs, &source.crs) {
        (Some(found), Some(given)) if &found != given => {
            return Err(TerrainError::invalid(
                "crs",
                given,
                format!(
                    "the file's own CRS {found} (roughplan does not reproject; leave crs unset)"
                ),
            ));
        }
        (Some(found), _) => Some(found),
        (None, given) => given.clone(),
    };
    let grid = options.process(grid)?;
    Ok((
        grid,
        SourceInfo {
            format,
            crs,
            points,
            dropped_non_finite: dropped,
            binning,
        },
    ))
}
