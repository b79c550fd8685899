//! `roughplan.read_las` / `roughplan.write_las`: LAS and LAZ point clouds from Python.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use roughplan_terrain::io::{LasFilter, LasWriteOptions, read_las, write_las};
use roughplan_terrain::{Crs, PointCloud};

use crate::errors::{terrain_err, value_err};
use crate::points::extract_points;

fn bytes_arg(name: &str, values: Option<Vec<i128>>) -> PyResult<Vec<u8>> {
    values
        .unwrap_or_default()
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            u8::try_from(v).map_err(|_| {
                value_err(format!(
                    "invalid {name}[{i}] = {v}: expected an integer 0..255"
                ))
            })
        })
        .collect()
}

/// Reads the points of a LAS/LAZ file as an (N, 3) float64 array (scale and offset applied),
/// keeping only `classes` (e.g. `[2]`, ground) and `returns` ("first", "last" or return
/// numbers), with a dict of what the header said: version, point_format, compressed,
/// points_in_file, points_kept, crs.
#[pyfunction(name = "read_las")]
#[pyo3(signature = (path, *, classes = None, returns = None))]
pub fn py_read_las<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    classes: Option<Vec<i128>>,
    returns: Option<&Bound<'py, PyAny>>,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyDict>)> {
    let filter = LasFilter {
        classes: classes.map(|c| bytes_arg("classes", Some(c))).transpose()?,
        returns: crate::terrain::parse_returns(returns)?,
    };
    let (cloud, info) = py
        .detach(|| read_las(&path, &filter))
        .map_err(terrain_err)?;
    let flat: Vec<f64> = cloud.points().iter().flatten().copied().collect();
    let array = Array2::from_shape_vec((cloud.len(), 3), flat)
        .expect("3 coordinates per point")
        .into_pyarray(py);
    let d = PyDict::new(py);
    d.set_item("version", info.version)?;
    d.set_item("point_format", info.point_format)?;
    d.set_item("compressed", info.compressed)?;
    d.set_item("points_in_file", info.points_in_file)?;
    d.set_item("points_kept", info.points_kept)?;
    d.set_item("crs", info.crs.map(|c| c.to_string()))?;
    Ok((array, d))
}

/// Writes an (N, 3) array as LAS, or LAZ for a `.laz` path (or `compress=True`), with
/// optional per-point `classification`, `return_number` and `number_of_returns`, coordinates
/// stored as integers of `scale` metres from `offset` (default: the points' minimum), and
/// `crs` ("EPSG:CODE" or WKT) recorded in the header.
#[pyfunction(name = "write_las")]
#[pyo3(signature = (path, points, *, classification = None, return_number = None, number_of_returns = None,
    scale = (0.001, 0.001, 0.001), offset = None, crs = None, point_format = 6, compress = None))]
// One Rust parameter per keyword of the Python signature: pyo3 has no keyword structs.
#[allow(clippy::too_many_arguments)]
pub fn py_write_las(
    py: Python<'_>,
    path: std::path::PathBuf,
    points: &Bound<'_, PyAny>,
    classification: Option<Vec<i128>>,
    return_number: Option<Vec<i128>>,
    number_of_returns: Option<Vec<i128>>,
    scale: (f64, f64, f64),
    offset: Option<(f64, f64, f64)>,
    crs: Option<&str>,
    point_format: i128,
    compress: Option<bool>,
) -> PyResult<()> {
    let pts = extract_points::<3>(points, "points")?;
    let cloud = PointCloud::from_points(pts.rows.iter().copied());
    if cloud.dropped_non_finite() > 0 {
        return Err(value_err(format!(
            "points must be finite: {} have a NaN or infinite coordinate",
            cloud.dropped_non_finite()
        )));
    }
    let point_format = u8::try_from(point_format).map_err(|_| {
        value_err(format!(
            "invalid point_format = {point_format}: expected a LAS point data format 0..10"
        ))
    })?;
    let options = LasWriteOptions {
        point_format,
        minor_version: 4,
        scale: [scale.0, scale.1, scale.2],
        offset: offset.map(|o| [o.0, o.1, o.2]),
        compress,
        classification: bytes_arg("classification", classification)?,
        return_number: bytes_arg("return_number", return_number)?,
        number_of_returns: bytes_arg("number_of_returns", number_of_returns)?,
        crs: crs
            .map(str::parse::<Crs>)
            .transpose()
            .map_err(terrain_err)?,
    };
    py.detach(|| write_las(&path, &cloud, &options))
        .map_err(terrain_err)
}
