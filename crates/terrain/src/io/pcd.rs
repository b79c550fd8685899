//! PCD, the Point Cloud Library's format (versions 0.5 to 0.7).
//!
//! A text header (`VERSION`, `FIELDS`, `SIZE`, `TYPE`, `COUNT`, `WIDTH`, `HEIGHT`, `VIEWPOINT`,
//! `POINTS`, then `DATA`; `#` starts a comment line) is followed by the points as
//! `DATA ascii` lines, `DATA binary` little-endian packed records, or `DATA binary_compressed`:
//! two little-endian `u32` (compressed and uncompressed size) and an LZF stream that unpacks to
//! the fields stored one after the other (all x, then all y, ...).
//!
//! Fields x, y and z may come in any order among others; they may have any numeric type and
//! must have `COUNT 1`. `VIEWPOINT` is read past, as PCL's own loader does: the points are
//! returned in the file's frame.

use std::io::Write;
use std::path::Path;

use super::{
    Line, Lines, Scalar, at_byte, at_line, is_blank, parse_f64, quote, tokens, write_atomically,
};
use crate::{PointCloud, TerrainError};

/// How [`write_pcd`] stores the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PcdEncoding {
    /// `DATA ascii`: one line of text per point.
    Ascii,
    /// `DATA binary`: packed little-endian records (the compact and fast choice).
    #[default]
    Binary,
}

/// How the points follow the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Data {
    Ascii,
    Binary,
    BinaryCompressed,
}

/// One field of the header.
#[derive(Debug, Clone)]
struct Field {
    name: String,
    scalar: Scalar,
    count: usize,
}

/// What the header says, checked for consistency.
#[derive(Debug)]
struct Header {
    fields: Vec<Field>,
    points: usize,
    data: Data,
    /// Byte offset where the body starts.
    body: usize,
    /// Number of the first line after the header.
    body_line: usize,
    /// Index in `fields` of x, y and z.
    xyz: [usize; 3],
}

impl Header {
    /// Bytes of one packed record.
    fn record_size(&self) -> usize {
        // Cannot overflow: checked while parsing the header.
        self.fields.iter().map(|f| f.scalar.size() * f.count).sum()
    }

    /// Values on one ASCII line.
    fn values_per_point(&self) -> usize {
        self.fields.iter().map(|f| f.count).sum()
    }

    fn field_list(&self) -> String {
        self.fields
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(" ")
    }
}

const KEYWORDS: &str =
    "VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS or DATA";

/// Largest COUNT of one field accepted; real files have at most a few hundred (histograms).
const MAX_COUNT: usize = 1 << 20;

/// Reads a PCD file.
pub fn read_pcd(path: impl AsRef<Path>) -> Result<PointCloud, TerrainError> {
    let path = path.as_ref();
    let max_bytes = super::DEFAULT_MAX_READ_BYTES;
    parse_within(&super::read_bytes(path, max_bytes)?, path, max_bytes)
}

/// Parses PCD bytes; `path` is only used in error messages.
pub fn parse_pcd(bytes: &[u8], path: &Path) -> Result<PointCloud, TerrainError> {
    parse_within(bytes, path, super::DEFAULT_MAX_READ_BYTES)
}

/// [`parse_pcd`] under a memory guard of `max_bytes` (see [`super::read_point_cloud_with_limit`]).
pub(super) fn parse_within(
    bytes: &[u8],
    path: &Path,
    max_bytes: u64,
) -> Result<PointCloud, TerrainError> {
    let header = parse_header(bytes, path)?;
    let body = &bytes[header.body.min(bytes.len())..];
    match header.data {
        Data::Ascii => {
            let lines = super::line_count(body);
            super::check_read_memory(path, bytes.len(), 0, header.points.min(lines), max_bytes)?;
            parse_ascii(&header, bytes, path)
        }
        Data::Binary => {
            let record = header.record_size();
            check_body_size(&header, body.len(), record, path)?;
            super::check_read_memory(path, bytes.len(), 0, header.points, max_bytes)?;
            let offsets = field_offsets(&header, 1);
            Ok(read_records(&header, body, |i, k| {
                i * record + offsets[header.xyz[k]]
            }))
        }
        Data::BinaryCompressed => {
            // What the body can unpack to at most (a header claiming more is refused by
            // decompress_body, naming the mismatch).
            let record = header.record_size().max(1);
            let unpacked = header
                .points
                .saturating_mul(record)
                .min(body.len().saturating_mul(LZF_MAX_RATIO));
            let points = unpacked / record;
            super::check_read_memory(path, bytes.len(), unpacked, points, max_bytes)?;
            let unpacked = decompress_body(&header, body, path)?;
            // Field-major layout: field f's values for all points start at points * offset_f.
            let offsets = field_offsets(&header, header.points);
            let sizes = header.xyz.map(|f| header.fields[f].scalar.size());
            Ok(read_records(&header, &unpacked, |i, k| {
                offsets[header.xyz[k]] + i * sizes[k]
            }))
        }
    }
}

fn parse_err(path: &Path, line: &Line<'_>, message: impl Into<String>) -> TerrainError {
    TerrainError::parse(path, at_line(line.number), message)
}

/// One keyword line of the header: its keyword (in upper case) and the values after it.
struct Entry<'a> {
    line: Line<'a>,
    keyword: String,
    values: Vec<&'a str>,
}

impl<'a> Entry<'a> {
    /// The keyword line `line`, `None` for a blank or comment line.
    fn of(line: Line<'a>, path: &Path) -> Result<Option<Self>, TerrainError> {
        let text = line.text.trim_ascii();
        if text.is_empty() || text.starts_with(b"#") {
            return Ok(None);
        }
        let Ok(text) = std::str::from_utf8(text) else {
            return Err(parse_err(
                path,
                &line,
                "header line is not text (invalid UTF-8); expected a PCD header line",
            ));
        };
        let mut words = text.split_ascii_whitespace();
        let keyword = words.next().unwrap_or_default().to_ascii_uppercase();
        Ok(Some(Entry {
            line,
            keyword,
            values: words.collect(),
        }))
    }

    fn err(&self, path: &Path, message: impl Into<String>) -> TerrainError {
        parse_err(path, &self.line, message)
    }

    /// The line's only value (`what` it is, for the message).
    fn one_value(&self, path: &Path, what: &str) -> Result<&'a str, TerrainError> {
        match self.values.as_slice() {
            [v] => Ok(*v),
            _ => Err(self.err(
                path,
                format!(
                    "{} has {} values; expected one {what}",
                    self.keyword,
                    self.values.len()
                ),
            )),
        }
    }

    /// The line's only value, a whole number (WIDTH, HEIGHT, POINTS).
    fn number(&self, path: &Path, what: &str) -> Result<(Line<'a>, u64), TerrainError> {
        let v = self.one_value(path, what)?;
        let n = v.parse::<u64>().map_err(|_| {
            self.err(
                path,
                format!(
                    "cannot parse {v:?} as a {} value; expected a whole number >= 0",
                    self.keyword
                ),
            )
        })?;
        Ok((self.line, n))
    }
}

/// The header's keyword lines, each read on its own, before they are checked together.
#[derive(Default)]
struct Declared<'a> {
    fields: Option<(Line<'a>, Vec<String>)>,
    sizes: Option<(Line<'a>, Vec<usize>)>,
    types: Option<(Line<'a>, Vec<u8>)>,
    counts: Option<(Line<'a>, Vec<usize>)>,
    width: Option<(Line<'a>, u64)>,
    height: Option<(Line<'a>, u64)>,
    points: Option<(Line<'a>, u64)>,
}

/// `VERSION`: 0.5 to 0.7.
fn version(entry: &Entry<'_>, path: &Path) -> Result<(), TerrainError> {
    let v = entry.one_value(path, "version")?;
    if matches!(v, "0.5" | ".5" | "0.6" | ".6" | "0.7" | ".7") {
        Ok(())
    } else {
        Err(entry.err(
            path,
            format!("unsupported PCD version {v:?}; expected 0.6 or 0.7"),
        ))
    }
}

/// `FIELDS` (or `COLUMNS`): the fields' names, at least one.
fn field_names<'a>(
    entry: &Entry<'a>,
    path: &Path,
) -> Result<(Line<'a>, Vec<String>), TerrainError> {
    if entry.values.is_empty() {
        return Err(entry.err(
            path,
            format!("{} names no field; expected at least x y z", entry.keyword),
        ));
    }
    let names = entry.values.iter().map(|s| s.to_string()).collect();
    Ok((entry.line, names))
}

/// `SIZE`: bytes per value of each field, 1, 2, 4 or 8.
fn sizes<'a>(entry: &Entry<'a>, path: &Path) -> Result<(Line<'a>, Vec<usize>), TerrainError> {
    let sizes = entry.values.iter().map(|v| match v.parse::<usize>() {
        Ok(s @ (1 | 2 | 4 | 8)) => Ok(s),
        _ => Err(entry.err(
            path,
            format!("invalid SIZE {v:?}; expected 1, 2, 4 or 8 bytes"),
        )),
    });
    Ok((entry.line, sizes.collect::<Result<_, _>>()?))
}

/// `TYPE`: the kind of each field, `F`, `I` or `U` (in upper case).
fn types<'a>(entry: &Entry<'a>, path: &Path) -> Result<(Line<'a>, Vec<u8>), TerrainError> {
    let types = entry.values.iter().map(|v| match v.as_bytes() {
        [t @ (b'F' | b'I' | b'U' | b'f' | b'i' | b'u')] => Ok(t.to_ascii_uppercase()),
        _ => Err(entry.err(
            path,
            format!("unknown TYPE {v:?}; expected F (float), I (signed) or U (unsigned integer)"),
        )),
    });
    Ok((entry.line, types.collect::<Result<_, _>>()?))
}

/// `COUNT`: values per field, 1 to [`MAX_COUNT`].
fn counts<'a>(entry: &Entry<'a>, path: &Path) -> Result<(Line<'a>, Vec<usize>), TerrainError> {
    let counts = entry.values.iter().map(|v| match v.parse::<usize>() {
        Ok(c @ 1..=MAX_COUNT) => Ok(c),
        _ => Err(entry.err(
            path,
            format!("invalid COUNT {v:?}; expected a whole number 1..={MAX_COUNT}"),
        )),
    });
    Ok((entry.line, counts.collect::<Result<_, _>>()?))
}

/// `DATA`: how the points are stored.
fn data_encoding(entry: &Entry<'_>, path: &Path) -> Result<Data, TerrainError> {
    match entry
        .one_value(path, "encoding")?
        .to_ascii_lowercase()
        .as_str()
    {
        "ascii" => Ok(Data::Ascii),
        "binary" => Ok(Data::Binary),
        "binary_compressed" => Ok(Data::BinaryCompressed),
        other => Err(entry.err(
            path,
            format!("unknown DATA encoding {other:?}; expected ascii, binary or binary_compressed"),
        )),
    }
}

/// Reads the header's lines up to `DATA`, each keyword by its own function; returns what they
/// declare, the `DATA` line and the encoding.
fn read_keywords<'a>(
    bytes: &'a [u8],
    path: &Path,
) -> Result<(Declared<'a>, Line<'a>, Data), TerrainError> {
    let mut declared = Declared::default();
    let mut seen: Vec<(String, usize)> = Vec::new();
    let mut lines = Lines::new(bytes, 0, 1);
    loop {
        let Some(line) = lines.next() else {
            return Err(TerrainError::parse(
                path,
                at_line(lines.next_number()),
                "the file ends inside the header (truncated header); expected a DATA line \
                 (DATA ascii, binary or binary_compressed) before the points",
            ));
        };
        let Some(entry) = Entry::of(line, path)? else {
            continue;
        };
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == entry.keyword) {
            return Err(entry.err(
                path,
                format!(
                    "duplicate {} line (the first is on line {first})",
                    entry.keyword
                ),
            ));
        }
        seen.push((entry.keyword.clone(), line.number));
        match entry.keyword.as_str() {
            "VERSION" => version(&entry, path)?,
            "FIELDS" | "COLUMNS" => declared.fields = Some(field_names(&entry, path)?),
            "SIZE" => declared.sizes = Some(sizes(&entry, path)?),
            "TYPE" => declared.types = Some(types(&entry, path)?),
            "COUNT" => declared.counts = Some(counts(&entry, path)?),
            "WIDTH" => declared.width = Some(entry.number(path, "width")?),
            "HEIGHT" => declared.height = Some(entry.number(path, "height")?),
            "POINTS" => declared.points = Some(entry.number(path, "point count")?),
            "VIEWPOINT" => {}
            "DATA" => return Ok((declared, line, data_encoding(&entry, path)?)),
            _ => {
                return Err(entry.err(
                    path,
                    format!(
                        "unknown PCD header keyword {}; expected {KEYWORDS}",
                        quote(entry.keyword.as_bytes())
                    ),
                ));
            }
        }
    }
}

/// The error for a keyword the header lacks, on the `DATA` line.
fn missing(path: &Path, data_line: &Line<'_>, what: &str) -> TerrainError {
    parse_err(
        path,
        data_line,
        format!("the header has no {what} line before DATA; expected {KEYWORDS}"),
    )
}

/// The scalar type of `TYPE` `t` with `SIZE` `s`.
fn scalar(t: u8, s: usize) -> Option<Scalar> {
    Some(match (t, s) {
        (b'F', 4) => Scalar::F32,
        (b'F', 8) => Scalar::F64,
        (b'I', 1) => Scalar::I8,
        (b'I', 2) => Scalar::I16,
        (b'I', 4) => Scalar::I32,
        (b'I', 8) => Scalar::I64,
        (b'U', 1) => Scalar::U8,
        (b'U', 2) => Scalar::U16,
        (b'U', 4) => Scalar::U32,
        (b'U', 8) => Scalar::U64,
        _ => return None,
    })
}

/// The fields of `FIELDS`, `SIZE`, `TYPE` and `COUNT` together (one value per field in each,
/// `COUNT` 1 when absent), with the `FIELDS` line.
fn field_list<'a>(
    declared: &mut Declared<'a>,
    data_line: &Line<'_>,
    path: &Path,
) -> Result<(Line<'a>, Vec<Field>), TerrainError> {
    let (fields_line, names) = declared
        .fields
        .take()
        .ok_or_else(|| missing(path, data_line, "FIELDS"))?;
    let (sizes_line, sizes) = declared
        .sizes
        .take()
        .ok_or_else(|| missing(path, data_line, "SIZE"))?;
    let (types_line, types) = declared
        .types
        .take()
        .ok_or_else(|| missing(path, data_line, "TYPE"))?;
    let n = names.len();
    let wrong_length = |line: &Line<'_>, what: &str, got: usize| {
        parse_err(
            path,
            line,
            format!("{what} has {got} values but FIELDS names {n} fields; expected one per field"),
        )
    };
    if sizes.len() != n {
        return Err(wrong_length(&sizes_line, "SIZE", sizes.len()));
    }
    if types.len() != n {
        return Err(wrong_length(&types_line, "TYPE", types.len()));
    }
    let counts = match declared.counts.take() {
        Some((line, c)) if c.len() != n => return Err(wrong_length(&line, "COUNT", c.len())),
        Some((_, c)) => c,
        None => vec![1; n],
    };
    let mut fields = Vec::with_capacity(n);
    for (i, name) in names.into_iter().enumerate() {
        let Some(scalar) = scalar(types[i], sizes[i]) else {
            return Err(parse_err(
                path,
                &types_line,
                format!(
                    "field {name:?} has TYPE {} with SIZE {}; a float field must have SIZE 4 or 8",
                    types[i] as char, sizes[i]
                ),
            ));
        };
        fields.push(Field {
            name,
            scalar,
            count: counts[i],
        });
    }
    // Record size and values per point must fit comfortably: n <= line length, count <= 2^20.
    let record: Option<usize> = fields.iter().try_fold(0usize, |acc, f| {
        acc.checked_add(f.scalar.size().checked_mul(f.count)?)
    });
    if record.is_none_or(|r| r > u32::MAX as usize) {
        return Err(parse_err(
            path,
            &fields_line,
            "the fields' SIZE x COUNT add up to more than 4 GB per point",
        ));
    }
    Ok((fields_line, fields))
}

/// Indices of the fields x, y and z, each of `COUNT` 1.
fn xyz_fields(
    fields: &[Field],
    fields_line: &Line<'_>,
    path: &Path,
) -> Result<[usize; 3], TerrainError> {
    let mut xyz = [0; 3];
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let Some(i) = fields.iter().position(|f| f.name == axis) else {
            return Err(parse_err(
                path,
                fields_line,
                format!(
                    "no field {axis:?} among the FIELDS ({}); expected fields x, y and z",
                    fields
                        .iter()
                        .map(|f| f.name.as_str())
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
            ));
        };
        if fields[i].count != 1 {
            return Err(parse_err(
                path,
                fields_line,
                format!("field {axis:?} has COUNT {}; expected 1", fields[i].count),
            ));
        }
        xyz[k] = i;
    }
    Ok(xyz)
}

/// The number of points: `WIDTH x HEIGHT` (`HEIGHT` 1 when absent), which `POINTS` must
/// match, or `POINTS` alone.
fn point_count(
    declared: &Declared<'_>,
    data_line: &Line<'_>,
    path: &Path,
) -> Result<usize, TerrainError> {
    let count = match (declared.width, declared.height, declared.points) {
        (Some((_, w)), h, p) => {
            let h = h.map_or(1, |(_, h)| h);
            let wh = w.checked_mul(h);
            match p {
                Some((line, p)) if Some(p) != wh => {
                    return Err(parse_err(
                        path,
                        &line,
                        format!(
                            "POINTS {p} does not match WIDTH x HEIGHT = {w} x {h}; expected POINTS = WIDTH x HEIGHT"
                        ),
                    ));
                }
                _ => wh,
            }
        }
        (None, _, Some((_, p))) => Some(p),
        (None, _, None) => return Err(missing(path, data_line, "WIDTH")),
    };
    count
        .and_then(|p| usize::try_from(p).ok())
        .ok_or_else(|| parse_err(path, data_line, "the declared number of points overflows"))
}

fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, TerrainError> {
    if is_blank(bytes) {
        return Err(TerrainError::parse(
            path,
            at_line(1),
            "empty file; expected a PCD header (VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, POINTS, DATA)",
        ));
    }
    let (mut declared, data_line, data) = read_keywords(bytes, path)?;
    let (fields_line, fields) = field_list(&mut declared, &data_line, path)?;
    let xyz = xyz_fields(&fields, &fields_line, path)?;
    let points = point_count(&declared, &data_line, path)?;
    Ok(Header {
        fields,
        points,
        data,
        body: data_line.end,
        body_line: data_line.number + 1,
        xyz,
    })
}

/// Byte offset of each field within a record (`scale` = 1) or, for the field-major layout of
/// compressed data, within the whole body (`scale` = number of points).
fn field_offsets(header: &Header, scale: usize) -> Vec<usize> {
    let mut offset = 0;
    header
        .fields
        .iter()
        .map(|f| {
            let o = offset;
            offset += f.scalar.size() * f.count * scale;
            o
        })
        .collect()
}

/// Reads x, y, z of every point; `at(i, k)` is the byte offset of coordinate `k` of point `i`,
/// within `body` (checked by the caller).
fn read_records(header: &Header, body: &[u8], at: impl Fn(usize, usize) -> usize) -> PointCloud {
    let scalars = header.xyz.map(|f| header.fields[f].scalar);
    let mut cloud = PointCloud::default();
    super::push_all(&mut cloud, header.points, |i, k| {
        body.get(at(i, k)..)
            .and_then(|b| scalars[k].read(b, false))
            .unwrap_or(f64::NAN)
    });
    cloud
}

fn check_body_size(
    header: &Header,
    held: usize,
    record: usize,
    path: &Path,
) -> Result<(), TerrainError> {
    let need = header.points.checked_mul(record);
    if need.is_none_or(|need| need > held) {
        return Err(TerrainError::parse(
            path,
            at_byte(header.body),
            format!(
                "declared {} points but the body holds only {held} bytes; a point of fields {} takes {record} bytes \
                 (binary data shorter than declared)",
                header.points,
                header.field_list()
            ),
        ));
    }
    let need = header.points * record;
    if held > need {
        return Err(TerrainError::parse(
            path,
            at_byte(header.body + need),
            format!(
                "{} bytes after the {} points declared; expected the file to end here",
                held - need,
                header.points
            ),
        ));
    }
    Ok(())
}

fn parse_ascii(header: &Header, bytes: &[u8], path: &Path) -> Result<PointCloud, TerrainError> {
    let per_point = header.values_per_point();
    let held = bytes.len().saturating_sub(header.body);
    // Each value takes at least one character and one separator.
    if header.points > 0 && header.points.saturating_mul(2 * per_point) > held + 1 {
        return Err(TerrainError::parse(
            path,
            at_line(header.body_line),
            format!(
                "declared {} points but the body holds only {held} bytes; a point of {per_point} values needs at least {} bytes",
                header.points,
                2 * per_point
            ),
        ));
    }
    // Column of x, y and z on a line.
    let column = header
        .xyz
        .map(|f| header.fields[..f].iter().map(|g| g.count).sum::<usize>());
    let mut cloud = PointCloud::default();
    let mut read = 0;
    let mut lines = Lines::new(bytes, header.body, header.body_line);
    for line in lines.by_ref() {
        if is_blank(line.text) {
            continue;
        }
        if read == header.points {
            return Err(parse_err(
                path,
                &line,
                format!(
                    "more data lines than the {} points declared; expected the file to end",
                    header.points
                ),
            ));
        }
        let mut found = 0;
        let mut p = [0.0; 3];
        for (i, token) in tokens(line.text).enumerate() {
            found += 1;
            for k in 0..3 {
                if column[k] == i {
                    p[k] = parse_f64(token).ok_or_else(|| {
                        parse_err(
                            path,
                            &line,
                            format!(
                                "cannot parse {} as a number for field {}",
                                quote(token),
                                ["x", "y", "z"][k]
                            ),
                        )
                    })?;
                }
            }
        }
        if found != per_point {
            return Err(parse_err(
                path,
                &line,
                format!(
                    "found {found} values, expected {per_point} (fields {} with their COUNTs)",
                    header.field_list()
                ),
            ));
        }
        cloud.push(p);
        read += 1;
    }
    if read < header.points {
        return Err(TerrainError::parse(
            path,
            at_line(lines.next_number()),
            format!(
                "the file ends after {read} of the {} points declared (truncated body)",
                header.points
            ),
        ));
    }
    Ok(cloud)
}

/// The uncompressed, field-major body of `DATA binary_compressed`.
fn decompress_body(header: &Header, body: &[u8], path: &Path) -> Result<Vec<u8>, TerrainError> {
    let err = |offset: usize, message: String| {
        TerrainError::parse(path, at_byte(header.body + offset), message)
    };
    let (Some(compressed), Some(unpacked)) = (
        body.first_chunk::<4>(),
        body.get(4..).and_then(|b| b.first_chunk::<4>()),
    ) else {
        return Err(err(
            0,
            format!(
                "binary_compressed body of {} bytes; expected at least 8 (compressed and uncompressed size)",
                body.len()
            ),
        ));
    };
    let (compressed, unpacked) = (
        u32::from_le_bytes(*compressed) as usize,
        u32::from_le_bytes(*unpacked) as usize,
    );
    let record = header.record_size();
    if header.points.checked_mul(record) != Some(unpacked) {
        return Err(err(
            4,
            format!(
                "uncompressed size {unpacked} does not match the {} points of {record} bytes declared; expected {}",
                header.points,
                header.points.saturating_mul(record)
            ),
        ));
    }
    let stream = &body[8..];
    if compressed > stream.len() {
        return Err(err(
            0,
            format!(
                "declared {compressed} compressed bytes but the body holds only {} after the sizes",
                stream.len()
            ),
        ));
    }
    if compressed < stream.len() {
        return Err(err(
            8 + compressed,
            format!(
                "{} bytes after the compressed data; expected the file to end here",
                stream.len() - compressed
            ),
        ));
    }
    lzf_decompress(stream, unpacked).map_err(|(offset, message)| err(8 + offset, message))
}

/// Longest output of one LZF instruction (a back reference of 3 bytes expands to 264).
const LZF_MAX_RATIO: usize = 88;

/// Decompresses an LZF stream (liblzf's format, as PCL writes it) that must unpack to exactly
/// `expected` bytes. Errors carry the offset in `input` and the problem.
fn lzf_decompress(input: &[u8], expected: usize) -> Result<Vec<u8>, (usize, String)> {
    if expected > input.len().saturating_mul(LZF_MAX_RATIO) {
        return Err((
            0,
            format!(
                "{} compressed bytes cannot unpack to the {expected} bytes declared (LZF expands at most 88-fold)",
                input.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(expected);
    let mut ip = 0;
    let overflow = |ip: usize| {
        (
            ip,
            format!("the compressed data unpacks to more than the {expected} bytes declared"),
        )
    };
    let truncated = |ip: usize| {
        (
            ip,
            "the compressed data ends inside an LZF instruction (truncated)".to_string(),
        )
    };
    while ip < input.len() {
        let start = ip;
        let ctrl = input[ip] as usize;
        ip += 1;
        if ctrl < 32 {
            let len = ctrl + 1;
            let literal = input.get(ip..ip + len).ok_or_else(|| truncated(start))?;
            if out.len() + len > expected {
                return Err(overflow(start));
            }
            out.extend_from_slice(literal);
            ip += len;
        } else {
            let mut len = ctrl >> 5;
            if len == 7 {
                len += *input.get(ip).ok_or_else(|| truncated(start))? as usize;
                ip += 1;
            }
            let low = *input.get(ip).ok_or_else(|| truncated(start))? as usize;
            ip += 1;
            let distance = ((ctrl & 0x1f) << 8) + low + 1;
            len += 2;
            if distance > out.len() {
                return Err((
                    start,
                    format!(
                        "LZF back reference {distance} bytes behind, but only {} bytes are unpacked (corrupt data)",
                        out.len()
                    ),
                ));
            }
            if out.len() + len > expected {
                return Err(overflow(start));
            }
            let from = out.len() - distance;
            for j in 0..len {
                out.push(out[from + j]);
            }
        }
    }
    if out.len() != expected {
        return Err((
            ip,
            format!(
                "the compressed data unpacks to {} bytes; expected {expected}",
                out.len()
            ),
        ));
    }
    Ok(out)
}

/// Writes a PCD v0.7 file with fields x y z as `F 8` (f64, stored exactly).
///
/// PCL reads it into a `pcl::PCLPointCloud2`; a `pcl::PointXYZ` (f32) needs the fields
/// converted first (e.g. by `pcl_convert_pcd_ascii_binary` after a type change).
/// The file is written to a temporary name and renamed at the end.
pub fn write_pcd(
    path: impl AsRef<Path>,
    cloud: &PointCloud,
    encoding: PcdEncoding,
) -> Result<(), TerrainError> {
    write_atomically(path.as_ref(), |out| write_pcd_to(out, cloud, encoding))
}

/// Writes the PCD bytes of [`write_pcd`] to any writer.
pub fn write_pcd_to(
    mut out: impl Write,
    cloud: &PointCloud,
    encoding: PcdEncoding,
) -> std::io::Result<()> {
    let n = cloud.len();
    let data = match encoding {
        PcdEncoding::Ascii => "ascii",
        PcdEncoding::Binary => "binary",
    };
    write!(
        out,
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\n\
         WIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n"
    )?;
    for p in cloud.points() {
        match encoding {
            PcdEncoding::Ascii => super::write_xyz_line(&mut out, p, b' ')?,
            PcdEncoding::Binary => {
                for v in p {
                    out.write_all(&v.to_le_bytes())?;
                }
            }
        }
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    fn parse(text: impl AsRef<[u8]>) -> Result<PointCloud, TerrainError> {
        parse_pcd(text.as_ref(), Path::new("t.pcd"))
    }

    /// Asserts a parse error at `location` whose message contains every piece of `words`.
    #[track_caller]
    fn assert_parse_error(
        result: Result<PointCloud, TerrainError>,
        location: &str,
        words: &[&str],
    ) {
        match result {
            Err(TerrainError::Parse {
                path,
                location: l,
                message,
            }) => {
                assert_eq!(path, Path::new("t.pcd"));
                assert_eq!(l, location, "{message}");
                for w in words {
                    assert!(message.contains(w), "{message:?} lacks {w:?}");
                }
            }
            other => panic!("expected a parse error at {location}, got {other:?}"),
        }
    }

    fn header(
        fields: &str,
        size: &str,
        ty: &str,
        count: &str,
        points: usize,
        data: &str,
    ) -> String {
        format!(
            "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {ty}\n\
             COUNT {count}\nWIDTH {points}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n"
        )
    }

    #[test]
    fn round_trips_every_encoding_exactly() {
        for (seed, n) in [(1, 0), (2, 1), (3, 500)] {
            let cloud = random_cloud(seed, n);
            for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary] {
                let mut bytes = Vec::new();
                write_pcd_to(&mut bytes, &cloud, encoding).unwrap();
                assert_bit_equal(&parse(&bytes).unwrap(), &cloud);
            }
        }
        let dir = temp_folder("pcd-roundtrip");
        let cloud = random_cloud(4, 100);
        for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary] {
            let path = dir.join("c.pcd");
            write_pcd(&path, &cloud, encoding).unwrap();
            assert_bit_equal(&read_pcd(&path).unwrap(), &cloud);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn ascii_fields_in_any_order_among_others() {
        let rgb = header("x y z rgb", "4 4 4 4", "F F F F", "1 1 1 1", 2, "ascii")
            + "1 2 3 4.2108e+06\n-1.5 0.25 7 0\n";
        assert_eq!(
            parse(rgb).unwrap().points(),
            [[1.0, 2.0, 3.0], [-1.5, 0.25, 7.0]]
        );
        let shuffled = header("rgb z x y", "4 4 4 4", "U F F F", "1 1 1 1", 2, "ascii")
            + "255 3 1 2\n0 7 -1.5 0.25\n";
        assert_eq!(
            parse(shuffled).unwrap().points(),
            [[1.0, 2.0, 3.0], [-1.5, 0.25, 7.0]]
        );
        let normals = header(
            "x y z normal_x normal_y normal_z curvature",
            "4 4 4 4 4 4 4",
            "F F F F F F F",
            "1 1 1 1 1 1 1",
            1,
            "ascii",
        ) + "0.5 0.25 2 0 0 1 0.01\n";
        assert_eq!(parse(normals).unwrap().points(), [[0.5, 0.25, 2.0]]);
        // A COUNT 3 field before z shifts z's column by three.
        let counted = header(
            "x y color z _",
            "8 4 1 4 1",
            "F F U F U",
            "1 1 3 1 2",
            2,
            "ascii",
        ) + "1 2 10 20 30 3 0 0\r\n\n  4\t5 1 1 1 6 9 9  \n\n";
        assert_eq!(
            parse(counted).unwrap().points(),
            [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
        );
    }

    #[test]
    fn reads_the_real_header_style_and_drops_nan_points() {
        let text = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n\
                    VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n-16.25 -3.25 -0.05\nnan nan nan\n1 2 3";
        let cloud = parse(text).unwrap();
        assert_eq!(cloud.points(), [[-16.25, -3.25, -0.05], [1.0, 2.0, 3.0]]);
        assert_eq!(cloud.dropped_non_finite(), 1);
        // Version 0.6 had no VIEWPOINT; POINTS may stand alone; HEIGHT defaults to 1; COUNT to 1.
        let old = "VERSION .6\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n";
        assert_eq!(parse(old).unwrap().points(), [[1.0, 2.0, 3.0]]);
        let organised = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n0 0 0\n1 0 0\n0 1 0\n1 1 1\n";
        assert_eq!(parse(organised).unwrap().len(), 4);
    }

    /// A binary record: intensity (U 1), x (F 4), label (I 2), y (F 8), z (F 4),
    /// normal (F 4 x 3), id (U 8).
    fn mixed_record(out: &mut Vec<u8>, p: [f64; 3], i: u8) {
        out.push(i);
        out.extend((p[0] as f32).to_le_bytes());
        out.extend((-(i as i16)).to_le_bytes());
        out.extend(p[1].to_le_bytes());
        out.extend((p[2] as f32).to_le_bytes());
        for v in [0.0f32, 0.6, 0.8] {
            out.extend(v.to_le_bytes());
        }
        out.extend(u64::MAX.to_le_bytes());
    }

    const MIXED: (&str, &str, &str, &str) = (
        "intensity x label y z normal id",
        "1 4 2 8 4 4 8",
        "U F I F F F U",
        "1 1 1 1 1 3 1",
    );

    #[test]
    fn binary_with_mixed_types_and_counts() {
        let points = [[1.5, -2.000000000000001, 3.25], [0.1, 1e300, -7.0]];
        let mut bytes = header(MIXED.0, MIXED.1, MIXED.2, MIXED.3, 2, "binary").into_bytes();
        for (i, p) in points.iter().enumerate() {
            mixed_record(&mut bytes, *p, i as u8);
        }
        let cloud = parse(&bytes).unwrap();
        // y is f64 (exact), x and z are f32 (rounded).
        assert_eq!(
            cloud.points(),
            points.map(|p| [p[0] as f32 as f64, p[1], p[2] as f32 as f64])
        );
        // Integer x, y, z work too.
        let mut ints = header("z y x", "1 2 8", "I U I", "1 1 1", 1, "binary").into_bytes();
        ints.push(-3i8 as u8);
        ints.extend(65535u16.to_le_bytes());
        ints.extend((-(1i64 << 40)).to_le_bytes());
        assert_eq!(
            parse(&ints).unwrap().points(),
            [[-(2f64.powi(40)), 65535.0, -3.0]]
        );
    }

    /// LZF stream of literal runs only (valid, uncompressed).
    fn lzf_literals(data: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        for chunk in data.chunks(32) {
            out.push(chunk.len() as u8 - 1);
            out.extend_from_slice(chunk);
        }
        out
    }

    fn compressed_file(header_text: String, stream: &[u8], unpacked: usize) -> Vec<u8> {
        let mut bytes = header_text.into_bytes();
        bytes.extend((stream.len() as u32).to_le_bytes());
        bytes.extend((unpacked as u32).to_le_bytes());
        bytes.extend_from_slice(stream);
        bytes
    }

    #[test]
    fn the_read_guard_counts_the_unpacked_body() {
        // 100 points of x y z as F 8: 2400 unpacked bytes, and 2400 bytes of points.
        let raw: Vec<u8> = (0..300).flat_map(|i| (i as f64).to_le_bytes()).collect();
        let h = header("x y z", "8 8 8", "F F F", "1 1 1", 100, "binary_compressed");
        let file = compressed_file(h, &lzf_literals(&raw), raw.len());
        let need = (file.len() + 2400 + 2400) as u64;
        let path = Path::new("c.pcd");
        assert_eq!(parse_within(&file, path, need).unwrap().len(), 100);
        assert_eq!(
            parse_within(&file, path, need - 1),
            Err(TerrainError::ReadTooLarge {
                path: path.into(),
                bytes: need as u128,
                limit: need - 1
            })
        );
        // A header declaring huge counts is held to what the body could unpack to (88 times
        // its size): within the default guard that is a parse error naming the mismatch, under
        // a small guard it is refused before anything is decompressed.
        let h = header(
            "x y z",
            "8 8 8",
            "F F F",
            "1 1 1",
            1 << 40,
            "binary_compressed",
        );
        let file = compressed_file(h, &lzf_literals(&raw), raw.len());
        assert!(matches!(
            parse_within(&file, path, super::super::DEFAULT_MAX_READ_BYTES),
            Err(TerrainError::Parse { .. })
        ));
        assert!(matches!(
            parse_within(&file, path, 100_000),
            Err(TerrainError::ReadTooLarge { .. })
        ));
    }

    #[test]
    fn binary_compressed_is_unpacked_field_by_field() {
        // Fields x (F 4), rgb (U 4), y z (F 8): field-major, all x, then all rgb, ...
        let points: [[f64; 3]; 3] = [[1.0, 2.0, 3.0], [-4.5, 5.25, 1e-300], [7.0, 8.0, 9.0]];
        let mut raw = Vec::new();
        for p in &points {
            raw.extend((p[0] as f32).to_le_bytes());
        }
        raw.extend([0xAB; 12]);
        for k in [1, 2] {
            for p in &points {
                raw.extend(p[k].to_le_bytes());
            }
        }
        let h = header(
            "x rgb y z",
            "4 4 8 8",
            "F U F F",
            "1 1 1 1",
            3,
            "binary_compressed",
        );
        let cloud = parse(compressed_file(h.clone(), &lzf_literals(&raw), raw.len())).unwrap();
        assert_eq!(cloud.points(), points);
        // A back reference: 0xAB once as a literal, then "copy 11 bytes from 1 byte back":
        // len - 2 = 9 needs the extended form (7 in the control byte, 2 in the next), distance 1 -> 0.
        let mut stream = lzf_literals(&raw[..13]);
        stream.extend([7 << 5, 2, 0]);
        stream.extend(lzf_literals(&raw[24..]));
        assert_eq!(
            parse(compressed_file(h.clone(), &stream, raw.len()))
                .unwrap()
                .points(),
            points
        );
        // Corrupt back reference, size mismatches, truncated stream.
        let body = h.len();
        let mut bad = lzf_literals(&raw[..2]);
        bad.extend([0b001_00000, 9]);
        assert_parse_error(
            parse(compressed_file(h.clone(), &bad, raw.len())),
            &format!("byte offset {}", body + 8 + 3),
            &["back reference 10 bytes behind", "only 2 bytes"],
        );
        assert_parse_error(
            parse(compressed_file(
                h.clone(),
                &lzf_literals(&raw),
                raw.len() + 1,
            )),
            &format!("byte offset {}", body + 4),
            &["uncompressed size 73", "expected 72"],
        );
        let mut short = compressed_file(h.clone(), &lzf_literals(&raw), raw.len());
        short.truncate(short.len() - 5);
        assert_parse_error(
            parse(&short),
            &format!("byte offset {body}"),
            &["declared", "compressed bytes", "holds only"],
        );
        let mut cut = lzf_literals(&raw);
        cut.truncate(cut.len() - 5);
        assert_parse_error(
            parse(compressed_file(h.clone(), &cut, raw.len())),
            &format!("byte offset {}", body + 8 + 66),
            &["truncated"],
        );
        let mut long = lzf_literals(&raw);
        long.extend(lzf_literals(b"xx"));
        assert_parse_error(
            parse(compressed_file(h.clone(), &long, raw.len())),
            &format!("byte offset {}", body + 8 + 75),
            &["more than the 72 bytes"],
        );
        assert_parse_error(
            parse(h.clone() + "\x05\0"),
            &format!("byte offset {body}"),
            &["expected at least 8"],
        );
        // A huge claimed size from a few bytes is refused before allocating.
        let huge = header(
            "x y z",
            "4 4 4",
            "F F F",
            "1 1 1",
            357_913_941,
            "binary_compressed",
        );
        let at = format!("byte offset {}", huge.len() + 8);
        assert_parse_error(
            parse(compressed_file(huge, b"\x00\x01", 4_294_967_292)),
            &at,
            &["cannot unpack", "88-fold"],
        );
    }

    #[test]
    fn header_errors_name_the_line_and_the_problem() {
        assert_parse_error(parse(""), "line 1", &["empty file", "PCD header"]);
        assert_parse_error(parse(" \n\n"), "line 1", &["empty file"]);
        assert_parse_error(
            parse("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"),
            "line 4",
            &["truncated header", "DATA"],
        );
        assert_parse_error(
            parse("VERSION 0.9\n"),
            "line 1",
            &["unsupported PCD version \"0.9\"", "0.6 or 0.7"],
        );
        assert_parse_error(
            parse("VERSION 0.7\n1.0 2.0 3.0\n"),
            "line 2",
            &["unknown PCD header keyword \"1.0\"", "FIELDS"],
        );
        assert_parse_error(
            parse("FIELDS x y z\nFIELDS x y z\n"),
            "line 2",
            &["duplicate FIELDS", "line 1"],
        );
        let base = |f: &str, s: &str, t: &str, c: &str| header(f, s, t, c, 1, "ascii") + "1 2 3\n";
        assert_parse_error(
            parse(base("x y z", "4 4", "F F F", "1 1 1")),
            "line 4",
            &["SIZE has 2 values", "3 fields"],
        );
        assert_parse_error(
            parse(base("x y z", "4 4 4", "F F F F", "1 1 1")),
            "line 5",
            &["TYPE has 4 values"],
        );
        assert_parse_error(
            parse(base("x y z", "4 4 4", "F F F", "1 1")),
            "line 6",
            &["COUNT has 2 values"],
        );
        assert_parse_error(
            parse(base("x y z", "4 4 3", "F F F", "1 1 1")),
            "line 4",
            &["invalid SIZE \"3\"", "1, 2, 4 or 8"],
        );
        assert_parse_error(
            parse(base("x y z", "4 4 4", "F F D", "1 1 1")),
            "line 5",
            &["unknown TYPE \"D\"", "F (float)"],
        );
        assert_parse_error(
            parse(base("x y z", "4 4 2", "F F F", "1 1 1")),
            "line 5",
            &["\"z\" has TYPE F with SIZE 2", "SIZE 4 or 8"],
        );
        assert_parse_error(
            parse(base("x y z", "4 4 4", "F F F", "1 1 0")),
            "line 6",
            &["invalid COUNT \"0\""],
        );
        assert_parse_error(
            parse(base("x y intensity", "4 4 4", "F F F", "1 1 1")),
            "line 3",
            &["no field \"z\"", "x y intensity", "x, y and z"],
        );
        assert_parse_error(
            parse(base("x y z", "4 4 4", "F F F", "1 1 2")),
            "line 3",
            &["\"z\" has COUNT 2; expected 1"],
        );
        assert_parse_error(
            parse(header("x y z", "4 4 4", "F F F", "1 1 1", 1, "lzma")),
            "line 11",
            &["unknown DATA encoding \"lzma\""],
        );
        let mismatch =
            "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 3\nPOINTS 5\nDATA ascii\n";
        assert_parse_error(
            parse(mismatch),
            "line 6",
            &["POINTS 5 does not match WIDTH x HEIGHT = 2 x 3"],
        );
        assert_parse_error(
            parse("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nDATA ascii\n"),
            "line 4",
            &["no WIDTH line"],
        );
        assert_parse_error(
            parse("FIELDS x y z\nTYPE F F F\nWIDTH 1\nDATA ascii\n"),
            "line 4",
            &["no SIZE line"],
        );
        assert_parse_error(
            parse("WIDTH -1\n"),
            "line 1",
            &["cannot parse \"-1\" as a WIDTH value"],
        );
        assert_parse_error(
            parse("WIDTH 1 2\n"),
            "line 1",
            &["WIDTH has 2 values; expected one width"],
        );
        let overflow = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 18446744073709551615\nHEIGHT 2\nDATA binary\n";
        assert_parse_error(parse(overflow), "line 6", &["overflows"]);
        assert_parse_error(
            parse(b"FIELDS x y \xff\n".as_slice()),
            "line 1",
            &["invalid UTF-8"],
        );
    }

    #[test]
    fn body_errors_name_the_location_and_the_problem() {
        let h = header("x y z rgb", "4 4 4 4", "F F F U", "1 1 1 1", 3, "ascii");
        assert_parse_error(
            parse(h.clone() + "1.0 2.0 3.0 0\n4.0 5.0 6.0 0\n"),
            "line 14",
            &["ends after 2 of the 3 points", "truncated"],
        );
        assert_parse_error(
            parse(h.clone() + "1 2 3 0\n4 5 6\n7.5 8.5 9.5 0\n"),
            "line 13",
            &["found 3 values, expected 4", "x y z rgb"],
        );
        assert_parse_error(
            parse(h.clone() + "1 2 3 0\n4 5 6 0 0\n7 8 9 0\n"),
            "line 13",
            &["found 5 values, expected 4"],
        );
        assert_parse_error(
            parse(h.clone() + "1 2 3 0\n4 5,0 6 0\n7 8 9 0\n"),
            "line 13",
            &["cannot parse \"5,0\" as a number for field y"],
        );
        assert_parse_error(
            parse(h.clone() + "1 2 3 0\n4 5 6 0\n7 8 9 0\n1 1 1 1\n"),
            "line 15",
            &["more data lines than the 3 points"],
        );
        // A body that cannot hold the declared points fails before reading it.
        let huge = header(
            "x y z",
            "4 4 4",
            "F F F",
            "1 1 1",
            1_000_000_000_000,
            "ascii",
        ) + "1 2 3\n";
        assert_parse_error(
            parse(huge),
            "line 12",
            &["declared 1000000000000 points but the body holds only 6 bytes"],
        );
        // Binary: shorter and longer than declared.
        let h = header("x y z", "4 4 4", "F F F", "1 1 1", 2, "binary");
        let body = h.len();
        let mut bytes = h.into_bytes();
        bytes.extend([0; 23]);
        assert_parse_error(
            parse(&bytes),
            &format!("byte offset {body}"),
            &[
                "declared 2 points but the body holds only 23 bytes",
                "x y z takes 12 bytes",
            ],
        );
        bytes.extend([0; 3]);
        assert_parse_error(
            parse(&bytes),
            &format!("byte offset {}", body + 24),
            &["2 bytes after the 2 points"],
        );
        let huge = header(
            "x y z",
            "4 4 4",
            "F F F",
            "1 1 1",
            1_000_000_000_000,
            "binary",
        );
        let at = format!("byte offset {}", huge.len());
        assert_parse_error(
            parse(huge + "abc"),
            &at,
            &["declared 1000000000000 points but the body holds only 3 bytes"],
        );
        let mut nan = header("x y z", "4 4 4", "F F F", "1 1 1", 2, "binary").into_bytes();
        for v in [f32::NAN, 0.0, 0.0, 1.0, 2.0, 3.0] {
            nan.extend(v.to_le_bytes());
        }
        let cloud = parse(&nan).unwrap();
        assert_eq!(
            (cloud.points(), cloud.dropped_non_finite()),
            (&[[1.0, 2.0, 3.0]][..], 1)
        );
    }
}
