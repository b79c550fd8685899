//! How many threads a batch (RRT* seeds, simulations) runs on.

use std::fmt;
use std::num::NonZeroUsize;
use std::str::FromStr;

use crate::TerrainError;

/// The most threads a batch (RRT* seeds, simulations) may ask for. Larger counts are refused
/// before any thread is started: a pool of thousands of threads takes tens of seconds to
/// spawn and gains nothing over one per core.
pub const MAX_THREADS: usize = 256;

/// The thread count of a batch: all cores (rayon's global pool), or a fixed count from 1 to
/// [`MAX_THREADS`] (a pool of its own). The count is checked when the value is made, so a
/// batch given a `Threads` never fails on it before it starts.
///
/// It reads and prints as `"all"` or a number:
///
/// ```
/// use roughplan_terrain::{MAX_THREADS, TerrainError, Threads};
///
/// let two = Threads::new(2).unwrap();
/// assert_eq!(two.count(), Some(2));
/// assert_eq!(Threads::default(), Threads::ALL);
/// assert_eq!(Threads::ALL.count(), None);
/// assert_eq!("all".parse::<Threads>(), Ok(Threads::ALL));
/// assert_eq!("2".parse::<Threads>(), Ok(two));
/// assert_eq!((two.to_string(), Threads::ALL.to_string()), ("2".into(), "all".into()));
/// for bad in [0, MAX_THREADS + 1] {
///     assert!(matches!(
///         Threads::new(bad),
///         Err(TerrainError::InvalidParameter { name: "threads", .. })
///     ));
/// }
/// let e = "many".parse::<Threads>().unwrap_err();
/// assert!(e.to_string().contains("\"many\""), "{e}");
/// // Runs a closure (and the parallel iterators in it) on that many threads.
/// assert_eq!(two.install(|| 1 + 2 + 3), Ok(6));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Threads(Option<NonZeroUsize>);

impl Threads {
    /// All cores: rayon's global pool (one thread per core unless `RAYON_NUM_THREADS` says
    /// otherwise).
    pub const ALL: Threads = Threads(None);

    /// Exactly `n` threads, from 1 to [`MAX_THREADS`].
    pub fn new(n: usize) -> Result<Self, TerrainError> {
        match NonZeroUsize::new(n) {
            Some(nz) if n <= MAX_THREADS => Ok(Threads(Some(nz))),
            _ => Err(TerrainError::invalid(
                "threads",
                n,
                format!("a count from 1 to {MAX_THREADS}, or all cores"),
            )),
        }
    }

    /// The fixed count, `None` for all cores.
    pub fn count(self) -> Option<usize> {
        self.0.map(NonZeroUsize::get)
    }

    /// Runs `op` on these threads: in rayon's global pool for [`Threads::ALL`], else in a pool
    /// of its own of that many threads (rayon's parallel iterators inside `op` use it).
    ///
    /// Errors: the system cannot start the pool's threads
    /// ([`TerrainError::InvalidParameter`] naming `threads` and the system's message).
    pub fn install<R, F>(self, op: F) -> Result<R, TerrainError>
    where
        R: Send,
        F: FnOnce() -> R + Send,
    {
        let Some(n) = self.count() else {
            return Ok(op());
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| {
                TerrainError::invalid(
                    "threads",
                    n,
                    format!("a thread count the system can start ({e})"),
                )
            })?;
        Ok(pool.install(op))
    }
}

impl TryFrom<usize> for Threads {
    type Error = TerrainError;
    fn try_from(n: usize) -> Result<Self, Self::Error> {
        Threads::new(n)
    }
}

impl FromStr for Threads {
    type Err = TerrainError;

    /// `"all"` (any case) or a count from 1 to [`MAX_THREADS`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        if t.eq_ignore_ascii_case("all") {
            return Ok(Threads::ALL);
        }
        match t.parse::<usize>() {
            Ok(n) => Threads::new(n),
            Err(_) => Err(TerrainError::invalid(
                "threads",
                format!("{s:?}"),
                format!("\"all\" or a count from 1 to {MAX_THREADS}"),
            )),
        }
    }
}

impl fmt::Display for Threads {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.count() {
            None => f.write_str("all"),
            Some(n) => write!(f, "{n}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_valid_count_round_trips_and_the_rest_are_refused() {
        for n in 1..=MAX_THREADS {
            let t = Threads::new(n).unwrap();
            assert_eq!(t.count(), Some(n));
            assert_eq!(t.to_string().parse::<Threads>(), Ok(t));
            assert_eq!(Threads::try_from(n), Ok(t));
        }
        for n in [0, MAX_THREADS + 1, 100_000] {
            let e = Threads::new(n).unwrap_err();
            assert!(e.to_string().contains(&format!("threads = {n}:")), "{e}");
            assert!(e.to_string().contains("from 1 to 256"), "{e}");
        }
        assert!(Threads::new(usize::MAX).is_err());
        for s in ["ALL", " all ", "All"] {
            assert_eq!(s.parse::<Threads>(), Ok(Threads::ALL));
        }
        for s in ["", "0", "-1", "1.5", "257", "every", "4 threads"] {
            let e = s.parse::<Threads>().unwrap_err();
            assert!(
                matches!(
                    e,
                    TerrainError::InvalidParameter {
                        name: "threads",
                        ..
                    }
                ),
                "{s:?}: {e}"
            );
        }
    }

    #[test]
    fn install_runs_on_the_asked_number_of_threads() {
        for n in [1, 3] {
            let seen = Threads::new(n)
                .unwrap()
                .install(rayon::current_num_threads)
                .unwrap();
            assert_eq!(seen, n);
        }
        let all = Threads::ALL.install(rayon::current_num_threads).unwrap();
        assert_eq!(all, rayon::current_num_threads());
    }
}
