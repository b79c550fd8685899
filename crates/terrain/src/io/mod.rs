//! Point-cloud readers and writers: PCD, PLY and XYZ/CSV text.
//!
//! [`read_point_cloud`] picks the reader from the file's extension (case-insensitive): `.pcd`
//! ([PCL's format](https://pointclouds.org/documentation/tutorials/pcd_file_format.html),
//! `DATA ascii`, `binary` and `binary_compressed`), `.ply` (ascii, binary little- and big-endian)
//! and `.xyz`, `.csv`, `.txt` (columns of numbers). Each reader also exists for bytes already in
//! memory ([`parse_pcd`], [`parse_ply`], [`parse_xyz`]), and each writer for any
//! [`std::io::Write`] ([`write_pcd_to`], [`write_ply_to`], [`write_xyz_to`]).
//!
//! Only x, y and z are kept; other fields (colour, intensity, normals, faces) are read past.
//! Points with a NaN or infinite coordinate are dropped and counted by the [`PointCloud`].
//! A malformed file gives [`TerrainError::Parse`] with the location (`line N` or
//! `byte offset N`) and what was expected there; a reader never panics and never allocates
//! more than the file's own size justifies, whatever counts its header claims.
//!
//! The writers store f64 coordinates exactly (PCD `F 8`, PLY `double`, shortest round-trip
//! decimals in text), and write through a temporary file in the target's folder that is renamed
//! over the target at the end, so a failed write never leaves half a file behind.
//!
//! ```
//! use roughplan_terrain::{PointCloud, io};
//!
//! let cloud = PointCloud::from_points([[0.0, 0.0, 1.5], [0.1, -2.0, 1e-300], [1e300, 4.0, -0.25]]);
//! let path = std::env::temp_dir().join(format!("roughplan-io-doc-{}.ply", std::process::id()));
//! io::write_ply(&path, &cloud, io::PlyEncoding::BinaryLittleEndian).unwrap();
//! let back = roughplan_terrain::read_point_cloud(&path).unwrap();
//! assert_eq!(back, cloud);
//! std::fs::remove_file(&path).unwrap();
//!
//! // Malformed input says where and what.
//! let err = io::parse_xyz(b"1 2 3\n4 five 6\n", "cloud.xyz".as_ref()).unwrap_err();
//! assert_eq!(err.to_string(), "cloud.xyz: line 2: cannot parse \"five\" as a number (column 2, y)");
//! ```

mod geotiff;
mod las;
mod pcd;
mod ply;
mod source;
mod xyz;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::{PointCloud, TerrainError};

pub use geotiff::{
    GeoTiffCompression, GeoTiffInfo, GeoTiffSample, GeoTiffWriteOptions, read_geotiff,
    write_geotiff,
};
pub use las::{LasFilter, LasInfo, LasWriteOptions, Returns, read_las, read_las_grid, write_las};
pub use pcd::{PcdEncoding, parse_pcd, read_pcd, write_pcd, write_pcd_to};
pub use ply::{PlyEncoding, parse_ply, read_ply, write_ply, write_ply_to};
pub use source::{SourceInfo, SourceOptions, read_grid};
pub use xyz::{parse_xyz, read_xyz, write_xyz, write_xyz_to};

/// The file formats roughplan knows, as named by an extension or recognised by content.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileFormat {
    /// PCL's PCD (`.pcd`).
    Pcd,
    /// Stanford PLY (`.ply`).
    Ply,
    /// Columns of numbers (`.xyz`, `.csv`, `.txt`); has no signature.
    Xyz,
    /// ASPRS LAS or LAZ (`.las`, `.laz`; starts with `LASF`).
    Las,
    /// TIFF / GeoTIFF DEM (`.tif`, `.tiff`; starts with `II*\0`, `MM\0*` or BigTIFF's `II+\0`).
    Tiff,
    /// ROS 1 bag (`.bag`; starts with `#ROSBAG V2.0`).
    RosBag,
    /// MCAP (ROS 2 bag storage, `.mcap`).
    Mcap,
    /// SQLite (ROS 2 bag storage, `.db3`).
    Sqlite,
}

impl FileFormat {
    /// The format's usual name.
    pub fn name(self) -> &'static str {
        match self {
            FileFormat::Pcd => "PCD",
            FileFormat::Ply => "PLY",
            FileFormat::Xyz => "XYZ/CSV text",
            FileFormat::Las => "LAS/LAZ",
            FileFormat::Tiff => "TIFF",
            FileFormat::RosBag => "ROS 1 bag",
            FileFormat::Mcap => "MCAP",
            FileFormat::Sqlite => "SQLite (ROS 2 bag)",
        }
    }

    /// The format an extension names (case-insensitive), if any.
    pub fn from_extension(extension: &str) -> Option<FileFormat> {
        Some(match extension.to_ascii_lowercase().as_str() {
            "pcd" => FileFormat::Pcd,
            "ply" => FileFormat::Ply,
            "xyz" | "csv" | "txt" => FileFormat::Xyz,
            "las" | "laz" => FileFormat::Las,
            "tif" | "tiff" => FileFormat::Tiff,
            "bag" => FileFormat::RosBag,
            "mcap" => FileFormat::Mcap,
            "db3" => FileFormat::Sqlite,
            _ => return None,
        })
    }

    /// The format the first bytes of a file announce, if they carry a signature (text
    /// formats without one give `None`).
    pub fn from_content(head: &[u8]) -> Option<FileFormat> {
        let starts = |m: &[u8]| head.starts_with(m);
        if starts(b"LASF") {
            Some(FileFormat::Las)
        } else if starts(b"II*\0") || starts(b"MM\0*") || starts(b"II+\0") || starts(b"MM\0+") {
            Some(FileFormat::Tiff)
        } else if starts(b"#ROSBAG V") {
            Some(FileFormat::RosBag)
        } else if starts(b"\x89MCAP") {
            Some(FileFormat::Mcap)
        } else if starts(b"SQLite format 3\0") {
            Some(FileFormat::Sqlite)
        } else if starts(b"ply\n") || starts(b"ply\r\n") {
            Some(FileFormat::Ply)
        } else if starts(b"# .PCD") || starts(b"VERSION") || starts(b"FIELDS") {
            Some(FileFormat::Pcd)
        } else {
            None
        }
    }
}

/// Bytes read from the start of a file to recognise its format.
const SNIFF_BYTES: usize = 16;

/// The format of a file: by its content where the content has a signature, else by its
/// extension. A signature that contradicts the extension is an error naming both.
pub fn detect_format(path: impl AsRef<Path>) -> Result<FileFormat, TerrainError> {
    let path = path.as_ref();
    let mut head = [0u8; SNIFF_BYTES];
    // Checked before opening: opening a FIFO would block until someone writes to it.
    let meta = std::fs::metadata(path).map_err(|e| io_error(path, &e))?;
    if !meta.is_file() {
        return Err(TerrainError::Io {
            path: path.to_path_buf(),
            message: format!("{}, expected a regular file", kind_of(&meta)),
        });
    }
    let n = {
        let mut file = File::open(path).map_err(|e| io_error(path, &e))?;
        let mut n = 0;
        while n < head.len() {
            match std::io::Read::read(&mut file, &mut head[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) => return Err(io_error(path, &e)),
            }
        }
        n
    };
    format_from(path, &head[..n])
}

fn extension_of(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn format_from(path: &Path, head: &[u8]) -> Result<FileFormat, TerrainError> {
    let extension = extension_of(path);
    let by_name = FileFormat::from_extension(&extension);
    match (FileFormat::from_content(head), by_name) {
        (Some(content), Some(name)) if content != name => Err(TerrainError::parse(
            path,
            "byte offset 0",
            format!(
                "the extension .{extension} says {} but the content is {} (it starts with {}); rename the file or check it",
                name.name(),
                content.name(),
                quote(&head[..head.len().min(8)])
            ),
        )),
        (Some(content), _) => Ok(content),
        (None, Some(name)) => Ok(name),
        (None, None) => Err(TerrainError::UnsupportedFormat {
            path: path.to_path_buf(),
            extension,
        }),
    }
}

/// The point-cloud format for a file's extension alone (for bytes already in memory).
fn format_of(path: &Path) -> Result<FileFormat, TerrainError> {
    let extension = extension_of(path);
    FileFormat::from_extension(&extension).ok_or(TerrainError::UnsupportedFormat {
        path: path.to_path_buf(),
        extension,
    })
}

/// Reads a point cloud. The format comes from the content where it has a signature (LAS
/// `LASF`, PLY `ply`, PCD's header), else from the extension: `.pcd`, `.ply`, `.las`/`.laz`,
/// or `.xyz`, `.csv`, `.txt` (case-insensitive). LAS/LAZ keeps every point (use [`read_las`]
/// or [`read_las_grid`] to filter by class or return).
///
/// Errors: [`TerrainError::UnsupportedFormat`] when neither the content nor the extension names
/// a point-cloud format, [`TerrainError::Parse`] when they disagree, when the file holds a grid
/// or a bag rather than a cloud, or when its contents are malformed, [`TerrainError::Io`] when
/// the file cannot be read.
pub fn read_point_cloud(path: impl AsRef<Path>) -> Result<PointCloud, TerrainError> {
    read_point_cloud_with_limit(path, DEFAULT_MAX_READ_BYTES)
}

/// [`read_point_cloud`] with a memory guard of `max_bytes` instead of
/// [`DEFAULT_MAX_READ_BYTES`]: the file's bytes, any unpacked (compressed) body and the points
/// it declares or can hold (24 bytes each) must fit in `max_bytes`, else
/// [`TerrainError::ReadTooLarge`] before anything that large is allocated.
pub fn read_point_cloud_with_limit(
    path: impl AsRef<Path>,
    max_bytes: u64,
) -> Result<PointCloud, TerrainError> {
    let path = path.as_ref();
    let format = detect_format(path)?;
    match format {
        FileFormat::Las => {
            let (cloud, _) = las::read_las_within(path, &LasFilter::all(), max_bytes)?;
            return Ok(cloud);
        }
        FileFormat::Pcd | FileFormat::Ply | FileFormat::Xyz => {}
        other => {
            return Err(TerrainError::parse(
                path,
                "byte offset 0",
                format!(
                    "a {} file is not a point cloud this reader handles{}",
                    other.name(),
                    match other {
                        FileFormat::Tiff =>
                            " (a GeoTIFF DEM is a grid: read it with io::read_geotiff)",
                        _ =>
                            " (ROS bags are read from Python: Terrain.from_file with the roughplan[ros] extra)",
                    }
                ),
            ));
        }
    }
    let bytes = read_bytes(path, max_bytes)?;
    parse_as(format, &bytes, path, max_bytes)
}

/// Parses a point cloud from bytes already in memory, choosing the format from `path`'s
/// extension like [`read_point_cloud`]; `path` is only used for that and for error messages.
/// (LAS/LAZ and grids are read from files only.)
pub fn parse_point_cloud(bytes: &[u8], path: &Path) -> Result<PointCloud, TerrainError> {
    parse_as(format_of(path)?, bytes, path, DEFAULT_MAX_READ_BYTES)
}

fn parse_as(
    format: FileFormat,
    bytes: &[u8],
    path: &Path,
    max_bytes: u64,
) -> Result<PointCloud, TerrainError> {
    match format {
        FileFormat::Pcd => pcd::parse_within(bytes, path, max_bytes),
        FileFormat::Ply => ply::parse_within(bytes, path, max_bytes),
        FileFormat::Xyz => xyz::parse_within(bytes, path, max_bytes),
        other => Err(TerrainError::parse(
            path,
            "byte offset 0",
            format!(
                "{} data cannot be parsed from memory; read the file instead",
                other.name()
            ),
        )),
    }
}

/// The memory guard of one read by default: 4 GiB for the file, any unpacked body and the
/// points together.
pub const DEFAULT_MAX_READ_BYTES: u64 = 4 << 30;

/// Bytes a decoded point takes in a [`PointCloud`].
const POINT_BYTES: u128 = 24;

/// Checks one read's memory against the guard: `file` bytes held, `unpacked` bytes of a
/// decompressed body, and `points` points to be decoded.
fn check_read_memory(
    path: &Path,
    file: usize,
    unpacked: usize,
    points: usize,
    max_bytes: u64,
) -> Result<(), TerrainError> {
    let bytes = file as u128 + unpacked as u128 + points as u128 * POINT_BYTES;
    if bytes > max_bytes as u128 {
        return Err(TerrainError::ReadTooLarge {
            path: path.to_path_buf(),
            bytes,
            limit: max_bytes,
        });
    }
    Ok(())
}

/// Number of lines in `bytes` (the most points a text body can hold).
fn line_count(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count() + 1
}

/// What kind of file system object `meta` describes, for an error message.
fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Reads a whole regular file (devices, FIFOs, sockets and directories are refused, also
/// behind symbolic links), never more bytes than its size says, and only when that size fits
/// the memory guard. Failures are [`TerrainError::Io`] naming the file.
fn read_bytes(path: &Path, max_bytes: u64) -> Result<Vec<u8>, TerrainError> {
    use std::io::Read;
    let not_regular = |meta: &std::fs::Metadata| TerrainError::Io {
        path: path.to_path_buf(),
        message: format!("{}, expected a regular file", kind_of(meta)),
    };
    // Checked before opening: opening a FIFO would block until someone writes to it.
    let meta = std::fs::metadata(path).map_err(|e| io_error(path, &e))?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let file = File::open(path).map_err(|e| io_error(path, &e))?;
    // Checked again on the opened file, in case the path was replaced in between.
    let meta = file.metadata().map_err(|e| io_error(path, &e))?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let size = meta.len();
    if size > max_bytes {
        return Err(TerrainError::ReadTooLarge {
            path: path.to_path_buf(),
            bytes: size as u128,
            limit: max_bytes,
        });
    }
    let size = usize::try_from(size).map_err(|_| TerrainError::ReadTooLarge {
        path: path.to_path_buf(),
        bytes: size as u128,
        limit: max_bytes,
    })?;
    let mut bytes = Vec::new();
    bytes
        .try_reserve_exact(size)
        .map_err(|_| TerrainError::Io {
            path: path.to_path_buf(),
            message: format!("cannot allocate {size} bytes to read it"),
        })?;
    // A file that grows while it is read is read up to the size it had.
    file.take(size as u64)
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(path, &e))?;
    Ok(bytes)
}

/// Opens a regular file for reading (devices, FIFOs, sockets and directories are refused before
/// opening, since opening a FIFO blocks).
fn open_regular(path: &Path) -> Result<File, TerrainError> {
    let meta = std::fs::metadata(path).map_err(|e| io_error(path, &e))?;
    if !meta.is_file() {
        return Err(TerrainError::Io {
            path: path.to_path_buf(),
            message: format!("{}, expected a regular file", kind_of(&meta)),
        });
    }
    File::open(path).map_err(|e| io_error(path, &e))
}

fn io_error(path: &Path, e: &std::io::Error) -> TerrainError {
    TerrainError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Writes `path` atomically: `write` fills a temporary file in the same folder, which is then
/// flushed, synced and renamed over `path`. On any failure the temporary file is removed and
/// an existing `path` is left untouched.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<(), TerrainError> {
    let Some(name) = path.file_name() else {
        return Err(TerrainError::Io {
            path: path.to_path_buf(),
            message: "the path names no file".into(),
        });
    };
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let unique = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let temp = folder.join(format!(
        ".{}.{}-{unique}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)?;
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        io_error(path, &e)
    })
}

/// Like [`write_atomically`] for writers that must own the file (the `las` crate's): `write`
/// gets the temporary file and hands it back when done.
fn write_atomically_owned(
    path: &Path,
    write: impl FnOnce(File) -> std::io::Result<File>,
) -> Result<(), TerrainError> {
    let mut slot = None;
    write_atomically(path, |out| {
        // The buffered writer is empty here: hand its file over, then take it back.
        out.flush()?;
        let file = out.get_ref().try_clone()?;
        let file = write(file)?;
        slot = Some(file);
        Ok(())
    })?;
    drop(slot);
    Ok(())
}

/// One line of a text file or text header.
#[derive(Debug, Clone, Copy)]
struct Line<'a> {
    /// 1-based line number.
    number: usize,
    /// The line without its `\n` or `\r\n`.
    text: &'a [u8],
    /// Byte offset just past the line's terminator (where the next line starts).
    end: usize,
}

/// The lines of `bytes` from byte offset `start`, numbered from `first_number`.
#[derive(Debug, Clone)]
struct Lines<'a> {
    bytes: &'a [u8],
    pos: usize,
    number: usize,
}

impl<'a> Lines<'a> {
    fn new(bytes: &'a [u8], start: usize, first_number: usize) -> Self {
        Lines {
            bytes,
            pos: start,
            number: first_number,
        }
    }

    /// Number the next line would have (the line after the last one read).
    fn next_number(&self) -> usize {
        self.number
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = Line<'a>;

    fn next(&mut self) -> Option<Line<'a>> {
        let rest = self.bytes.get(self.pos..).filter(|r| !r.is_empty())?;
        let (mut text, consumed) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        if let [head @ .., b'\r'] = text {
            text = head;
        }
        let line = Line {
            number: self.number,
            text,
            end: self.pos + consumed,
        };
        self.pos += consumed;
        self.number += 1;
        Some(line)
    }
}

/// Whitespace-separated tokens of a line.
fn tokens(text: &[u8]) -> impl Iterator<Item = &[u8]> {
    text.split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
}

/// `text` without leading and trailing ASCII whitespace.
fn trim(text: &[u8]) -> &[u8] {
    text.trim_ascii()
}

/// Parses a decimal number (also `nan`, `inf`), or `None`.
fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A token quoted for an error message, shortened when long.
fn quote(token: &[u8]) -> String {
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(&token[..token.len().min(MAX)]);
    if token.len() > MAX {
        format!("{:?}...", text)
    } else {
        format!("{:?}", text)
    }
}

/// True when the bytes hold nothing but ASCII whitespace.
fn is_blank(bytes: &[u8]) -> bool {
    bytes.iter().all(u8::is_ascii_whitespace)
}

fn at_line(n: usize) -> String {
    format!("line {n}")
}

fn at_byte(offset: usize) -> String {
    format!("byte offset {offset}")
}

/// Scalar types of binary PCD and PLY data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The value at the start of `bytes`, or `None` when `bytes` is too short.
    fn read(self, bytes: &[u8], big_endian: bool) -> Option<f64> {
        macro_rules! get {
            ($t:ty, $n:literal) => {{
                let b = *bytes.first_chunk::<$n>()?;
                if big_endian {
                    <$t>::from_be_bytes(b)
                } else {
                    <$t>::from_le_bytes(b)
                }
            }};
        }
        Some(match self {
            Scalar::I8 => get!(i8, 1) as f64,
            Scalar::U8 => get!(u8, 1) as f64,
            Scalar::I16 => get!(i16, 2) as f64,
            Scalar::U16 => get!(u16, 2) as f64,
            Scalar::I32 => get!(i32, 4) as f64,
            Scalar::U32 => get!(u32, 4) as f64,
            Scalar::I64 => get!(i64, 8) as f64,
            Scalar::U64 => get!(u64, 8) as f64,
            Scalar::F32 => get!(f32, 4) as f64,
            Scalar::F64 => get!(f64, 8),
        })
    }
}

/// Appends `points` to `cloud`, reading x, y and z with `coordinate(point, axis)`.
fn push_all(
    cloud: &mut PointCloud,
    points: usize,
    mut coordinate: impl FnMut(usize, usize) -> f64,
) {
    for i in 0..points {
        cloud.push([coordinate(i, 0), coordinate(i, 1), coordinate(i, 2)]);
    }
}

/// Shortest decimal text that reads back as exactly `v` (exponent notation for very large and
/// very small magnitudes).
fn write_f64(out: &mut impl Write, v: f64) -> std::io::Result<()> {
    write!(out, "{v:?}")
}

fn write_xyz_line(out: &mut impl Write, p: &[f64; 3], separator: u8) -> std::io::Result<()> {
    write_f64(out, p[0])?;
    out.write_all(&[separator])?;
    write_f64(out, p[1])?;
    out.write_all(&[separator])?;
    write_f64(out, p[2])?;
    out.write_all(b"\n")
}

#[cfg(test)]
pub(crate) mod test_support {
    //! Random clouds with extreme values and temporary folders for the IO tests.
    use rand::{RngExt, SeedableRng};

    use crate::PointCloud;

    /// Values that stress a format's number handling.
    pub const EXTREMES: [f64; 12] = [
        0.0,
        -0.0,
        1.0,
        -1.5,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        5e-324,
        1e300,
        -1e-300,
        0.1,
        123456789.12345679,
    ];

    /// A cloud of `n` points mixing random magnitudes and the extreme values.
    pub fn random_cloud(seed: u64, n: usize) -> PointCloud {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        PointCloud::from_points((0..n).map(|i| {
            std::array::from_fn(|k| match (i + k) % 4 {
                0 => EXTREMES[rng.random_range(0..EXTREMES.len())],
                1 => rng.random_range(-1e6..1e6),
                2 => rng.random_range(-1.0..1.0) * 10f64.powi(rng.random_range(-300..300)),
                _ => f64::from_bits(
                    rng.random::<u64>() & !(0x7ff << 52) | (rng.random_range(1..0x7fe_u64) << 52),
                ),
            })
        }))
    }

    /// Asserts that two clouds hold bit-identical points.
    pub fn assert_bit_equal(a: &PointCloud, b: &PointCloud) {
        assert_eq!(a.len(), b.len());
        for (p, q) in a.points().iter().zip(b.points()) {
            assert_eq!(p.map(f64::to_bits), q.map(f64::to_bits), "{p:?} vs {q:?}");
        }
    }

    /// A fresh, empty temporary folder for one test.
    pub fn temp_folder(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("roughplan-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }
}

#[cfg(test)]
mod tests {
    use super::test_support::*;
    use super::*;

    #[test]
    fn dispatches_on_the_extension_case_insensitively() {
        let dir = temp_folder("dispatch");
        let cloud = random_cloud(1, 20);
        for name in [
            "a.pcd", "b.PCD", "c.ply", "d.Ply", "e.xyz", "f.CSV", "g.txt",
        ] {
            let path = dir.join(name);
            match format_of(&path).unwrap() {
                FileFormat::Pcd => write_pcd(&path, &cloud, PcdEncoding::Binary).unwrap(),
                FileFormat::Ply => write_ply(&path, &cloud, PlyEncoding::Ascii).unwrap(),
                FileFormat::Xyz => write_xyz(&path, &cloud).unwrap(),
                other => panic!("{other:?}"),
            }
            let back = read_point_cloud(&path).unwrap();
            assert_bit_equal(&back, &cloud);
            let bytes = std::fs::read(&path).unwrap();
            assert_bit_equal(&parse_point_cloud(&bytes, &path).unwrap(), &cloud);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unsupported_extension_and_missing_file() {
        let dir = temp_folder("unsupported");
        for (name, ext) in [("cloud", ""), ("cloud.pcd.gz", "gz"), ("cloud.e57", "e57")] {
            let path = dir.join(name);
            std::fs::write(&path, b"1 2 3\n").unwrap();
            assert_eq!(
                read_point_cloud(&path),
                Err(TerrainError::UnsupportedFormat {
                    path: path.clone(),
                    extension: ext.into()
                })
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
        let err = read_point_cloud("/nonexistent/folder/cloud.pcd").unwrap_err();
        assert!(
            matches!(&err, TerrainError::Io { path, .. } if path == Path::new("/nonexistent/folder/cloud.pcd"))
        );
        assert!(
            err.to_string()
                .contains("cannot read /nonexistent/folder/cloud.pcd"),
            "{err}"
        );
        for read in [read_pcd, read_ply, read_xyz] {
            assert!(matches!(
                read(Path::new("/nonexistent/x")),
                Err(TerrainError::Io { .. })
            ));
        }
    }

    #[test]
    fn formats_are_recognised_by_content_and_a_contradiction_is_an_error() {
        let dir = temp_folder("sniff");
        let cloud = random_cloud(2, 10);
        let ply = dir.join("cloud.ply");
        write_ply(&ply, &cloud, PlyEncoding::BinaryLittleEndian).unwrap();
        let pcd = dir.join("cloud.pcd");
        write_pcd(&pcd, &cloud, PcdEncoding::Ascii).unwrap();
        // Right content under no extension or an unknown one: read by content.
        for (from, to) in [(&ply, "noext"), (&pcd, "cloud.dat")] {
            let target = dir.join(to);
            std::fs::copy(from, &target).unwrap();
            assert_bit_equal(&read_point_cloud(&target).unwrap(), &cloud);
        }
        // Content that contradicts the extension: an error naming both.
        let cases: [(&str, &[u8], &str, &str); 6] = [
            ("a.pcd", b"ply\nformat ascii 1.0\n", "PCD", "PLY"),
            ("b.ply", b"LASF\0\0\0\0", "PLY", "LAS/LAZ"),
            ("c.las", b"II*\0\x08\0\0\0", "LAS/LAZ", "TIFF"),
            ("d.tif", b"#ROSBAG V2.0\n", "TIFF", "ROS 1 bag"),
            ("e.xyz", b"MM\0*\0\0\0\x08", "XYZ/CSV text", "TIFF"),
            ("f.bag", b"# .PCD v0.7\n", "ROS 1 bag", "PCD"),
        ];
        for (name, bytes, says, is) in cases {
            let path = dir.join(name);
            std::fs::write(&path, bytes).unwrap();
            let err = read_point_cloud(&path).unwrap_err();
            let text = err.to_string();
            assert!(matches!(err, TerrainError::Parse { .. }), "{text}");
            assert!(
                text.starts_with(&format!("{}: byte offset 0: the extension", path.display()))
                    && text.contains(&format!("says {says} but the content is {is}")),
                "{text}"
            );
        }
        // A grid or a bag is not a point cloud: said so, not parsed as one.
        let tif = dir.join("dem.tif");
        std::fs::write(&tif, b"II*\0\x08\0\0\0").unwrap();
        let err = read_point_cloud(&tif).unwrap_err().to_string();
        assert!(err.contains("TIFF file is not a point cloud"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary() {
        let dir = temp_folder("atomic");
        let path = dir.join("cloud.xyz");
        std::fs::write(&path, "1 2 3\n").unwrap();
        let err = write_atomically(&path, |w| {
            w.write_all(b"half a fi")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(
            err,
            TerrainError::Io {
                path: path.clone(),
                message: "disk full".into()
            }
        );
        assert_eq!(std::fs::read(&path).unwrap(), b"1 2 3\n");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["cloud.xyz"]);
        // Overwriting works, and leaves only the target.
        write_xyz(&path, &PointCloud::from_points([[4.0, 5.0, 6.0]])).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "x y z\n4.0 5.0 6.0\n"
        );
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // A folder that does not exist is an IO error, not a panic.
        let missing = dir.join("no/such/folder/c.pcd");
        assert!(matches!(
            write_pcd(&missing, &PointCloud::default(), PcdEncoding::Ascii),
            Err(TerrainError::Io { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The message of reading `path`, which must fail with [`TerrainError::Io`] naming it.
    fn io_message(path: &Path) -> String {
        match read_point_cloud(path) {
            Err(e @ TerrainError::Io { .. }) => {
                let text = e.to_string();
                assert!(text.contains(&path.display().to_string()), "{text}");
                text
            }
            other => panic!("{}: {other:?}", path.display()),
        }
    }

    #[test]
    fn devices_fifos_sockets_and_folders_are_refused_also_behind_links() {
        let dir = temp_folder("special");
        for (name, target, kind) in [
            ("zero.ply", "/dev/zero", "a character device"),
            ("random.pcd", "/dev/urandom", "a character device"),
            ("null.xyz", "/dev/null", "a character device"),
        ] {
            let link = dir.join(name);
            std::os::unix::fs::symlink(target, &link).unwrap();
            let text = io_message(&link);
            assert!(
                text.contains(kind) && text.contains("regular file"),
                "{text}"
            );
            // The device itself, under its own name, too (it has no extension: read as XYZ).
            assert!(matches!(
                read_xyz(Path::new(target)),
                Err(TerrainError::Io { .. })
            ));
        }
        // A FIFO: opening it would block until a writer comes; it is refused before opening.
        let fifo = dir.join("pipe.xyz");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        if made {
            assert!(io_message(&fifo).contains("a FIFO"));
            let link = dir.join("pipe-link.ply");
            std::os::unix::fs::symlink(&fifo, &link).unwrap();
            assert!(io_message(&link).contains("a FIFO"));
        } else {
            eprintln!("mkfifo is not available: the FIFO case is not run");
        }
        let socket = dir.join("sock.pcd");
        let _listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
        assert!(io_message(&socket).contains("a socket"));
        let folder = dir.join("folder.pcd");
        std::fs::create_dir(&folder).unwrap();
        assert!(io_message(&folder).contains("a directory"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_read_guard_counts_the_file_the_unpacked_body_and_the_points() {
        let dir = temp_folder("guard");
        let cloud = random_cloud(2, 100);
        let path = dir.join("c.pcd");
        write_pcd(&path, &cloud, PcdEncoding::Binary).unwrap();
        let size = std::fs::metadata(&path).unwrap().len();
        // File bytes plus 24 bytes per point: exactly at the guard it reads, one byte less not.
        let need = size + 24 * 100;
        assert_bit_equal(&read_point_cloud_with_limit(&path, need).unwrap(), &cloud);
        let err = read_point_cloud_with_limit(&path, need - 1).unwrap_err();
        assert_eq!(
            err,
            TerrainError::ReadTooLarge {
                path: path.clone(),
                bytes: need as u128,
                limit: need - 1
            }
        );
        assert!(err.to_string().contains("max_read_bytes"), "{err}");
        // A file larger than the guard is refused before it is read.
        let err = read_point_cloud_with_limit(&path, 10).unwrap_err();
        assert!(
            matches!(err, TerrainError::ReadTooLarge { bytes, limit: 10, .. } if bytes == size as u128),
            "{err:?}"
        );
        // Text: at most one point per line.
        for (name, encoding) in [("c.ply", Some(PlyEncoding::Ascii)), ("c.xyz", None)] {
            let path = dir.join(name);
            match encoding {
                Some(e) => write_ply(&path, &cloud, e).unwrap(),
                None => write_xyz(&path, &cloud).unwrap(),
            }
            let bytes = std::fs::read(&path).unwrap();
            let lines = bytes.iter().filter(|&&b| b == b'\n').count() as u64 + 1;
            let points = if name.ends_with("ply") { 100 } else { lines };
            let need = bytes.len() as u64 + 24 * points;
            assert_bit_equal(&read_point_cloud_with_limit(&path, need).unwrap(), &cloud);
            assert!(matches!(
                read_point_cloud_with_limit(&path, need - 1),
                Err(TerrainError::ReadTooLarge { .. })
            ));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn sizes_and_numbers_in_messages_stay_short() {
        assert_eq!(crate::compact(1e308), "1e+308");
        assert_eq!(crate::compact(-2.5e300), "-2.5e+300");
        assert_eq!(crate::compact(3e-7), "3e-7");
        assert_eq!(crate::compact(0.1), "0.1");
        assert_eq!(crate::compact(12345.0), "12345");
        assert_eq!(crate::compact(f64::NAN), "NaN");
        assert_eq!(crate::compact(-f64::INFINITY), "-inf");
        for v in [1e308, -3.7e17, 1e-300, 0.3, 123456789.125] {
            assert_eq!(crate::compact(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(
            crate::byte_size(u64::MAX as u128),
            "18446744073709551615 bytes"
        );
        assert_eq!(
            crate::byte_size(u64::MAX as u128 + 1),
            "more than 2^64 bytes"
        );
        let err = TerrainError::invalid("resolution", 1e300, "a step > 0");
        assert_eq!(
            err.to_string(),
            "invalid resolution = 1e+300: expected a step > 0"
        );
    }

    #[test]
    fn lines_strip_terminators_and_track_offsets() {
        let text = b"a\r\nbb\n\nc";
        let lines: Vec<_> = Lines::new(text, 0, 1)
            .map(|l| (l.number, l.text, l.end))
            .collect();
        assert_eq!(
            lines,
            [(1, &b"a"[..], 3), (2, b"bb", 6), (3, b"", 7), (4, b"c", 8)]
        );
        assert_eq!(quote(b"abc"), "\"abc\"");
        assert_eq!(quote(&[b'x'; 50]), format!("{:?}...", "x".repeat(40)));
    }

    #[test]
    fn scalars_read_both_byte_orders() {
        assert_eq!(Scalar::I16.read(&(-2i16).to_be_bytes(), true), Some(-2.0));
        assert_eq!(Scalar::U32.read(&7u32.to_le_bytes(), false), Some(7.0));
        assert_eq!(Scalar::F32.read(&0.5f32.to_be_bytes(), true), Some(0.5));
        assert_eq!(Scalar::F64.read(&[0; 7], false), None);
    }
}
