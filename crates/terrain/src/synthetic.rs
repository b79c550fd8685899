//! Seeded synthetic terrains.
use crate::{ElevationGrid, TerrainError};

/// The kinds of synthetic terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SyntheticKind {
    /// A flat plane at height 0.
    Flat,
    /// A plane rising along +x at the given angle.
    Incline {
        /// Slope angle in degrees.
        angle_deg: f64,
    },
}

/// Generates a synthetic terrain of `size` = `[width, depth]` metres at `resolution`.
pub fn synthetic(kind: SyntheticKind, size: [f64; 2], resolution: f64, _seed: u64) -> Result<ElevationGrid, TerrainError> {
    let nx = (size[0] / resolution).round() as usize + 1;
    let ny = (size[1] / resolution).round() as usize + 1;
    let t = match kind {
        SyntheticKind::Flat => 0.0,
        SyntheticKind::Incline { angle_deg } => angle_deg.to_radians().tan(),
    };
    let mut h = Vec::with_capacity(nx * ny);
    for _ in 0..ny {
        for ix in 0..nx {
            h.push(t * ix as f64 * resolution);
        }
    }
    ElevationGrid::from_heights(h, nx, ny, resolution, [0.0, 0.0])
}
