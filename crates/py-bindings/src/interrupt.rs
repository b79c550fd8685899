//! Long native calls that Ctrl-C stops.

use std::sync::{Condvar, Mutex};
use std::time::Duration;

use pyo3::prelude::*;
use roughplan_terrain::Cancel;

/// How often the calling thread runs Python's signal handlers while the work runs.
const POLL: Duration = Duration::from_millis(50);

/// Grid searches on at least this many nodes run interruptibly (fewer take milliseconds).
pub const LONG_GRID_NODES: usize = 100_000;

/// RRT* runs (summed over a batch) of at least this many iterations, or with a time budget,
/// run interruptibly.
pub const LONG_ITERATIONS: usize = 20_000;

/// Runs `work` on a worker thread while the calling thread, with the GIL released, waits for
/// it and every 50 ms runs Python's signal handlers (`check_signals`). When a handler raises
/// (Ctrl-C's `KeyboardInterrupt`), the work's [`Cancel`] handle is set, the worker is joined
/// (the planners and the simulation poll the handle every few iterations, so this takes
/// milliseconds) and the exception is raised. Signal handlers only run on Python's main
/// thread: called from another thread, this just runs the work.
///
/// `long` says whether the work may take long enough to need this: handing it to a worker
/// thread costs a thread start and a wake-up (tens of microseconds on a quiet machine, up to
/// a millisecond on a busy one), so short work (a small grid, a few thousand RRT* iterations:
/// well under the half second Ctrl-C may take) runs on the calling thread with the GIL
/// released, as before.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    long: bool,
    work: impl FnOnce(Cancel) -> T + Send,
) -> PyResult<T> {
    if !long {
        return Ok(py.detach(|| work(Cancel::new())));
    }
    let cancel = Cancel::new();
    let for_worker = cancel.clone();
    let slot: (Mutex<Option<T>>, Condvar) = (Mutex::new(None), Condvar::new());
    std::thread::scope(|scope| {
        let slot = &slot;
        let worker = scope.spawn(move || {
            let value = work(for_worker);
            *slot.0.lock().unwrap_or_else(|p| p.into_inner()) = Some(value);
            slot.1.notify_all();
        });
        loop {
            let done = py.detach(|| {
                let guard = slot.0.lock().unwrap_or_else(|p| p.into_inner());
                let (mut guard, _) = slot
                    .1
                    .wait_timeout_while(guard, POLL, |v| v.is_none())
                    .unwrap_or_else(|p| p.into_inner());
                guard.take()
            });
            if let Some(value) = done {
                return Ok(value);
            }
            if worker.is_finished() {
                // It stored its value after the wait timed out, or it panicked: then let the
                // panic surface as it would have without the worker.
                if let Some(value) = slot.0.lock().unwrap_or_else(|p| p.into_inner()).take() {
                    return Ok(value);
                }
                if let Err(panic) = worker.join() {
                    std::panic::resume_unwind(panic);
                }
                unreachable!("a worker that returned stored its value");
            }
            if let Err(e) = py.check_signals() {
                cancel.cancel();
                // The worker's result (a Cancelled error, or a value it finished just now) is
                // dropped: the exception wins.
                let _ = py.detach(|| worker.join());
                return Err(e);
            }
        }
    })
}
