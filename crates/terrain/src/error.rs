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
        "grid of {nx} x {ny} cells ({bytes} bytes) exceeds the limit of {limit} cells; use a coarser resolution"
    )]
    GridTooLarge {
        /// Columns the grid would have.
        nx: u64,
        /// Rows the grid would have.
        ny: u64,
        /// Memory the heights alone would take.
        bytes: u64,
        /// The cell-count limit.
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
        "point ({x}, {y}) is outside the terrain bounds x {min_x}..{max_x}, y {min_y}..{max_y}"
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
    #[error("point ({x}, {y}) lies in a cell of unknown height")]
    UnknownCell {
        /// Query x.
        x: f64,
        /// Query y.
        y: f64,
    },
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
            value: value.to_string(),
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
