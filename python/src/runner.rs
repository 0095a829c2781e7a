//! The study runner from Python: the core's parallel [`run_cells`] with the GIL released,
//! and Ctrl-C (any pending Python signal) checked each time a cell finishes, so a long
//! study stops within one cell's time and raises `KeyboardInterrupt`.

use crate::errors::bad;
use pyo3::prelude::*;
use rosin::study::sweep::run_cells;
use std::sync::atomic::{AtomicBool, Ordering};

/// `compute` every cell on `threads` threads (0: all cores), in parallel, without the GIL;
/// the results in cell order. Stops early with the signal handler's exception (Ctrl-C:
/// `KeyboardInterrupt`) when one is raised.
pub fn run_interruptible<C, R, F>(
    py: Python<'_>,
    cells: &[C],
    threads: usize,
    compute: F,
) -> PyResult<Vec<R>>
where
    C: Sync,
    R: Send,
    F: Fn(&C) -> R + Sync,
{
    let cancel = AtomicBool::new(false);
    let mut out: Vec<Option<R>> = (0..cells.len()).map(|_| None).collect();
    let mut interrupted: Option<PyErr> = None;
    let ran = py.detach(|| {
        run_cells(
            cells,
            threads,
            |c| {
                // After Ctrl-C the remaining cells are skipped, not computed.
                if cancel.load(Ordering::Relaxed) {
                    None
                } else {
                    Some(compute(c))
                }
            },
            |i, r| {
                out[i] = r;
                if interrupted.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    interrupted = Some(e);
                    cancel.store(true, Ordering::Relaxed);
                }
            },
        )
    });
    if let Some(e) = interrupted {
        return Err(e);
    }
    ran.map_err(|e| bad(e.to_string()))?;
    out.into_iter()
        .map(|r| r.ok_or_else(|| bad("internal: a cell was not computed")))
        .collect()
}
