//! Bindings for `bo_core::optimizer`: the ask/tell engine behind `gaitbo.BayesOpt`.

use crate::convert::to_py_err;
use bo_core::design::Design;
use bo_core::gp::LogNormalPrior;
use bo_core::kernel::KernelKind;
use bo_core::optimizer::{Optimizer, OptimizerConfig, OptimizerState};
use bo_core::transform::OutputTransform;
use numpy::{PyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn bounds_from(b: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<(f64, f64)>> {
    let shape = b.shape();
    if shape.len() != 2 || shape[1] != 2 {
        return Err(PyValueError::new_err(format!(
            "bounds: need shape (d, 2), got {shape:?}"
        )));
    }
    let a = b.as_array();
    Ok((0..shape[0]).map(|i| (a[[i, 0]], a[[i, 1]])).collect())
}

fn rows(x: &PyReadonlyArray2<'_, f64>, d: usize, name: &str) -> PyResult<Vec<f64>> {
    let shape = x.shape();
    if shape[0] > 0 && shape[1] != d {
        return Err(PyValueError::new_err(format!(
            "{name}: need shape (m, {d}), got {shape:?}"
        )));
    }
    Ok(x.as_array().iter().copied().collect())
}

fn design_from(name: &str) -> PyResult<Design> {
    match name {
        "uniform" => Ok(Design::Uniform),
        "lhs" => Ok(Design::LatinHypercube),
        "sobol" => Ok(Design::Sobol),
        other => Err(PyValueError::new_err(format!(
            "init: unknown design {other:?}; expected uniform, lhs or sobol"
        ))),
    }
}

/// `(x, source, info)` returned by `Optimizer.ask`.
type AskResult<'py> = (Bound<'py, PyArray1<f64>>, &'static str, Bound<'py, PyDict>);
/// `(mean, std)` arrays returned by `Optimizer.predict`.
type MeanStd<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Ask/tell Bayesian optimizer (Rust core). Use `gaitbo.BayesOpt`, which adds the journal.
#[pyclass(module = "gaitbo._core", name = "Optimizer")]
pub struct PyOptimizer {
    inner: Optimizer,
}

#[pymethods]
impl PyOptimizer {
    #[new]
    #[pyo3(signature = (bounds, *, acquisition="gp-ucb", kappa=None, delta=0.1, n_init=None,
        init="uniform", seed=0, kernel="se_ard", refit_every=1, restarts=4, full_refit_every=5,
        refit_growth=0.0, warm_refit_max_iter=0, kappa_scale=None,
        output_transform="auto", direct_evals_per_dim=250, lbfgs_starts=5, prior=true,
        min_noise_variance=1e-6, lengthscale_prior=None, noise_prior=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        bounds: PyReadonlyArray2<'_, f64>,
        acquisition: &str,
        kappa: Option<f64>,
        delta: f64,
        n_init: Option<usize>,
        init: &str,
        seed: u64,
        kernel: &str,
        refit_every: usize,
        restarts: usize,
        full_refit_every: usize,
        refit_growth: f64,
        warm_refit_max_iter: usize,
        kappa_scale: Option<f64>,
        output_transform: &str,
        direct_evals_per_dim: usize,
        lbfgs_starts: usize,
        prior: bool,
        min_noise_variance: f64,
        lengthscale_prior: Option<(f64, f64)>,
        noise_prior: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let b = bounds_from(&bounds)?;
        let mut cfg = OptimizerConfig::new(b);
        // A fixed kappa with "gp-ucb" means UCB with that kappa instead of the schedule.
        let lower = acquisition.to_ascii_lowercase();
        let is_gp_ucb = matches!(lower.as_str(), "gp-ucb" | "gp_ucb" | "gpucb");
        let name = if is_gp_ucb && kappa.is_some() {
            "ucb"
        } else {
            acquisition
        };
        let delta = (is_gp_ucb && kappa.is_none()).then_some(delta);
        cfg.acquisition =
            bo_core::acquisition::parse(name, kappa, delta, None).map_err(to_py_err)?;
        if let Some(n) = n_init {
            cfg.n_init = n;
        }
        cfg.design = design_from(init)?;
        cfg.seed = seed;
        cfg.kernel = KernelKind::from_name("kernel", kernel).map_err(to_py_err)?;
        cfg.refit_every = refit_every;
        cfg.restarts = restarts;
        cfg.full_refit_every = full_refit_every;
        cfg.refit_growth = refit_growth;
        cfg.warm_refit_max_iter = warm_refit_max_iter;
        if let Some(nu) = kappa_scale {
            cfg.acquisition = cfg.acquisition.clone().with_nu(nu).map_err(to_py_err)?;
        }
        cfg.output_transform = OutputTransform::from_name(output_transform).map_err(to_py_err)?;
        cfg.inner.direct_evals_per_dim = direct_evals_per_dim;
        cfg.inner.lbfgs_starts = lbfgs_starts;
        // Out-of-range values (median <= 0, log_std <= 0) fail the config's prior validation.
        if let Some((median, log_std)) = lengthscale_prior {
            cfg.lengthscale_prior = Some(LogNormalPrior::with_median(median, log_std));
        }
        if let Some((median, log_std)) = noise_prior {
            cfg.noise_prior = Some(LogNormalPrior::with_median(median, log_std));
        }
        if !prior {
            cfg.prior = None;
        }
        cfg.min_noise_variance = min_noise_variance;
        Ok(PyOptimizer {
            inner: Optimizer::new(cfg).map_err(to_py_err)?,
        })
    }

    /// Number of observations told.
    fn n_obs(&self) -> usize {
        self.inner.n_obs()
    }

    /// Input dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// Record a finite observation `y` at `x` (user units).
    fn tell(&mut self, x: Vec<f64>, y: f64) -> PyResult<()> {
        self.inner.tell(&x, y).map_err(to_py_err)
    }

    /// Next point given pending points (p, d): returns `(x, source, info)`.
    fn ask<'py>(
        &mut self,
        py: Python<'py>,
        pending: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<AskResult<'py>> {
        let p = rows(&pending, self.inner.dim(), "pending")?;
        let inner = &mut self.inner;
        let s = py.detach(|| inner.ask(&p)).map_err(to_py_err)?;
        let info = PyDict::new(py);
        info.set_item("kappa", s.kappa)?;
        info.set_item("mean", s.mean)?;
        info.set_item("std", s.std)?;
        info.set_item("acquisition", s.acquisition)?;
        info.set_item("lower95", s.band95.0)?;
        info.set_item("upper95", s.band95.1)?;
        Ok((PyArray1::from_vec(py, s.x), s.source.name(), info))
    }

    /// `(x, mean, std)` of the evaluated point with the lowest posterior mean.
    fn recommend<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, f64)> {
        let inner = &mut self.inner;
        let r = py.detach(|| inner.recommend()).map_err(to_py_err)?;
        Ok((PyArray1::from_vec(py, r.x), r.mean, r.std))
    }

    /// Posterior mean and std (user units) at points X (m, d).
    fn predict<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<MeanStd<'py>> {
        let xs = rows(&x, self.inner.dim(), "X")?;
        let inner = &mut self.inner;
        let (m, s) = py.detach(|| inner.predict(&xs)).map_err(to_py_err)?;
        Ok((PyArray1::from_vec(py, m), PyArray1::from_vec(py, s)))
    }

    /// Resume state as a dict (`None` before the first fit).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        match self.inner.state() {
            None => Ok(None),
            Some(s) => {
                let d = PyDict::new(py);
                d.set_item("log_hyperparameters", s.log_hyperparameters)?;
                d.set_item("n_fit", s.n_fit)?;
                d.set_item("n_refits", s.n_refits)?;
                Ok(Some(d))
            }
        }
    }

    /// Restore a state dict from `state()` after re-telling the same observations.
    fn set_state(&mut self, py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<()> {
        let theta: Vec<f64> = state
            .get_item("log_hyperparameters")?
            .ok_or_else(|| PyValueError::new_err("state: missing 'log_hyperparameters'"))?
            .extract()?;
        let n_fit: usize = state
            .get_item("n_fit")?
            .ok_or_else(|| PyValueError::new_err("state: missing 'n_fit'"))?
            .extract()?;
        let n_refits: usize = match state.get_item("n_refits")? {
            Some(v) => v.extract()?,
            None => 0,
        };
        let st = OptimizerState {
            log_hyperparameters: theta,
            n_fit,
            n_refits,
        };
        let inner = &mut self.inner;
        py.detach(|| inner.set_state(&st)).map_err(to_py_err)
    }

    /// Change the seed (redraws the initial design).
    fn set_seed(&mut self, seed: u64) -> PyResult<()> {
        self.inner.set_seed(seed).map_err(to_py_err)
    }

    /// Mark the first k initial-design points as handed out (resume).
    fn set_init_used(&mut self, k: usize) {
        self.inner.set_init_used(k)
    }

    /// The fitted model as a dict: `log_hyperparameters`, `X_unit` (n, d), `y_model` (n,),
    /// `lo`, `width`, `transform` (kind, shift, scale), `kernel`; `None` before any data.
    fn model<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let kernel = self.inner.config().kernel.name();
        let (lo, width) = {
            let (l, w) = self.inner.scaling();
            (l.to_vec(), w.to_vec())
        };
        let m = self.inner.model().map_err(to_py_err)?;
        let Some((gp, tr)) = m else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("log_hyperparameters", gp.log_hyperparameters())?;
        d.set_item("X_unit", gp.x_train().to_vec())?;
        d.set_item("y_model", gp.y_train().to_vec())?;
        d.set_item("dim", gp.dim())?;
        d.set_item("lo", lo)?;
        d.set_item("width", width)?;
        d.set_item("transform", tr.kind().name())?;
        d.set_item("shift", tr.shift())?;
        d.set_item("scale", tr.scale())?;
        d.set_item("kernel", kernel)?;
        Ok(Some(d))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyOptimizer>()?;
    Ok(())
}
