//! Ctrl-C during long Rust work: the work polls a `bo_core::cancel::Interrupt` between its
//! steps (DIRECT iterations, L-BFGS-B iterations, MAP starts), and the Python thread that
//! made the call runs Python's signal handlers meanwhile.
//!
//! Why the work runs on a scoped helper thread while the calling thread waits: the calling
//! thread is the only one that may run signal handlers, but inside the Rust call it would
//! spend long stretches blocked in rayon joins (the parallel local searches of the
//! acquisition, batched predictions), where it polls nothing; so it waits instead, with the
//! GIL released, and every [`POLL`] re-attaches briefly to call `Python::check_signals`.
//! When a handler raises (`KeyboardInterrupt` from the default SIGINT handler, or whatever a
//! user's handler raises), the flag the work polls is set; the work stops at its next poll
//! with `bo_core::Error::Interrupted`, the helper thread is joined, and the caller gets the
//! handler's exception unchanged. Nothing outlives the call.

use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often the waiting thread runs Python's signal handlers: the longest a signal waits,
/// plus one step of the work (see `bo_core::cancel`), before the call stops.
pub const POLL: Duration = Duration::from_millis(10);

/// The outcome of [`run_interruptibly`]: the work's result, and the exception a signal
/// handler raised while it ran (`None` if none did). With a signal, the result is normally
/// `Err(Interrupted)`; it is `Ok` when the work completed before it saw the flag, and the
/// caller then undoes what the work changed (if that matters) and raises the exception.
pub struct Interruptible<T> {
    pub result: bo_core::Result<T>,
    pub signal: Option<PyErr>,
}

/// Run `work(interrupt)` with the GIL released, on a helper thread, while this thread runs
/// Python's signal handlers every [`POLL`]; `interrupt` fires once one raised. A panic in
/// `work` is re-raised here (PyO3 turns it into `PanicException`).
pub fn run_interruptibly<T, F>(py: Python<'_>, work: F) -> Interruptible<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> bo_core::Result<T> + Send,
{
    let stop = AtomicBool::new(false);
    let mut signal: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = mpsc::channel::<()>();
            let stop = &stop;
            let worker = scope.spawn(move || {
                let r = work(stop);
                // The receiver lives until the worker is joined.
                let _ = done.send(());
                r
            });
            // `Disconnected`: the worker panicked before sending; `join` re-raises it.
            while let Err(mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(POLL) {
                if signal.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    signal = Some(e);
                    stop.store(true, Ordering::Relaxed);
                }
            }
            match worker.join() {
                Ok(r) => r,
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    });
    Interruptible { result, signal }
}
