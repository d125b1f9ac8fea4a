//! PyO3 bindings for gaitbo: the private extension module `gaitbo._core`.
//!
//! This crate holds no numerics. It validates and converts arguments (numpy in, numpy out),
//! releases the GIL around long Rust work, and turns `bo_core::Error` into Python exceptions.
//! Each submodule registers the functions and classes of one concern.

use pyo3::prelude::*;

mod convert;
mod direct;
mod fox;
mod gp;
mod lbfgs;
mod lqr;
mod optimizer;
mod rmp;
mod signals;

/// The compiled core of gaitbo. Import `gaitbo`, not this module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    direct::register(m)?;
    fox::register(m)?;
    gp::register(m)?;
    lbfgs::register(m)?;
    lqr::register(m)?;
    optimizer::register(m)?;
    rmp::register(m)?;
    Ok(())
}
