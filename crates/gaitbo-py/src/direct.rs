//! Bindings for `bo_core::direct` (the DIRECT optimizer) and `bo_problems::testfns` (benchmark
//! functions with known optima, class `TestFunction`).

use crate::convert::{CallbackError, to_py_err};
use bo_core::direct::{DirectOptions, SelectionRule};
use bo_problems::testfns;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// How many objective calls between two `check_signals` (Ctrl-C) checks.
const SIGNAL_EVERY: usize = 64;

fn non_negative(name: &'static str, v: i64) -> PyResult<usize> {
    usize::try_from(v).map_err(|_| {
        to_py_err(bo_core::Error::invalid(
            name,
            format!("must be >= 1, got {v}"),
        ))
    })
}

/// Minimize `fun(x) -> float` over `bounds` (a list of `(lo, hi)`) with DIRECT / DIRECT-L.
/// With `vectorized=True`, `fun(X)` gets an `(m, d)` array (all new points of an iteration)
/// and returns `m` values.
///
/// Returns a dict with `x` (ndarray), `fun`, `nfev`, `nit`, `status` (termination name),
/// `success` and `message`. An exception raised by `fun` propagates unchanged.
#[pyfunction]
#[pyo3(signature = (fun, bounds, *, max_evals=None, max_iter=1000, eps=1e-4, locally_biased=false,
                    f_min=None, f_min_rtol=1e-4, vol_tol=1e-16, len_tol=1e-6, rule="scipy",
                    vectorized=false))]
#[allow(clippy::too_many_arguments)]
fn direct<'py>(
    py: Python<'py>,
    fun: &Bound<'py, PyAny>,
    bounds: Vec<(f64, f64)>,
    max_evals: Option<i64>,
    max_iter: i64,
    eps: f64,
    locally_biased: bool,
    f_min: Option<f64>,
    f_min_rtol: f64,
    vol_tol: f64,
    len_tol: f64,
    rule: &str,
    vectorized: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let rule = match rule {
        "scipy" => SelectionRule::Scipy,
        "convex_hull" => SelectionRule::ConvexHull,
        other => {
            return Err(to_py_err(bo_core::Error::invalid(
                "rule",
                format!("must be 'scipy' or 'convex_hull', got {other:?}"),
            )));
        }
    };
    let opts = DirectOptions {
        max_evals: max_evals
            .map(|m| non_negative("max_evals", m))
            .transpose()?,
        max_iter: non_negative("max_iter", max_iter)?,
        eps,
        locally_biased,
        f_min,
        f_min_rtol,
        vol_tol,
        len_tol,
        rule,
        keep_best: 1,
    };
    let cb = CallbackError::default();
    let r = if vectorized {
        let d = bounds.len();
        bo_core::direct::minimize_batch(
            |xs, out| {
                // One Python call per iteration: Ctrl-C is checked every time.
                py.check_signals().map_err(|e| cb.stash(e))?;
                let m = out.len();
                let arr = PyArray1::from_slice(py, xs)
                    .reshape([m, d])
                    .map_err(|e| cb.stash(e))?;
                let v = fun.call1((arr,)).map_err(|e| cb.stash(e))?;
                let vals: Vec<f64> = match v.extract::<PyReadonlyArray1<'_, f64>>() {
                    Ok(a) => a.as_array().to_vec(),
                    Err(_) => v.extract().map_err(|e| cb.stash(e))?,
                };
                if vals.len() != m {
                    return Err(cb.stash(PyValueError::new_err(format!(
                        "invalid `fun`: vectorized objective returned {} values for {m} points",
                        vals.len()
                    ))));
                }
                out.copy_from_slice(&vals);
                Ok(())
            },
            &bounds,
            &opts,
        )
    } else {
        let mut calls = 0usize;
        bo_core::direct::minimize(
            |x| {
                calls += 1;
                if calls.is_multiple_of(SIGNAL_EVERY) {
                    py.check_signals().map_err(|e| cb.stash(e))?;
                }
                let arr = PyArray1::from_slice(py, x);
                let v = fun.call1((arr,)).map_err(|e| cb.stash(e))?;
                v.extract::<f64>().map_err(|e| cb.stash(e))
            },
            &bounds,
            &opts,
        )
    };
    let r = cb.finish(r)?;
    let out = PyDict::new(py);
    out.set_item("x", PyArray1::from_vec(py, r.x))?;
    out.set_item("fun", r.f)?;
    out.set_item("nfev", r.nfev)?;
    out.set_item("nit", r.nit)?;
    out.set_item("status", format!("{:?}", r.termination))?;
    out.set_item("success", r.termination.is_success())?;
    out.set_item("message", r.termination.message())?;
    Ok(out)
}

/// A benchmark function with known optimum: `TestFunction(name, dim=None)`.
#[pyclass(name = "TestFunction", module = "gaitbo._core", frozen)]
struct PyTestFunction {
    inner: testfns::TestFunction,
}

#[pymethods]
impl PyTestFunction {
    #[new]
    #[pyo3(signature = (name, dim=None))]
    fn new(name: &str, dim: Option<i64>) -> PyResult<Self> {
        let dim = dim.map(|d| non_negative("dim", d)).transpose()?;
        let inner = testfns::by_name_dim(name, dim).map_err(to_py_err)?;
        Ok(PyTestFunction { inner })
    }

    /// Name, as accepted by the constructor.
    #[getter]
    fn name(&self) -> &'static str {
        self.inner.name
    }

    /// Input dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim
    }

    /// Global minimum value.
    #[getter]
    fn f_opt(&self) -> f64 {
        self.inner.f_opt
    }

    /// Domain as a `(dim, 2)` array of `(lo, hi)` rows.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.inner.bounds.iter().map(|&(l, h)| vec![l, h]).collect();
        PyArray2::from_vec2(py, &rows)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// All global minimizers as a `(k, dim)` array.
    #[getter]
    fn x_opt<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray2::from_vec2(py, &self.inner.x_opt)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// Value at `x` (1-D, length `dim`).
    fn __call__(&self, x: &Bound<'_, PyAny>) -> PyResult<f64> {
        let v = if let Ok(a) = x.extract::<PyReadonlyArray1<'_, f64>>() {
            match a.as_slice() {
                Ok(s) => self.inner.value(s),
                Err(_) => self.inner.value(&a.as_array().to_vec()),
            }
        } else {
            let v: Vec<f64> = x.extract()?;
            self.inner.value(&v)
        };
        v.map_err(to_py_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "TestFunction(name={:?}, dim={}, f_opt={})",
            self.inner.name, self.inner.dim, self.inner.f_opt
        )
    }
}

/// Names of the benchmark functions, in registry order.
#[pyfunction]
fn testfn_names() -> Vec<&'static str> {
    testfns::NAMES.to_vec()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(direct, m)?)?;
    m.add_function(wrap_pyfunction!(testfn_names, m)?)?;
    m.add_class::<PyTestFunction>()?;
    Ok(())
}
