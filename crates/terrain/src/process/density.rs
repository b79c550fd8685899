//! Point density and the automatic binning resolution ([`Resolution::Auto`]).
//!
//! The density is measured from the points themselves, not from their bounding box (which a
//! missing corner or an L-shaped scan would make too large): around each of up to
//! [`DENSITY_SAMPLES`] points (an even stride through the cloud), the distance `d` to the
//! [`DENSITY_NEIGHBOURS`]-th nearest distinct (x, y) position gives a local density; the
//! cloud's density is `(k − 1/3) / median(π d²)`, which is the density itself for points
//! scattered at random (Poisson: `π ρ d²` follows a Gamma(k) law whose median is close to
//! `k − 1/3`). The median ignores the thinner edges of the scan and dense clusters.
//!
//! The automatic resolution is the smallest step at which a node inside the scanned area
//! receives at least one point with probability [`AUTO_COVERAGE`] for points scattered at
//! random at that density: a node's cell of `r²` gets `ρ r²` points on average, none with
//! probability `exp(−ρ r²)`, so `r = sqrt(ln(1 / (1 − coverage)) / ρ)`, rounded up to two
//! significant digits (25 points/m² give 0.35 m). Real scans are more even than random
//! points, so their coverage is at least this.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::num::NonZero;

use crate::{PointCloud, TerrainError};

/// How the binning step of [`GridOptions`](super::GridOptions) is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Resolution {
    /// A step in metres.
    Fixed(f64),
    /// Chosen from the point density so that most nodes of the scanned area get a point
    /// (see [`auto_resolution`]). A DEM keeps its own pixel grid.
    Auto,
}

impl From<f64> for Resolution {
    fn from(r: f64) -> Self {
        Resolution::Fixed(r)
    }
}

impl std::fmt::Display for Resolution {
    /// `"auto"` or the number of metres.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Resolution::Fixed(r) => write!(f, "{r}"),
            Resolution::Auto => write!(f, "auto"),
        }
    }
}

impl std::str::FromStr for Resolution {
    type Err = TerrainError;
    /// `"auto"` or a number of metres (its range is checked where it is used).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(Resolution::Auto);
        }
        t.parse::<f64>().map(Resolution::Fixed).map_err(|_| {
            TerrainError::invalid(
                "resolution",
                format!("{s:?}"),
                "\"auto\" or a number of metres > 0",
            )
        })
    }
}

/// The probability, for points scattered at random, that a node of the scanned area gets at
/// least one point at the automatic resolution.
pub const AUTO_COVERAGE: f64 = 0.95;
/// The neighbour whose distance measures the local density.
pub const DENSITY_NEIGHBOURS: usize = 8;
/// At most this many points (an even stride through the cloud) measure the density.
pub const DENSITY_SAMPLES: usize = 20_000;

/// What [`auto_resolution`] measured and chose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutoResolution {
    /// The chosen binning step, metres.
    pub resolution: f64,
    /// The cloud's density, points per square metre (counting distinct x, y positions).
    pub density: f64,
    /// How many points measured it.
    pub samples: usize,
}

/// The points' density (distinct x, y positions per square metre; see the module
/// documentation) and how many points measured it. Needs at least
/// [`DENSITY_NEIGHBOURS`]` + 1` distinct positions.
pub fn point_density(cloud: &PointCloud) -> Result<(f64, usize), TerrainError> {
    let mut xy: Vec<[f64; 2]> = cloud.points().iter().map(|p| [p[0], p[1]]).collect();
    xy.sort_unstable_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    xy.dedup();
    let k = DENSITY_NEIGHBOURS;
    if xy.len() <= k {
        return Err(TerrainError::NotEnoughPoints {
            message: format!(
                "{} distinct x, y position(s); measuring the point density (resolution \"auto\") needs at least {}",
                xy.len(),
                k + 1
            ),
        });
    }
    let tree: ImmutableKdTree<f64, 2> =
        ImmutableKdTree::new_from_slice(&xy).map_err(|e| TerrainError::NotEnoughPoints {
            message: format!("cannot index the points to measure their density: {e}"),
        })?;
    // Sample an even stride of the cloud in its own order (not the sorted one, which would
    // sample a strip at the smallest x).
    let pts = cloud.points();
    let stride = pts.len().div_ceil(DENSITY_SAMPLES).max(1);
    let n_k1 = NonZero::new(k + 1).expect("k + 1 > 0");
    let mut areas: Vec<f64> = pts
        .iter()
        .step_by(stride)
        .map(|p| {
            let found = tree
                .query(&[p[0], p[1]])
                .nearest_n::<SquaredEuclidean<f64>>(n_k1)
                .execute();
            // The query point itself is in the tree (distance 0) unless it is one of several
            // points at one position, which dedup merged: either way, skip the position itself.
            let d2 = found
                .iter()
                .map(|f| f.distance)
                .filter(|&d| d > 0.0)
                .nth(k - 1)
                .or_else(|| found.last().map(|f| f.distance))
                .unwrap_or(0.0);
            std::f64::consts::PI * d2
        })
        .filter(|a| *a > 0.0 && a.is_finite())
        .collect();
    if areas.is_empty() {
        return Err(TerrainError::NotEnoughPoints {
            message: "every sampled point has its neighbours at the same position; the density cannot be measured".into(),
        });
    }
    let samples = areas.len();
    let mid = samples / 2;
    let (_, median, _) = areas.select_nth_unstable_by(mid, f64::total_cmp);
    Ok(((k as f64 - 1.0 / 3.0) / *median, samples))
}

/// Rounds `r > 0` up to two significant digits (0.3462 → 0.35, 1.201 → 1.3).
fn round_up_2_digits(r: f64) -> f64 {
    let e = r.log10().floor() - 1.0;
    let scale = 10f64.powf(e);
    let m = (r / scale * (1.0 - 1e-12)).ceil();
    // Divide by the inverse for negative exponents, so 35 × 10⁻² prints as 0.35.
    if e < 0.0 {
        m / 10f64.powf(-e)
    } else {
        m * scale
    }
}

/// The automatic binning resolution of a cloud (see the module documentation).
pub fn auto_resolution(cloud: &PointCloud) -> Result<AutoResolution, TerrainError> {
    let (density, samples) = point_density(cloud)?;
    let r = ((1.0 / (1.0 - AUTO_COVERAGE)).ln() / density).sqrt();
    if !(r.is_finite() && r > 0.0) {
        return Err(TerrainError::invalid(
            "resolution \"auto\"",
            format!("{r} m from a density of {density} points/m²"),
            "a finite step > 0 (the points are too dense or too few to measure)",
        ));
    }
    Ok(AutoResolution {
        resolution: round_up_2_digits(r),
        density,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn random_cloud(density: f64, w: f64, h: f64, seed: u64) -> PointCloud {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let n = (density * w * h) as usize;
        PointCloud::from_points((0..n).map(|_| {
            let (x, y) = (rng.random::<f64>() * w, rng.random::<f64>() * h);
            [x, y, 0.1 * x]
        }))
    }

    #[test]
    fn rounding_up_to_two_digits() {
        for (r, want) in [
            (0.3462, 0.35),
            (0.35, 0.35),
            (1.201, 1.3),
            (12.0, 12.0),
            (0.0123, 0.013),
            (0.1, 0.1),
        ] {
            assert_eq!(round_up_2_digits(r), want, "{r}");
        }
    }

    #[test]
    fn density_of_random_points_is_measured_within_a_few_percent() {
        for (density, seed) in [(25.0, 1), (4.0, 2), (400.0, 3)] {
            // A square with a missing quarter: the bounding box would be 4/3 too large.
            let full = random_cloud(density, 40.0, 40.0, seed);
            let cloud = PointCloud::from_points(
                full.points()
                    .iter()
                    .copied()
                    .filter(|p| p[0] < 20.0 || p[1] < 20.0),
            );
            let (got, samples) = point_density(&cloud).unwrap();
            assert!(samples >= 1000);
            assert!(
                (got / density - 1.0).abs() < 0.05,
                "density {density}: measured {got}"
            );
        }
    }

    #[test]
    fn auto_resolution_gives_the_coverage_it_promises() {
        let cloud = random_cloud(25.0, 60.0, 60.0, 7);
        let auto = auto_resolution(&cloud).unwrap();
        assert_eq!(auto.resolution, 0.35);
        // Occupancy of interior nodes (away from the border) at that resolution.
        let g = crate::ElevationGrid::from_points(
            &cloud,
            auto.resolution,
            crate::Aggregation::Max,
            crate::DEFAULT_MAX_CELLS,
        )
        .unwrap();
        let (mut known, mut all) = (0, 0);
        for iy in 2..g.ny() - 2 {
            for ix in 2..g.nx() - 2 {
                all += 1;
                known += g.is_known(ix, iy) as usize;
            }
        }
        let coverage = known as f64 / all as f64;
        assert!(coverage >= 0.94, "{coverage}");
    }

    #[test]
    fn duplicates_and_tiny_clouds() {
        // Every position twice (two returns): the same density as once.
        let once = random_cloud(25.0, 30.0, 30.0, 4);
        let twice = PointCloud::from_points(
            once.points()
                .iter()
                .flat_map(|p| [*p, [p[0], p[1], p[2] + 0.5]]),
        );
        let (a, _) = point_density(&once).unwrap();
        let (b, _) = point_density(&twice).unwrap();
        assert!((a / b - 1.0).abs() < 0.02, "{a} vs {b}");
        let few = PointCloud::from_points((0..5).map(|i| [i as f64, 0.0, 0.0]));
        assert!(matches!(
            auto_resolution(&few),
            Err(TerrainError::NotEnoughPoints { .. })
        ));
        assert_eq!("auto".parse::<Resolution>().unwrap(), Resolution::Auto);
        assert_eq!(
            "0.25".parse::<Resolution>().unwrap(),
            Resolution::Fixed(0.25)
        );
        assert!("fine".parse::<Resolution>().is_err());
    }
}
