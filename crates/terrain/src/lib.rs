//! Terrain model of roughplan: point clouds → uniform elevation grids → continuous heightfields.
//!
//! ```
//! use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
//! use nalgebra::Point2;
//!
//! // A 20 m x 20 m inclined plane at 0.25 m resolution, rising 10 degrees along x.
//! let grid = synthetic(SyntheticKind::Incline { angle_deg: 10.0 }, [20.0, 20.0], 0.25, 0).unwrap();
//! let field = Heightfield::new(grid, Interpolation::Bicubic);
//! let slope = field.slope(Point2::new(3.0, 4.0)).unwrap();
//! assert!((slope.to_degrees() - 10.0).abs() < 1e-9);
//! // Outside the bounds there is no height, never a made-up one.
//! assert!(field.height(Point2::new(100.0, 0.0)).is_none());
//! ```

mod cancel;
mod crs;
mod error;
mod grid;
mod heightfield;
pub mod io;
pub mod mem;
mod points;
pub mod process;
mod robot;
mod synthetic;
#[cfg(test)]
mod test_rng;
mod threads;

pub use cancel::Cancel;
pub use crs::Crs;
pub use error::{PLANNING_BYTES_PER_NODE, TerrainError, byte_size, compact, compact_value};
pub use grid::{Aggregation, Binner, Bounds, DEFAULT_MAX_CELLS, ElevationGrid, MAX_ABS_HEIGHT};
pub use heightfield::{
    Heightfield, HeightfieldMemory, Interpolation, Sample, SlopeLimit, SlopePoint,
    THREE_POINT_DELTA,
};
pub use io::{
    DEFAULT_MAX_READ_BYTES, parse_point_cloud, read_point_cloud, read_point_cloud_with_limit,
};
pub use nalgebra;
pub use points::PointCloud;
pub use process::{
    AutoResolution, BinningReport, GridOptions, HoleFill, IirFilter, OutlierRemoval, Resolution,
    Smoothing,
};
pub use robot::{
    PoseBounds, PoseFrame, PreparedRobot, Robot, RobotCertificate, RobotLimit, RobotPose,
    RobotViolation, WHEEL_COUNT,
};
pub use synthetic::{SyntheticKind, synthetic};
pub use threads::{MAX_THREADS, Threads};
