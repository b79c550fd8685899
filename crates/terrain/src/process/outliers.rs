//! Statistical outlier removal of point clouds, as PCL's `StatisticalOutlierRemoval`.
//!
//! For every point, the mean 3D distance to its `k` nearest neighbours; over the cloud, the
//! mean `μ` and standard deviation `σ` of those means; a point whose mean exceeds
//! `μ + std_ratio · σ` is removed. Dust, birds and multipath returns far above or below the
//! surface have large mean distances; points of the surface do not. As in PCL, `σ` is the
//! sample standard deviation and one pass is made (a huge outlier inflates `μ` and `σ`, so it
//! is removed but milder ones in the same pass may stay: robust aggregation per node
//! ([`Aggregation::Median`](crate::Aggregation::Median)) catches those).

use std::num::NonZero;

use kiddo::{ImmutableKdTree, SquaredEuclidean};

use crate::{PointCloud, TerrainError};

/// Statistical outlier removal (PCL's `StatisticalOutlierRemoval`: `setMeanK(k)`,
/// `setStddevMulThresh(std_ratio)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlierRemoval {
    /// Neighbours whose mean distance is measured (≥ 1; PCL's tutorial uses 50, 8..16 is
    /// enough for terrain and faster).
    pub k: usize,
    /// Points whose mean distance exceeds the cloud's mean by more than this many standard
    /// deviations are removed (> 0; PCL's tutorial: 1).
    pub std_ratio: f64,
}

impl Default for OutlierRemoval {
    /// `k = 16`, `std_ratio = 3`: removes isolated returns, keeps the surface's edges.
    fn default() -> Self {
        OutlierRemoval {
            k: 16,
            std_ratio: 3.0,
        }
    }
}

const OUTLIER_FORMS: &str = "\"sor\" (k 16, ratio 3) or \"sor:K:RATIO\"";

impl std::str::FromStr for OutlierRemoval {
    type Err = TerrainError;
    /// `"sor"` (the defaults) or `"sor:K:RATIO"`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || TerrainError::invalid("outliers", format!("{s:?}"), OUTLIER_FORMS);
        let parts: Vec<&str> = s.trim().split(':').map(str::trim).collect();
        match parts.as_slice() {
            ["sor"] => Ok(OutlierRemoval::default()),
            ["sor", k, ratio] => {
                let k: usize = k.parse().map_err(|_| bad())?;
                let std_ratio: f64 = ratio.parse().map_err(|_| bad())?;
                if !std_ratio.is_finite() {
                    return Err(bad());
                }
                Ok(OutlierRemoval { k, std_ratio })
            }
            _ => Err(bad()),
        }
    }
}

impl std::fmt::Display for OutlierRemoval {
    /// The `"sor:K:RATIO"` form.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "sor:{}:{}", self.k, self.std_ratio)
    }
}

impl OutlierRemoval {
    fn check(&self) -> Result<(), TerrainError> {
        if self.k == 0 {
            return Err(TerrainError::invalid(
                "outliers k",
                0,
                "at least 1 neighbour",
            ));
        }
        if !(self.std_ratio.is_finite() && self.std_ratio > 0.0) {
            return Err(TerrainError::invalid(
                "outliers std_ratio",
                self.std_ratio,
                "a finite number of standard deviations > 0",
            ));
        }
        Ok(())
    }

    /// The mean distance of every point to its `k` nearest neighbours (itself excluded).
    /// A cloud of at most `k` points gives the mean distance to all the others.
    pub fn mean_distances(&self, cloud: &PointCloud) -> Result<Vec<f64>, TerrainError> {
        self.check()?;
        let pts = cloud.points();
        if pts.len() < 2 {
            return Ok(vec![0.0; pts.len()]);
        }
        // Centre the points so that the tree's coordinates keep their precision whatever the
        // datum (UTM eastings, a height offset of 1e8 m).
        let lo = cloud.bounds().expect("at least 2 points").0;
        let centred: Vec<[f64; 3]> = pts
            .iter()
            .map(|p| [p[0] - lo[0], p[1] - lo[1], p[2] - lo[2]])
            .collect();
        let tree: ImmutableKdTree<f64, 3> =
            ImmutableKdTree::new_from_slice(&centred).map_err(|e| {
                TerrainError::NotEnoughPoints {
                    message: format!("cannot index the points for outlier removal: {e}"),
                }
            })?;
        let want = (self.k + 1).min(pts.len());
        let n = NonZero::new(want).expect("want >= 2");
        Ok(centred
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let found = tree
                    .query(p)
                    .nearest_n::<SquaredEuclidean<f64>>(n)
                    .execute();
                // Skip the point itself (by index: duplicates of it are real neighbours).
                let mut sum = 0.0;
                let mut count = 0usize;
                for f in &found {
                    if f.item as usize == i || count == want - 1 {
                        continue;
                    }
                    sum += f.distance.sqrt();
                    count += 1;
                }
                sum / count.max(1) as f64
            })
            .collect())
    }

    /// The cloud without its outliers, and how many were removed.
    pub fn apply(&self, cloud: &PointCloud) -> Result<(PointCloud, usize), TerrainError> {
        let d = self.mean_distances(cloud)?;
        if d.len() < 2 {
            return Ok((cloud.clone(), 0));
        }
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let var = d.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
        let threshold = mean + self.std_ratio * var.sqrt();
        let mut kept = PointCloud::default();
        let mut removed = 0;
        for (p, &di) in cloud.points().iter().zip(&d) {
            if di > threshold {
                removed += 1;
            } else {
                kept.push(*p);
            }
        }
        Ok((kept.with_dropped(cloud.dropped_non_finite()), removed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(n: usize) -> Vec<[f64; 3]> {
        let mut v = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (i as f64 * 0.2, j as f64 * 0.2);
                v.push([x, y, 0.05 * x + 0.01 * ((i * 7 + j * 3) % 5) as f64]);
            }
        }
        v
    }

    #[test]
    fn mean_distances_match_brute_force() {
        let mut pts = plane(12);
        pts.push(pts[5]); // a duplicate: distance 0 to its twin
        let cloud = PointCloud::from_points(pts.clone());
        let sor = OutlierRemoval {
            k: 6,
            std_ratio: 1.0,
        };
        let got = sor.mean_distances(&cloud).unwrap();
        for (i, p) in pts.iter().enumerate() {
            let mut d: Vec<f64> = pts
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, q)| {
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
                })
                .collect();
            d.sort_by(f64::total_cmp);
            let want = d[..6].iter().sum::<f64>() / 6.0;
            assert!((got[i] - want).abs() < 1e-12, "{i}: {} vs {want}", got[i]);
        }
    }

    #[test]
    fn removes_wild_points_and_keeps_the_surface() {
        let mut pts = plane(40);
        let surface = pts.len();
        pts.push([3.0, 3.0, 1e8]);
        pts.push([4.1, 2.3, -50.0]);
        pts.push([1.0, 6.0, 7.0]);
        let cloud = PointCloud::from_points(pts);
        let (kept, removed) = OutlierRemoval::default().apply(&cloud).unwrap();
        // The 1e8 spike inflates the threshold; it goes, and nothing of the surface does.
        assert!(kept.points().iter().all(|p| p[2] < 1e7));
        assert!(removed >= 1 && kept.len() >= surface);
        // A second pass removes the milder ones.
        let (again, _) = OutlierRemoval::default().apply(&kept).unwrap();
        assert_eq!(again.len(), surface);
        assert!(again.points().iter().all(|p| p[2].abs() < 3.0));
    }

    #[test]
    fn forms_and_bad_parameters() {
        assert_eq!(
            "sor".parse::<OutlierRemoval>().unwrap(),
            OutlierRemoval::default()
        );
        let s: OutlierRemoval = "sor:8:2.5".parse().unwrap();
        assert_eq!(
            s,
            OutlierRemoval {
                k: 8,
                std_ratio: 2.5
            }
        );
        assert_eq!(s.to_string(), "sor:8:2.5");
        for bad in ["", "sor:8", "sor:x:1", "sor:8:nan", "median"] {
            assert!(bad.parse::<OutlierRemoval>().is_err(), "{bad}");
        }
        let cloud = PointCloud::from_points(plane(3));
        for sor in [
            OutlierRemoval {
                k: 0,
                std_ratio: 1.0,
            },
            OutlierRemoval {
                k: 3,
                std_ratio: 0.0,
            },
            OutlierRemoval {
                k: 3,
                std_ratio: f64::INFINITY,
            },
        ] {
            assert!(matches!(
                sor.apply(&cloud),
                Err(TerrainError::InvalidParameter { .. })
            ));
        }
        // Fewer points than k: the mean over all others.
        let (kept, removed) = OutlierRemoval::default().apply(&cloud).unwrap();
        assert_eq!((kept.len(), removed), (9, 0));
    }
}
