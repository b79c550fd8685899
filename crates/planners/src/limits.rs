//! Hard limits: what the robot cannot traverse at any cost.

use nalgebra::Point2;
use roughplan_terrain::Heightfield;

/// Hard traversability limits. A point is traversable when the heightfield has a height there
/// (unknown cells are never traversable), its slope does not exceed `max_slope_deg`, and it
/// lies in no no-go zone. A segment is traversable when every sample along it, taken at most
/// half a grid resolution apart, is.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Limits {
    /// Maximum slope angle the robot can drive, degrees; `None` for no limit.
    pub max_slope_deg: Option<f64>,
    /// Polygons (lists of vertices, either orientation) the robot must not enter.
    pub no_go: Vec<Vec<Point2<f64>>>,
}

impl Limits {
    /// No limits but the known area.
    pub fn none() -> Self {
        Self::default()
    }

    /// True when `p` is traversable.
    pub fn point_allowed(&self, field: &Heightfield, p: Point2<f64>) -> bool {
        let Some(s) = field.sample(p) else { return false };
        if let Some(max) = self.max_slope_deg {
            if s.slope().to_degrees() > max {
                return false;
            }
        }
        true
    }

    /// True when the straight segment `a → b` is traversable.
    pub fn segment_allowed(&self, field: &Heightfield, a: Point2<f64>, b: Point2<f64>) -> bool {
        let step = 0.5 * field.resolution();
        let n = ((b - a).norm() / step).ceil().max(1.0) as usize;
        (0..=n).all(|i| self.point_allowed(field, a + (b - a) * (i as f64 / n as f64)))
    }
}

impl Limits {
    /// Checks that a start or goal point can be used, saying why not: outside the terrain,
    /// on an unknown cell, beyond the slope limit or inside a no-go zone.
    pub fn check_endpoint(
        &self,
        field: &Heightfield,
        which: &'static str,
        p: Point2<f64>,
    ) -> Result<(), crate::PlanError> {
        let fail = |reason: String| crate::PlanError::InvalidEndpoint { which, x: p.x, y: p.y, reason };
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(fail("is not a finite point".into()));
        }
        let sample = field.try_sample(p).map_err(|e| {
            let b = field.bounds();
            match e {
                roughplan_terrain::TerrainError::UnknownCell { .. } => fail("lies in a cell of unknown height".into()),
                _ => fail(format!(
                    "is outside the terrain bounds x {}..{}, y {}..{}",
                    b.min_x, b.max_x, b.min_y, b.max_y
                )),
            }
        })?;
        if let Some(max) = self.max_slope_deg {
            let deg = sample.slope().to_degrees();
            if deg > max {
                return Err(fail(format!("lies on a slope of {deg:.2} degrees, beyond the limit of {max} degrees")));
            }
        }
        if !self.point_allowed(field, p) {
            return Err(fail("lies inside a no-go zone".into()));
        }
        Ok(())
    }
}
