//! Point clouds: the raw input of the pipeline.

use crate::TerrainError;

/// A point cloud in the terrain frame (metres), z up.
///
/// Points with a NaN or infinite coordinate are never stored: constructors drop them and
/// count them in [`PointCloud::dropped_non_finite`], so a caller can report how many were lost.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PointCloud {
    points: Vec<[f64; 3]>,
    dropped_non_finite: usize,
}

impl PointCloud {
    /// Builds a cloud from points, dropping (and counting) those with a non-finite coordinate.
    pub fn from_points(points: impl IntoIterator<Item = [f64; 3]>) -> Self {
        let mut cloud = PointCloud::default();
        for p in points {
            cloud.push(p);
        }
        cloud
    }

    /// Builds a cloud from a flat row-major `[x0, y0, z0, x1, y1, z1, ...]` buffer.
    pub fn from_flat(xyz: &[f64]) -> Result<Self, TerrainError> {
        if !xyz.len().is_multiple_of(3) {
            return Err(TerrainError::InvalidShape {
                name: "points",
                got: format!("{} values", xyz.len()),
                expected: "a multiple of 3 (x, y, z per point)".into(),
            });
        }
        Ok(Self::from_points(
            xyz.chunks_exact(3).map(|c| [c[0], c[1], c[2]]),
        ))
    }

    /// Appends one point; a point with a non-finite coordinate is counted and dropped.
    pub fn push(&mut self, p: [f64; 3]) {
        if p.iter().all(|v| v.is_finite()) {
            self.points.push(p);
        } else {
            self.dropped_non_finite += 1;
        }
    }

    /// The same cloud, counting `dropped` more points dropped for a non-finite coordinate
    /// (for a cloud filtered from another one).
    pub(crate) fn with_dropped(mut self, dropped: usize) -> Self {
        self.dropped_non_finite += dropped;
        self
    }

    /// The stored (finite) points.
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// Number of stored points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when no point is stored.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// How many points were dropped because a coordinate was NaN or infinite.
    pub fn dropped_non_finite(&self) -> usize {
        self.dropped_non_finite
    }

    /// Axis-aligned bounds `([min_x, min_y, min_z], [max_x, max_y, max_z])`, or `None` when empty.
    pub fn bounds(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.points.first()?;
        let (mut lo, mut hi) = (first, first);
        for p in &self.points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        Some((lo, hi))
    }
}
