//! Batch runs: one RRT* planner per seed, in parallel, and summary statistics for box plots.

use nalgebra::Point2;
use rayon::prelude::*;
use roughplan_terrain::Heightfield;

use super::planner::{Problem, run};
use super::{RrtStarConfig, RrtStarResult};
use crate::{Limits, Metric, PlanError};

/// Runs one RRT* query per seed in parallel with rayon and returns the results in the order of
/// `seeds`. `config.seed` is ignored: run `i` uses `seeds[i]`.
///
/// `threads`: `None` uses rayon's global pool (all cores); `Some(n)` a local pool of `n`
/// threads (`n == 0` and `n >` [`MAX_THREADS`](roughplan_terrain::MAX_THREADS) are errors, before
/// any thread starts). Every run is independent and seeded, so the results are the
/// same whatever the number of threads (apart from `seconds`, and unless a time budget is set).
///
/// ```
/// use nalgebra::Point2;
/// use roughplan_planners::{BatchSummary, Distance, Limits, RrtStarConfig, rrt_star_batch};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, synthetic};
///
/// let field = Heightfield::new(synthetic(SyntheticKind::Flat, [10.0, 10.0], 0.5, 0).unwrap(), Interpolation::Bicubic);
/// let config = RrtStarConfig { iterations: 1_000, ..Default::default() };
/// let (s, g) = (Point2::new(1.0, 1.0), Point2::new(9.0, 9.0));
/// let runs = rrt_star_batch(&field, s, g, &Distance, &Limits::none(), &config, &[1, 2, 3, 4], Some(2)).unwrap();
/// let summary = BatchSummary::from_results(&runs);
/// assert_eq!(summary.runs, 4);
/// assert!(summary.cost.unwrap().min >= (g - s).norm());
/// ```
pub fn rrt_star_batch<M: Metric + ?Sized>(
    field: &Heightfield,
    start: Point2<f64>,
    goal: Point2<f64>,
    metric: &M,
    limits: &Limits,
    config: &RrtStarConfig,
    seeds: &[u64],
    threads: Option<usize>,
) -> Result<Vec<RrtStarResult>, PlanError> {
    let problem = Problem::new(field, start, goal, metric, limits, config)?;
    let go = || -> Result<Vec<RrtStarResult>, PlanError> {
        seeds
            .par_iter()
            .map(|&seed| run(&problem, field, metric, config, seed))
            .collect()
    };
    match threads {
        None => go(),
        Some(0) => Err(PlanError::invalid(
            "threads",
            0,
            "at least 1 thread, or None for all cores",
        )),
        Some(n) if n > roughplan_terrain::MAX_THREADS => Err(PlanError::invalid(
            "threads",
            n,
            format!(
                "at most {} threads, or None for all cores",
                roughplan_terrain::MAX_THREADS
            ),
        )),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| {
                    PlanError::invalid(
                        "threads",
                        n,
                        format!("a thread count the system can start ({e})"),
                    )
                })?;
            pool.install(go)
        }
    }
}

/// Five-number summary of a sample: smallest, quartiles, largest.
///
/// Quartiles interpolate linearly between order statistics (numpy's default `linear` method).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quartiles {
    /// Smallest value (the best, for costs and times).
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
}

impl Quartiles {
    /// The summary of `values`, `None` when empty. NaNs are ordered last (`total_cmp`).
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let h = p * (v.len() - 1) as f64;
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            v[lo] + (h - lo as f64) * (v[hi] - v[lo])
        };
        Some(Quartiles {
            min: v[0],
            q1: q(0.25),
            median: q(0.5),
            q3: q(0.75),
            max: v[v.len() - 1],
        })
    }
}

/// Summary statistics of a batch, for box plots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchSummary {
    /// Number of runs.
    pub runs: usize,
    /// Runs that reached the goal.
    pub found: usize,
    /// Path cost over the runs that reached the goal (`None` when none did).
    pub cost: Option<Quartiles>,
    /// Planning time in seconds over all runs (`None` for an empty batch).
    pub seconds: Option<Quartiles>,
}

impl BatchSummary {
    /// Summarises the results of a batch.
    pub fn from_results(results: &[RrtStarResult]) -> Self {
        let costs: Vec<f64> = results.iter().filter(|r| r.found).map(|r| r.cost).collect();
        let seconds: Vec<f64> = results.iter().map(|r| r.seconds).collect();
        BatchSummary {
            runs: results.len(),
            found: costs.len(),
            cost: Quartiles::of(&costs),
            seconds: Quartiles::of(&seconds),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_match_numpy_linear() {
        // numpy.percentile([3, 1, 4, 1, 5], [0, 25, 50, 75, 100]) = [1, 1, 3, 4, 5]
        let q = Quartiles::of(&[3.0, 1.0, 4.0, 1.0, 5.0]).unwrap();
        assert_eq!(
            q,
            Quartiles {
                min: 1.0,
                q1: 1.0,
                median: 3.0,
                q3: 4.0,
                max: 5.0
            }
        );
        // numpy.percentile([1, 2, 3, 4], [25, 50, 75]) = [1.75, 2.5, 3.25]
        let q = Quartiles::of(&[4.0, 2.0, 1.0, 3.0]).unwrap();
        assert_eq!((q.q1, q.median, q.q3), (1.75, 2.5, 3.25));
        let q = Quartiles::of(&[7.0]).unwrap();
        assert_eq!(
            (q.min, q.q1, q.median, q.q3, q.max),
            (7.0, 7.0, 7.0, 7.0, 7.0)
        );
        assert_eq!(Quartiles::of(&[]), None);
    }
}
