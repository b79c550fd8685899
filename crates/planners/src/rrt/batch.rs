//! Batch runs: one RRT* planner per seed, in parallel, and summary statistics for box plots.

use rayon::prelude::*;
use roughplan_terrain::{Heightfield, Threads};

use super::planner::{Problem, run};
use super::{RrtStarConfig, RrtStarResult};
use crate::{Limits, Metric, PlanError, Query};

/// Which runs a batch makes ([`rrt_star_batch`]): one per seed, on `threads`.
///
/// ```
/// use roughplan_planners::Batch;
/// use roughplan_terrain::Threads;
///
/// let batch = Batch::runs(3).with_threads(Threads::new(2).unwrap());
/// assert_eq!(batch, Batch { seeds: vec![0, 1, 2], threads: Threads::new(2).unwrap() });
/// assert_eq!(Batch::seeds([7, 9]).threads, Threads::ALL);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Batch {
    /// One run per seed, results in this order; [`RrtStarConfig::seed`] is ignored.
    pub seeds: Vec<u64>,
    /// The threads the runs share: all cores by default.
    pub threads: Threads,
}

impl Batch {
    /// One run per seed of `seeds`, on all cores.
    pub fn seeds(seeds: impl Into<Vec<u64>>) -> Self {
        Batch {
            seeds: seeds.into(),
            threads: Threads::ALL,
        }
    }

    /// `n` runs seeded `0, 1, ..., n - 1`, on all cores.
    pub fn runs(n: u64) -> Self {
        Batch::seeds((0..n).collect::<Vec<_>>())
    }

    /// The same runs on `threads`.
    pub fn with_threads(self, threads: Threads) -> Self {
        Batch { threads, ..self }
    }
}

/// Runs one RRT* query per seed of the batch in parallel with rayon and returns the results
/// in the order of `batch.seeds`. `config.seed` is ignored: run `i` uses `batch.seeds[i]`.
///
/// The runs share `batch.threads` ([`Threads::ALL`]: rayon's global pool; a count: a pool of
/// its own). Every run is independent and seeded, so the results are the same whatever the
/// number of threads (apart from `seconds`, and unless a time budget is set). The query, the
/// metric, the limits and the settings are checked once, before any run starts.
///
/// ```
/// use roughplan_planners::{Batch, BatchSummary, Distance, Limits, RrtStarConfig, rrt_star_batch};
/// use roughplan_terrain::{Heightfield, Interpolation, SyntheticKind, Threads, synthetic};
///
/// let grid = synthetic(SyntheticKind::Flat, [10.0, 10.0], 0.5, 0).unwrap();
/// let field = Heightfield::new(grid, Interpolation::Bicubic);
/// let config = RrtStarConfig { iterations: 1_000, ..Default::default() };
/// let batch = Batch::seeds([1, 2, 3, 4]).with_threads(Threads::new(2).unwrap());
/// let runs = rrt_star_batch(&field, ([1.0, 1.0], [9.0, 9.0]), &Distance, &Limits::none(), &config, &batch)
///     .unwrap();
/// let summary = BatchSummary::from_results(&runs);
/// assert_eq!(summary.runs, 4);
/// assert!(summary.cost.unwrap().min >= 8.0 * 2f64.sqrt());
/// ```
///
/// Errors as [`rrt_star`](crate::rrt_star), and a thread pool the system cannot start
/// ([`PlanError::Terrain`] naming `threads`).
pub fn rrt_star_batch<M: Metric + ?Sized>(
    field: &Heightfield,
    query: impl Into<Query>,
    metric: &M,
    limits: &Limits,
    config: &RrtStarConfig,
    batch: &Batch,
) -> Result<Vec<RrtStarResult>, PlanError> {
    let problem = Problem::new(field, query.into(), metric, limits, config)?;
    batch.threads.install(|| {
        batch
            .seeds
            .par_iter()
            .map(|&seed| run(&problem, field, metric, config, seed))
            .collect()
    })?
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
