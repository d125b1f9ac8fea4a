//! The one error type of `bo-core`.
//!
//! Every fallible public function returns [`Result`]. Errors name the offending argument and
//! value so that the Python layer can turn them into a `ValueError`/`RuntimeError` verbatim.

use std::fmt;

/// Everything that can go wrong inside `bo-core`.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// An argument is out of its domain: `name` is the argument, `message` says what and which value.
    InvalidArgument {
        /// The argument's name as the caller spells it (e.g. `"bounds"`).
        name: &'static str,
        /// What is wrong, including the offending value.
        message: String,
    },
    /// A covariance matrix stayed non-positive-definite even after the largest jitter.
    NotPositiveDefinite {
        /// The largest jitter (added to the diagonal, in the units of the matrix) that was tried.
        max_jitter: f64,
    },
    /// A computation produced a NaN or infinity where a finite number is required.
    NonFinite {
        /// What became non-finite.
        what: String,
    },
    /// A user callback asked to stop (e.g. it raised a Python exception); the caller holds the cause.
    Aborted(String),
    /// The caller's [`crate::cancel::Interrupt`] asked to stop; the work was abandoned between
    /// two steps and its object is left usable.
    Interrupted,
}

impl Error {
    /// Shorthand for [`Error::InvalidArgument`].
    pub fn invalid(name: &'static str, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            name,
            message: message.into(),
        }
    }

    /// True for errors caused by the caller's input (a Python `ValueError`), false for
    /// numerical failures (a Python `RuntimeError`).
    pub fn is_invalid_input(&self) -> bool {
        matches!(self, Error::InvalidArgument { .. })
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidArgument { name, message } => write!(f, "invalid `{name}`: {message}"),
            Error::NotPositiveDefinite { max_jitter } => write!(
                f,
                "covariance matrix is not positive definite even with jitter {max_jitter:.3e} on the diagonal"
            ),
            Error::NonFinite { what } => write!(f, "non-finite value in {what}"),
            Error::Aborted(why) => write!(f, "aborted by callback: {why}"),
            Error::Interrupted => write!(f, "interrupted: the caller asked to stop"),
        }
    }
}

impl std::error::Error for Error {}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// `Ok` if `v` is finite and `> 0`, else [`Error::InvalidArgument`] naming `name` and `v`.
pub fn require_positive(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            format!("must be finite and > 0, got {v}"),
        ))
    }
}

/// `Ok` if `v` is finite and `>= 0`, else [`Error::InvalidArgument`] naming `name` and `v`.
pub fn require_non_negative(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            name,
            format!("must be finite and >= 0, got {v}"),
        ))
    }
}
