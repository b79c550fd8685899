//! The terrain crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong while reading point clouds, building grids or querying a
/// heightfield. Each variant carries the offending value and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TerrainError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The file was read but its contents are malformed.
    #[error("{path}: {location}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where in the file, e.g. `line 12` or `byte offset 4096`.
        location: String,
        /// What was wrong and what was expected.
        message: String,
    },
    /// Neither the file's extension nor its content names a supported format.
    #[error(
        "{path}: unsupported point-cloud format {extension:?}; expected .pcd, .ply, .las, .laz, .tif, .xyz, .csv or .txt (or content with one of their signatures)"
    )]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// The extension found (may be empty).
        extension: String,
    },
    /// A parameter is outside its valid range.
    #[error("invalid {name} = {value}: expected {expected}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given, formatted.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// An input array has the wrong shape or length.
    #[error("invalid shape of {name}: got {got}, expected {expected}")]
    InvalidShape {
        /// The input's name.
        name: &'static str,
        /// The shape or length found.
        got: String,
        /// The shape or length expected.
        expected: String,
    },
    /// Too few usable points to build a grid.
    #[error("not enough points: {message}")]
    NotEnoughPoints {
        /// What was found and what is needed.
        message: String,
    },
    /// The grid would be larger than the memory guard allows.
    #[error(
        "grid of {} x {} cells ({}) of heights, {} with its heightfield and a search ({} bytes a node), \
         exceeds the limit of {limit} cells; use a coarser resolution (or \"auto\", from the point density) or raise max_cells",
        compact(*nx), compact(*ny), grid_bytes(*nx, *ny, 8), grid_bytes(*nx, *ny, PLANNING_BYTES_PER_NODE),
        PLANNING_BYTES_PER_NODE
    )]
    GridTooLarge {
        /// Columns the grid would have (a whole number, possibly beyond any integer type).
        nx: f64,
        /// Rows the grid would have.
        ny: f64,
        /// The cell-count limit.
        limit: u64,
    },
    /// Reading a file would take more memory than the read guard allows.
    #[error(
        "{path}: reading it takes {} (the file, any unpacked data and 24 bytes per point), more than the limit of {}; \
         pass a larger max_read_bytes to read it",
        byte_size(*bytes), byte_size(*limit as u128)
    )]
    ReadTooLarge {
        /// The file.
        path: PathBuf,
        /// The memory the read would take.
        bytes: u128,
        /// The guard, in bytes.
        limit: u64,
    },
    /// Every cell of the grid is unknown.
    #[error("every cell of the {nx} x {ny} grid is unknown")]
    AllUnknown {
        /// Columns.
        nx: usize,
        /// Rows.
        ny: usize,
    },
    /// A query point lies outside the heightfield's bounds.
    #[error(
        "point ({}, {}) is outside the terrain bounds x {}..{}, y {}..{}",
        compact(*x), compact(*y), compact(*min_x), compact(*max_x), compact(*min_y), compact(*max_y)
    )]
    OutOfBounds {
        /// Query x.
        x: f64,
        /// Query y.
        y: f64,
        /// Bounds.
        min_x: f64,
        /// Bounds.
        max_x: f64,
        /// Bounds.
        min_y: f64,
        /// Bounds.
        max_y: f64,
    },
    /// A query point lies in a cell whose height is unknown.
    #[error("point ({}, {}) lies in a cell of unknown height", compact(*x), compact(*y))]
    UnknownCell {
        /// Query x.
        x: f64,
        /// Query y.
        y: f64,
    },
}

/// `v` as text that stays short: the shortest round-trip decimal, in exponent notation
/// (`1e+308`, `2.5e-7`) when the magnitude is at least 1e16 or below 1e-5, where plain
/// decimals would print hundreds of digits.
pub fn compact(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-5..1e16).contains(&a) {
        let text = format!("{v:e}");
        match text.split_once('e') {
            Some((mantissa, exp)) if !exp.starts_with('-') => format!("{mantissa}e+{exp}"),
            _ => text,
        }
    } else {
        v.to_string()
    }
}

/// A formatted value for a message: a number printed with more than 17 characters (1e300
/// printed by `Display`) is shortened by [`compact`]; anything else is kept as it is.
pub fn compact_value(value: impl std::fmt::Display) -> String {
    let text = value.to_string();
    match text.parse::<f64>() {
        Ok(v) if text.len() > 17 => compact(v),
        _ => text,
    }
}

/// A size in bytes for a message: exact, or "more than 2^64 bytes" beyond that (never a
/// saturated count).
pub fn byte_size(bytes: u128) -> String {
    if bytes > u64::MAX as u128 {
        "more than 2^64 bytes".into()
    } else {
        format!("{bytes} bytes")
    }
}

/// Peak memory of planning on a grid, bytes per node, as measured by `benches/big_map.py`
/// (4096² to 10⁸ nodes, 44.3-44.5 rounded up): the grid's heights (8), the bicubic
/// heightfield's node derivatives (24) and known-cell bits (1/8), and the search state (about
/// 12: f64 costs, which `cost_to_come` hands back as its field, and u32 parents). A slope limit
/// adds about 5 (per-cell bounds and node flags).
pub const PLANNING_BYTES_PER_NODE: u64 = 45;

/// The bytes of an `nx` x `ny` grid at `per_node` bytes a node, for a message.
fn grid_bytes(nx: f64, ny: f64, per_node: u64) -> String {
    // Both below 2^64: their product fits in a u128; the bytes per node may not, so checked.
    if nx >= 0.0 && ny >= 0.0 && nx < 18446744073709551616.0 && ny < 18446744073709551616.0 {
        let cells = (nx as u128) * (ny as u128);
        match cells.checked_mul(per_node as u128) {
            Some(b) => byte_size(b),
            None => "more than 2^64 bytes".into(),
        }
    } else {
        "more than 2^64 bytes".into()
    }
}

impl TerrainError {
    /// Shorthand for [`TerrainError::InvalidParameter`].
    pub fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        TerrainError::InvalidParameter {
            name,
            value: compact_value(value),
            expected: expected.into(),
        }
    }

    /// Shorthand for [`TerrainError::Parse`].
    pub fn parse(
        path: &std::path::Path,
        location: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        TerrainError::Parse {
            path: path.to_path_buf(),
            location: location.into(),
            message: message.into(),
        }
    }
}
