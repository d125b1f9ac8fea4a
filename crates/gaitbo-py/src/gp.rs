//! Bindings for `bo_core::gp`: the class `_core.GpModel` (wrapped by `gaitbo.GaussianProcess`)
//! and the helpers `gp_default_prior()` / `gp_default_bounds()` / `kernel_names()`.
//!
//! Arrays come in as float64 numpy arrays of any memory layout (copied into row-major `Vec`s);
//! every numeric call that can take long (factorization, fitting, batch prediction) releases the
//! GIL. All validation happens in `bo_core` and surfaces as `ValueError` naming the argument.

use bo_core::gp::{
    FitOptions, GaussianProcess, HyperBounds, HyperPrior, Hyperparameters, LogNormalPrior,
    MeanFunction,
};
use bo_core::kernel::KernelKind;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::to_py_err;
use crate::signals::run_interruptibly;

/// `(mean, variance)` arrays returned by `predict`.
type MeanVar<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);
/// `(mean, variance, d mean/dx, d variance/dx)` returned by `predict_with_gradients`.
type MeanVarGrads<'py> = (
    f64,
    f64,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// Row-major copy of a 2-D array, with its shape.
fn rows(a: &PyReadonlyArray2<'_, f64>) -> (Vec<f64>, usize, usize) {
    let v = a.as_array();
    let (n, d) = v.dim();
    (v.iter().copied().collect(), n, d)
}

fn vec1(a: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}

fn parse_mean(mean: &str, mean_value: f64) -> PyResult<MeanFunction> {
    match mean {
        "zero" => Ok(MeanFunction::Zero),
        "constant" => Ok(MeanFunction::Estimated),
        "fixed" => Ok(MeanFunction::Fixed(mean_value)),
        other => Err(PyValueError::new_err(format!(
            "invalid `mean`: expected \"zero\", \"constant\" or \"fixed\", got {other:?}"
        ))),
    }
}

/// `[mean_log_l, std_l, mean_log_sf2, std_sf2, mean_log_sw2, std_sw2]` → prior.
fn parse_prior(p: Option<Vec<f64>>) -> PyResult<Option<HyperPrior>> {
    let Some(p) = p else { return Ok(None) };
    if p.len() != 6 {
        return Err(PyValueError::new_err(format!(
            "invalid `prior`: expected 6 numbers (mean and std of log l, log s_f^2, log s_w^2), got {}",
            p.len()
        )));
    }
    let prior = HyperPrior {
        lengthscale: LogNormalPrior {
            mean: p[0],
            std: p[1],
        },
        signal_variance: LogNormalPrior {
            mean: p[2],
            std: p[3],
        },
        noise_variance: LogNormalPrior {
            mean: p[4],
            std: p[5],
        },
    };
    prior.validate().map_err(to_py_err)?;
    Ok(Some(prior))
}

fn parse_bounds(b: Vec<(f64, f64)>) -> PyResult<HyperBounds> {
    if b.len() != 3 {
        return Err(PyValueError::new_err(format!(
            "invalid `bounds`: expected 3 (lower, upper) pairs, got {}",
            b.len()
        )));
    }
    let bounds = HyperBounds {
        lengthscale: b[0],
        signal_variance: b[1],
        noise_variance: b[2],
    };
    bounds.validate().map_err(to_py_err)?;
    Ok(bounds)
}

/// Default prior as 6 numbers: mean and std of `log l`, `log s_f²`, `log s_w²`.
#[pyfunction]
fn gp_default_prior() -> Vec<f64> {
    let p = HyperPrior::default();
    vec![
        p.lengthscale.mean,
        p.lengthscale.std,
        p.signal_variance.mean,
        p.signal_variance.std,
        p.noise_variance.mean,
        p.noise_variance.std,
    ]
}

/// Names of the registered kernels (`bo_core::kernel::KernelKind::ALL`), in registration
/// order: what `kernel=` accepts everywhere.
#[pyfunction]
fn kernel_names() -> Vec<&'static str> {
    KernelKind::ALL.iter().map(|k| k.name()).collect()
}

/// Default bounds as 3 `(lower, upper)` pairs: length-scale, signal variance, noise variance.
#[pyfunction]
fn gp_default_bounds() -> Vec<(f64, f64)> {
    let b = HyperBounds::default();
    vec![b.lengthscale, b.signal_variance, b.noise_variance]
}

/// An exact GP posterior (see `bo_core::gp::GaussianProcess`).
#[pyclass(module = "gaitbo._core")]
pub struct GpModel {
    inner: GaussianProcess,
}

#[pymethods]
impl GpModel {
    /// Condition a GP with the given hyperparameters on `X` (n, d) and `y` (n,).
    #[new]
    #[pyo3(signature = (x, y, kernel, lengthscales, signal_variance, noise_variance, mean="zero", mean_value=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        x: PyReadonlyArray2<'_, f64>,
        y: PyReadonlyArray1<'_, f64>,
        kernel: &str,
        lengthscales: PyReadonlyArray1<'_, f64>,
        signal_variance: f64,
        noise_variance: f64,
        mean: &str,
        mean_value: f64,
    ) -> PyResult<Self> {
        let kind = KernelKind::from_name("kernel", kernel).map_err(to_py_err)?;
        let mean = parse_mean(mean, mean_value)?;
        let (xv, n, d) = rows(&x);
        let yv = vec1(&y);
        let hyp = Hyperparameters {
            lengthscales: vec1(&lengthscales),
            signal_variance,
            noise_variance,
        };
        if hyp.lengthscales.len() != d {
            return Err(PyValueError::new_err(format!(
                "invalid `lengthscales`: has {} entries but X has shape ({n}, {d})",
                hyp.lengthscales.len()
            )));
        }
        let inner = py
            .detach(|| GaussianProcess::new(kind, &hyp, mean, &xv, &yv))
            .map_err(to_py_err)?;
        Ok(GpModel { inner })
    }

    /// MAP (ML if `prior` is None) hyperparameter fit starting from the current values.
    /// `prior`: 6 numbers as from `gp_default_prior()`; `bounds`: 3 pairs. Returns a dict report.
    /// Ctrl-C stops it within one L-BFGS-B iteration with `KeyboardInterrupt`.
    #[pyo3(signature = (prior, bounds, restarts=5, seed=0))]
    fn optimize<'py>(
        &mut self,
        py: Python<'py>,
        prior: Option<Vec<f64>>,
        bounds: Vec<(f64, f64)>,
        restarts: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let opts = FitOptions {
            prior: parse_prior(prior)?,
            bounds: parse_bounds(bounds)?,
            restarts,
            seed,
            ..FitOptions::default()
        };
        let inner = &mut self.inner;
        let run = run_interruptibly(py, |stop| {
            inner.optimize_hyperparameters_with_interrupt(&opts, stop)
        });
        // Ctrl-C: the handler's exception, the model left as it was.
        if let Some(e) = run.signal {
            return Err(e);
        }
        let report = run.result.map_err(to_py_err)?;
        let out = PyDict::new(py);
        out.set_item("best", report.best)?;
        out.set_item("log_posterior", report.log_posterior)?;
        out.set_item("log_marginal_likelihood", report.log_marginal_likelihood)?;
        out.set_item("nfev", report.nfev)?;
        let starts: Vec<f64> = report.restarts.iter().map(|o| o.log_posterior).collect();
        out.set_item("restart_log_posteriors", starts)?;
        let msgs: Vec<String> = report
            .restarts
            .iter()
            .map(|o| match (&o.termination, &o.error) {
                (Some(t), _) => t.message().to_string(),
                (None, Some(e)) => e.to_string(),
                (None, None) => String::new(),
            })
            .collect();
        out.set_item("restart_messages", msgs)?;
        Ok(out)
    }

    /// Set the prior used by `log_posterior` (6 numbers or None).
    #[pyo3(signature = (prior))]
    fn set_prior(&mut self, prior: Option<Vec<f64>>) -> PyResult<()> {
        self.inner.set_prior(parse_prior(prior)?).map_err(to_py_err)
    }

    /// Predictive mean and variance at `X` (m, d); latent unless `include_noise`.
    #[pyo3(signature = (x, include_noise=false))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray2<'_, f64>,
        include_noise: bool,
    ) -> PyResult<MeanVar<'py>> {
        let (xv, m, d) = rows(&x);
        if d != self.inner.dim() {
            return Err(PyValueError::new_err(format!(
                "invalid `X`: has shape ({m}, {d}) but the GP has d = {}",
                self.inner.dim()
            )));
        }
        let inner = &self.inner;
        let (mu, var) = py
            .detach(|| inner.predict(&xv, include_noise))
            .map_err(|e| to_py_err(rename_x(e)))?;
        Ok((PyArray1::from_vec(py, mu), PyArray1::from_vec(py, var)))
    }

    /// `(mean, variance, d mean/dx, d variance/dx)` of the latent f at one point `x` (d,).
    fn predict_with_gradients<'py>(
        &self,
        py: Python<'py>,
        x: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<MeanVarGrads<'py>> {
        let xv = vec1(&x);
        let d = self.inner.dim();
        if xv.len() != d {
            return Err(PyValueError::new_err(format!(
                "invalid `x`: has {} values, expected d = {d}",
                xv.len()
            )));
        }
        if let Some(i) = xv.iter().position(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "invalid `x`: value {i} is {} (must be finite)",
                xv[i]
            )));
        }
        let mut ws = self.inner.workspace();
        let mut dmu = vec![0.0; d];
        let mut dvar = vec![0.0; d];
        let (m, v) = self
            .inner
            .predict_with_grad(&xv, &mut ws, &mut dmu, &mut dvar);
        Ok((
            m,
            v,
            PyArray1::from_vec(py, dmu),
            PyArray1::from_vec(py, dvar),
        ))
    }

    /// Add one observation with fixed hyperparameters (O(n²) Cholesky extension).
    fn add_observation(&mut self, x: PyReadonlyArray1<'_, f64>, y: f64) -> PyResult<()> {
        let xv = vec1(&x);
        self.inner.add_observation(&xv, y).map_err(to_py_err)
    }

    /// Replace the hyperparameters (refactorizes).
    fn set_hyperparameters(
        &mut self,
        py: Python<'_>,
        lengthscales: PyReadonlyArray1<'_, f64>,
        signal_variance: f64,
        noise_variance: f64,
    ) -> PyResult<()> {
        let hyp = Hyperparameters {
            lengthscales: vec1(&lengthscales),
            signal_variance,
            noise_variance,
        };
        let inner = &mut self.inner;
        py.detach(|| inner.set_hyperparameters(&hyp))
            .map_err(to_py_err)
    }

    /// Log marginal likelihood (nats).
    fn log_marginal_likelihood(&self) -> f64 {
        self.inner.log_marginal_likelihood()
    }

    /// Log marginal likelihood plus log prior density of θ (nats).
    fn log_posterior(&self) -> f64 {
        self.inner.log_posterior()
    }

    /// Gradient of the LML w.r.t. θ = [log l (d), log s_f², log s_w²].
    fn log_marginal_likelihood_gradient<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let inner = &self.inner;
        PyArray1::from_vec(py, py.detach(|| inner.log_marginal_likelihood_gradient()))
    }

    /// Gradient of the log posterior w.r.t. θ.
    fn log_posterior_gradient<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let inner = &self.inner;
        PyArray1::from_vec(py, py.detach(|| inner.log_posterior_gradient()))
    }

    /// θ = [log l (d), log s_f², log s_w²].
    #[getter]
    fn log_hyperparameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.log_hyperparameters())
    }

    /// Length-scales (d,).
    #[getter]
    fn lengthscales<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.kernel().lengthscales().to_vec())
    }

    #[getter]
    fn signal_variance(&self) -> f64 {
        self.inner.kernel().signal_variance()
    }

    #[getter]
    fn noise_variance(&self) -> f64 {
        self.inner.hyperparameters().noise_variance
    }

    /// Constant prior mean in use (0, the fixed value, or the GLS estimate).
    #[getter]
    fn mean_value(&self) -> f64 {
        self.inner.mean_value()
    }

    /// Jitter added to the diagonal beyond the noise (0 unless needed).
    #[getter]
    fn jitter(&self) -> f64 {
        self.inner.jitter()
    }

    #[getter]
    fn n(&self) -> usize {
        self.inner.n()
    }

    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    #[getter]
    fn kernel(&self) -> &'static str {
        self.inner.kernel_kind().name()
    }

    /// Training inputs (n, d), a copy.
    #[getter]
    fn x_train<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let d = self.inner.dim();
        let rows: Vec<Vec<f64>> = self
            .inner
            .x_train()
            .chunks_exact(d)
            .map(|r| r.to_vec())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// Training targets (n,), a copy.
    #[getter]
    fn y_train<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.y_train().to_vec())
    }
}

/// Prediction inputs are called `X` in the Python API.
fn rename_x(e: bo_core::Error) -> bo_core::Error {
    match e {
        bo_core::Error::InvalidArgument { name: "x", message } => {
            bo_core::Error::InvalidArgument { name: "X", message }
        }
        other => other,
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<GpModel>()?;
    m.add_function(wrap_pyfunction!(gp_default_prior, m)?)?;
    m.add_function(wrap_pyfunction!(gp_default_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(kernel_names, m)?)?;
    Ok(())
}
