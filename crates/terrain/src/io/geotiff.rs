//! GeoTIFF elevation models (DEMs) in and out, with the `tiff` crate (pure Rust).
//!
//! Georeferencing: ModelPixelScale (33550) with ModelTiepoint (33922), or a ModelTransformation
//! (34264) without rotation (a rotated or sheared one is refused); the GeoKeyDirectory (34735)
//! gives the raster type (PixelIsArea: the tiepoint is a pixel's corner, so node centres are
//! half a pixel in; PixelIsPoint: the tiepoint is the pixel's centre) and the EPSG code
//! (ProjectedCSType 3072, else GeographicType 2048). Row 0 of the image is the top (largest y);
//! the grid's rows run along +y, so rows are flipped on the way in and out. GDAL_NODATA (42113)
//! and NaN samples become unknown nodes. Samples: 8- to 64-bit integers and 32/64-bit floats,
//! one band, striped or tiled, uncompressed, LZW or deflate.

use std::io::{BufReader, BufWriter, Seek};
use std::path::Path;

use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::encoder::{Compression, DeflateLevel, TiffEncoder, colortype};
use tiff::tags::Tag;

use crate::{Crs, ElevationGrid, TerrainError};

const GT_RASTER_TYPE: u16 = 1025;
const GEOGRAPHIC_TYPE: u16 = 2048;
const PROJECTED_CS_TYPE: u16 = 3072;
const GT_MODEL_TYPE: u16 = 1024;
const USER_DEFINED: u16 = 32767;

/// What a GeoTIFF said besides its heights.
#[derive(Debug, Clone, PartialEq)]
pub struct GeoTiffInfo {
    /// The EPSG code from the geokeys, if one is given.
    pub crs: Option<Crs>,
    /// True for PixelIsPoint, false for PixelIsArea (the default when the key is absent).
    pub pixel_is_point: bool,
    /// The GDAL_NODATA value, if any.
    pub nodata: Option<f64>,
    /// Image width and height in pixels.
    pub size: (u32, u32),
    /// True when the image is stored in tiles rather than strips.
    pub tiled: bool,
}

/// Sample type of a written GeoTIFF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GeoTiffSample {
    /// 32-bit float (half the size; heights to about 0.1 mm at 1 km).
    F32,
    /// 64-bit float (exact).
    #[default]
    F64,
}

/// Compression of a written GeoTIFF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GeoTiffCompression {
    /// Uncompressed.
    None,
    /// LZW.
    Lzw,
    /// Deflate (zlib).
    #[default]
    Deflate,
}

/// Options of [`write_geotiff`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GeoTiffWriteOptions {
    /// Sample type.
    pub sample: GeoTiffSample,
    /// Compression.
    pub compression: GeoTiffCompression,
    /// Write PixelIsPoint (tiepoint at the first node's centre) instead of PixelIsArea.
    pub pixel_is_point: bool,
    /// The CRS: an EPSG code is written as ProjectedCSType; a WKT one only as a citation (GDAL
    /// then shows it as the CRS's name, not as a definition).
    pub crs: Option<Crs>,
}

fn tiff_error(path: &Path, e: tiff::TiffError) -> TerrainError {
    match e {
        tiff::TiffError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            TerrainError::parse(path, "image data", format!("the file ends early ({io})"))
        }
        other => TerrainError::parse(path, "TIFF", other.to_string()),
    }
}

fn geo_error(path: &Path, message: impl Into<String>) -> TerrainError {
    TerrainError::parse(path, "GeoTIFF tags", message)
}

/// Reads a single-band GeoTIFF DEM into an elevation grid, with its CRS and encoding.
///
/// The grid's nodes are the pixel centres; its resolution is the pixel size, which must be the
/// same in x and y. Refuses, before decoding, an image of more than `max_cells` pixels.
///
/// Errors ([`TerrainError::Parse`] naming the file): not a TIFF, truncated or corrupt image
/// data, more than one band, no georeferencing, a rotated or sheared transformation,
/// non-square pixels, a missing GeoKeyDirectory (without it PixelIsArea and PixelIsPoint, half
/// a pixel apart, cannot be told apart), or a malformed one.
pub fn read_geotiff(
    path: impl AsRef<Path>,
    max_cells: u64,
) -> Result<(ElevationGrid, GeoTiffInfo), TerrainError> {
    let path = path.as_ref();
    let file = super::open_regular(path)?;
    let mut decoder = Decoder::new(BufReader::new(file)).map_err(|e| tiff_error(path, e))?;
    let (width, height) = decoder.dimensions().map_err(|e| tiff_error(path, e))?;
    crate::grid::check_size(u64::from(width), u64::from(height), max_cells)?;
    let samples = decoder
        .find_tag_unsigned::<u16>(Tag::SamplesPerPixel)
        .map_err(|e| tiff_error(path, e))?
        .unwrap_or(1);
    if samples != 1 {
        return Err(geo_error(
            path,
            format!("{samples} samples per pixel; expected a single-band elevation model"),
        ));
    }
    let f64_tag = |d: &mut Decoder<_>, tag: Tag| -> Result<Option<Vec<f64>>, TerrainError> {
        match d.find_tag(tag).map_err(|e| tiff_error(path, e))? {
            None => Ok(None),
            Some(v) => v
                .into_f64_vec()
                .map(Some)
                .map_err(|e| geo_error(path, format!("{tag:?}: {e}"))),
        }
    };
    let scale = f64_tag(&mut decoder, Tag::ModelPixelScaleTag)?;
    let tiepoint = f64_tag(&mut decoder, Tag::ModelTiepointTag)?;
    let transformation = f64_tag(&mut decoder, Tag::ModelTransformationTag)?;
    let keys = match decoder
        .find_tag(Tag::GeoKeyDirectoryTag)
        .map_err(|e| tiff_error(path, e))?
    {
        Some(v) => v
            .into_u16_vec()
            .map_err(|e| geo_error(path, format!("GeoKeyDirectory: {e}")))?,
        None => {
            return Err(geo_error(
                path,
                "no GeoKeyDirectory (tag 34735): without its raster type, PixelIsArea and PixelIsPoint \
                 (half a pixel apart) cannot be told apart",
            ));
        }
    };
    let keys = parse_geokeys(path, &keys)?;
    let pixel_is_point = match keys.get(GT_RASTER_TYPE) {
        None | Some(1) => false,
        Some(2) => true,
        Some(other) => {
            return Err(geo_error(
                path,
                format!(
                    "GTRasterTypeGeoKey = {other}; expected 1 (PixelIsArea) or 2 (PixelIsPoint)"
                ),
            ));
        }
    };
    let crs = keys
        .get(PROJECTED_CS_TYPE)
        .or_else(|| keys.get(GEOGRAPHIC_TYPE))
        .filter(|&c| c > 0 && c != USER_DEFINED)
        .map(|c| Crs::Epsg(u32::from(c)));
    // x = x0 + col * dx, y = y0 + row * dy for raster coordinates (col, row).
    let (x0, dx, y0, dy) = match (scale, tiepoint, transformation) {
        (_, _, Some(m)) => {
            if m.len() != 16 {
                return Err(geo_error(
                    path,
                    format!("ModelTransformation has {} values; expected 16", m.len()),
                ));
            }
            if m[1] != 0.0 || m[4] != 0.0 {
                return Err(geo_error(
                    path,
                    format!(
                        "ModelTransformation is rotated or sheared (terms {} and {}); expected a north-up \
                         raster (resample it, e.g. with gdalwarp, first)",
                        m[1], m[4]
                    ),
                ));
            }
            (m[3], m[0], m[7], m[5])
        }
        (Some(s), Some(t), None) => {
            if s.len() < 2 || t.len() < 6 {
                return Err(geo_error(
                    path,
                    format!(
                        "ModelPixelScale has {} values and ModelTiepoint {}; expected at least 2 and 6",
                        s.len(),
                        t.len()
                    ),
                ));
            }
            if t.len() > 6 {
                return Err(geo_error(
                    path,
                    format!(
                        "{} tiepoints; expected one (a grid of tiepoints is a warp, not a north-up raster)",
                        t.len() / 6
                    ),
                ));
            }
            (t[3] - t[0] * s[0], s[0], t[4] + t[1] * s[1], -s[1])
        }
        _ => {
            return Err(geo_error(
                path,
                "not georeferenced: expected ModelPixelScale with ModelTiepoint, or ModelTransformation",
            ));
        }
    };
    if !(dx.is_finite() && dy.is_finite() && x0.is_finite() && y0.is_finite())
        || dx == 0.0
        || dy == 0.0
    {
        return Err(geo_error(
            path,
            format!("pixel size {dx} x {dy} at ({x0}, {y0}); expected finite, non-zero values"),
        ));
    }
    if ((dx.abs() - dy.abs()) / dx.abs()).abs() > 1e-9 {
        return Err(geo_error(
            path,
            format!(
                "pixels of {} x {} are not square; the grid needs one resolution (resample the DEM first)",
                dx.abs(),
                dy.abs()
            ),
        ));
    }
    let nodata = match decoder
        .find_tag(Tag::GdalNodata)
        .map_err(|e| tiff_error(path, e))?
    {
        None => None,
        Some(v) => {
            let text = v
                .into_string()
                .map_err(|e| geo_error(path, format!("GDAL_NODATA: {e}")))?;
            let text = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
            Some(text.parse::<f64>().map_err(|_| {
                geo_error(path, format!("GDAL_NODATA = {text:?}; expected a number"))
            })?)
        }
    };
    let tiled = decoder.get_chunk_type() == tiff::decoder::ChunkType::Tile;
    let bytes = (u64::from(width) * u64::from(height)).saturating_mul(8);
    let mut limits = Limits::default();
    limits.decoding_buffer_size = usize::try_from(bytes).unwrap_or(usize::MAX).max(1 << 20);
    limits.intermediate_buffer_size = limits.decoding_buffer_size;
    let mut decoder = decoder.with_limits(limits);
    let image = decoder.read_image().map_err(|e| tiff_error(path, e))?;
    let values: Vec<f64> = match image {
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U64(v) => v.into_iter().map(|x| x as f64).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I64(v) => v.into_iter().map(|x| x as f64).collect(),
        DecodingResult::F16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F64(v) => v,
    };
    let (nx, ny) = (width as usize, height as usize);
    if values.len() != nx * ny {
        return Err(geo_error(
            path,
            format!(
                "{} samples decoded; expected {width} x {height}",
                values.len()
            ),
        ));
    }
    // Node centres: half a pixel in from the corner for PixelIsArea.
    let shift = if pixel_is_point { 0.0 } else { 0.5 };
    let res = dx.abs();
    let x_of = |col: f64| x0 + (col + shift) * dx;
    let y_of = |row: f64| y0 + (row + shift) * dy;
    let origin = [
        x_of(if dx > 0.0 { 0.0 } else { (nx - 1) as f64 }),
        y_of(if dy > 0.0 { 0.0 } else { (ny - 1) as f64 }),
    ];
    let mut heights = vec![f64::NAN; nx * ny];
    for row in 0..ny {
        let iy = if dy > 0.0 { row } else { ny - 1 - row };
        for col in 0..nx {
            let ix = if dx > 0.0 { col } else { nx - 1 - col };
            let v = values[row * nx + col];
            let unknown = v.is_nan() || nodata.is_some_and(|n| v == n);
            if !unknown {
                heights[iy * nx + ix] = v;
            }
        }
    }
    let grid = ElevationGrid::from_heights(heights, nx, ny, res, origin).map_err(|e| match e {
        TerrainError::InvalidParameter { value, .. } => geo_error(
            path,
            format!(
                "sample {value} is not a usable height (NaN or GDAL_NODATA marks unknown nodes)"
            ),
        ),
        other => other,
    })?;
    let info = GeoTiffInfo {
        crs,
        pixel_is_point,
        nodata,
        size: (width, height),
        tiled,
    };
    Ok((grid, info))
}

/// GeoKeys with a short value stored in the directory itself.
struct GeoKeys(Vec<(u16, u16)>);

impl GeoKeys {
    fn get(&self, id: u16) -> Option<u16> {
        self.0.iter().find(|(k, _)| *k == id).map(|(_, v)| *v)
    }
}

fn parse_geokeys(path: &Path, raw: &[u16]) -> Result<GeoKeys, TerrainError> {
    if raw.len() < 4 {
        return Err(geo_error(
            path,
            format!(
                "GeoKeyDirectory has {} values; expected a 4-value header",
                raw.len()
            ),
        ));
    }
    if raw[0] != 1 {
        return Err(geo_error(
            path,
            format!("GeoKeyDirectory version {}; expected 1", raw[0]),
        ));
    }
    let n = raw[3] as usize;
    if raw.len() < 4 + 4 * n {
        return Err(geo_error(
            path,
            format!(
                "GeoKeyDirectory declares {n} keys but holds {} values; expected {}",
                raw.len(),
                4 + 4 * n
            ),
        ));
    }
    Ok(GeoKeys(
        raw[4..4 + 4 * n]
            .chunks_exact(4)
            // Location 0: the value is the key's short value itself.
            .filter(|e| e[1] == 0 && e[2] == 1)
            .map(|e| (e[0], e[3]))
            .collect(),
    ))
}

/// Writes a layer over `grid`'s nodes (heights, slope, cost-to-come, ...: `layer` row-major
/// `(ny, nx)` like [`ElevationGrid::heights`], NaN for no data) as a single-band GeoTIFF with
/// the grid's georeferencing, so GDAL and QGIS place it where the terrain is.
///
/// Row 0 of the image is the grid's last row (largest y). NaN is declared as GDAL_NODATA.
/// Written through a temporary file renamed over `path`, so a failed write leaves no half file.
pub fn write_geotiff(
    path: impl AsRef<Path>,
    grid: &ElevationGrid,
    layer: &[f64],
    options: &GeoTiffWriteOptions,
) -> Result<(), TerrainError> {
    let path = path.as_ref();
    let (nx, ny) = (grid.nx(), grid.ny());
    if layer.len() != nx * ny {
        return Err(TerrainError::InvalidShape {
            name: "layer",
            got: format!("{} values", layer.len()),
            expected: format!("{ny} rows x {nx} columns = {} values", nx * ny),
        });
    }
    let (Ok(width), Ok(height)) = (u32::try_from(nx), u32::try_from(ny)) else {
        return Err(TerrainError::InvalidShape {
            name: "layer",
            got: format!("{ny} x {nx}"),
            expected: "at most 2^32 - 1 rows and columns".into(),
        });
    };
    let epsg = match &options.crs {
        Some(Crs::Epsg(code)) => Some(u16::try_from(*code).map_err(|_| {
            TerrainError::invalid("crs", code, "an EPSG code below 65536 for a GeoTIFF key")
        })?),
        _ => None,
    };
    let res = grid.resolution();
    let b = grid.bounds();
    let shift = if options.pixel_is_point { 0.0 } else { 0.5 };
    let tiepoint = [
        0.0,
        0.0,
        0.0,
        b.min_x - shift * res,
        b.max_y + shift * res,
        0.0,
    ];
    let mut keys: Vec<u16> = vec![1, 1, 0, 0];
    let mut citation = None;
    let mut push = |id: u16, location: u16, count: u16, value: u16| {
        keys.extend_from_slice(&[id, location, count, value]);
    };
    // Projected when an EPSG code is given (codes of geographic CRSs are below 5000 and are
    // written as GeographicType instead).
    match (epsg, &options.crs) {
        (Some(code), _) if code < 5000 => {
            push(GT_MODEL_TYPE, 0, 1, 2);
            push(
                GT_RASTER_TYPE,
                0,
                1,
                if options.pixel_is_point { 2 } else { 1 },
            );
            push(GEOGRAPHIC_TYPE, 0, 1, code);
        }
        (Some(code), _) => {
            push(GT_MODEL_TYPE, 0, 1, 1);
            push(
                GT_RASTER_TYPE,
                0,
                1,
                if options.pixel_is_point { 2 } else { 1 },
            );
            push(PROJECTED_CS_TYPE, 0, 1, code);
        }
        (None, Some(Crs::Wkt(wkt))) => {
            let text = format!("{wkt}|");
            push(GT_MODEL_TYPE, 0, 1, 1);
            push(
                GT_RASTER_TYPE,
                0,
                1,
                if options.pixel_is_point { 2 } else { 1 },
            );
            // GTCitationGeoKey, in GeoAsciiParams.
            push(1026, 34737, text.len().min(u16::MAX as usize) as u16, 0);
            citation = Some(text);
        }
        _ => {
            push(
                GT_RASTER_TYPE,
                0,
                1,
                if options.pixel_is_point { 2 } else { 1 },
            );
        }
    }
    keys[3] = ((keys.len() - 4) / 4) as u16;
    let mut rows = Vec::with_capacity(nx * ny);
    for row in 0..ny {
        rows.extend_from_slice(&layer[(ny - 1 - row) * nx..(ny - row) * nx]);
    }
    let compression = match options.compression {
        GeoTiffCompression::None => Compression::Uncompressed,
        GeoTiffCompression::Lzw => Compression::Lzw,
        GeoTiffCompression::Deflate => Compression::Deflate(DeflateLevel::Balanced),
    };
    super::write_atomically_owned(path, |file| {
        let mut out = BufWriter::new(file);
        let image = Image {
            width,
            height,
            rows: &rows,
            sample: options.sample,
            compression,
        };
        let tags = GeoTags {
            scale: &[res, res, 0.0],
            tiepoint: &tiepoint,
            keys: &keys,
            citation: citation.as_deref(),
        };
        write_tiff(&mut out, &image, &tags).map_err(|e| std::io::Error::other(e.to_string()))?;
        out.into_inner().map_err(|e| e.into_error())
    })
}

/// The pixels of a one-band image to write, top row first.
struct Image<'a> {
    width: u32,
    height: u32,
    rows: &'a [f64],
    sample: GeoTiffSample,
    compression: Compression,
}

/// The GeoTIFF tags that place the image: pixel scale, tie point, GeoKey directory and the
/// optional ASCII parameters (a WKT citation).
struct GeoTags<'a> {
    scale: &'a [f64],
    tiepoint: &'a [f64],
    keys: &'a [u16],
    citation: Option<&'a str>,
}

fn write_tiff<W: std::io::Write + Seek>(
    out: W,
    image: &Image<'_>,
    tags: &GeoTags<'_>,
) -> tiff::TiffResult<()> {
    let &Image {
        width,
        height,
        rows,
        sample,
        compression,
    } = image;
    let &GeoTags {
        scale,
        tiepoint,
        keys,
        citation,
    } = tags;
    let mut encoder = TiffEncoder::new(out)?.with_compression(compression);
    macro_rules! write_with {
        ($color:ty, $data:expr) => {{
            let mut image = encoder.new_image::<$color>(width, height)?;
            let dir = image.encoder();
            dir.write_tag(Tag::ModelPixelScaleTag, scale)?;
            dir.write_tag(Tag::ModelTiepointTag, tiepoint)?;
            dir.write_tag(Tag::GeoKeyDirectoryTag, keys)?;
            if let Some(text) = citation {
                dir.write_tag(Tag::GeoAsciiParamsTag, text)?;
            }
            dir.write_tag(Tag::GdalNodata, "nan")?;
            image.write_data($data)
        }};
    }
    match sample {
        GeoTiffSample::F64 => write_with!(colortype::Gray64Float, rows),
        GeoTiffSample::F32 => {
            let data: Vec<f32> = rows.iter().map(|&v| v as f32).collect();
            write_with!(colortype::Gray32Float, &data[..])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::temp_folder;
    use super::*;

    fn sample_grid(origin: [f64; 2]) -> ElevationGrid {
        let (nx, ny) = (7, 5);
        let heights = (0..nx * ny)
            .map(|k| {
                let (ix, iy) = (k % nx, k / nx);
                if (ix, iy) == (3, 2) {
                    f64::NAN
                } else {
                    0.25 * ix as f64 - 0.5 * iy as f64 + 100.0
                }
            })
            .collect();
        ElevationGrid::from_heights(heights, nx, ny, 0.5, origin).unwrap()
    }

    fn same_heights(a: &ElevationGrid, b: &ElevationGrid) -> bool {
        a.heights()
            .iter()
            .zip(b.heights())
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
    }

    #[test]
    fn round_trips_every_encoding_and_raster_type() {
        let dir = temp_folder("geotiff-rt");
        let grid = sample_grid([500_000.25, 7_000_000.75]);
        for sample in [GeoTiffSample::F32, GeoTiffSample::F64] {
            for compression in [
                GeoTiffCompression::None,
                GeoTiffCompression::Lzw,
                GeoTiffCompression::Deflate,
            ] {
                for pixel_is_point in [false, true] {
                    let path = dir.join("dem.tif");
                    let options = GeoTiffWriteOptions {
                        sample,
                        compression,
                        pixel_is_point,
                        crs: Some(Crs::Epsg(32723)),
                    };
                    write_geotiff(&path, &grid, grid.heights(), &options).unwrap();
                    let (back, info) = read_geotiff(&path, 1 << 20).unwrap();
                    assert_eq!(info.crs, Some(Crs::Epsg(32723)));
                    assert_eq!(info.pixel_is_point, pixel_is_point);
                    assert!(info.nodata.unwrap().is_nan());
                    assert_eq!(back.shape(), grid.shape());
                    assert_eq!(back.resolution(), grid.resolution());
                    for k in 0..2 {
                        let (a, b) = (back.origin()[k], grid.origin()[k]);
                        assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} vs {b}");
                    }
                    assert!(same_heights(&back, &grid), "{sample:?} {compression:?}");
                    assert!(back.heights()[back.index(3, 2)].is_nan());
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn half_pixel_shift_follows_the_raster_type() {
        // The same tiepoint read as PixelIsArea (the corner) and PixelIsPoint (the centre):
        // the node centres differ by half a pixel in x and y.
        let dir = temp_folder("geotiff-shift");
        let path = dir.join("dem.tif");
        let grid = sample_grid([10.0, 20.0]);
        for pixel_is_point in [false, true] {
            write_geotiff(
                &path,
                &grid,
                grid.heights(),
                &GeoTiffWriteOptions {
                    pixel_is_point,
                    ..Default::default()
                },
            )
            .unwrap();
            // Flip the raster-type key in the file and read again: the grid moves by half a
            // pixel (0.25 m) towards or away from the tiepoint.
            let bytes = std::fs::read(&path).unwrap();
            let flipped = flip_raster_type(&bytes);
            let flipped_path = dir.join("flipped.tif");
            std::fs::write(&flipped_path, flipped).unwrap();
            let (a, _) = read_geotiff(&path, 1 << 20).unwrap();
            let (b, info) = read_geotiff(&flipped_path, 1 << 20).unwrap();
            assert_eq!(info.pixel_is_point, !pixel_is_point);
            assert_eq!(a.origin(), [10.0, 20.0]);
            let d = if pixel_is_point { 0.25 } else { -0.25 };
            assert_eq!(b.origin(), [10.0 + d, 20.0 - d]);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The file with GTRasterTypeGeoKey's value switched between 1 and 2.
    fn flip_raster_type(bytes: &[u8]) -> Vec<u8> {
        let mut out = bytes.to_vec();
        for (area, point) in [(1u16, 2u16), (2, 1)] {
            let from: Vec<u8> = [GT_RASTER_TYPE, 0, 1, area]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            if let Some(at) = out.windows(8).position(|w| w == from) {
                out[at + 6..at + 8].copy_from_slice(&point.to_le_bytes());
                return out;
            }
        }
        panic!("no raster type key found")
    }

    #[test]
    fn malformed_and_unsupported_georeferencing_is_refused_with_a_reason() {
        let dir = temp_folder("geotiff-bad");
        let grid = sample_grid([0.0, 0.0]);
        let path = dir.join("dem.tif");
        write_geotiff(
            &path,
            &grid,
            grid.heights(),
            &GeoTiffWriteOptions::default(),
        )
        .unwrap();
        let good = std::fs::read(&path).unwrap();
        let write = |name: &str, bytes: &[u8]| {
            let p = dir.join(name);
            std::fs::write(&p, bytes).unwrap();
            p
        };
        let expect = |p: &Path, needle: &str| {
            let err = read_geotiff(p, 1 << 20).unwrap_err();
            let text = err.to_string();
            assert!(matches!(err, TerrainError::Parse { .. }), "{text}");
            assert!(text.starts_with(&format!("{}: ", p.display())), "{text}");
            assert!(text.contains(needle), "{text}");
        };
        // Missing geokey directory: the tag number changed to an unknown private tag.
        let mut bytes = good.clone();
        retag(&mut bytes, 34735, 65000);
        expect(&write("nokeys.tif", &bytes), "no GeoKeyDirectory");
        // No georeferencing at all.
        let mut bytes = good.clone();
        retag(&mut bytes, 33550, 65001);
        retag(&mut bytes, 33922, 65002);
        expect(&write("nogeo.tif", &bytes), "not georeferenced");
        // Truncated image data.
        expect(&write("cut.tif", &good[..good.len() / 3]), "");
        // Not a TIFF.
        expect(&write("text.tif", b"hello"), "TIFF");
        // Too large for the cell limit: refused before decoding.
        assert!(matches!(
            read_geotiff(&path, 10),
            Err(TerrainError::GridTooLarge { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Renames a tag in a little-endian classic TIFF's first IFD.
    fn retag(bytes: &mut [u8], from: u16, to: u16) {
        let ifd = u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize;
        let n = u16::from_le_bytes([bytes[ifd], bytes[ifd + 1]]) as usize;
        for e in 0..n {
            let at = ifd + 2 + 12 * e;
            if u16::from_le_bytes([bytes[at], bytes[at + 1]]) == from {
                bytes[at..at + 2].copy_from_slice(&to.to_le_bytes());
                return;
            }
        }
        panic!("tag {from} not found");
    }

    #[test]
    fn any_layer_is_written_with_the_grids_georeferencing() {
        let dir = temp_folder("geotiff-layer");
        let grid = sample_grid([3.0, -4.0]);
        let layer: Vec<f64> = (0..grid.nx() * grid.ny()).map(|k| k as f64 * 0.5).collect();
        let path = dir.join("cost.tif");
        write_geotiff(&path, &grid, &layer, &GeoTiffWriteOptions::default()).unwrap();
        let (back, _) = read_geotiff(&path, 1 << 20).unwrap();
        assert_eq!(back.heights(), &layer[..]);
        assert_eq!(back.origin(), grid.origin());
        let err = write_geotiff(&path, &grid, &layer[1..], &GeoTiffWriteOptions::default());
        assert!(matches!(
            err,
            Err(TerrainError::InvalidShape { name: "layer", .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
