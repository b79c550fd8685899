//! PLY (Stanford polygon format): `format ascii 1.0`, `binary_little_endian 1.0` and
//! `binary_big_endian 1.0`.
//!
//! The points are the `vertex` element's properties x, y and z, of any scalar type. Other
//! vertex properties, and other elements before or after the vertices (faces with list
//! properties, edges, ...), are read past; in ASCII each element instance is one line.

use std::io::Write;
use std::path::Path;

use super::{
    Line, Lines, Scalar, at_byte, at_line, is_blank, parse_f64, quote, tokens, write_atomically,
};
use crate::{PointCloud, TerrainError};

/// How [`write_ply`] stores the points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyEncoding {
    /// `format ascii 1.0`: one line of text per vertex.
    Ascii,
    /// `format binary_little_endian 1.0` (the usual binary choice).
    #[default]
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

#[derive(Debug, Clone)]
enum Property {
    Scalar {
        name: String,
        scalar: Scalar,
    },
    List {
        name: String,
        count: Scalar,
        item: Scalar,
    },
}

impl Property {
    fn name(&self) -> &str {
        match self {
            Property::Scalar { name, .. } | Property::List { name, .. } => name,
        }
    }
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

impl Element {
    fn property_list(&self) -> String {
        self.properties
            .iter()
            .map(Property::name)
            .collect::<Vec<_>>()
            .join(" ")
    }
}

#[derive(Debug)]
struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    /// Index of the vertex element.
    vertex: usize,
    /// Index of x, y and z among the vertex properties.
    xyz: [usize; 3],
    body: usize,
    body_line: usize,
}

const TYPE_NAMES: &str = "char, uchar, short, ushort, int, uint, float, double (or int8, uint8, int16, uint16, int32, \
                          uint32, float32, float64)";

fn scalar_named(name: &str) -> Option<Scalar> {
    Some(match name {
        "char" | "int8" => Scalar::I8,
        "uchar" | "uint8" => Scalar::U8,
        "short" | "int16" => Scalar::I16,
        "ushort" | "uint16" => Scalar::U16,
        "int" | "int32" => Scalar::I32,
        "uint" | "uint32" => Scalar::U32,
        "float" | "float32" => Scalar::F32,
        "double" | "float64" => Scalar::F64,
        _ => return None,
    })
}

fn scalar_name(scalar: Scalar) -> &'static str {
    match scalar {
        Scalar::I8 => "char",
        Scalar::U8 => "uchar",
        Scalar::I16 => "short",
        Scalar::U16 => "ushort",
        Scalar::I32 => "int",
        Scalar::U32 => "uint",
        Scalar::F32 => "float",
        Scalar::F64 => "double",
        Scalar::I64 | Scalar::U64 => "(64-bit integer)",
    }
}

/// Reads a PLY file.
pub fn read_ply(path: impl AsRef<Path>) -> Result<PointCloud, TerrainError> {
    let path = path.as_ref();
    let max_bytes = super::DEFAULT_MAX_READ_BYTES;
    parse_within(&super::read_bytes(path, max_bytes)?, path, max_bytes)
}

/// Parses PLY bytes; `path` is only used in error messages.
pub fn parse_ply(bytes: &[u8], path: &Path) -> Result<PointCloud, TerrainError> {
    parse_within(bytes, path, super::DEFAULT_MAX_READ_BYTES)
}

/// [`parse_ply`] under a memory guard of `max_bytes` (see [`super::read_point_cloud_with_limit`]).
pub(super) fn parse_within(
    bytes: &[u8],
    path: &Path,
    max_bytes: u64,
) -> Result<PointCloud, TerrainError> {
    let header = parse_header(bytes, path)?;
    // The points the body can hold at most: one a line in text, one per vertex record in
    // binary (a header claiming more is refused by the parser, naming the shortfall).
    let body = &bytes[header.body.min(bytes.len())..];
    let vertices = &header.elements[header.vertex];
    let points = if header.encoding == PlyEncoding::Ascii {
        vertices.count.min(super::line_count(body))
    } else {
        let record: usize = vertices
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar { scalar, .. } => scalar.size(),
                Property::List { count, .. } => count.size(),
            })
            .sum();
        vertices.count.min(body.len() / record.max(1))
    };
    super::check_read_memory(path, bytes.len(), 0, points, max_bytes)?;
    match header.encoding {
        PlyEncoding::Ascii => parse_ascii(&header, bytes, path),
        PlyEncoding::BinaryLittleEndian => parse_binary(&header, bytes, false, path),
        PlyEncoding::BinaryBigEndian => parse_binary(&header, bytes, true, path),
    }
}

fn parse_err(path: &Path, line: &Line<'_>, message: impl Into<String>) -> TerrainError {
    TerrainError::parse(path, at_line(line.number), message)
}

/// One line of the header, split into words.
struct HeaderLine<'a> {
    line: Line<'a>,
    text: &'a str,
    words: Vec<&'a str>,
}

impl<'a> HeaderLine<'a> {
    fn of(line: Line<'a>, path: &Path) -> Result<Self, TerrainError> {
        let Ok(text) = std::str::from_utf8(line.text) else {
            return Err(parse_err(
                path,
                &line,
                "header line is not text (invalid UTF-8); expected a PLY header line",
            ));
        };
        Ok(HeaderLine {
            line,
            text,
            words: text.split_ascii_whitespace().collect(),
        })
    }

    fn err(&self, path: &Path, message: impl Into<String>) -> TerrainError {
        parse_err(path, &self.line, message)
    }

    /// The line does not have the shape its keyword needs.
    fn malformed(&self, path: &Path, expected: &str) -> TerrainError {
        self.err(
            path,
            format!(
                "malformed header line {}; expected {expected}",
                quote(self.text.trim().as_bytes())
            ),
        )
    }

    /// The scalar type called `name` on this line.
    fn scalar(&self, path: &Path, name: &str) -> Result<Scalar, TerrainError> {
        scalar_named(name).ok_or_else(|| {
            self.err(
                path,
                format!(
                    "unknown property type {}; expected one of {TYPE_NAMES}",
                    quote(name.as_bytes())
                ),
            )
        })
    }
}

/// The first line: `ply`.
fn magic(lines: &mut Lines<'_>, path: &Path) -> Result<(), TerrainError> {
    match lines.next() {
        Some(first) if first.text.trim_ascii() != b"ply" => Err(parse_err(
            path,
            &first,
            format!(
                "expected the PLY magic line \"ply\", found {}",
                quote(first.text.trim_ascii())
            ),
        )),
        _ => Ok(()),
    }
}

/// `format ENCODING 1.0`, the first of the header (`duplicate` when one came before).
fn format(hl: &HeaderLine<'_>, duplicate: bool, path: &Path) -> Result<PlyEncoding, TerrainError> {
    let ["format", format, version] = hl.words.as_slice() else {
        return Err(hl.malformed(
            path,
            "format ascii|binary_little_endian|binary_big_endian 1.0",
        ));
    };
    if duplicate {
        return Err(hl.err(path, "duplicate format line"));
    }
    let encoding = match *format {
        "ascii" => PlyEncoding::Ascii,
        "binary_little_endian" => PlyEncoding::BinaryLittleEndian,
        "binary_big_endian" => PlyEncoding::BinaryBigEndian,
        other => {
            return Err(hl.err(
                path,
                format!(
                    "unknown PLY format {}; expected ascii, binary_little_endian or binary_big_endian",
                    quote(other.as_bytes())
                ),
            ));
        }
    };
    if !matches!(*version, "1.0" | "1") {
        return Err(hl.err(
            path,
            format!("unsupported PLY version {version:?}; expected 1.0"),
        ));
    }
    Ok(encoding)
}

/// `element NAME COUNT`: a new element, its properties to follow.
fn element(hl: &HeaderLine<'_>, path: &Path) -> Result<Element, TerrainError> {
    let ["element", name, count] = hl.words.as_slice() else {
        return Err(hl.malformed(path, "element NAME COUNT"));
    };
    let count = count
        .parse::<u64>()
        .ok()
        .and_then(|c| usize::try_from(c).ok())
        .ok_or_else(|| {
            hl.err(
                path,
                format!(
                    "cannot parse {count:?} as the count of element {name}; expected a whole number >= 0"
                ),
            )
        })?;
    Ok(Element {
        name: name.to_string(),
        count,
        properties: Vec::new(),
    })
}

/// `property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME`, of the last element.
fn property(hl: &HeaderLine<'_>, path: &Path) -> Result<Property, TerrainError> {
    match &hl.words[1..] {
        ["list", count, item, name] => {
            let count = hl.scalar(path, count)?;
            if !count.is_integer() {
                return Err(hl.err(
                    path,
                    format!(
                        "list {name} has length type {}; expected an integer type",
                        scalar_name(count)
                    ),
                ));
            }
            Ok(Property::List {
                name: name.to_string(),
                count,
                item: hl.scalar(path, item)?,
            })
        }
        ["list", ..] => Err(hl.malformed(path, "property list COUNT_TYPE ITEM_TYPE NAME")),
        [ty, name] => Ok(Property::Scalar {
            name: name.to_string(),
            scalar: hl.scalar(path, ty)?,
        }),
        _ => Err(hl.malformed(
            path,
            "property TYPE NAME or property list COUNT_TYPE ITEM_TYPE NAME",
        )),
    }
}

/// What the header's keyword lines declare, before they are checked together.
struct Declared<'a> {
    /// The format line's encoding, if there was one.
    encoding: Option<PlyEncoding>,
    /// The elements with their element lines.
    elements: Vec<(Line<'a>, Element)>,
    /// The `end_header` line.
    end: Line<'a>,
}

/// Reads the header's lines after `ply` up to `end_header`, each keyword by its own function.
fn read_keywords<'a>(lines: &mut Lines<'a>, path: &Path) -> Result<Declared<'a>, TerrainError> {
    let mut encoding: Option<PlyEncoding> = None;
    let mut elements: Vec<(Line<'a>, Element)> = Vec::new();
    loop {
        let Some(line) = lines.next() else {
            return Err(TerrainError::parse(
                path,
                at_line(lines.next_number()),
                "the file ends inside the header (truncated header); expected an end_header line",
            ));
        };
        let hl = HeaderLine::of(line, path)?;
        match hl.words.as_slice() {
            [] | ["comment" | "obj_info", ..] => {}
            ["format", ..] => encoding = Some(format(&hl, encoding.is_some(), path)?),
            ["element", ..] => elements.push((line, element(&hl, path)?)),
            ["property", ..] => {
                let Some((_, last)) = elements.last_mut() else {
                    return Err(hl.err(
                        path,
                        "property line before any element line; expected element NAME COUNT first",
                    ));
                };
                last.properties.push(property(&hl, path)?);
            }
            ["end_header"] => {
                return Ok(Declared {
                    encoding,
                    elements,
                    end: line,
                });
            }
            [keyword, ..] => {
                return Err(hl.err(
                    path,
                    format!(
                        "unknown PLY header keyword {}; expected format, element, property, comment, obj_info or end_header",
                        quote(keyword.as_bytes())
                    ),
                ));
            }
        }
    }
}

/// Index of the `vertex` element.
fn vertex_element(
    elements: &[(Line<'_>, Element)],
    end: &Line<'_>,
    path: &Path,
) -> Result<usize, TerrainError> {
    elements
        .iter()
        .position(|(_, e)| e.name == "vertex")
        .ok_or_else(|| {
            let names: Vec<&str> = elements.iter().map(|(_, e)| e.name.as_str()).collect();
            parse_err(
                path,
                end,
                format!(
                    "no element vertex (elements: {}); expected a vertex element with properties x, y and z",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(" ")
                    }
                ),
            )
        })
}

/// Indices of the scalar properties x, y and z of the vertex element.
fn xyz_properties(
    element: &Element,
    vertex_line: &Line<'_>,
    path: &Path,
) -> Result<[usize; 3], TerrainError> {
    let mut xyz = [0; 3];
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        match element.properties.iter().position(|p| p.name() == axis) {
            Some(i) if matches!(element.properties[i], Property::Scalar { .. }) => xyz[k] = i,
            Some(_) => {
                return Err(parse_err(
                    path,
                    vertex_line,
                    format!("vertex property {axis} is a list; expected a scalar"),
                ));
            }
            None => {
                return Err(parse_err(
                    path,
                    vertex_line,
                    format!(
                        "element vertex has no property {axis} (properties: {}); expected properties x, y and z",
                        element.property_list()
                    ),
                ));
            }
        }
    }
    Ok(xyz)
}

fn parse_header(bytes: &[u8], path: &Path) -> Result<Header, TerrainError> {
    if is_blank(bytes) {
        return Err(TerrainError::parse(
            path,
            at_line(1),
            "empty file; expected a PLY header starting with \"ply\"",
        ));
    }
    let mut lines = Lines::new(bytes, 0, 1);
    magic(&mut lines, path)?;
    let Declared {
        encoding,
        elements,
        end,
    } = read_keywords(&mut lines, path)?;
    let Some(encoding) = encoding else {
        return Err(parse_err(
            path,
            &end,
            "the header has no format line; expected format ascii|binary_little_endian|binary_big_endian 1.0",
        ));
    };
    let vertex = vertex_element(&elements, &end, path)?;
    let (vertex_line, element) = &elements[vertex];
    let xyz = xyz_properties(element, vertex_line, path)?;
    Ok(Header {
        encoding,
        elements: elements.into_iter().map(|(_, e)| e).collect(),
        vertex,
        xyz,
        body: end.end,
        body_line: end.number + 1,
    })
}

fn parse_ascii(header: &Header, bytes: &[u8], path: &Path) -> Result<PointCloud, TerrainError> {
    let vertices = &header.elements[header.vertex];
    let held = bytes.len().saturating_sub(header.body);
    // Each value takes at least one character and one separator.
    let per_vertex = 2 * vertices.properties.len();
    if vertices.count > 0 && vertices.count.saturating_mul(per_vertex) > held + 1 {
        return Err(TerrainError::parse(
            path,
            at_line(header.body_line),
            format!(
                "declared {} vertices but the body holds only {held} bytes; a vertex of {} values needs at least {per_vertex} bytes",
                vertices.count,
                vertices.properties.len()
            ),
        ));
    }
    let mut cloud = PointCloud::default();
    let mut lines = Lines::new(bytes, header.body, header.body_line)
        .filter(|l| !is_blank(l.text))
        .peekable();
    let mut next_number = header.body_line;
    for (e, element) in header.elements.iter().enumerate() {
        if element.properties.is_empty() {
            continue;
        }
        let is_vertex = e == header.vertex;
        for instance in 0..element.count {
            let Some(line) = lines.next() else {
                return Err(TerrainError::parse(
                    path,
                    at_line(next_number),
                    format!(
                        "the file ends after {instance} of the {} {} elements declared (truncated body)",
                        element.count, element.name
                    ),
                ));
            };
            next_number = line.number + 1;
            let found = || tokens(line.text).count();
            let mut values = tokens(line.text);
            let mut used = 0;
            let mut p = [0.0; 3];
            for (i, property) in element.properties.iter().enumerate() {
                let mut next = || {
                    used += 1;
                    values.next().ok_or_else(|| {
                        parse_err(
                            path,
                            &line,
                            format!(
                                "found {} values, too few for element {} (ran out at property {}; properties: {})",
                                found(),
                                element.name,
                                property.name(),
                                element.property_list()
                            ),
                        )
                    })
                };
                match property {
                    Property::Scalar { .. } => {
                        let token = next()?;
                        if let Some(k) = header.xyz.iter().position(|&j| is_vertex && j == i) {
                            p[k] = parse_f64(token).ok_or_else(|| {
                                parse_err(
                                    path,
                                    &line,
                                    format!(
                                        "cannot parse {} as a number for vertex property {}",
                                        quote(token),
                                        property.name()
                                    ),
                                )
                            })?;
                        }
                    }
                    Property::List { name, .. } => {
                        let token = next()?;
                        let Some(n) = std::str::from_utf8(token)
                            .ok()
                            .and_then(|t| t.parse::<usize>().ok())
                        else {
                            return Err(parse_err(
                                path,
                                &line,
                                format!(
                                    "cannot parse {} as the length of list {name}; expected a whole number >= 0",
                                    quote(token)
                                ),
                            ));
                        };
                        for _ in 0..n {
                            next()?;
                        }
                    }
                }
            }
            if values.next().is_some() {
                return Err(parse_err(
                    path,
                    &line,
                    format!(
                        "found {} values, expected {used} for element {} (properties: {})",
                        found(),
                        element.name,
                        element.property_list()
                    ),
                ));
            }
            if is_vertex {
                cloud.push(p);
            }
        }
    }
    if let Some(line) = lines.next() {
        return Err(parse_err(
            path,
            &line,
            "more lines than the elements declared; expected the file to end",
        ));
    }
    Ok(cloud)
}

fn parse_binary(
    header: &Header,
    bytes: &[u8],
    big_endian: bool,
    path: &Path,
) -> Result<PointCloud, TerrainError> {
    let mut cloud = PointCloud::default();
    let mut pos = header.body;
    for (e, element) in header.elements.iter().enumerate() {
        let is_vertex = e == header.vertex;
        let sizes: Option<Vec<usize>> = element
            .properties
            .iter()
            .map(|p| match p {
                Property::Scalar { scalar, .. } => Some(scalar.size()),
                Property::List { .. } => None,
            })
            .collect();
        let held = bytes.len() - pos;
        if let Some(sizes) = sizes {
            // Fixed-size records: check the whole element at once.
            let record: usize = sizes.iter().sum();
            let need = element.count.checked_mul(record);
            if need.is_none_or(|need| need > held) {
                return Err(TerrainError::parse(
                    path,
                    at_byte(pos),
                    format!(
                        "declared {} {} elements but the body holds only {held} bytes from here; each takes {record} \
                         bytes (binary data shorter than declared)",
                        element.count, element.name
                    ),
                ));
            }
            if is_vertex {
                let offsets = header.xyz.map(|i| sizes[..i].iter().sum::<usize>());
                let scalars = header.xyz.map(|i| match &element.properties[i] {
                    Property::Scalar { scalar, .. } => *scalar,
                    Property::List { .. } => Scalar::F64, // excluded by the header check
                });
                let body = &bytes[pos..];
                super::push_all(&mut cloud, element.count, |i, k| {
                    body.get(i * record + offsets[k]..)
                        .and_then(|b| scalars[k].read(b, big_endian))
                        .unwrap_or(f64::NAN)
                });
            }
            pos += element.count * record;
            continue;
        }
        // Records with lists: walk each instance (each takes at least one byte, so the loop
        // ends at the end of the data whatever the declared count).
        for instance in 0..element.count {
            let mut p = [0.0; 3];
            for (i, property) in element.properties.iter().enumerate() {
                let truncated = |pos: usize, need: usize| {
                    TerrainError::parse(
                        path,
                        at_byte(pos),
                        format!(
                            "the file ends inside {} element {instance} of {} (property {}: {need} bytes needed, {} left); \
                             binary data shorter than declared",
                            element.name,
                            element.count,
                            property.name(),
                            bytes.len() - pos
                        ),
                    )
                };
                match property {
                    Property::Scalar { scalar, .. } => {
                        let v = bytes
                            .get(pos..)
                            .and_then(|b| scalar.read(b, big_endian))
                            .ok_or_else(|| truncated(pos, scalar.size()))?;
                        if let Some(k) = header.xyz.iter().position(|&j| is_vertex && j == i) {
                            p[k] = v;
                        }
                        pos += scalar.size();
                    }
                    Property::List { name, count, item } => {
                        let n = bytes
                            .get(pos..)
                            .and_then(|b| count.read(b, big_endian))
                            .ok_or_else(|| truncated(pos, count.size()))?;
                        if n < 0.0 {
                            return Err(TerrainError::parse(
                                path,
                                at_byte(pos),
                                format!(
                                    "list {name} of {} element {instance} has length {n}; expected a length >= 0",
                                    element.name
                                ),
                            ));
                        }
                        pos += count.size();
                        let need = (n as usize).saturating_mul(item.size());
                        if need > bytes.len() - pos {
                            return Err(truncated(pos, need));
                        }
                        pos += need;
                    }
                }
            }
            if is_vertex {
                cloud.push(p);
            }
        }
    }
    if pos < bytes.len() {
        return Err(TerrainError::parse(
            path,
            at_byte(pos),
            format!(
                "{} bytes after the last element declared; expected the file to end here",
                bytes.len() - pos
            ),
        ));
    }
    Ok(cloud)
}

/// Writes a PLY file with one `vertex` element of `double` x, y, z (f64, stored exactly).
/// The file is written to a temporary name and renamed at the end.
pub fn write_ply(
    path: impl AsRef<Path>,
    cloud: &PointCloud,
    encoding: PlyEncoding,
) -> Result<(), TerrainError> {
    write_atomically(path.as_ref(), |out| write_ply_to(out, cloud, encoding))
}

/// Writes the PLY bytes of [`write_ply`] to any writer.
pub fn write_ply_to(
    mut out: impl Write,
    cloud: &PointCloud,
    encoding: PlyEncoding,
) -> std::io::Result<()> {
    let format = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    write!(
        out,
        "ply\nformat {format} 1.0\ncomment written by roughplan-terrain\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\nend_header\n",
        cloud.len()
    )?;
    for p in cloud.points() {
        match encoding {
            PlyEncoding::Ascii => super::write_xyz_line(&mut out, p, b' ')?,
            PlyEncoding::BinaryLittleEndian => {
                p.iter().try_for_each(|v| out.write_all(&v.to_le_bytes()))?
            }
            PlyEncoding::BinaryBigEndian => {
                p.iter().try_for_each(|v| out.write_all(&v.to_be_bytes()))?
            }
        }
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    const ENCODINGS: [PlyEncoding; 3] = [
        PlyEncoding::Ascii,
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ];

    fn parse(bytes: impl AsRef<[u8]>) -> Result<PointCloud, TerrainError> {
        parse_ply(bytes.as_ref(), Path::new("t.ply"))
    }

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
                assert_eq!(path, Path::new("t.ply"));
                assert_eq!(l, location, "{message}");
                for w in words {
                    assert!(message.contains(w), "{message:?} lacks {w:?}");
                }
            }
            other => panic!("expected a parse error at {location}, got {other:?}"),
        }
    }

    /// Encodes one element instance: `(type, value)` pairs (a list is its length then items).
    fn instance(out: &mut Vec<u8>, values: &[(Scalar, f64)], encoding: PlyEncoding) {
        let big = encoding == PlyEncoding::BinaryBigEndian;
        for (i, &(s, v)) in values.iter().enumerate() {
            macro_rules! put {
                ($t:ty) => {
                    out.extend(if big {
                        (v as $t).to_be_bytes()
                    } else {
                        (v as $t).to_le_bytes()
                    })
                };
            }
            match (encoding, s) {
                (PlyEncoding::Ascii, _) => {
                    out.extend(format!("{}{v}", if i > 0 { " " } else { "" }).bytes());
                }
                (_, Scalar::I8) => put!(i8),
                (_, Scalar::U8) => put!(u8),
                (_, Scalar::I16) => put!(i16),
                (_, Scalar::U16) => put!(u16),
                (_, Scalar::I32) => put!(i32),
                (_, Scalar::U32) => put!(u32),
                (_, Scalar::F32) => put!(f32),
                (_, Scalar::F64) => put!(f64),
                (_, Scalar::I64 | Scalar::U64) => unreachable!(),
            }
        }
        if encoding == PlyEncoding::Ascii {
            out.push(b'\n');
        }
    }

    fn format_line(encoding: PlyEncoding) -> &'static str {
        match encoding {
            PlyEncoding::Ascii => "format ascii 1.0\n",
            PlyEncoding::BinaryLittleEndian => "format binary_little_endian 1.0\n",
            PlyEncoding::BinaryBigEndian => "format binary_big_endian 1.0\n",
        }
    }

    const VERTEX: &str = "element vertex 3\nproperty float32 x\nproperty uchar red\nproperty double y\nproperty int16 z\n\
                          property list uint8 int32 extra\n";
    const FACE: &str =
        "element face 2\nproperty list uchar int vertex_indices\nproperty ushort flags\n";
    const EDGE: &str = "element edge 1\nproperty int vertex1\nproperty int vertex2\n";

    fn vertices(out: &mut Vec<u8>, encoding: PlyEncoding) {
        use Scalar::*;
        instance(
            out,
            &[(F32, 1.5), (U8, 255.0), (F64, 0.1), (I16, -7.0), (U8, 0.0)],
            encoding,
        );
        instance(
            out,
            &[
                (F32, -2.25),
                (U8, 0.0),
                (F64, 1e300),
                (I16, 300.0),
                (U8, 2.0),
                (I32, 9.0),
                (I32, 8.0),
            ],
            encoding,
        );
        instance(
            out,
            &[
                (F32, 0.0),
                (U8, 1.0),
                (F64, -3.0),
                (I16, 0.0),
                (U8, 1.0),
                (I32, -1.0),
            ],
            encoding,
        );
    }

    fn faces(out: &mut Vec<u8>, encoding: PlyEncoding) {
        use Scalar::*;
        instance(
            out,
            &[(U8, 3.0), (I32, 0.0), (I32, 1.0), (I32, 2.0), (U16, 1.0)],
            encoding,
        );
        instance(
            out,
            &[
                (U8, 4.0),
                (I32, 2.0),
                (I32, 1.0),
                (I32, 0.0),
                (I32, 1.0),
                (U16, 65535.0),
            ],
            encoding,
        );
    }

    const EXPECTED: [[f64; 3]; 3] = [[1.5, 0.1, -7.0], [-2.25, 1e300, 300.0], [0.0, -3.0, 0.0]];

    #[test]
    fn round_trips_every_encoding_exactly() {
        for (seed, n) in [(1, 0), (2, 1), (3, 500)] {
            let cloud = random_cloud(seed, n);
            for encoding in ENCODINGS {
                let mut bytes = Vec::new();
                write_ply_to(&mut bytes, &cloud, encoding).unwrap();
                assert_bit_equal(&parse(&bytes).unwrap(), &cloud);
            }
        }
        let dir = temp_folder("ply-roundtrip");
        let cloud = random_cloud(4, 100);
        for encoding in ENCODINGS {
            let path = dir.join("c.ply");
            write_ply(&path, &cloud, encoding).unwrap();
            assert_bit_equal(&read_ply(&path).unwrap(), &cloud);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn faces_and_edges_before_or_after_the_vertices_are_skipped() {
        for encoding in ENCODINGS {
            // Faces and an edge after the vertices.
            let mut after = format!(
                "ply\n{}comment c\n{VERTEX}{FACE}{EDGE}end_header\n",
                format_line(encoding)
            )
            .into_bytes();
            vertices(&mut after, encoding);
            faces(&mut after, encoding);
            instance(
                &mut after,
                &[(Scalar::I32, 0.0), (Scalar::I32, 1.0)],
                encoding,
            );
            assert_eq!(parse(&after).unwrap().points(), EXPECTED, "{encoding:?}");
            // Before, with an empty element and one with no properties in between.
            let mut before = format!(
                "ply\r\n{}{FACE}element empty 0\nproperty float q\nelement nothing 5\n{VERTEX}obj_info o\nend_header\n",
                format_line(encoding)
            )
            .into_bytes();
            faces(&mut before, encoding);
            vertices(&mut before, encoding);
            assert_eq!(parse(&before).unwrap().points(), EXPECTED, "{encoding:?}");
            // Truncating the binary file anywhere in the last element is an error, not a panic.
            if encoding != PlyEncoding::Ascii {
                for cut in 1..8 {
                    let err = parse(&after[..after.len() - cut]).unwrap_err();
                    assert!(err.to_string().contains("shorter than declared"), "{err}");
                }
            }
        }
    }

    #[test]
    fn x_y_z_of_any_type_and_alias() {
        for (names, values) in [
            (["char", "uchar", "short"], [-5.0, 200.0, -30000.0]),
            (["int8", "uint8", "int16"], [-5.0, 200.0, -30000.0]),
            (["ushort", "int", "uint"], [65535.0, -2e9, 4e9]),
            (["uint16", "int32", "uint32"], [65535.0, -2e9, 4e9]),
            (["float", "double", "float32"], [0.5, 0.1, -1.25]),
        ] {
            for encoding in ENCODINGS {
                let scalars = names.map(|n| scalar_named(n).unwrap());
                let mut bytes = format!(
                    "ply\n{}element vertex 1\nproperty {} z\nproperty {} x\nproperty {} y\nend_header\n",
                    format_line(encoding),
                    names[2],
                    names[0],
                    names[1]
                )
                .into_bytes();
                instance(
                    &mut bytes,
                    &[
                        (scalars[2], values[2]),
                        (scalars[0], values[0]),
                        (scalars[1], values[1]),
                    ],
                    encoding,
                );
                assert_eq!(
                    parse(&bytes).unwrap().points(),
                    [values],
                    "{names:?} {encoding:?}"
                );
            }
        }
    }

    #[test]
    fn header_errors() {
        assert_parse_error(parse(""), "line 1", &["empty file"]);
        assert_parse_error(
            parse("PLY\nformat ascii 1.0\n"),
            "line 1",
            &["magic line \"ply\"", "found \"PLY\""],
        );
        assert_parse_error(
            parse("ply\nformat ascii 1.0\nelement vertex 3\n"),
            "line 4",
            &["truncated header", "end_header"],
        );
        assert_parse_error(
            parse("ply\nformat binary 1.0\n"),
            "line 2",
            &["unknown PLY format \"binary\""],
        );
        assert_parse_error(
            parse("ply\nformat ascii 2.0\n"),
            "line 2",
            &["unsupported PLY version \"2.0\""],
        );
        assert_parse_error(
            parse("ply\nformat ascii\n"),
            "line 2",
            &["malformed header line \"format ascii\""],
        );
        assert_parse_error(
            parse("ply\nformat ascii 1.0\nproperty float x\n"),
            "line 3",
            &["before any element"],
        );
        assert_parse_error(
            parse("ply\nformat ascii 1.0\nelement vertex -1\n"),
            "line 3",
            &["cannot parse \"-1\" as the count of element vertex"],
        );
        assert_parse_error(
            parse("ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\n"),
            "line 4",
            &["unknown property type \"float16\"", "uchar"],
        );
        assert_parse_error(
            parse("ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\n"),
            "line 4",
            &["length type float; expected an integer type"],
        );
        assert_parse_error(
            parse("ply\nformat ascii 1.0\nelemnt vertex 1\n"),
            "line 3",
            &["unknown PLY header keyword \"elemnt\""],
        );
        assert_parse_error(
            parse("ply\nelement vertex 0\nend_header\n"),
            "line 3",
            &["no format line"],
        );
        assert_parse_error(
            parse(
                "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
            ),
            "line 5",
            &["no element vertex (elements: face)", "x, y and z"],
        );
        let no_z = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float w\nend_header\n1 2 3\n";
        assert_parse_error(
            parse(no_z),
            "line 3",
            &["no property z (properties: x y w)", "x, y and z"],
        );
        let list = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty list uchar float z\nend_header\n";
        assert_parse_error(parse(list), "line 3", &["vertex property z is a list"]);
    }

    const ASCII: &str = "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\n\
                         element face 1\nproperty list uchar int vertex_indices\nend_header\n";

    #[test]
    fn ascii_body_errors() {
        assert_eq!(
            parse(format!("{ASCII}1 2 3\n\n4 5 6\n3 0 1 1\n"))
                .unwrap()
                .len(),
            2
        );
        assert_parse_error(
            parse(format!("{ASCII}1 2 3\n4 5\n3 0 1 1\n")),
            "line 11",
            &["found 2 values, too few for element vertex", "property z"],
        );
        assert_parse_error(
            parse(format!("{ASCII}1 2 3\n4 5 6 7\n3 0 1 1\n")),
            "line 11",
            &["found 4 values, expected 3 for element vertex"],
        );
        assert_parse_error(
            parse(format!("{ASCII}1 2 3\n4 5 6\n3 0 1\n")),
            "line 12",
            &["found 3 values, too few for element face"],
        );
        assert_parse_error(
            parse(format!("{ASCII}1 2 3\n4 5 6\nthree 0 1 2\n")),
            "line 12",
            &["cannot parse \"three\" as the length of list vertex_indices"],
        );
        assert_parse_error(
            parse(format!("{ASCII}1 2 3\n4 y 6\n3 0 1 2\n")),
            "line 11",
            &["cannot parse \"y\" as a number for vertex property y"],
        );
        assert_parse_error(
            parse(format!("{ASCII}1 2 3\n4 5 6\n")),
            "line 12",
            &["ends after 0 of the 1 face elements", "truncated"],
        );
        assert_parse_error(
            parse(format!("{ASCII}1.000 2.000 3.000\n")),
            "line 11",
            &["ends after 1 of the 2 vertex elements"],
        );
        assert_parse_error(
            parse(format!("{ASCII}1 2 3\n4 5 6\n3 0 1 1\n1\n")),
            "line 13",
            &["more lines than the elements declared"],
        );
        let huge = ASCII.replace("vertex 2", "vertex 1000000000000") + "1 2 3\n";
        assert_parse_error(
            parse(huge),
            "line 10",
            &["declared 1000000000000 vertices but the body holds only 6 bytes"],
        );
        // NaN vertices are dropped and counted.
        let cloud = parse(format!("{ASCII}nan 2 3\n4 5 6\n0\n")).unwrap();
        assert_eq!(
            (cloud.points(), cloud.dropped_non_finite()),
            (&[[4.0, 5.0, 6.0]][..], 1)
        );
    }

    #[test]
    fn binary_body_errors() {
        let head = ASCII.replace("ascii", "binary_little_endian");
        let body = head.len();
        let mut bytes = head.clone().into_bytes();
        bytes.extend([0; 47]);
        assert_parse_error(
            parse(&bytes),
            &format!("byte offset {body}"),
            &[
                "declared 2 vertex elements but the body holds only 47 bytes",
                "each takes 24 bytes",
            ],
        );
        bytes.extend([0; 1]); // 2 vertices; now the face's list length is missing
        assert_parse_error(
            parse(&bytes),
            &format!("byte offset {}", body + 48),
            &["ends inside face element 0 of 1", "vertex_indices"],
        );
        bytes.extend([2, 0, 0, 0, 0, 1, 0, 0]); // length 2, then only 7 of 8 bytes
        bytes.pop();
        assert_parse_error(
            parse(&bytes),
            &format!("byte offset {}", body + 49),
            &["8 bytes needed, 6 left"],
        );
        bytes.extend([0, 9, 9]);
        assert_parse_error(
            parse(&bytes),
            &format!("byte offset {}", body + 57),
            &["1 bytes after the last element"],
        );
        let signed = head.replace("list uchar", "list char");
        let mut negative = signed.clone().into_bytes();
        negative.extend([0; 48]);
        negative.push(0xff);
        assert_parse_error(
            parse(&negative),
            &format!("byte offset {}", signed.len() + 48),
            &["has length -1; expected a length >= 0"],
        );
        let huge = head.replace("vertex 2", "vertex 1000000000000");
        let at = format!("byte offset {}", huge.len());
        assert_parse_error(
            parse(huge + "abc"),
            &at,
            &["declared 1000000000000 vertex elements but the body holds only 3 bytes"],
        );
        // A face count far beyond the data ends at the data's end.
        let many = head.replace("face 1", "face 1000000000000");
        let mut bytes = many.clone().into_bytes();
        bytes.extend([0; 48]);
        bytes.extend([0; 100]);
        assert_parse_error(
            parse(&bytes),
            &format!("byte offset {}", many.len() + 148),
            &["face element 100 of 1000000000000"],
        );
    }
}
