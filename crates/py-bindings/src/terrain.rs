//! `roughplan.Terrain`: the continuous heightfield, seen from Python.

use std::sync::Arc;

use nalgebra::Point2;
use numpy::ndarray::{Array1, Array2};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use roughplan_terrain::{
    Aggregation, BinningReport, Crs, DEFAULT_MAX_CELLS, DEFAULT_MAX_READ_BYTES, ElevationGrid,
    GridOptions, Heightfield, HoleFill, Interpolation, OutlierRemoval, PointCloud, Resolution,
    Sample, Smoothing, SyntheticKind, TerrainError, synthetic,
};

use roughplan_terrain::io::{
    FileFormat, GeoTiffCompression, GeoTiffSample, GeoTiffWriteOptions, LasFilter, Returns,
    SourceOptions, detect_format, read_grid, write_geotiff,
};

use crate::errors::{count, terrain_err, unsigned64, value_err};
use crate::points::{Masked, extract_points};

/// A terrain: a uniform elevation grid and the continuous heightfield h(x, y) over it.
///
/// Build one with `Terrain.from_file`, `Terrain.from_points`, `Terrain.from_heights` or
/// `Terrain.synthetic`. Heights are in metres, the frame is the input's (x, y horizontal, z up).
/// Unknown cells (no data) have no height: queries there raise (or give NaN with
/// `strict=False`), never a made-up value.
#[pyclass(name = "Terrain", module = "roughplan._native", frozen)]
pub struct PyTerrain {
    pub(crate) field: Arc<Heightfield>,
    pub(crate) dropped_points: usize,
    pub(crate) crs: Option<Crs>,
    pub(crate) binning: Option<BinningReport>,
}

impl PyTerrain {
    pub(crate) fn new(grid: ElevationGrid, interpolation: &str) -> PyResult<Self> {
        let interpolation: Interpolation = interpolation.parse().map_err(terrain_err)?;
        Ok(PyTerrain {
            field: Arc::new(Heightfield::new(grid, interpolation)),
            dropped_points: 0,
            crs: None,
            binning: None,
        })
    }
}

fn parse_aggregation(s: &str) -> PyResult<Aggregation> {
    s.parse().map_err(terrain_err)
}

/// `fill`: None or the [`HoleFill`] string form ("harmonic", "harmonic_all", "idw:RADIUS").
fn parse_fill(s: Option<&str>) -> PyResult<Option<HoleFill>> {
    s.map(str::parse).transpose().map_err(terrain_err)
}

/// `smoothing`: None or the [`Smoothing`] string form ("none", "paper", "butterworth",
/// "butterworth:ORDER:CUTOFF", "gaussian:SIGMA").
fn parse_smoothing(s: Option<&str>) -> PyResult<Smoothing> {
    s.map_or(Ok(Smoothing::None), str::parse)
        .map_err(terrain_err)
}

/// `resolution`: a number of metres or "auto" (None: `default`).
fn parse_resolution(r: Option<&Bound<'_, PyAny>>, default: f64) -> PyResult<Resolution> {
    let Some(r) = r else {
        return Ok(Resolution::Fixed(default));
    };
    if let Ok(s) = r.extract::<String>() {
        return match s.parse().map_err(terrain_err)? {
            Resolution::Auto => Ok(Resolution::Auto),
            Resolution::Fixed(_) => Err(value_err(format!(
                "invalid resolution = {s:?}: expected \"auto\" or a number of metres > 0 (not a string of one)"
            ))),
        };
    }
    if r.is_instance_of::<pyo3::types::PyBool>() {
        return Err(value_err(
            "invalid resolution = a bool: expected \"auto\" or a number of metres > 0",
        ));
    }
    r.extract::<f64>().map(Resolution::Fixed).map_err(|_| {
        value_err(format!(
            "invalid resolution = {}: expected \"auto\" or a number of metres > 0",
            r.repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })
}

/// `outliers`: None or the [`OutlierRemoval`] string form ("sor", "sor:K:RATIO").
fn parse_outliers(s: Option<&str>) -> PyResult<Option<OutlierRemoval>> {
    s.map(str::parse).transpose().map_err(terrain_err)
}

fn grid_options(
    resolution: Resolution,
    aggregation: &str,
    fill: Option<&str>,
    smoothing: Option<&str>,
    decimate: usize,
    max_cells: u64,
) -> PyResult<GridOptions> {
    Ok(GridOptions {
        resolution,
        outliers: None,
        aggregation: parse_aggregation(aggregation)?,
        fill: parse_fill(fill)?,
        smoothing: parse_smoothing(smoothing)?,
        decimate,
        max_cells,
    })
}

/// `returns`: None (all), "all", "first", "last", or a list of return numbers.
pub(crate) fn parse_returns(returns: Option<&Bound<'_, PyAny>>) -> PyResult<Returns> {
    let Some(r) = returns else {
        return Ok(Returns::All);
    };
    if let Ok(s) = r.extract::<String>() {
        return s.parse().map_err(terrain_err);
    }
    let numbers: Vec<i128> = r.extract().map_err(|_| {
        value_err("returns must be None, \"all\", \"first\", \"last\" or a list of return numbers")
    })?;
    numbers
        .into_iter()
        .map(|n| {
            u8::try_from(n)
                .ok()
                .filter(|n| (1..=15).contains(n))
                .ok_or_else(|| {
                    value_err(format!(
                        "invalid returns entry {n}: expected a return number 1..15"
                    ))
                })
        })
        .collect::<PyResult<Vec<u8>>>()
        .map(Returns::Numbers)
}

/// What to read from a ROS bag (see `roughplan.ros.read_bag`).
struct BagRequest {
    topic: Option<String>,
    message: Option<i64>,
    layer: Option<String>,
}

/// A ROS 2 bag folder (with its metadata.yaml), or a file whose content (or, without a
/// signature, extension) says ROS bag, MCAP or SQLite.
fn is_bag(path: &std::path::Path) -> bool {
    if path.is_dir() {
        return path.join("metadata.yaml").is_file();
    }
    matches!(
        detect_format(path),
        Ok(FileFormat::RosBag | FileFormat::Mcap | FileFormat::Sqlite)
    )
}

/// A terrain from a ROS bag: `roughplan.ros` (pure Python, on rosbags) decodes the messages to
/// points or a grid, which go through the same binning and processing as the other formats.
fn from_bag(
    py: Python<'_>,
    path: &std::path::Path,
    bag: BagRequest,
    options: &GridOptions,
    source: &SourceOptions,
    interpolation: &str,
) -> PyResult<PyTerrain> {
    let ros = py.import("roughplan.ros")?;
    let got = ros.call_method1(
        "_terrain_source",
        (path.to_path_buf(), bag.topic, bag.message, bag.layer),
    )?;
    let kind: String = got.get_item(0)?.extract()?;
    let (grid, dropped, binning) = if kind == "points" {
        let pts = extract_points::<3>(&got.get_item(1)?, "points")?;
        let cloud = PointCloud::from_points(pts.rows);
        let dropped = cloud.dropped_non_finite();
        let (grid, report) = py
            .detach(|| ElevationGrid::from_points_reported(&cloud, options))
            .map_err(|e| value_err(format!("{}: {e}", path.display())))?;
        (grid, dropped, Some(report))
    } else {
        let heights = got.get_item(1)?;
        let heights: PyArrayLike2<'_, f64, AllowTypeChange> = heights.extract()?;
        let shape = heights.shape();
        let (ny, nx) = (shape[0], shape[1]);
        let data: Vec<f64> = heights.as_array().iter().copied().collect();
        let resolution: f64 = got.get_item(2)?.extract()?;
        let origin: (f64, f64) = got.get_item(3)?.extract()?;
        let grid = py
            .detach(|| {
                let mut grid =
                    ElevationGrid::from_heights(data, nx, ny, resolution, [origin.0, origin.1])?;
                if let Some(r) = source.dem_resolution
                    && r != grid.resolution()
                {
                    grid = grid.resample(r, Interpolation::Bilinear, options.max_cells)?;
                }
                options.process(grid)
            })
            .map_err(|e| value_err(format!("{}: {e}", path.display())))?;
        (grid, 0, None)
    };
    let mut t = PyTerrain::new(grid, interpolation)?;
    t.dropped_points = dropped;
    t.crs = source.crs.clone();
    t.binning = binning;
    Ok(t)
}

/// What one query returns per point.
enum Query {
    Height,
    Gradient,
    Normal,
    Slope { degrees: bool },
}

impl Query {
    fn width(&self) -> usize {
        match self {
            Query::Height | Query::Slope { .. } => 1,
            Query::Gradient => 2,
            Query::Normal => 3,
        }
    }

    fn write(&self, s: &Sample, out: &mut [f64]) {
        match self {
            Query::Height => out[0] = s.height,
            Query::Gradient => out.copy_from_slice(&[s.gradient.x, s.gradient.y]),
            Query::Normal => {
                let n = s.normal();
                out.copy_from_slice(&[n.x, n.y, n.z]);
            }
            Query::Slope { degrees } => {
                out[0] = if *degrees {
                    s.slope().to_degrees()
                } else {
                    s.slope()
                }
            }
        }
    }
}

impl PyTerrain {
    fn query<'py>(
        &self,
        py: Python<'py>,
        xy: &Bound<'py, PyAny>,
        q: Query,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pts = extract_points::<2>(xy, "xy")?;
        let w = q.width();
        let field = Arc::clone(&self.field);
        let rows = pts.rows;
        let result: Result<Vec<f64>, (usize, [f64; 2], TerrainError)> = py.detach(move || {
            let mut out = vec![f64::NAN; rows.len() * w];
            for (i, p) in rows.iter().enumerate() {
                match field.try_sample(Point2::new(p[0], p[1])) {
                    Ok(s) => q.write(&s, &mut out[i * w..(i + 1) * w]),
                    Err(e) if strict => return Err((i, *p, e)),
                    Err(_) => {}
                }
            }
            Ok(out)
        });
        let out = result.map_err(|(i, p, e)| {
            value_err(format!(
                "xy[{i}] = ({}, {}): {e} (pass strict=False to get NaN instead)",
                p[0], p[1]
            ))
        })?;
        let n = out.len() / w;
        Ok(match (pts.single, w) {
            (true, 1) => out[0].into_pyobject(py)?.into_any(),
            (true, _) => Array1::from(out).into_pyarray(py).into_any(),
            (false, 1) => Array1::from(out).into_pyarray(py).into_any(),
            (false, _) => Array2::from_shape_vec((n, w), out)
                .expect("n * w values")
                .into_pyarray(py)
                .into_any(),
        })
    }
}

#[pymethods]
impl PyTerrain {
    /// Builds a terrain from a ready 2-D height array of shape (rows, columns) = (ny, nx):
    /// `heights[iy, ix]` is the height at `(origin[0] + ix * resolution, origin[1] + iy * resolution)`.
    /// NaN marks an unknown cell, and so do the masked values of a numpy masked array and,
    /// with `nodata`, every height equal to it (a DEM's -9999). The array is copied.
    #[staticmethod]
    #[pyo3(signature = (heights, resolution, origin = (0.0, 0.0), *, interpolation = "bicubic", nodata = None))]
    fn from_heights(
        heights: &Bound<'_, PyAny>,
        resolution: f64,
        origin: (f64, f64),
        interpolation: &str,
        nodata: Option<f64>,
    ) -> PyResult<Self> {
        let checked = crate::points::checked_array(heights, "heights", Masked::Unknown)?;
        let heights = &checked;
        let heights: PyArrayLike2<'_, f64, AllowTypeChange> = heights.extract().map_err(|_| {
            value_err(format!(
                "heights must be a 2-D array of numbers (rows along y, columns along x), got {}",
                heights
                    .repr()
                    .map(|r| r.to_string())
                    .unwrap_or_else(|_| "an unprintable object".into())
            ))
        })?;
        let shape = heights.shape();
        let (ny, nx) = (shape[0], shape[1]);
        let mut data: Vec<f64> = heights.as_array().iter().copied().collect();
        match nodata {
            Some(v) if v.is_nan() => {}
            Some(v) if v.is_infinite() => {
                return Err(value_err(format!(
                    "invalid nodata = {v}: expected a finite height (or NaN, which is always unknown)"
                )));
            }
            Some(v) => data
                .iter_mut()
                .filter(|h| **h == v)
                .for_each(|h| *h = f64::NAN),
            None => {}
        }
        let grid = ElevationGrid::from_heights(data, nx, ny, resolution, [origin.0, origin.1])
            .map_err(terrain_err)?;
        PyTerrain::new(grid, interpolation)
    }

    /// Builds a terrain from an (N, 3) array of x, y, z points binned onto a grid of the given
    /// resolution (metres, or "auto": chosen from the point density so that most nodes of the
    /// scanned area get a point; node (0, 0) at the smallest x and y; each point to its nearest
    /// node, combined by `aggregation`: "max", "mean", "min", "median" or "percentile:P"); nodes
    /// without a point are unknown. Before binning, `outliers="sor"` (or "sor:K:RATIO") removes
    /// statistical outliers; after it, in order: hole filling (`fill`), smoothing
    /// (`smoothing`), decimation by an integer factor. Points with NaN or infinite coordinates
    /// are dropped and counted in `dropped_points`. `roughplan.CLEAN` holds the preprocessing
    /// for sparse, noisy clouds.
    #[staticmethod]
    #[pyo3(signature = (points, *, resolution = None, aggregation = "max", fill = None, smoothing = None, decimate = 1,
        interpolation = "bicubic", max_cells = DEFAULT_MAX_CELLS as i128, outliers = None))]
    // One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
    #[allow(clippy::too_many_arguments)]
    fn from_points(
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        resolution: Option<&Bound<'_, PyAny>>,
        aggregation: &str,
        fill: Option<&str>,
        smoothing: Option<&str>,
        decimate: i128,
        interpolation: &str,
        max_cells: i128,
        outliers: Option<&str>,
    ) -> PyResult<Self> {
        let pts = extract_points::<3>(points, "points")?;
        if pts.single {
            return Err(value_err(
                "points must have shape (N, 3); got a single point of shape (3,)",
            ));
        }
        let mut options = grid_options(
            parse_resolution(resolution, 0.1)?,
            aggregation,
            fill,
            smoothing,
            count("decimate", decimate)?,
            unsigned64("max_cells", max_cells)?,
        )?;
        options.outliers = parse_outliers(outliers)?;
        let cloud = PointCloud::from_points(pts.rows);
        let dropped = cloud.dropped_non_finite();
        let (grid, report) = py
            .detach(|| ElevationGrid::from_points_reported(&cloud, &options))
            .map_err(terrain_err)?;
        let mut t = PyTerrain::new(grid, interpolation)?;
        t.dropped_points = dropped;
        t.binning = Some(report);
        Ok(t)
    }

    /// Reads a file and builds a terrain from it. Point clouds (.pcd, .ply, .xyz/.csv/.txt,
    /// .las/.laz) are binned as `from_points` does (LAS/LAZ streamed into the grid chunk by
    /// chunk, keeping only `classes`, e.g. `[2]` for ground, and `returns`: "first", "last" or
    /// a list of return numbers); a GeoTIFF DEM (.tif) keeps its own pixel grid unless
    /// `resolution` is given. The format is recognised by content where it has a signature.
    /// ROS bags (a ROS 1 .bag, a ROS 2 bag folder, .db3 or .mcap; needs `roughplan[ros]`) are
    /// read by `roughplan.ros.read_bag`: `topic` (default the only PointCloud2 or GridMap
    /// topic), `message` (an index; default all clouds merged, or the last map) and `layer`
    /// (a GridMap layer, default "elevation"); clouds are binned, maps kept like a DEM.
    /// `crs` ("EPSG:32723" or WKT) is recorded when the file has none. `resolution="auto"` and
    /// `outliers` work as in `from_points` (they read a LAS/LAZ file whole, under
    /// `max_read_bytes`). `roughplan.PAPER` holds the paper's preprocessing (0.1 m, max,
    /// harmonic fill, Butterworth, decimate 3), `roughplan.CLEAN` the one for sparse, noisy
    /// clouds (outlier removal, auto resolution, median, bounded fill, Butterworth).
    #[staticmethod]
    #[pyo3(signature = (path, *, resolution = None, aggregation = "max", fill = None, smoothing = None, decimate = 1,
        interpolation = "bicubic", max_cells = DEFAULT_MAX_CELLS as i128, max_read_bytes = DEFAULT_MAX_READ_BYTES as i128,
        classes = None, returns = None, crs = None, topic = None, message = None, layer = None, outliers = None))]
    // One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
    #[allow(clippy::too_many_arguments)]
    fn from_file(
        py: Python<'_>,
        path: std::path::PathBuf,
        resolution: Option<&Bound<'_, PyAny>>,
        aggregation: &str,
        fill: Option<&str>,
        smoothing: Option<&str>,
        decimate: i128,
        interpolation: &str,
        max_cells: i128,
        max_read_bytes: i128,
        classes: Option<Vec<i128>>,
        returns: Option<&Bound<'_, PyAny>>,
        crs: Option<&str>,
        topic: Option<String>,
        message: Option<i64>,
        layer: Option<String>,
        outliers: Option<&str>,
    ) -> PyResult<Self> {
        let max_read_bytes = unsigned64("max_read_bytes", max_read_bytes)?;
        let resolution_given = resolution.is_some();
        let resolution = parse_resolution(resolution, 0.1)?;
        let mut options = grid_options(
            resolution,
            aggregation,
            fill,
            smoothing,
            count("decimate", decimate)?,
            unsigned64("max_cells", max_cells)?,
        )?;
        options.outliers = parse_outliers(outliers)?;
        let classes = classes
            .map(|c| {
                c.into_iter()
                    .map(|v| {
                        u8::try_from(v).map_err(|_| {
                            value_err(format!(
                                "invalid classes entry {v}: expected a LAS class code 0..255"
                            ))
                        })
                    })
                    .collect::<PyResult<Vec<u8>>>()
            })
            .transpose()?;
        let source = SourceOptions {
            las: LasFilter {
                classes,
                returns: parse_returns(returns)?,
            },
            crs: crs.map(str::parse).transpose().map_err(terrain_err)?,
            dem_resolution: match resolution {
                Resolution::Fixed(r) if resolution_given => Some(r),
                _ => None,
            },
            max_read_bytes,
        };
        if is_bag(&path) {
            let bag = BagRequest {
                topic,
                message,
                layer,
            };
            return from_bag(py, &path, bag, &options, &source, interpolation);
        }
        if let Some(option) = [
            ("topic", topic.is_some()),
            ("message", message.is_some()),
            ("layer", layer.is_some()),
        ]
        .iter()
        .find_map(|(name, given)| given.then_some(name))
        {
            return Err(value_err(format!(
                "{}: {option} applies to ROS bags only, and this is not one (a ROS 1 .bag, a ROS 2 bag folder, .db3 or .mcap)",
                path.display()
            )));
        }
        let (grid, info) = py
            .detach(|| read_grid(&path, &options, &source))
            .map_err(terrain_err)?;
        let mut t = PyTerrain::new(grid, interpolation)?;
        t.dropped_points = info.dropped_non_finite;
        t.crs = info.crs;
        t.binning = info.binning;
        Ok(t)
    }

    /// The coordinate reference system ("EPSG:CODE" or WKT) read from the file or given to
    /// `from_file`, or None. roughplan plans in the file's own coordinates and never reprojects.
    #[getter]
    fn crs(&self) -> Option<String> {
        self.crs.as_ref().map(Crs::to_string)
    }

    /// Writes a layer over this terrain's grid nodes as a single-band GeoTIFF with the
    /// terrain's georeferencing and CRS: `layer` is a (ny, nx) array like `heights` (the
    /// default), e.g. a slope map or `cost_to_come(...)`; NaN is nodata. `sample` is "float64"
    /// or "float32", `compression` "deflate", "lzw" or "none".
    #[pyo3(signature = (path, layer = None, *, sample = "float64", compression = "deflate", pixel_is_point = false))]
    fn write_geotiff(
        &self,
        py: Python<'_>,
        path: std::path::PathBuf,
        layer: Option<&Bound<'_, PyAny>>,
        sample: &str,
        compression: &str,
        pixel_is_point: bool,
    ) -> PyResult<()> {
        let grid = self.field.grid();
        let values = match layer {
            None => grid.heights().to_vec(),
            Some(obj) => {
                let obj =
                    crate::points::checked_array(obj, "layer", crate::points::Masked::Unknown)?;
                let a: PyArrayLike2<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
                    value_err(
                        "layer must be a 2-D array of numbers shaped like the terrain's heights",
                    )
                })?;
                let shape = a.shape();
                if shape != [grid.ny(), grid.nx()] {
                    return Err(value_err(format!(
                        "layer must have the terrain's shape ({}, {}), got {shape:?}",
                        grid.ny(),
                        grid.nx()
                    )));
                }
                a.as_array().iter().copied().collect()
            }
        };
        let options = GeoTiffWriteOptions {
            sample: match sample {
                "float64" | "f64" => GeoTiffSample::F64,
                "float32" | "f32" => GeoTiffSample::F32,
                _ => {
                    return Err(value_err(format!(
                        "sample must be \"float64\" or \"float32\", got {sample:?}"
                    )));
                }
            },
            compression: match compression {
                "deflate" => GeoTiffCompression::Deflate,
                "lzw" => GeoTiffCompression::Lzw,
                "none" => GeoTiffCompression::None,
                _ => {
                    return Err(value_err(format!(
                        "compression must be \"deflate\", \"lzw\" or \"none\", got {compression:?}"
                    )));
                }
            },
            pixel_is_point,
            crs: self.crs.clone(),
        };
        py.detach(|| write_geotiff(&path, grid, &values, &options))
            .map_err(terrain_err)
    }

    /// A seeded synthetic terrain: kind is "flat", "incline:DEG" (rising along +x),
    /// "hills", "ridges" or "motocross". `size` is (width, depth) in metres.
    #[staticmethod]
    #[pyo3(signature = (kind = "motocross", *, size = None, resolution = 0.1, seed = 0, interpolation = "bicubic"))]
    fn synthetic(
        py: Python<'_>,
        kind: &str,
        size: Option<(f64, f64)>,
        resolution: f64,
        seed: i128,
        interpolation: &str,
    ) -> PyResult<Self> {
        let seed = unsigned64("seed", seed)?;
        let kind: SyntheticKind = kind.parse().map_err(terrain_err)?;
        let size = size
            .map(|(w, d)| [w, d])
            .unwrap_or_else(|| kind.default_size());
        let grid = py
            .detach(|| synthetic(kind, size, resolution, seed))
            .map_err(terrain_err)?;
        PyTerrain::new(grid, interpolation)
    }

    /// Heights as a (ny, nx) float64 array, NaN where unknown. A copy: changing it does not
    /// change the terrain.
    #[getter]
    fn heights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let g = self.field.grid();
        Array2::from_shape_vec((g.ny(), g.nx()), g.heights().to_vec())
            .expect("ny * nx heights")
            .into_pyarray(py)
    }

    /// Node spacing in metres.
    #[getter]
    fn resolution(&self) -> f64 {
        self.field.resolution()
    }

    /// (min_x, max_x, min_y, max_y) of the grid's nodes, metres.
    #[getter]
    fn bounds(&self) -> (f64, f64, f64, f64) {
        let b = self.field.bounds();
        (b.min_x, b.max_x, b.min_y, b.max_y)
    }

    /// (ny, nx): rows along y, columns along x.
    #[getter]
    fn shape(&self) -> (usize, usize) {
        self.field.grid().shape()
    }

    /// Position (x, y) of node (0, 0), i.e. of `heights[0, 0]`.
    #[getter]
    fn origin(&self) -> (f64, f64) {
        let o = self.field.grid().origin();
        (o[0], o[1])
    }

    /// Bytes held by the terrain's arrays, part by part: {"heights": 8 per node, "derivatives":
    /// 24 per node (bicubic; 0 for bilinear), "known_cells": a bit per cell (plus 4 per node once
    /// Lazy Theta* ran on a terrain with unknown cells), "slope_bounds": 4
    /// per cell once a slope limit was checked (else 0), "height_bounds": 4 per cell once a
    /// robot's limits were checked (else 0), "total": their sum}.
    #[getter]
    fn memory(&self) -> std::collections::HashMap<&'static str, usize> {
        let m = self.field.memory();
        std::collections::HashMap::from([
            ("heights", m.heights),
            ("derivatives", m.derivatives),
            ("known_cells", m.known_cells),
            ("slope_bounds", m.slope_bounds),
            ("height_bounds", m.height_bounds),
            ("total", m.total()),
        ])
    }

    /// "bilinear" or "bicubic".
    #[getter]
    fn interpolation(&self) -> &'static str {
        match self.field.interpolation() {
            Interpolation::Bilinear => "bilinear",
            Interpolation::Bicubic => "bicubic",
        }
    }

    /// Fraction of grid nodes with a known height.
    #[getter]
    fn known_fraction(&self) -> f64 {
        let g = self.field.grid();
        g.known_count() as f64 / (g.nx() * g.ny()) as f64
    }

    /// Points dropped while building from a cloud because a coordinate was NaN or infinite.
    #[getter]
    fn dropped_points(&self) -> usize {
        self.dropped_points
    }

    /// The step at which the points were binned, metres (before any decimation; the chosen
    /// one with `resolution="auto"`), or None for a terrain not built from points.
    #[getter]
    fn binning_resolution(&self) -> Option<f64> {
        self.binning.map(|b| b.resolution)
    }

    /// With `resolution="auto"`: the point density measured, points per square metre (distinct
    /// x, y positions), else None.
    #[getter]
    fn point_density(&self) -> Option<f64> {
        self.binning.and_then(|b| b.auto).map(|a| a.density)
    }

    /// Points removed as statistical outliers (`outliers="sor"`), 0 without.
    #[getter]
    fn outliers_removed(&self) -> usize {
        self.binning.map_or(0, |b| b.outliers_removed)
    }

    /// (min, max) of the known heights.
    #[getter]
    fn height_range(&self) -> (f64, f64) {
        self.field.grid().height_range()
    }

    /// (X, Y): the x and y coordinates of every grid node, two arrays of shape `shape`
    /// (`X[iy, ix]`, `Y[iy, ix]`, as `numpy.meshgrid` lays them out).
    #[allow(clippy::type_complexity)]
    fn node_grid<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>) {
        let g = self.field.grid();
        let (ny, nx) = g.shape();
        let x = Array2::from_shape_fn((ny, nx), |(iy, ix)| g.node_position(ix, iy)[0]);
        let y = Array2::from_shape_fn((ny, nx), |(iy, ix)| g.node_position(ix, iy)[1]);
        (x.into_pyarray(py), y.into_pyarray(py))
    }

    /// The slope angle at every grid node, an array of shape `shape` (degrees by default),
    /// NaN where the heightfield has no height (a node of unknown cells only).
    #[pyo3(signature = (*, degrees = true))]
    fn slope_map<'py>(&self, py: Python<'py>, degrees: bool) -> Bound<'py, PyArray2<f64>> {
        let field = Arc::clone(&self.field);
        let (ny, nx) = field.grid().shape();
        let values = py.detach(move || {
            let g = field.grid();
            Array2::from_shape_fn((ny, nx), |(iy, ix)| {
                let [x, y] = g.node_position(ix, iy);
                match field.slope(Point2::new(x, y)) {
                    Some(s) if degrees => s.to_degrees(),
                    Some(s) => s,
                    None => f64::NAN,
                }
            })
        });
        values.into_pyarray(py)
    }

    /// h at each point of an (N, 2) array (or one (2,) point, giving a float). Raises
    /// ValueError naming the first point outside the known area, unless `strict=False`, which
    /// gives NaN there.
    #[pyo3(signature = (xy, *, strict = true))]
    fn height<'py>(
        &self,
        py: Python<'py>,
        xy: &Bound<'py, PyAny>,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.query(py, xy, Query::Height, strict)
    }

    /// ∇h = (∂h/∂x, ∂h/∂y) at each point: an (N, 2) array.
    #[pyo3(signature = (xy, *, strict = true))]
    fn gradient<'py>(
        &self,
        py: Python<'py>,
        xy: &Bound<'py, PyAny>,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.query(py, xy, Query::Gradient, strict)
    }

    /// Upward unit normal at each point: an (N, 3) array.
    #[pyo3(signature = (xy, *, strict = true))]
    fn normal<'py>(
        &self,
        py: Python<'py>,
        xy: &Bound<'py, PyAny>,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.query(py, xy, Query::Normal, strict)
    }

    /// Slope angle (normal against the vertical) at each point, degrees by default.
    #[pyo3(signature = (xy, *, degrees = true, strict = true))]
    fn slope<'py>(
        &self,
        py: Python<'py>,
        xy: &Bound<'py, PyAny>,
        degrees: bool,
        strict: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.query(py, xy, Query::Slope { degrees }, strict)
    }

    /// The paper's three-point slope (degrees) at each point, stencil step `delta` metres;
    /// NaN where the stencil has no height.
    #[pyo3(signature = (xy, *, delta = 1e-3))]
    fn three_point_slope<'py>(
        &self,
        py: Python<'py>,
        xy: &Bound<'py, PyAny>,
        delta: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if !(delta.is_finite() && delta > 0.0) {
            return Err(value_err(format!(
                "delta must be a finite number of metres > 0, got {delta}"
            )));
        }
        let pts = extract_points::<2>(xy, "xy")?;
        let out: Vec<f64> = pts
            .rows
            .iter()
            .map(|p| {
                self.field
                    .three_point_slope(Point2::new(p[0], p[1]), delta)
                    .map_or(f64::NAN, f64::to_degrees)
            })
            .collect();
        Ok(Array1::from(out).into_pyarray(py))
    }

    /// The robot's pose at each point of an (N, 2) array (or one (2,) point), heading `yaw`
    /// radians (one float, or one per point): roll, pitch, step between wheels, belly
    /// clearance and roughness as arrays (see `RobotPoses`; NaN where part of the footprint
    /// has no terrain). `robot` defaults to `Robot()`.
    #[pyo3(signature = (xy, yaw, robot = None))]
    fn pose(
        &self,
        py: Python<'_>,
        xy: &Bound<'_, PyAny>,
        yaw: &Bound<'_, PyAny>,
        robot: Option<PyRef<'_, crate::robot::PyRobot>>,
    ) -> PyResult<crate::robot::PyRobotPoses> {
        crate::robot::poses(py, &self.field, xy, yaw, robot.as_deref())
    }

    fn __repr__(&self) -> String {
        let (ny, nx) = self.shape();
        let (min_x, max_x, min_y, max_y) = self.bounds();
        format!(
            "Terrain(shape=({ny}, {nx}), resolution={}, x={min_x:.3}..{max_x:.3}, y={min_y:.3}..{max_y:.3}, known={:.1}%, {})",
            self.resolution(),
            100.0 * self.known_fraction(),
            self.interpolation()
        )
    }

    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, [self.resolution()])
    }
}
