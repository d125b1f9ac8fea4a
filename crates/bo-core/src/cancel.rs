//! Cooperative cancellation: a caller-supplied [`Interrupt`] that long computations poll
//! between steps, stopping with [`Error::Interrupted`] (never a panic) once it says so.
//!
//! Where it is checked: before every DIRECT iteration ([`crate::direct`]), before every
//! L-BFGS-B iteration ([`crate::lbfgs`]), before every start of the MAP hyperparameter fit
//! and every evaluation of its log posterior
//! ([`crate::gp::GaussianProcess::optimize_hyperparameters_with_interrupt`]), before and
//! after a fit of the fall model, and so, through these, in the refits and the acquisition
//! search of [`crate::optimizer::Optimizer::ask_with_interrupt`] and of the calls of
//! [`crate::study::Study`] that fit a model. One step (one DIRECT iteration, one L-BFGS-B
//! iteration of the acquisition search, one log-posterior evaluation of the MAP fit) is the
//! longest the work runs on after the interrupt fires. The entry points without
//! `_with_interrupt` use [`Never`].
//!
//! An interrupted call leaves its object usable: an interrupted `ask` keeps the data, and the
//! next `ask` returns what an uninterrupted one would have; an interrupted
//! [`crate::study::Study::ask_with_interrupt`] also withdraws its whole batch from the ledger.
//!
//! ```
//! use bo_core::cancel::Interrupt;
//! use std::sync::atomic::{AtomicBool, Ordering};
//!
//! let flag = AtomicBool::new(false); // e.g. set by a Ctrl-C handler or another thread
//! assert!(!flag.should_stop());
//! flag.store(true, Ordering::Relaxed);
//! assert!(flag.should_stop());
//! // Any `Fn() -> bool + Sync` closure is an interrupt too.
//! let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
//! let before_deadline = move || std::time::Instant::now() >= deadline;
//! assert!(!before_deadline.should_stop());
//! ```

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};

/// "Should the work stop now?", asked between steps of long computations.
///
/// `Sync` because the MAP restarts and the local refinements run on several threads and poll
/// the same interrupt. Checks are cheap to make (a few per iteration), so an implementation
/// should answer quickly (an atomic load, a clock read).
pub trait Interrupt: Sync {
    /// `true` once the computation should stop.
    fn should_stop(&self) -> bool;
}

/// The interrupt that never fires: the default of every entry point without one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Never;

impl Interrupt for Never {
    #[inline]
    fn should_stop(&self) -> bool {
        false
    }
}

/// Any thread-safe closure returning `true` to stop.
impl<F: Fn() -> bool + Sync> Interrupt for F {
    #[inline]
    fn should_stop(&self) -> bool {
        self()
    }
}

/// A flag another thread (or a signal handler) sets; read with `Ordering::Relaxed`.
impl Interrupt for AtomicBool {
    #[inline]
    fn should_stop(&self) -> bool {
        self.load(Ordering::Relaxed)
    }
}

/// `Err(Error::Interrupted)` if `interrupt` says stop.
#[inline]
pub(crate) fn check(interrupt: &dyn Interrupt) -> Result<()> {
    if interrupt.should_stop() {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}
