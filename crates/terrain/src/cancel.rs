//! Cooperative cancellation of long computations.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A cancellation handle for long computations: the grid planners and cost-to-come fields,
/// RRT* and its batches, the simulation and its batches.
///
/// Clones share one flag. Keep a clone, put one in the computation's configuration, and call
/// [`Cancel::cancel`] from any thread: the computation polls the flag every few iterations
/// (a relaxed atomic load, a fraction of a percent of its time) and stops with a `Cancelled`
/// error. Two handles compare equal when they share the flag.
///
/// ```
/// use roughplan_terrain::Cancel;
///
/// let cancel = Cancel::new();
/// let handle = cancel.clone();
/// assert!(!cancel.is_cancelled());
/// std::thread::spawn(move || handle.cancel()).join().unwrap();
/// assert!(cancel.is_cancelled());
/// assert_eq!(cancel, cancel.clone());
/// assert_ne!(cancel, Cancel::new());
/// ```
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A fresh handle, not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every computation holding a clone of this handle to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`cancel`](Self::cancel) was called on this handle or a clone.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Whether an optional handle is cancelled (`None` never is).
    pub fn is_set(cancel: Option<&Cancel>) -> bool {
        cancel.is_some_and(Cancel::is_cancelled)
    }
}

impl PartialEq for Cancel {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}
