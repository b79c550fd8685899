//! LAS and LAZ (ASPRS LAS 1.0–1.4, point formats 0–10; LAZ through the `las` crate's pure-Rust
//! `laz` decompressor).
//!
//! Coordinates are the stored integers times the header's scale plus its offset, in f64, so
//! map coordinates (UTM x ≈ 5·10⁵, y ≈ 7·10⁶) keep the file's full precision. Points can be
//! filtered by classification (e.g. class 2, ground) and by return number. [`read_las_grid`]
//! bins the points straight into an elevation grid while it reads, chunk by chunk, so memory
//! holds the grid and one chunk of points, never the whole file.

use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::Path;

use las::{Builder, PointData, PointDataBuilder, Reader, Transform, Vector, Vlr, Writer};

use crate::grid::check_resolution;
use crate::{Aggregation, Binner, Crs, ElevationGrid, PointCloud, TerrainError};

/// Point records read (or decompressed) per chunk while streaming a file: 240 KiB of records
/// in point format 6, which stay in the L2 cache while they are decoded.
const CHUNK_POINTS: u64 = 1 << 13;
/// At most this many bytes of point records per chunk (more only for a single record).
const CHUNK_BYTES: u64 = 1 << 18;
/// The bytes of a point record that the reader decodes (the shortest format, 0, has 20).
const MIN_RECORD: usize = 20;

/// Which returns of each laser pulse to keep.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Returns {
    /// Every return.
    #[default]
    All,
    /// First returns (return number 1).
    First,
    /// Last returns (return number = number of returns).
    Last,
    /// The returns with these return numbers (1-based).
    Numbers(Vec<u8>),
}

impl std::str::FromStr for Returns {
    type Err = TerrainError;

    /// `all`, `first`, `last`, or comma-separated return numbers such as `1,2`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "all" => Ok(Returns::All),
            "first" => Ok(Returns::First),
            "last" => Ok(Returns::Last),
            other => other
                .split(',')
                .map(|n| {
                    n.trim()
                        .parse::<u8>()
                        .ok()
                        .filter(|&n| (1..=15).contains(&n))
                })
                .collect::<Option<Vec<u8>>>()
                .map(Returns::Numbers)
                .ok_or_else(|| {
                    TerrainError::invalid(
                        "returns",
                        format!("{s:?}"),
                        "\"all\", \"first\", \"last\" or return numbers 1..15 separated by commas",
                    )
                }),
        }
    }
}

/// Which points of a LAS/LAZ file to keep.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LasFilter {
    /// Keep only these classifications (ASPRS codes: 2 = ground, 9 = water, ...); `None`
    /// keeps every class.
    pub classes: Option<Vec<u8>>,
    /// Which returns to keep.
    pub returns: Returns,
}

impl LasFilter {
    /// Keep every point.
    pub fn all() -> Self {
        LasFilter::default()
    }

    /// Keep only points of these classes.
    pub fn classes(classes: impl Into<Vec<u8>>) -> Self {
        LasFilter {
            classes: Some(classes.into()),
            returns: Returns::All,
        }
    }

    /// A table for the classification byte: `keep[c]` for class `c`.
    fn class_table(&self) -> [bool; 256] {
        let mut keep = [self.classes.is_none(); 256];
        for &c in self.classes.iter().flatten() {
            keep[c as usize] = true;
        }
        keep
    }

    fn keeps_return(&self, number: u8, of: u8) -> bool {
        match &self.returns {
            Returns::All => true,
            Returns::First => number == 1,
            Returns::Last => number == of,
            Returns::Numbers(n) => n.contains(&number),
        }
    }
}

/// What a LAS/LAZ file's header said and what the reader kept.
#[derive(Debug, Clone, PartialEq)]
pub struct LasInfo {
    /// LAS version `(major, minor)`.
    pub version: (u8, u8),
    /// Point data format number (0–10).
    pub point_format: u8,
    /// True for LAZ (compressed) point data.
    pub compressed: bool,
    /// Points the header declares.
    pub points_in_file: u64,
    /// Points kept by the filter.
    pub points_kept: u64,
    /// The CRS from the file's WKT or GeoTIFF-key records, if any.
    pub crs: Option<Crs>,
    /// The header's bounds `([min_x, min_y, min_z], [max_x, max_y, max_z])`.
    pub header_bounds: ([f64; 3], [f64; 3]),
    /// How many times the point data were read: 1 for [`read_las`]; 1 or 2 for
    /// [`read_las_grid`] (see there).
    pub point_passes: u32,
}

/// Per-point attributes and encoding choices for [`write_las`].
#[derive(Debug, Clone, PartialEq)]
pub struct LasWriteOptions {
    /// Point data format 0–10 (default 6, LAS 1.4's basic format).
    pub point_format: u8,
    /// LAS minor version (major is 1); default 4. Formats 6–10 need 1.4.
    pub minor_version: u8,
    /// Scale of the stored integers per axis (default 1 mm).
    pub scale: [f64; 3],
    /// Offset per axis; `None` uses the cloud's minimum, so that large map coordinates keep
    /// the scale's precision.
    pub offset: Option<[f64; 3]>,
    /// Compress (LAZ); `None` decides by the extension (`.laz`).
    pub compress: Option<bool>,
    /// One classification per point; empty gives every point class 1 (unclassified).
    pub classification: Vec<u8>,
    /// One return number per point (1-based); empty gives 1.
    pub return_number: Vec<u8>,
    /// One number of returns per point; empty gives 1.
    pub number_of_returns: Vec<u8>,
    /// The CRS to record: WKT as a LAS 1.4 WKT record, an EPSG code as a GeoTIFF key record.
    pub crs: Option<Crs>,
}

impl Default for LasWriteOptions {
    fn default() -> Self {
        LasWriteOptions {
            point_format: 6,
            minor_version: 4,
            scale: [0.001; 3],
            offset: None,
            compress: None,
            classification: Vec::new(),
            return_number: Vec::new(),
            number_of_returns: Vec::new(),
            crs: None,
        }
    }
}

fn las_error(path: &Path, location: &str, e: las::Error) -> TerrainError {
    match e {
        las::Error::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            TerrainError::parse(path, location, format!("the file ends early ({io})"))
        }
        las::Error::Io(io) if location == "open" => super::io_error(path, &io),
        other => TerrainError::parse(path, location, other.to_string()),
    }
}

/// The first bytes of a LAS/LAZ file.
pub(crate) const LAS_SIGNATURE: &[u8; 4] = b"LASF";

/// An opened file: the reader, and what its header said.
struct Opened {
    reader: Reader,
    info: LasInfo,
}

fn open(path: &Path) -> Result<Opened, TerrainError> {
    let mut file = super::open_regular(path)?;
    let file_len = file
        .metadata()
        .map_err(|e| super::io_error(path, &e))?
        .len();
    // The raw header first, to check the declared point data against the file's size before
    // anything is allocated for it.
    let mut magic = [0u8; 4];
    let got = read_up_to(&mut file, &mut magic).map_err(|e| super::io_error(path, &e))?;
    if got < 4 || &magic != LAS_SIGNATURE {
        return Err(TerrainError::parse(
            path,
            "byte offset 0",
            format!(
                "not a LAS/LAZ file: expected the signature \"LASF\", found {}",
                super::quote(&magic[..got])
            ),
        ));
    }
    file.rewind().map_err(|e| super::io_error(path, &e))?;
    let raw = las::raw::Header::read_from(BufReader::new(&mut file))
        .map_err(|e| las_error(path, "header", e))?;
    // The count the `las` crate reads: the legacy field unless it is 0 (LAS 1.4 R15 says a
    // reader uses a non-zero legacy count when the two disagree).
    let points = match (raw.number_of_point_records, raw.large_file) {
        (0, Some(l)) => l.number_of_point_records,
        (legacy, _) => u64::from(legacy),
    };
    let compressed =
        raw.point_data_record_format & 0x80 != 0 || raw.point_data_record_format & 0x40 != 0;
    let Some(needed) = points
        .checked_mul(u64::from(raw.point_data_record_length))
        .and_then(|b| b.checked_add(u64::from(raw.offset_to_point_data)))
    else {
        // Refused here: the `las` crate computes this size without a check (found by fuzzing).
        return Err(TerrainError::parse(
            path,
            "header",
            format!(
                "the header declares {points} points of {} bytes, more bytes than any file can hold",
                raw.point_data_record_length
            ),
        ));
    };
    if !compressed && needed > file_len {
        return Err(TerrainError::parse(
            path,
            format!("byte offset {file_len}"),
            format!(
                "truncated: the header declares {points} points of {} bytes from byte offset {}, \
                 {needed} bytes in all, but the file has {file_len} bytes",
                raw.point_data_record_length, raw.offset_to_point_data
            ),
        ));
    }
    if compressed {
        check_laz_items(path, &mut file, &raw, file_len)
            .map_err(|e| super::io_error(path, &e))??;
        check_laz_chunk_count(
            path,
            &mut file,
            u64::from(raw.offset_to_point_data),
            points,
            file_len,
        )
        .map_err(|e| super::io_error(path, &e))??;
    }
    file.rewind().map_err(|e| super::io_error(path, &e))?;
    let reader = guard(path, "header", || {
        // A buffer smaller than a chunk of records: uncompressed chunks are read straight
        // into the point data, not copied through the buffer (LAZ reads go through it).
        Reader::new(BufReader::with_capacity(1 << 16, file))
            .map_err(|e| las_error(path, "header", e))
    })?;
    let header = reader.header();
    let b = header.bounds();
    let info = LasInfo {
        version: (header.version().major, header.version().minor),
        point_format: header.point_format().to_u8().unwrap_or(u8::MAX),
        compressed: header.point_format().is_compressed,
        points_in_file: header.number_of_points(),
        points_kept: 0,
        crs: crs_of(header),
        header_bounds: ([b.min.x, b.min.y, b.min.z], [b.max.x, b.max.y, b.max.z]),
        point_passes: 0,
    };
    Ok(Opened { reader, info })
}

/// Refuses a LAZ file whose LASzip record lists no compressed items, which the `laz` crate
/// meets with a panic (found by fuzzing). The records follow the header; the LASzip one is
/// user "laszip encoded", record 22204, with the item count at byte 32 of its data.
fn check_laz_items(
    path: &Path,
    file: &mut std::fs::File,
    raw: &las::raw::Header,
    file_len: u64,
) -> std::io::Result<Result<(), TerrainError>> {
    let mut at = u64::from(raw.header_size);
    for _ in 0..raw.number_of_variable_length_records {
        if at.saturating_add(54) > file_len {
            break;
        }
        file.seek(std::io::SeekFrom::Start(at))?;
        let mut head = [0u8; 54];
        if read_up_to(file, &mut head)? < 54 {
            break;
        }
        let user = &head[2..18];
        let record = u16::from_le_bytes([head[18], head[19]]);
        let len = u64::from(u16::from_le_bytes([head[20], head[21]]));
        if user.starts_with(b"laszip encoded") && record == 22204 && len >= 34 {
            let mut data = [0u8; 34];
            if read_up_to(file, &mut data)? == 34 && u16::from_le_bytes([data[32], data[33]]) == 0 {
                return Ok(Err(TerrainError::parse(
                    path,
                    format!("byte offset {}", at + 54 + 32),
                    "the LASzip record lists no compressed items (expected at least the point's)",
                )));
            }
        }
        at += 54 + len;
    }
    Ok(Ok(()))
}

/// Refuses a LAZ chunk table that declares more chunks than the file could hold, before the
/// `laz` crate allocates an entry for each (a few corrupt bytes would otherwise ask for
/// gigabytes; found by fuzzing). The table is found as the `laz` crate finds it: its offset is
/// the first 8 bytes of the point data, or the file's last 8 when those do not point past
/// them. Every chunk holds at least one point and one byte, so a count above the declared
/// points or the file's size is corrupt. Anything else is left to the decoder's own errors.
fn check_laz_chunk_count(
    path: &Path,
    file: &mut std::fs::File,
    data_start: u64,
    points: u64,
    file_len: u64,
) -> std::io::Result<Result<(), TerrainError>> {
    let read_u64_at = |at: std::io::SeekFrom, file: &mut std::fs::File| {
        file.seek(at)?;
        let mut b = [0u8; 8];
        Ok::<_, std::io::Error>((read_up_to(file, &mut b)? == 8).then(|| u64::from_le_bytes(b)))
    };
    if data_start.saturating_add(8) > file_len || file_len < 8 {
        return Ok(Ok(()));
    }
    let Some(mut table) = read_u64_at(std::io::SeekFrom::Start(data_start), file)? else {
        return Ok(Ok(()));
    };
    if (table as i64) <= data_start as i64 {
        match read_u64_at(std::io::SeekFrom::End(-8), file)? {
            Some(t) if (t as i64) > data_start as i64 => table = t,
            _ => return Ok(Ok(())),
        }
    }
    if table.saturating_add(8) > file_len {
        return Ok(Ok(()));
    }
    let Some(head) = read_u64_at(std::io::SeekFrom::Start(table), file)? else {
        return Ok(Ok(()));
    };
    let chunks = head >> 32;
    if chunks > points.max(1) || chunks > file_len {
        return Ok(Err(TerrainError::parse(
            path,
            format!("byte offset {table}"),
            format!(
                "the LAZ chunk table declares {chunks} chunks, more than the header's {points} \
                 points or the file's {file_len} bytes can fill"
            ),
        )));
    }
    Ok(Ok(()))
}

/// Reads into `buf` until it is full or the input ends; returns how many bytes were read.
fn read_up_to(read: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match read.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// Runs a step of the `las`/`laz` crates, turning a panic inside them (on a malformed file)
/// into a parse error naming the file.
fn guard<T>(
    path: &Path,
    location: &str,
    step: impl FnOnce() -> Result<T, TerrainError>,
) -> Result<T, TerrainError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(step)).unwrap_or_else(|_| {
        Err(TerrainError::parse(
            path,
            location,
            "malformed point data (the decoder gave up)",
        ))
    })
}

fn crs_of(header: &las::Header) -> Option<Crs> {
    if let Some(wkt) = header.get_wkt_crs_bytes() {
        let text = String::from_utf8_lossy(wkt);
        let text = text.trim_end_matches('\0').trim();
        if !text.is_empty() {
            return Some(Crs::Wkt(text.to_string()));
        }
    }
    let keys = header.get_geotiff_crs().ok().flatten()?;
    keys.get_projected_crs_geo_key_value()
        .or_else(|| keys.get_geodetic_crs_geo_key_value())
        .filter(|&code| code > 0 && code < 32767)
        .map(|code| Crs::Epsg(u32::from(code)))
}

/// Decodes the kept points of a run of point records straight from their bytes, in the layout
/// every point format shares: X, Y and Z as little-endian `i32` at offsets 0, 4 and 8; the
/// return byte at 14 (return number in bits 0–2 and number of returns in bits 3–5 for formats
/// 0–5, bits 0–3 and 4–7 for the extended formats 6–10); the class in the low 5 bits of byte 15
/// (formats 0–5) or in byte 16 (6–10). The same bytes the `las` crate's columns read; LAZ
/// points come here after the `laz` crate has decompressed them into that layout.
struct RecordDecoder {
    record_len: usize,
    class_offset: usize,
    /// Keep a record by its class byte, as stored (flags included for formats 0–5).
    keep_class: [bool; 256],
    /// Keep a record by its return byte.
    keep_return: [bool; 256],
    keeps_all: bool,
    scale: [f64; 3],
    offset: [f64; 3],
    /// The header's bounds widened by one scale step: a kept point outside is an error.
    lo: [f64; 3],
    hi: [f64; 3],
}

impl RecordDecoder {
    fn new(
        path: &Path,
        header: &las::Header,
        filter: &LasFilter,
        record_len: usize,
    ) -> Result<Self, TerrainError> {
        if record_len < MIN_RECORD {
            return Err(TerrainError::parse(
                path,
                "header",
                format!(
                    "point records of {record_len} bytes; every point format has at least {MIN_RECORD}"
                ),
            ));
        }
        let t = header.transforms();
        for (axis, t) in ["x", "y", "z"].iter().zip([t.x, t.y, t.z]) {
            if !(t.scale.is_finite() && t.offset.is_finite()) {
                return Err(TerrainError::parse(
                    path,
                    "header",
                    format!(
                        "{axis} scale {} and offset {}: expected finite numbers",
                        t.scale, t.offset
                    ),
                ));
            }
        }
        let extended = header.point_format().is_extended;
        let classes = filter.class_table();
        let keep_class: [bool; 256] = std::array::from_fn(|b| {
            let b = b as u8;
            classes[usize::from(if extended { b } else { b & 0b1_1111 })]
        });
        let keep_return: [bool; 256] = std::array::from_fn(|b| {
            let b = b as u8;
            let (number, of) = if extended {
                (b & 15, b >> 4)
            } else {
                (b & 7, (b >> 3) & 7)
            };
            filter.keeps_return(number, of)
        });
        let t = header.transforms();
        let t = [t.x, t.y, t.z];
        let b = header.bounds();
        let (lo, hi) = ([b.min.x, b.min.y, b.min.z], [b.max.x, b.max.y, b.max.z]);
        Ok(RecordDecoder {
            record_len,
            class_offset: if extended { 16 } else { 15 },
            keeps_all: keep_class.iter().chain(&keep_return).all(|&k| k),
            keep_class,
            keep_return,
            scale: t.map(|t| t.scale),
            offset: t.map(|t| t.offset),
            lo: std::array::from_fn(|a| lo[a] - t[a].scale.abs()),
            hi: std::array::from_fn(|a| hi[a] + t[a].scale.abs()),
        })
    }

    #[inline(always)]
    fn keeps(&self, record: &[u8; MIN_RECORD]) -> bool {
        self.keeps_all
            || (self.keep_class[usize::from(record[self.class_offset])]
                & self.keep_return[usize::from(record[14])])
    }

    /// The point of one record, scaled and offset in f64 as `scale * X + offset`: the `las`
    /// crate's transform, to the bit.
    #[inline(always)]
    fn point(&self, record: &[u8; MIN_RECORD]) -> [f64; 3] {
        let int = |at: usize| {
            i32::from_le_bytes([record[at], record[at + 1], record[at + 2], record[at + 3]])
        };
        let ([sx, sy, sz], [ox, oy, oz]) = (self.scale, self.offset);
        [
            sx * f64::from(int(0)) + ox,
            sy * f64::from(int(4)) + oy,
            sz * f64::from(int(8)) + oz,
        ]
    }

    /// The records of a run of point data (every format's record is longer than
    /// [`MIN_RECORD`] bytes; the `las` crate's header checks the record length).
    fn records<'a>(&self, bytes: &'a [u8]) -> impl Iterator<Item = &'a [u8; MIN_RECORD]> {
        bytes
            .chunks_exact(self.record_len)
            .filter_map(|r| r.first_chunk::<MIN_RECORD>())
    }

    /// Decodes the kept points of `bytes` (whole records) into the front of `out`, which holds
    /// at least one slot per record. Returns how many were kept with their box in x and y, or
    /// the position among the records of the first kept point outside the header's bounds.
    fn decode(&self, bytes: &[u8], out: &mut [[f64; 3]]) -> Result<Decoded, usize> {
        // Every record is decoded into the next slot, which only a kept one claims: no branch
        // on the filter, whose answer is random from point to point.
        let mut kept = 0;
        for (record, _) in self.records(bytes).zip(0..out.len()) {
            out[kept] = self.point(record);
            kept += usize::from(self.keeps(record));
        }
        // The block's box against the header's, once per block; the rare bad block is walked
        // again to name the first bad point. (Scale and offset are finite, so no point is NaN
        // and the box says whether every point is inside.)
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &out[..kept] {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        if (0..3).all(|a| lo[a] >= self.lo[a] && hi[a] <= self.hi[a]) || kept == 0 {
            return Ok(Decoded {
                kept,
                lo: [lo[0], lo[1]],
                hi: [hi[0], hi[1]],
            });
        }
        Err(self
            .records(bytes)
            .position(|r| self.keeps(r) && self.outside(&self.point(r)).is_some())
            .unwrap_or(0))
    }

    /// The first axis on which `p` lies outside the header's bounds.
    fn outside(&self, p: &[f64; 3]) -> Option<usize> {
        (0..3).find(|&a| !(p[a] >= self.lo[a] && p[a] <= self.hi[a]))
    }
}

/// A decoded block: how many points were kept, and their box in x and y.
struct Decoded {
    kept: usize,
    lo: [f64; 2],
    hi: [f64; 2],
}

/// What [`stream`] saw: the header's information with the kept points counted, and the kept
/// points' own box in x and y (`lo > hi` when none was kept).
struct Streamed {
    info: LasInfo,
    lo: [f64; 2],
    hi: [f64; 2],
}

/// Streams the kept points of an opened file through `visit`, a chunk of records at a time.
/// Checks every kept point against the header's bounds (with a tolerance of one scale step),
/// so a header that does not describe its points is an error, not a grid that silently clips
/// them.
fn stream(
    path: &Path,
    opened: Opened,
    filter: &LasFilter,
    mut visit: impl FnMut(&[[f64; 3]]),
) -> Result<Streamed, TerrainError> {
    let Opened {
        mut reader,
        mut info,
    } = opened;
    let mut data: PointData = PointDataBuilder::new().for_header(reader.header()).build();
    let decoder = RecordDecoder::new(path, reader.header(), filter, data.record_len())?;
    // Fewer records per chunk when they are long (up to 65,535 bytes each), so that a chunk's
    // bytes stay near CHUNK_BYTES whatever the header declares (the fuzzer's LAZ headers with
    // huge records made each chunk hundreds of MB).
    let chunk = (CHUNK_BYTES / decoder.record_len as u64).clamp(1, CHUNK_POINTS);
    let mut points = vec![[0.0; 3]; chunk as usize];
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut index = 0u64;
    let mut kept = 0u64;
    loop {
        let n = guard(path, &format!("point {index}"), || {
            reader
                .fill_points(chunk, &mut data)
                .map_err(|e| las_error(path, &format!("point {index}"), e))
        })?;
        if n == 0 {
            break;
        }
        let block = decoder
            .decode(data.raw_bytes(), &mut points)
            .map_err(|k| {
                let record = data.raw_bytes()[k * decoder.record_len..]
                    .first_chunk::<MIN_RECORD>()
                    .expect("a whole record");
                let p = decoder.point(record);
                let a = decoder.outside(&p).unwrap_or(0);
                let (hlo, hhi) = info.header_bounds;
                TerrainError::parse(
                    path,
                    format!("point {}", index + k as u64),
                    format!(
                        "{} = {} lies outside the header's bounds {}..{}; the header does not describe its points",
                        ["x", "y", "z"][a],
                        p[a],
                        hlo[a],
                        hhi[a]
                    ),
                )
            })?;
        for a in 0..2 {
            lo[a] = lo[a].min(block.lo[a]);
            hi[a] = hi[a].max(block.hi[a]);
        }
        visit(&points[..block.kept]);
        kept += block.kept as u64;
        index += n;
    }
    info.points_kept = kept;
    info.point_passes += 1;
    Ok(Streamed { info, lo, hi })
}

/// Reads the points of a LAS/LAZ file that pass `filter`, with what the header said.
///
/// Errors: [`TerrainError::Io`] when the file cannot be opened, [`TerrainError::Parse`]
/// (naming the file and the header or point) when it is not LAS, is truncated, its compressed
/// data are corrupt, or a point lies outside the header's bounds.
pub fn read_las(
    path: impl AsRef<Path>,
    filter: &LasFilter,
) -> Result<(PointCloud, LasInfo), TerrainError> {
    read_las_within(path.as_ref(), filter, super::DEFAULT_MAX_READ_BYTES)
}

/// [`read_las`] under a memory guard: the points the header declares (24 bytes each in the
/// cloud) must fit in `max_bytes`, else [`TerrainError::ReadTooLarge`] before any is decoded.
pub(crate) fn read_las_within(
    path: &Path,
    filter: &LasFilter,
    max_bytes: u64,
) -> Result<(PointCloud, LasInfo), TerrainError> {
    let opened = open(path)?;
    let bytes = u128::from(opened.info.points_in_file) * 24;
    if bytes > u128::from(max_bytes) {
        return Err(TerrainError::ReadTooLarge {
            path: path.to_path_buf(),
            bytes,
            limit: max_bytes,
        });
    }
    let mut cloud = PointCloud::default();
    let streamed = stream(path, opened, filter, |block| {
        for &p in block {
            cloud.push(p);
        }
    })?;
    Ok((cloud, streamed.info))
}

/// Reads a LAS/LAZ file straight into an elevation grid at `resolution`, keeping the points
/// that pass `filter`, chunk by chunk: memory is the grid's plus one chunk of points.
///
/// The grid is exactly [`ElevationGrid::from_points`] of [`read_las`]'s cloud, bit for bit:
/// node `(0, 0)` at the kept points' own minimum x and y, whatever the header says. It is
/// refused before allocating when it would exceed `max_cells` nodes.
///
/// How many passes that takes: without a filter (or for LAZ, where decompression dominates),
/// one pass bins into the box of the header's bounds while it tracks the points' own box. When
/// the two share their minimum (writers that record the points' exact bounds, or round the
/// maximum up only), the grid is cropped to the points' box and that is the result: one pass.
/// Otherwise (a header's minimum rounded down, or a filter that drops the extreme points), a
/// second pass bins into the points' box, now known. A filtered uncompressed file is read
/// twice: the points' box first (cheap: no binning), then the binning.
pub fn read_las_grid(
    path: impl AsRef<Path>,
    filter: &LasFilter,
    resolution: f64,
    aggregation: Aggregation,
    max_cells: u64,
) -> Result<(ElevationGrid, LasInfo), TerrainError> {
    let path = path.as_ref();
    check_resolution(resolution)?;
    aggregation.check()?;
    let opened = open(path)?;
    let (hlo, hhi) = opened.info.header_bounds;
    let (header_lo, header_hi) = ([hlo[0], hlo[1]], [hhi[0], hhi[1]]);
    let header_box_valid = (0..2).all(|a| {
        header_lo[a].is_finite() && header_hi[a].is_finite() && header_lo[a] <= header_hi[a]
    });
    let speculate = header_box_valid && (*filter == LasFilter::all() || opened.info.compressed);
    // A header's box too large for `max_cells` or narrower than one step may still hold a
    // fine set of points: then the points' own box decides, after a first pass.
    let speculative = speculate
        .then(|| Binner::new(header_lo, header_hi, resolution, aggregation, max_cells).ok())
        .flatten();
    let (streamed, mut binner) = match speculative {
        Some(mut binner) => {
            let streamed = stream(path, opened, filter, |block| binner.add_all(block))?;
            (streamed, Some(binner))
        }
        None => (stream(path, opened, filter, |_| {})?, None),
    };
    let Streamed { info, lo, hi } = streamed;
    let (nx, ny) = kept_grid_shape(path, &info, lo, hi, resolution, max_cells)?;
    if let Some(b) = binner.take() {
        // Same minimum (to the bit) and a grid at least as large: every point went to the node
        // it has in the points' own grid (none reached the larger grid's extra rows or columns,
        // see `Binner::crop`), so cropping gives that grid exactly.
        let (bx, by) = b.shape();
        let same_lo = (0..2).all(|a| lo[a].to_bits() == header_lo[a].to_bits());
        if same_lo && nx <= bx && ny <= by {
            return Ok((b.crop(nx, ny).finish()?, info));
        }
    }
    let mut binner = Binner::new(lo, hi, resolution, aggregation, max_cells)?;
    let mut second = stream(path, open(path)?, filter, |block| binner.add_all(block))?.info;
    second.point_passes = 2;
    Ok((binner.finish()?, second))
}

/// The shape of the grid of the kept points' box, or the error that says why there is none.
fn kept_grid_shape(
    path: &Path,
    info: &LasInfo,
    lo: [f64; 2],
    hi: [f64; 2],
    resolution: f64,
    max_cells: u64,
) -> Result<(usize, usize), TerrainError> {
    if info.points_kept == 0 {
        return Err(TerrainError::NotEnoughPoints {
            message: if info.points_in_file == 0 {
                format!("{}: the file holds no point", path.display())
            } else {
                format!(
                    "{}: none of the {} points passes the filter",
                    path.display(),
                    info.points_in_file
                )
            },
        });
    }
    Binner::shape_for(lo, hi, resolution, max_cells).map_err(|e| match e {
        TerrainError::NotEnoughPoints { message } => TerrainError::NotEnoughPoints {
            message: format!(
                "{}: {} point(s) {message}",
                path.display(),
                info.points_kept
            ),
        },
        other => other,
    })
}

/// Writes a cloud as LAS, or LAZ when `options.compress` says so or the extension is `.laz`.
///
/// Coordinates are stored as integers of `options.scale` from `options.offset`; a point that
/// does not fit in 32 bits at that scale is an error naming it. Written through a temporary
/// file renamed over `path` at the end, so a failed write leaves no half file.
pub fn write_las(
    path: impl AsRef<Path>,
    cloud: &PointCloud,
    options: &LasWriteOptions,
) -> Result<(), TerrainError> {
    let path = path.as_ref();
    let n = cloud.len();
    for (name, values) in [
        ("classification", &options.classification),
        ("return_number", &options.return_number),
        ("number_of_returns", &options.number_of_returns),
    ] {
        if !values.is_empty() && values.len() != n {
            return Err(TerrainError::InvalidShape {
                name,
                got: format!("{} values", values.len()),
                expected: format!("one per point ({n}) or none"),
            });
        }
    }
    if options.point_format > 10 {
        return Err(TerrainError::invalid(
            "point_format",
            options.point_format,
            "a LAS point data format 0..10",
        ));
    }
    if options.point_format >= 6 && options.minor_version < 4 {
        return Err(TerrainError::invalid(
            "minor_version",
            options.minor_version,
            format!("4 for point format {}", options.point_format),
        ));
    }
    if !options.scale.iter().all(|s| s.is_finite() && *s > 0.0) {
        return Err(TerrainError::invalid(
            "scale",
            format!("{:?}", options.scale),
            "finite scales > 0",
        ));
    }
    let offset = match options.offset {
        Some(o) if o.iter().all(|v| v.is_finite()) => o,
        Some(o) => {
            return Err(TerrainError::invalid(
                "offset",
                format!("{o:?}"),
                "finite offsets",
            ));
        }
        None => cloud.bounds().map(|(lo, _)| lo).unwrap_or([0.0; 3]),
    };
    let compress = options.compress.unwrap_or_else(|| {
        path.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("laz"))
    });
    let mut format = las::point::Format::new(options.point_format)
        .map_err(|e| TerrainError::invalid("point_format", options.point_format, e.to_string()))?;
    format.is_compressed = compress;
    let mut builder = Builder::from((1, options.minor_version));
    builder.point_format = format;
    builder.generating_software = "roughplan".into();
    builder.transforms = Vector {
        x: Transform {
            scale: options.scale[0],
            offset: offset[0],
        },
        y: Transform {
            scale: options.scale[1],
            offset: offset[1],
        },
        z: Transform {
            scale: options.scale[2],
            offset: offset[2],
        },
    };
    match &options.crs {
        Some(Crs::Wkt(wkt)) => {
            builder.has_wkt_crs = true;
            builder.vlrs.push(Vlr {
                user_id: "LASF_Projection".into(),
                record_id: 2112,
                description: "OGC WKT".into(),
                data: wkt.clone().into_bytes(),
            });
        }
        Some(Crs::Epsg(code)) => {
            let code = u16::try_from(*code).map_err(|_| {
                TerrainError::invalid("crs", code, "an EPSG code below 65536 for a GeoTIFF key")
            })?;
            let mut keys = Vec::new();
            // GeoKeyDirectory header, then ProjectedCSTypeGeoKey (3072) = code.
            for v in [1u16, 1, 0, 1, 3072, 0, 1, code] {
                keys.extend_from_slice(&v.to_le_bytes());
            }
            builder.vlrs.push(Vlr {
                user_id: "LASF_Projection".into(),
                record_id: 34735,
                description: "GeoKeyDirectoryTag".into(),
                data: keys,
            });
        }
        None => {}
    }
    let header = builder
        .into_header()
        .map_err(|e| TerrainError::invalid("point_format", options.point_format, e.to_string()))?;
    let transforms = *header.transforms();
    // Checked before the file is created, so a bad point leaves nothing behind; the points
    // themselves are made one at a time while writing (memory stays flat for large clouds).
    for (i, p) in cloud.points().iter().enumerate() {
        for (a, t) in [transforms.x, transforms.y, transforms.z]
            .iter()
            .enumerate()
        {
            if t.inverse(p[a]).is_err() {
                return Err(TerrainError::invalid(
                    "points",
                    format!("point {i} {} = {}", ["x", "y", "z"][a], p[a]),
                    format!(
                        "a value within ±2^31 steps of {} from the offset {} (choose a larger scale or another offset)",
                        t.scale, t.offset
                    ),
                ));
            }
        }
    }
    let classes = (0..=255u8)
        .map(las::point::Classification::new)
        .collect::<Vec<_>>();
    if let Some((i, &c)) = options
        .classification
        .iter()
        .enumerate()
        .find(|&(_, &c)| classes[c as usize].is_err())
    {
        return Err(TerrainError::invalid(
            "classification",
            format!("{c} (point {i})"),
            "a class code valid for the point format (12, overlap, is a flag in LAS 1.4)",
        ));
    }
    let get = |v: &Vec<u8>, i: usize, d: u8| v.get(i).copied().unwrap_or(d);
    let make = |i: usize, p: &[f64; 3]| las::Point {
        x: p[0],
        y: p[1],
        z: p[2],
        return_number: get(&options.return_number, i, 1),
        number_of_returns: get(&options.number_of_returns, i, 1),
        classification: classes[get(&options.classification, i, 1) as usize]
            .as_ref()
            .copied()
            .unwrap_or_default(),
        gps_time: format.has_gps_time.then_some(0.0),
        color: format.has_color.then(las::Color::default),
        nir: format.has_nir.then_some(0),
        waveform: format.has_waveform.then(Default::default),
        ..Default::default()
    };
    let points = cloud.points().iter().enumerate().map(|(i, p)| make(i, p));
    super::write_atomically_owned(path, |file| {
        let mut writer = Writer::new(BufWriter::new(file), header)
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        for (i, p) in points.into_iter().enumerate() {
            writer
                .write_point(p)
                .map_err(|e| std::io::Error::other(format!("point {i}: {e}")))?;
        }
        let mut out = writer
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        out.flush()?;
        out.into_inner().map_err(|e| e.into_error())
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_support::temp_folder;
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// A random terrain-like cloud with classes and returns, in UTM-sized coordinates.
    fn survey(seed: u64, n: usize, shift: [f64; 2]) -> (PointCloud, LasWriteOptions) {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let mut cloud = PointCloud::default();
        let mut options = LasWriteOptions::default();
        for _ in 0..n {
            let (x, y): (f64, f64) = (rng.random_range(0.0..20.0), rng.random_range(0.0..12.0));
            let class = [1u8, 2, 2, 5][rng.random_range(0..4)];
            let z = (0.3 * x).sin() + 0.1 * y + if class == 5 { 3.0 } else { 0.0 };
            // Quantized to the millimetre like the file, so the comparison is exact.
            let q = |v: f64| (v * 1000.0).round() / 1000.0;
            cloud.push([q(x) + shift[0], q(y) + shift[1], q(z)]);
            let returns = rng.random_range(1..=3u8);
            options.classification.push(class);
            options.number_of_returns.push(returns);
            options.return_number.push(rng.random_range(1..=returns));
        }
        options.offset = Some([shift[0], shift[1], 0.0]);
        (cloud, options)
    }

    fn brute_force_filter(cloud: &PointCloud, o: &LasWriteOptions, f: &LasFilter) -> PointCloud {
        PointCloud::from_points(cloud.points().iter().enumerate().filter_map(|(i, p)| {
            let class_ok = f
                .classes
                .as_ref()
                .is_none_or(|c| c.contains(&o.classification[i]));
            let ret_ok = f.keeps_return(o.return_number[i], o.number_of_returns[i]);
            (class_ok && ret_ok).then_some(*p)
        }))
    }

    fn assert_close(a: &PointCloud, b: &PointCloud, tol: f64) {
        assert_eq!(a.len(), b.len());
        for (p, q) in a.points().iter().zip(b.points()) {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() <= tol, "{p:?} vs {q:?}");
            }
        }
    }

    #[test]
    fn las_and_laz_round_trip_with_filters_in_every_point_format() {
        let dir = temp_folder("las-formats");
        let (cloud, base) = survey(7, 3000, [512_345.0, 7_123_456.0]);
        for format in 0..=10u8 {
            for ext in ["las", "laz"] {
                let path = dir.join(format!("f{format}.{ext}"));
                let options = LasWriteOptions {
                    point_format: format,
                    minor_version: 4,
                    crs: Some(Crs::Epsg(32723)),
                    ..base.clone()
                };
                write_las(&path, &cloud, &options).unwrap();
                let (back, info) = read_las(&path, &LasFilter::all()).unwrap();
                assert_eq!(info.point_format, format);
                assert_eq!(info.compressed, ext == "laz");
                assert_eq!(info.crs, Some(Crs::Epsg(32723)));
                assert_eq!(info.points_in_file, 3000);
                assert_close(&back, &cloud, 1e-6);
                for filter in [
                    LasFilter::classes([2]),
                    LasFilter::classes([1, 5]),
                    LasFilter {
                        classes: None,
                        returns: Returns::First,
                    },
                    LasFilter {
                        classes: Some(vec![2]),
                        returns: Returns::Last,
                    },
                    LasFilter {
                        classes: None,
                        returns: Returns::Numbers(vec![2, 3]),
                    },
                ] {
                    let (got, info) = read_las(&path, &filter).unwrap();
                    let want = brute_force_filter(&cloud, &options, &filter);
                    assert!(!want.is_empty());
                    assert_eq!(info.points_kept as usize, want.len());
                    assert_close(&got, &want, 1e-6);
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn scale_and_offset_are_applied_in_f64() {
        let dir = temp_folder("las-precision");
        let path = dir.join("utm.las");
        // Centimetre steps at UTM magnitudes: every point must come back to the bit, as the
        // integer times the scale plus the offset computed in f64.
        let cloud = PointCloud::from_points((0..100).map(|i| {
            [
                500_000.0 + i as f64 * 0.01,
                7_000_000.0 + i as f64 * 0.02,
                1.0,
            ]
        }));
        let options = LasWriteOptions {
            scale: [0.01; 3],
            offset: Some([500_000.0, 7_000_000.0, 0.0]),
            ..Default::default()
        };
        write_las(&path, &cloud, &options).unwrap();
        let (back, _) = read_las(&path, &LasFilter::all()).unwrap();
        for (i, p) in back.points().iter().enumerate() {
            assert_eq!(p[0], 0.01 * i as f64 + 500_000.0);
            assert_eq!(p[1], 0.01 * (2 * i) as f64 + 7_000_000.0);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_streamed_grid_equals_binning_the_read_cloud() {
        let dir = temp_folder("las-grid");
        let (cloud, options) = survey(3, 20_000, [500_000.0, 7_000_000.0]);
        for ext in ["las", "laz"] {
            let path = dir.join(format!("g.{ext}"));
            write_las(&path, &cloud, &options).unwrap();
            for aggregation in [
                Aggregation::Max,
                Aggregation::Mean,
                Aggregation::Min,
                Aggregation::Median,
                Aggregation::Percentile(90.0),
            ] {
                // Unfiltered: exactly from_points of the cloud read back.
                let (grid, info) =
                    read_las_grid(&path, &LasFilter::all(), 0.25, aggregation, 1 << 20).unwrap();
                assert_eq!(info.points_kept, 20_000);
                let (back, _) = read_las(&path, &LasFilter::all()).unwrap();
                let want = ElevationGrid::from_points(&back, 0.25, aggregation, 1 << 20).unwrap();
                assert_eq!(grid.shape(), want.shape());
                assert_eq!(grid.origin(), want.origin());
                let same = grid
                    .heights()
                    .iter()
                    .zip(want.heights())
                    .all(|(a, b)| a.to_bits() == b.to_bits());
                assert!(same, "{ext} {aggregation:?}");
                // Filtered to ground: the grid of the ground points alone, and brute force per
                // node: every kept point's node holds their aggregate.
                let filter = LasFilter::classes([2]);
                let (grid, _) = read_las_grid(&path, &filter, 0.25, aggregation, 1 << 20).unwrap();
                let (ground, _) = read_las(&path, &filter).unwrap();
                let want = ElevationGrid::from_points(&ground, 0.25, aggregation, 1 << 20).unwrap();
                assert_eq!((grid.shape(), grid.origin()), (want.shape(), want.origin()));
                let mut nodes = std::collections::HashMap::<(usize, usize), Vec<f64>>::new();
                for p in ground.points() {
                    nodes
                        .entry(grid.nearest_node(p[0], p[1]))
                        .or_default()
                        .push(p[2]);
                }
                assert_eq!(grid.known_count(), nodes.len());
                for ((ix, iy), zs) in nodes {
                    let h = grid.height_at_node(ix, iy).unwrap();
                    let want = match aggregation {
                        Aggregation::Max => zs.iter().cloned().fold(f64::MIN, f64::max),
                        Aggregation::Min => zs.iter().cloned().fold(f64::MAX, f64::min),
                        Aggregation::Mean => zs.iter().sum::<f64>() / zs.len() as f64,
                        // Brute force: sort, then numpy's linear percentile.
                        Aggregation::Median | Aggregation::Percentile(_) => {
                            let mut s = zs.clone();
                            s.sort_by(f64::total_cmp);
                            let q = match aggregation {
                                Aggregation::Percentile(p) => p / 100.0,
                                _ => 0.5,
                            };
                            let pos = q * (s.len() - 1) as f64;
                            let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
                            s[lo] * (1.0 - (pos - lo as f64)) + s[hi] * (pos - lo as f64)
                        }
                    };
                    assert!((h - want).abs() <= 1e-12, "{h} vs {want}");
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Overwrites the bounds in a LAS/LAZ file's header (max x at byte 179, then min x, max y,
    /// min y, max z, min z, little-endian f64).
    fn set_header_bounds(path: &Path, lo: [f64; 3], hi: [f64; 3]) {
        let mut bytes = std::fs::read(path).unwrap();
        for (k, v) in [hi[0], lo[0], hi[1], lo[1], hi[2], lo[2]]
            .iter()
            .enumerate()
        {
            bytes[179 + 8 * k..187 + 8 * k].copy_from_slice(&v.to_le_bytes());
        }
        std::fs::write(path, bytes).unwrap();
    }

    #[test]
    fn the_grid_is_the_points_own_whatever_the_header_bounds_say() {
        let dir = temp_folder("las-header-box");
        let (cloud, options) = survey(5, 6000, [500_000.0, 7_000_000.0]);
        let (lo, hi) = cloud.bounds().unwrap();
        // (header box, passes without a filter): the points' exact box and one with the
        // maximum rounded up are read once; a minimum rounded down, a box too large for the
        // grid's memory guard or no box at all (NaN) take a second pass.
        let boxes = [
            ((lo, hi), 1),
            ((lo, [hi[0] + 3.3, hi[1] + 1.1, hi[2] + 0.5]), 1),
            (([lo[0] - 0.7, lo[1], lo[2]], hi), 2),
            (
                (
                    [lo[0], lo[1] - 0.013, lo[2] - 1.0],
                    [hi[0] + 2.0, hi[1], hi[2]],
                ),
                2,
            ),
            (
                (
                    [lo[0] - 1e7, lo[1] - 1e7, lo[2]],
                    [hi[0] + 1e7, hi[1], hi[2]],
                ),
                2,
            ),
        ];
        for ext in ["las", "laz"] {
            let path = dir.join(format!("b.{ext}"));
            write_las(&path, &cloud, &options).unwrap();
            for ((box_lo, box_hi), passes) in boxes {
                set_header_bounds(&path, box_lo, box_hi);
                for filter in [LasFilter::all(), LasFilter::classes([2])] {
                    let (points, _) = read_las(&path, &filter).unwrap();
                    for aggregation in [Aggregation::Max, Aggregation::Mean, Aggregation::Median] {
                        let (grid, info) =
                            read_las_grid(&path, &filter, 0.25, aggregation, 1 << 20).unwrap();
                        let want = ElevationGrid::from_points(&points, 0.25, aggregation, 1 << 20)
                            .unwrap();
                        assert_eq!((grid.shape(), grid.origin()), (want.shape(), want.origin()));
                        let same = grid
                            .heights()
                            .iter()
                            .zip(want.heights())
                            .all(|(a, b)| a.to_bits() == b.to_bits());
                        assert!(same, "{ext} {box_lo:?} {filter:?} {aggregation:?}");
                        assert_eq!(info.points_kept as usize, points.len());
                        if filter == LasFilter::all() {
                            assert_eq!(info.point_passes, passes, "{ext} {box_lo:?}");
                        } else if ext == "las" {
                            assert_eq!(info.point_passes, 2, "a filtered LAS: box, then bins");
                        }
                    }
                }
            }
            // A point outside the header's box (beyond one scale step) is an error naming the
            // first such point, not a clipped grid.
            let first = cloud
                .points()
                .iter()
                .position(|p| p[1] > hi[1] - 0.5 + 0.001)
                .unwrap();
            set_header_bounds(&path, lo, [hi[0], hi[1] - 0.5, hi[2]]);
            let err = read_las_grid(&path, &LasFilter::all(), 0.25, Aggregation::Max, 1 << 20)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(&format!("point {first}: y = "))
                    && err.contains("lies outside the header's bounds"),
                "{err}"
            );
            // Non-finite scales leave no point a number: refused, naming the axis.
            let mut bytes = std::fs::read(&path).unwrap();
            bytes[139..147].copy_from_slice(&f64::NAN.to_le_bytes());
            std::fs::write(&path, bytes).unwrap();
            let err = read_las(&path, &LasFilter::all()).unwrap_err().to_string();
            assert!(err.contains("y scale NaN"), "{err}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn decoding_the_record_bytes_agrees_with_the_las_crate_in_every_format() {
        // An independent decoder: the `las` crate's own point reader, record by record, on a
        // file with every classification and return combination and extra bytes after each
        // record (which the reader must step over).
        let dir = temp_folder("las-decode");
        for format in 0..=10u8 {
            let path = dir.join(format!("d{format}.las"));
            let mut point_format = las::point::Format::new(format).unwrap();
            point_format.extra_bytes = 3;
            let mut builder = Builder::from((1, 4));
            builder.point_format = point_format;
            builder.transforms = Vector {
                x: Transform {
                    scale: 0.01,
                    offset: 512_000.0,
                },
                y: Transform {
                    scale: 0.001,
                    offset: 7_100_000.0,
                },
                z: Transform {
                    scale: 0.0001,
                    offset: -20.0,
                },
            };
            let header = builder.into_header().unwrap();
            let mut writer = Writer::from_path(&path, header).unwrap();
            let max_returns = if format >= 6 { 15 } else { 7 };
            let max_class = if format >= 6 { 255 } else { 31 };
            let mut i = 0i32;
            for of in 1..=max_returns {
                for number in 1..=of {
                    for class in (0..=max_class).step_by(7) {
                        i += 1;
                        let Ok(classification) = las::point::Classification::new(class) else {
                            continue;
                        };
                        let mut p = las::Point {
                            x: 512_000.0 + 0.01 * f64::from(i * 37 % 1000),
                            y: 7_100_000.0 + 0.001 * f64::from(i * 91 % 5000),
                            z: -20.0 + 0.0001 * f64::from(i * 13 % 70_000),
                            return_number: number,
                            number_of_returns: of,
                            classification,
                            extra_bytes: vec![0xA5, 0x5A, 0xFF],
                            // The flags that share the class and return bytes, which the
                            // reader must mask out.
                            is_synthetic: i % 2 == 0,
                            is_key_point: i % 3 == 0,
                            is_withheld: i % 5 == 0,
                            is_overlap: format >= 6 && i % 7 == 0,
                            scanner_channel: if format >= 6 { (i % 4) as u8 } else { 0 },
                            is_edge_of_flight_line: i % 2 == 1,
                            scan_direction: if i % 3 == 1 {
                                las::point::ScanDirection::LeftToRight
                            } else {
                                las::point::ScanDirection::RightToLeft
                            },
                            ..Default::default()
                        };
                        p.gps_time = point_format.has_gps_time.then_some(1.0);
                        p.color = point_format.has_color.then(las::Color::default);
                        p.nir = point_format.has_nir.then_some(0);
                        p.waveform = point_format.has_waveform.then(Default::default);
                        writer.write_point(p).unwrap();
                    }
                }
            }
            writer.close().unwrap();
            let all: Vec<las::Point> = Reader::from_path(&path)
                .unwrap()
                .read_all()
                .unwrap()
                .points()
                .map(|p| p.unwrap())
                .collect();
            for filter in [
                LasFilter::all(),
                LasFilter::classes([2, 7, 14]),
                LasFilter {
                    classes: None,
                    returns: Returns::Last,
                },
                LasFilter {
                    classes: Some(vec![0, 21]),
                    returns: Returns::Numbers(vec![1, 3]),
                },
            ] {
                let want: Vec<[f64; 3]> = all
                    .iter()
                    .filter(|p| {
                        filter
                            .classes
                            .as_ref()
                            .is_none_or(|c| c.contains(&u8::from(p.classification)))
                            && filter.keeps_return(p.return_number, p.number_of_returns)
                    })
                    .map(|p| [p.x, p.y, p.z])
                    .collect();
                let (got, info) = read_las(&path, &filter).unwrap();
                assert!(!want.is_empty(), "format {format} {filter:?}");
                assert_eq!(info.points_in_file as usize, all.len());
                assert_eq!(got.points(), &want[..], "format {format} {filter:?}");
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn wkt_crs_travels_through_the_file() {
        let dir = temp_folder("las-wkt");
        let path = dir.join("wkt.laz");
        let wkt = "PROJCS[\"WGS 84 / UTM zone 23S\",AUTHORITY[\"EPSG\",\"32723\"]]";
        let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]]);
        let options = LasWriteOptions {
            crs: Some(Crs::Wkt(wkt.into())),
            ..Default::default()
        };
        write_las(&path, &cloud, &options).unwrap();
        assert_eq!(
            read_las(&path, &LasFilter::all()).unwrap().1.crs,
            Some(Crs::Wkt(wkt.into()))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn malformed_files_name_the_file_and_the_problem() {
        let dir = temp_folder("las-bad");
        let (cloud, options) = survey(1, 5000, [0.0, 0.0]);
        let las_path = dir.join("good.las");
        let laz_path = dir.join("good.laz");
        write_las(&las_path, &cloud, &options).unwrap();
        write_las(&laz_path, &cloud, &options).unwrap();
        let las_bytes = std::fs::read(&las_path).unwrap();
        let laz_bytes = std::fs::read(&laz_path).unwrap();

        // Truncated in the point data: refused before reading, with the sizes.
        let cut = dir.join("cut.las");
        std::fs::write(&cut, &las_bytes[..las_bytes.len() - 100]).unwrap();
        let err = read_las(&cut, &LasFilter::all()).unwrap_err().to_string();
        assert!(err.starts_with(&format!("{}: ", cut.display())), "{err}");
        assert!(
            err.contains("truncated") && err.contains(&format!("{} bytes", las_bytes.len() - 100)),
            "{err}"
        );
        // Truncated in the header.
        std::fs::write(&cut, &las_bytes[..150]).unwrap();
        let err = read_las(&cut, &LasFilter::all()).unwrap_err();
        assert!(matches!(err, TerrainError::Parse { .. }), "{err}");
        // Not LAS at all.
        std::fs::write(&cut, b"ply\nformat ascii 1.0\n").unwrap();
        let err = read_las(&cut, &LasFilter::all()).unwrap_err().to_string();
        assert!(err.contains("expected the signature \"LASF\""), "{err}");
        // Truncated LAZ.
        let cut = dir.join("cut.laz");
        std::fs::write(&cut, &laz_bytes[..laz_bytes.len() / 2]).unwrap();
        let err = read_las(&cut, &LasFilter::all()).unwrap_err();
        assert!(
            matches!(&err, TerrainError::Parse { path, .. } if path == &cut),
            "{err}"
        );
        // LAZ whose chunk table offset (the 8 bytes at the start of the point data) points
        // past the end of the file, or at garbage.
        let raw = las::raw::Header::read_from(&laz_bytes[..]).unwrap();
        let at = raw.offset_to_point_data as usize;
        for table in [u64::MAX / 2, 10, laz_bytes.len() as u64 - 4] {
            let mut bad = laz_bytes.clone();
            bad[at..at + 8].copy_from_slice(&table.to_le_bytes());
            std::fs::write(&cut, &bad).unwrap();
            let err = read_las(&cut, &LasFilter::all());
            match err {
                Err(TerrainError::Parse { path, .. }) => assert_eq!(path, cut),
                // A chunk table is optional for sequential reading: when the decoder reads
                // past it, the points must still be the right ones.
                Ok((back, _)) => assert_close(&back, &cloud, 1e-6),
                Err(other) => panic!("{other}"),
            }
        }
        // Garbage in the compressed points themselves.
        let mut bad = laz_bytes.clone();
        for b in &mut bad[at + 8..at + 2000] {
            *b = !*b;
        }
        std::fs::write(&cut, &bad).unwrap();
        match read_las(&cut, &LasFilter::all()) {
            Err(TerrainError::Parse { path, .. }) => assert_eq!(path, cut),
            Ok((back, _)) => {
                assert_ne!(back, cloud, "corrupt data cannot decode to the same points")
            }
            Err(other) => panic!("{other}"),
        }
        // Missing file.
        assert!(matches!(
            read_las(dir.join("none.las"), &LasFilter::all()),
            Err(TerrainError::Io { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_laz_chunk_table_declaring_too_many_chunks_is_refused_before_allocating() {
        let dir = temp_folder("las-chunk-count");
        // The fuzzer's input: a LAZ header whose chunk table claims ~150 million chunks in a
        // 1.3 kB file (the `laz` crate then asked for 2.4 GB).
        let fuzzed = dir.join("fuzzed.laz");
        std::fs::write(
            &fuzzed,
            include_bytes!("regressions/las-chunk-count-oom.laz"),
        )
        .unwrap();
        let err = read_las(&fuzzed, &LasFilter::all())
            .unwrap_err()
            .to_string();
        assert!(err.contains("the LAZ chunk table declares"), "{err}");
        // Another: a point count whose size in bytes overflows 64 bits (the `las` crate's
        // size arithmetic overflowed).
        std::fs::write(
            &fuzzed,
            include_bytes!("regressions/las-point-bytes-overflow.laz"),
        )
        .unwrap();
        let err = read_las(&fuzzed, &LasFilter::all())
            .unwrap_err()
            .to_string();
        assert!(err.contains("more bytes than any file can hold"), "{err}");
        // And a LASzip record that lists no compressed items (the laz crate panicked).
        std::fs::write(&fuzzed, include_bytes!("regressions/laz-no-items.laz")).unwrap();
        let err = read_las(&fuzzed, &LasFilter::all())
            .unwrap_err()
            .to_string();
        assert!(err.contains("lists no compressed items"), "{err}");
        // The same in a good file: the count at the chunk table's offset, one more chunk than
        // points, is refused; the count as written reads.
        let (cloud, options) = survey(2, 300, [0.0, 0.0]);
        let path = dir.join("good.laz");
        write_las(&path, &cloud, &options).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let raw = las::raw::Header::read_from(&bytes[..]).unwrap();
        let at = raw.offset_to_point_data as usize;
        let table = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
        let written = u32::from_le_bytes(bytes[table + 4..table + 8].try_into().unwrap());
        assert!((1..=300).contains(&written), "{written}");
        for (count, ok) in [(written, true), (301, false), (u32::MAX, false)] {
            let mut bad = bytes.clone();
            bad[table + 4..table + 8].copy_from_slice(&count.to_le_bytes());
            let cut = dir.join("count.laz");
            std::fs::write(&cut, &bad).unwrap();
            match read_las(&cut, &LasFilter::all()) {
                Ok((back, _)) => {
                    assert!(ok, "{count} chunks");
                    assert_close(&back, &cloud, 1e-6);
                }
                Err(e) => {
                    assert!(!ok, "{count}: {e}");
                    assert!(
                        e.to_string().contains(&format!(
                            "declares {count} chunks, more than the header's 300 points"
                        )),
                        "{e}"
                    );
                }
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn filters_and_writer_options_reject_bad_values() {
        assert_eq!("first".parse(), Ok(Returns::First));
        assert_eq!("1, 3".parse(), Ok(Returns::Numbers(vec![1, 3])));
        for bad in ["0", "16", "x", ""] {
            assert!(matches!(
                bad.parse::<Returns>(),
                Err(TerrainError::InvalidParameter {
                    name: "returns",
                    ..
                })
            ));
        }
        let dir = temp_folder("las-write-bad");
        let cloud = PointCloud::from_points([[0.0, 0.0, 0.0], [1e9, 1.0, 1.0]]);
        let err = write_las(dir.join("a.las"), &cloud, &LasWriteOptions::default()).unwrap_err();
        assert!(err.to_string().contains("point 1 x = 1000000000"), "{err}");
        let err = write_las(
            dir.join("a.las"),
            &cloud,
            &LasWriteOptions {
                classification: vec![2],
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(
            err,
            TerrainError::InvalidShape {
                name: "classification",
                ..
            }
        ));
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "nothing written"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
