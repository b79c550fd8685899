//! XYZ / CSV text: one point per line, at least three columns of numbers.
//!
//! Columns are separated by whitespace, commas or semicolons (the first data or header line
//! decides: a `;` anywhere means semicolons, else a `,` means commas, else whitespace), and
//! every line must have the same number of columns. `#` starts a comment, to the end of the
//! line. The first non-comment line may be a header of names (no field a number): when it names
//! `x`, `y` and `z` (case-insensitive, quotes and CloudCompare's leading `//` removed) those
//! columns are used; otherwise, and without a header, the first three columns are x, y, z.

use std::io::Write;
use std::path::Path;

use super::{Lines, at_line, is_blank, parse_f64, quote, tokens, trim, write_atomically};
use crate::{PointCloud, TerrainError};

const AXES: [&str; 3] = ["x", "y", "z"];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Separator {
    Whitespace,
    Byte(u8),
}

fn split(text: &[u8], separator: Separator) -> Box<dyn Iterator<Item = &[u8]> + '_> {
    match separator {
        Separator::Whitespace => Box::new(tokens(text)),
        Separator::Byte(b) => Box::new(text.split(move |&c| c == b).map(trim)),
    }
}

/// A header name as compared with x, y, z.
fn column_name(field: &[u8]) -> String {
    let mut name = field.trim_ascii();
    if let [b'"' | b'\'', inner @ .., b'"' | b'\''] = name {
        name = inner.trim_ascii();
    }
    if let Some(rest) = name.strip_prefix(b"//") {
        name = rest.trim_ascii();
    }
    String::from_utf8_lossy(name).to_ascii_lowercase()
}

/// Reads an XYZ / CSV text file.
pub fn read_xyz(path: impl AsRef<Path>) -> Result<PointCloud, TerrainError> {
    let path = path.as_ref();
    let max_bytes = super::DEFAULT_MAX_READ_BYTES;
    parse_within(&super::read_bytes(path, max_bytes)?, path, max_bytes)
}

/// Parses XYZ / CSV text; `path` is only used in error messages.
pub fn parse_xyz(bytes: &[u8], path: &Path) -> Result<PointCloud, TerrainError> {
    parse_within(bytes, path, super::DEFAULT_MAX_READ_BYTES)
}

/// [`parse_xyz`] under a memory guard of `max_bytes` (see [`super::read_point_cloud_with_limit`]).
pub(super) fn parse_within(
    bytes: &[u8],
    path: &Path,
    max_bytes: u64,
) -> Result<PointCloud, TerrainError> {
    // A UTF-8 byte order mark (as some Windows tools write) is not part of the first line.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    super::check_read_memory(path, bytes.len(), 0, super::line_count(bytes), max_bytes)?;
    if is_blank(bytes) {
        return Err(TerrainError::parse(
            path,
            at_line(1),
            "empty file; expected lines of x y z values",
        ));
    }
    let err = |line: usize, message: String| TerrainError::parse(path, at_line(line), message);
    let mut separator = None;
    // Number of columns, and the line that set it.
    let mut columns: Option<(usize, usize)> = None;
    let mut xyz = [0, 1, 2];
    let mut first = true;
    let mut cloud = PointCloud::default();
    let mut lines = Lines::new(bytes, 0, 1);
    for line in lines.by_ref() {
        let text = trim(line.text.split(|&b| b == b'#').next().unwrap_or_default());
        if text.is_empty() {
            continue;
        }
        let separator = *separator.get_or_insert(if text.contains(&b';') {
            Separator::Byte(b';')
        } else if text.contains(&b',') {
            Separator::Byte(b',')
        } else {
            Separator::Whitespace
        });
        // A header: no field is a number, and every name has a letter (so "1,5;2,5" is data).
        let is_name = |f: &[u8]| {
            parse_f64(f).is_none() && (f.is_empty() || f.iter().any(u8::is_ascii_alphabetic))
        };
        if std::mem::take(&mut first) && split(text, separator).all(is_name) {
            let names: Vec<String> = split(text, separator).map(column_name).collect();
            if names.len() < 3 {
                return Err(err(
                    line.number,
                    format!(
                        "header of {} columns ({}); expected at least 3 (x, y, z)",
                        names.len(),
                        names.join(", ")
                    ),
                ));
            }
            if let [Some(x), Some(y), Some(z)] = AXES.map(|a| names.iter().position(|n| n == a)) {
                xyz = [x, y, z];
            }
            columns = Some((names.len(), line.number));
            continue;
        }
        let mut found = 0;
        let mut fields: [&[u8]; 3] = [&[]; 3];
        for (i, field) in split(text, separator).enumerate() {
            found += 1;
            for k in 0..3 {
                if xyz[k] == i {
                    fields[k] = field;
                }
            }
        }
        match columns {
            None if found < 3 => {
                return Err(err(
                    line.number,
                    format!("found {found} values; expected at least 3 (x y z)"),
                ));
            }
            None => columns = Some((found, line.number)),
            Some((expected, set_by)) if found != expected => {
                return Err(err(
                    line.number,
                    format!(
                        "found {found} values, expected {expected} (as on line {set_by}); every line needs the same columns"
                    ),
                ));
            }
            Some(_) => {}
        }
        let mut p = [0.0; 3];
        for k in 0..3 {
            p[k] = parse_f64(fields[k]).ok_or_else(|| {
                let what = if fields[k].is_empty() {
                    "an empty field".to_string()
                } else {
                    quote(fields[k])
                };
                err(
                    line.number,
                    format!(
                        "cannot parse {what} as a number (column {}, {})",
                        xyz[k] + 1,
                        AXES[k]
                    ),
                )
            })?;
        }
        cloud.push(p);
    }
    if first {
        return Err(err(
            lines.next_number(),
            "no data: only comments and blank lines; expected lines of x y z values".into(),
        ));
    }
    Ok(cloud)
}

/// Writes a text file of one point per line with a header line: comma-separated (`x,y,z`)
/// when the extension is `.csv` (case-insensitive), space-separated (`x y z`) otherwise.
/// Numbers are the shortest decimals that read back as exactly the same f64.
/// The file is written to a temporary name and renamed at the end.
pub fn write_xyz(path: impl AsRef<Path>, cloud: &PointCloud) -> Result<(), TerrainError> {
    let path = path.as_ref();
    let csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    write_atomically(path, |out| {
        write_xyz_to(out, cloud, if csv { b',' } else { b' ' })
    })
}

/// Writes the text of [`write_xyz`] with the given separator: `b' '`, `b'\t'`, `b','` or
/// `b';'` (another separator is an [`std::io::ErrorKind::InvalidInput`] error).
pub fn write_xyz_to(mut out: impl Write, cloud: &PointCloud, separator: u8) -> std::io::Result<()> {
    if !matches!(separator, b' ' | b'\t' | b',' | b';') {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "separator {:?}; expected ' ', '\\t', ',' or ';'",
                separator as char
            ),
        ));
    }
    let s = separator as char;
    writeln!(out, "x{s}y{s}z")?;
    for p in cloud.points() {
        super::write_xyz_line(&mut out, p, separator)?;
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::super::test_support::*;
    use super::*;

    fn parse(text: &str) -> Result<PointCloud, TerrainError> {
        parse_xyz(text.as_bytes(), Path::new("t.xyz"))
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
                assert_eq!(path, Path::new("t.xyz"));
                assert_eq!(l, location, "{message}");
                for w in words {
                    assert!(message.contains(w), "{message:?} lacks {w:?}");
                }
            }
            other => panic!("expected a parse error at {location}, got {other:?}"),
        }
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let path = Path::new("bom.xyz");
        let plain = parse_xyz(b"0.0 1 2\n3 4 5\n", path).unwrap();
        assert_eq!(plain.len(), 2);
        assert_eq!(
            parse_xyz(b"\xEF\xBB\xBF0.0 1 2\n3 4 5\n", path).unwrap(),
            plain
        );
        // With a header line of names too.
        assert_eq!(
            parse_xyz(b"\xEF\xBB\xBFx,y,z\n0.0,1,2\n3,4,5\n", path).unwrap(),
            plain
        );
        // Only at the very start: elsewhere it is not a number.
        let err = parse_xyz(b"0 1 2\n\xEF\xBB\xBF3 4 5\n", path).unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }

    #[test]
    fn round_trips_exactly() {
        for (seed, n) in [(1, 0), (2, 1), (3, 500)] {
            let cloud = random_cloud(seed, n);
            for separator in [b' ', b'\t', b',', b';'] {
                let mut bytes = Vec::new();
                write_xyz_to(&mut bytes, &cloud, separator).unwrap();
                assert_bit_equal(&parse_xyz(&bytes, Path::new("t.xyz")).unwrap(), &cloud);
            }
        }
        let dir = temp_folder("xyz-roundtrip");
        let cloud = random_cloud(4, 100);
        for name in ["c.xyz", "c.CSV", "c.txt"] {
            let path = dir.join(name);
            write_xyz(&path, &cloud).unwrap();
            assert_bit_equal(&read_xyz(&path).unwrap(), &cloud);
        }
        assert!(
            std::fs::read_to_string(dir.join("c.CSV"))
                .unwrap()
                .starts_with("x,y,z\n")
        );
        assert!(
            std::fs::read_to_string(dir.join("c.txt"))
                .unwrap()
                .starts_with("x y z\n")
        );
        assert!(write_xyz_to(Vec::new(), &cloud, b'.').is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn separators_comments_and_headers() {
        let expected = [[1.0, 2.0, 3.0], [-4.5, 0.25, 1e-3]];
        for text in [
            "1 2 3\n-4.5 0.25 1e-3\n",
            "# exported\n1\t2  3   \r\n\n  -4.5 0.25 1e-3 # last\n",
            "1,2,3\n-4.5, 0.25 ,1e-3\n",
            "1;2;3;a\n-4.5;0.25;1e-3;b\n",
            "x,y,z\n1,2,3\n-4.5,0.25,1e-3\n",
            "# header follows\nintensity;Z;Y;X\n7;3;2;1\n8;1e-3;0.25;-4.5\n",
            "//X,Y,Z,R,G,B\n1,2,3,0,0,0\n-4.5,0.25,1e-3,255,255,255\n",
            "\"x\",\"y\",\"z\"\n1,2,3\n-4.5,0.25,1e-3\n",
            "easting northing height\n1 2 3\n-4.5 0.25 1e-3\n",
            "1 2 3 9 9\n-4.5 0.25 1e-3 9 9\n",
        ] {
            assert_eq!(parse(text).unwrap().points(), expected, "{text:?}");
        }
        // Header only: an empty cloud. NaN points are dropped and counted.
        assert!(parse("x y z\n").unwrap().is_empty());
        let cloud = parse("1 2 3\nnan 0 0\n0 inf 0\n").unwrap();
        assert_eq!((cloud.len(), cloud.dropped_non_finite()), (1, 2));
    }

    #[test]
    fn errors_name_the_line_and_the_problem() {
        assert_parse_error(parse(""), "line 1", &["empty file"]);
        assert_parse_error(parse("\n  \n"), "line 1", &["empty file"]);
        assert_parse_error(
            parse("# only\n# comments\n"),
            "line 3",
            &["no data", "x y z"],
        );
        assert_parse_error(
            parse("1 2\n"),
            "line 1",
            &["found 2 values; expected at least 3"],
        );
        assert_parse_error(
            parse("x y\n1 2\n"),
            "line 1",
            &["header of 2 columns (x, y)", "at least 3"],
        );
        assert_parse_error(
            parse("1 2 3\n4 5 6 7\n"),
            "line 2",
            &["found 4 values, expected 3 (as on line 1)"],
        );
        assert_parse_error(
            parse("x,y,z\n1,2,3\n4,5\n"),
            "line 3",
            &["found 2 values, expected 3 (as on line 1)"],
        );
        assert_parse_error(
            parse("1 2 3\n4 five 6\n"),
            "line 2",
            &["cannot parse \"five\" as a number (column 2, y)"],
        );
        assert_parse_error(
            parse("z,x,y\n1,2,3\n1,,3\n"),
            "line 3",
            &["cannot parse an empty field as a number (column 2, x)"],
        );
        assert_parse_error(
            parse("x y z\nx y z\n"),
            "line 2",
            &["cannot parse \"x\" as a number (column 1, x)"],
        );
        // European decimal commas with semicolons are caught, not misread.
        assert_parse_error(parse("1,5;2,5;3,5\n"), "line 1", &["cannot parse \"1,5\""]);
    }
}
