//! Bindings for `bo_problems::lqr`: the class `gaitbo._core.StochasticLqr` (wrapped by
//! `gaitbo.problems.StochasticLQR`, which normalizes array arguments first).

use bo_problems::lqr::{LqrConfig, StochasticLqr};
use nalgebra::DMatrix;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::convert::to_py_err;

fn to_dmatrix(x: &PyReadonlyArray2<'_, f64>) -> DMatrix<f64> {
    let v = x.as_array();
    DMatrix::from_fn(v.nrows(), v.ncols(), |i, j| v[[i, j]])
}

fn to_numpy<'py>(py: Python<'py>, x: &DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn(x.shape(), |(i, j)| x[(i, j)]).into_pyarray(py)
}

/// The stochastic LQR of Calandra et al. (2014), Section 3.1 (see `bo_problems::lqr`).
///
/// Missing matrices default to: `A`, `B` the 2-state, 4-control defaults; `Q = I_n`,
/// `R = 0.1 I_m`, `W = 0.01 I_n` for the dimensions of the given `A`, `B`.
#[pyclass(name = "StochasticLqr", module = "gaitbo._core", frozen)]
pub struct PyStochasticLqr {
    inner: StochasticLqr,
}

#[pymethods]
impl PyStochasticLqr {
    #[new]
    #[pyo3(signature = (a=None, b=None, q=None, r=None, w=None, horizon=1000, bounds=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        a: Option<PyReadonlyArray2<'_, f64>>,
        b: Option<PyReadonlyArray2<'_, f64>>,
        q: Option<PyReadonlyArray2<'_, f64>>,
        r: Option<PyReadonlyArray2<'_, f64>>,
        w: Option<PyReadonlyArray2<'_, f64>>,
        horizon: i64,
        bounds: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<Self> {
        let defaults = LqrConfig::default();
        let a = a.map(|x| to_dmatrix(&x)).unwrap_or(defaults.a);
        let b = b.map(|x| to_dmatrix(&x)).unwrap_or(defaults.b);
        let (n, m) = (a.nrows(), b.ncols());
        let q = q
            .map(|x| to_dmatrix(&x))
            .unwrap_or_else(|| DMatrix::identity(n, n));
        let r = r
            .map(|x| to_dmatrix(&x))
            .unwrap_or_else(|| DMatrix::identity(m, m) * 0.1);
        let w = w
            .map(|x| to_dmatrix(&x))
            .unwrap_or_else(|| DMatrix::identity(n, n) * 0.01);
        let horizon = usize::try_from(horizon).map_err(|_| {
            to_py_err(bo_core::Error::invalid(
                "horizon",
                format!("must be at least 1, got {horizon}"),
            ))
        })?;
        let bounds = match bounds {
            None => None,
            Some(bd) => {
                let v = bd.as_array();
                if v.ncols() != 2 {
                    return Err(to_py_err(bo_core::Error::invalid(
                        "bounds",
                        format!("must have shape (d, 2), got {:?}", v.shape()),
                    )));
                }
                Some((0..v.nrows()).map(|i| (v[[i, 0]], v[[i, 1]])).collect())
            }
        };
        let inner = StochasticLqr::new(LqrConfig {
            a,
            b,
            q,
            r,
            w,
            horizon,
            bounds,
        })
        .map_err(to_py_err)?;
        Ok(PyStochasticLqr { inner })
    }

    /// One noisy rollout: log(J / N) (eq. 10), deterministic for `seed`.
    fn evaluate(&self, theta: PyReadonlyArray1<'_, f64>, seed: u64) -> PyResult<f64> {
        let theta = theta.as_array().to_vec();
        self.inner.evaluate(&theta, seed).map_err(to_py_err)
    }

    /// `evaluate` for each row of `thetas` (k, d) with `seeds[i]`, in parallel, GIL released.
    fn evaluate_many<'py>(
        &self,
        py: Python<'py>,
        thetas: PyReadonlyArray2<'py, f64>,
        seeds: PyReadonlyArray1<'py, u64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let thetas = to_dmatrix(&thetas);
        let seeds = seeds.as_array().to_vec();
        let inner = &self.inner;
        let out = py
            .detach(|| inner.evaluate_many(&thetas, &seeds))
            .map_err(to_py_err)?;
        Ok(Array1::from_vec(out).into_pyarray(py))
    }

    /// Exact E[J] (saturates at the largest float for unstable gains).
    fn expected_cost(&self, theta: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
        let theta = theta.as_array().to_vec();
        self.inner.expected_cost(&theta).map_err(to_py_err)
    }

    /// Exact log E[J] (finite for every finite gain).
    fn log_expected_cost(&self, theta: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
        let theta = theta.as_array().to_vec();
        self.inner.log_expected_cost(&theta).map_err(to_py_err)
    }

    /// Exact log(E[J] / N).
    fn expected_log_cost(&self, theta: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
        let theta = theta.as_array().to_vec();
        self.inner.expected_log_cost(&theta).map_err(to_py_err)
    }

    /// Spectral radius of A + BL.
    fn spectral_radius(&self, theta: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
        let theta = theta.as_array().to_vec();
        self.inner.spectral_radius(&theta).map_err(to_py_err)
    }

    /// The stationary optimal gain L* (m, n) from the DARE, for u = L x.
    fn optimal_gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self.inner.optimal_gain().map_err(to_py_err)?;
        Ok(to_numpy(py, &g))
    }

    /// vec(L*) in row-major order, shape (m*n,).
    fn optimal_theta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = self.inner.optimal_theta().map_err(to_py_err)?;
        Ok(Array1::from_vec(t).into_pyarray(py))
    }

    /// The stabilizing DARE solution P (n, n).
    fn riccati_solution<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = self.inner.dare().map_err(to_py_err)?;
        Ok(to_numpy(py, &s.p))
    }

    /// The box, shape (d, 2).
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let b = self.inner.bounds();
        Array2::from_shape_fn((b.len(), 2), |(i, j)| if j == 0 { b[i].0 } else { b[i].1 })
            .into_pyarray(py)
    }

    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    #[getter]
    fn state_dim(&self) -> usize {
        self.inner.state_dim()
    }

    #[getter]
    fn control_dim(&self) -> usize {
        self.inner.control_dim()
    }

    #[getter]
    fn horizon(&self) -> usize {
        self.inner.horizon()
    }

    #[getter(A)]
    fn a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.a())
    }

    #[getter(B)]
    fn b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.b())
    }

    #[getter(Q)]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.q())
    }

    #[getter(R)]
    fn r<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.r())
    }

    #[getter(W)]
    fn w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_numpy(py, self.inner.w())
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyStochasticLqr>()?;
    Ok(())
}
