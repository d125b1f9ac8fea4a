//! Bindings for `bo_core::settings` and `bo_core::study`: `gaitbo.Config` and the run behind
//! `gaitbo.BayesOpt` (its trial ledger and model).
//!
//! Settings cross the boundary as JSON values (Python objects converted one by one, see
//! [`to_json`]), so every setting is validated once, in Rust, and every error names the
//! setting and the value.

use crate::convert::to_py_err;
use crate::signals::{Interruptible, run_interruptibly};
use bo_core::ledger::{Outcome, Trial};
use bo_core::optimizer::OptimizerState;
use bo_core::settings::{FIELDS, SETTINGS_VERSION, Settings};
use bo_core::study::Study;
use numpy::{PyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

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

/// A Python value as JSON: `None`, bool, int, float (non-finite ones become their `repr`, so
/// the setting's check names them), str, and lists/tuples of these; numpy scalars and arrays
/// through their `tolist()`.
fn to_json(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::Number(i.into()));
        }
        return Ok(Value::String(v.str()?.to_string()));
    }
    if v.is_instance_of::<PyFloat>() {
        let f: f64 = v.extract()?;
        return Ok(Number::from_f64(f)
            .map(Value::Number)
            .unwrap_or_else(|| Value::String(format!("{f}"))));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for item in v.try_iter()? {
            out.push(to_json(&item?)?);
        }
        return Ok(Value::Array(out));
    }
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return to_json(&plain);
        }
    }
    Err(PyTypeError::new_err(format!(
        "cannot use a {} as a setting value: {}",
        v.get_type().name()?,
        v.repr()?
    )))
}

/// JSON as a Python value (via the `json` module, so dicts and lists come out plain).
fn from_json<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    let json = py.import("json")?;
    json.call_method1("loads", (v.to_string(),))
}

/// Every setting of a run: its values, defaults, validation and journal form live in Rust
/// (`bo_core::settings`). Build it with keyword arguments: `Config(acquisition="ei")`.
#[pyclass(module = "gaitbo._core", name = "Config", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyConfig {
    inner: Settings,
}

#[pymethods]
impl PyConfig {
    #[new]
    #[pyo3(signature = (**settings))]
    fn new(settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut s = Settings::default();
        if let Some(kw) = settings {
            for (k, v) in kw.iter() {
                let name: String = k.extract()?;
                s.set(&name, &to_json(&v)?).map_err(to_py_err)?;
            }
        }
        s.validate().map_err(to_py_err)?;
        Ok(PyConfig { inner: s })
    }

    /// A copy with the given settings changed.
    #[pyo3(signature = (**settings))]
    fn replace(&self, settings: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut s = self.inner.clone();
        if let Some(kw) = settings {
            for (k, v) in kw.iter() {
                let name: String = k.extract()?;
                s.set(&name, &to_json(&v)?).map_err(to_py_err)?;
            }
        }
        s.validate().map_err(to_py_err)?;
        Ok(PyConfig { inner: s })
    }

    /// The value of setting `name`.
    fn get<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.inner.get(name).map_err(to_py_err)?)
    }

    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        match self.inner.get(name) {
            Ok(v) => from_json(py, &v),
            Err(_) => Err(pyo3::exceptions::PyAttributeError::new_err(format!(
                "Config has no setting {name:?}"
            ))),
        }
    }

    /// Every setting as a plain dict (the journal header's `config`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.inner.to_journal())
    }

    /// The settings that differ from `other`'s: a list of `(name, self's value, other's)`.
    fn diff<'py>(&self, py: Python<'py>, other: &PyConfig) -> PyResult<Vec<Bound<'py, PyTuple>>> {
        self.inner
            .diff(&other.inner)
            .into_iter()
            .map(|(name, a, b)| {
                PyTuple::new(
                    py,
                    [
                        name.into_pyobject(py)?.into_any(),
                        from_json(py, &a)?,
                        from_json(py, &b)?,
                    ],
                )
            })
            .collect()
    }

    /// The settings of a journal header's `config` dict written with `version` (1 for
    /// journals without a `config_version`); older forms are migrated.
    #[staticmethod]
    fn from_journal(config: &Bound<'_, PyAny>, version: u32) -> PyResult<Self> {
        let v = to_json_obj(config)?;
        Ok(PyConfig {
            inner: Settings::from_journal(&v, version).map_err(to_py_err)?,
        })
    }

    /// `(name, accepts, doc)` of every setting, in declaration order.
    #[staticmethod]
    fn fields() -> Vec<(&'static str, &'static str, &'static str)> {
        FIELDS.iter().map(|f| (f.name, f.accepts, f.doc)).collect()
    }

    /// The version of the serialized form this build writes.
    #[staticmethod]
    fn version() -> u32 {
        SETTINGS_VERSION
    }

    fn __repr__(&self) -> String {
        let d = Settings::default().to_journal();
        let v = self.inner.to_journal();
        let changed: Vec<String> = FIELDS
            .iter()
            .filter(|f| v[f.name] != d[f.name])
            .map(|f| format!("{}={}", f.name, v[f.name]))
            .collect();
        format!("Config({})", changed.join(", "))
    }
}

/// A dict (from a journal) as a JSON object.
fn to_json_obj(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    let d = v.cast::<PyDict>().map_err(|_| {
        PyValueError::new_err(format!(
            "config: need a dict, got {}",
            v.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    let mut m = Map::new();
    for (k, val) in d.iter() {
        m.insert(k.extract::<String>()?, to_json(&val)?);
    }
    Ok(Value::Object(m))
}

fn state_dict<'py>(py: Python<'py>, s: &OptimizerState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("log_hyperparameters", s.log_hyperparameters.clone())?;
    d.set_item("n_fit", s.n_fit)?;
    d.set_item("n_refits", s.n_refits)?;
    Ok(d)
}

fn state_from(state: &Bound<'_, PyDict>) -> PyResult<OptimizerState> {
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
    Ok(OptimizerState {
        log_hyperparameters: theta,
        n_fit,
        n_refits,
    })
}

fn outcome(y: Option<f64>, reason: Option<String>, falls: Option<(u32, u32)>) -> PyResult<Outcome> {
    let o = match y {
        Some(v) if v.is_finite() => Outcome {
            value: Some(v),
            reason,
            falls: None,
        },
        Some(v) => Outcome::failed(reason.or_else(|| Some(format!("non-finite value {v}")))),
        None => Outcome::failed(reason),
    };
    match falls {
        Some((k, m)) => o.with_falls(k, m).map_err(to_py_err),
        None => Ok(o),
    }
}

fn trial_dict<'py>(py: Python<'py>, t: &Trial) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", t.id)?;
    d.set_item("x", PyArray1::from_vec(py, t.x.clone()))?;
    d.set_item("source", t.source.name())?;
    d.set_item("status", t.state.name())?;
    d.set_item("y", t.outcome.as_ref().and_then(|o| o.value))?;
    d.set_item("reason", t.outcome.as_ref().and_then(|o| o.reason.clone()))?;
    d.set_item("falls", t.outcome.as_ref().and_then(|o| o.falls))?;
    let runs: Vec<(Option<f64>, Option<String>)> =
        t.runs.iter().map(|r| (r.value, r.reason.clone())).collect();
    d.set_item("runs", runs)?;
    Ok(d)
}

/// `(mean, std)` arrays.
type MeanStd<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A run of Bayesian optimization with its trial ledger (Rust core). Use `gaitbo.BayesOpt`,
/// which adds the journal.
#[pyclass(module = "gaitbo._core", name = "Study")]
pub struct PyStudy {
    inner: Study,
}

#[pymethods]
impl PyStudy {
    #[new]
    fn new(bounds: PyReadonlyArray2<'_, f64>, config: &PyConfig) -> PyResult<Self> {
        let b = bounds_from(&bounds)?;
        Ok(PyStudy {
            inner: Study::new(b, config.inner.clone()).map_err(to_py_err)?,
        })
    }

    /// The settings in force.
    #[getter]
    fn config(&self) -> PyConfig {
        PyConfig {
            inner: self.inner.settings().clone(),
        }
    }

    /// Input dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// Observations the model holds (prior data included).
    fn n_obs(&self) -> usize {
        self.inner.n_obs()
    }

    /// Finished evaluations (failed and retracted ones included).
    fn n_evaluated(&self) -> usize {
        self.inner.n_evaluated()
    }

    /// Prior data point (user units); each one replaces a point of the initial design.
    fn add_prior(&mut self, x: Vec<f64>, y: f64) -> PyResult<()> {
        self.inner.add_prior(&x, y).map_err(to_py_err)
    }

    /// Start the MAP fits from `log_hyperparameters` (Algorithm 1, line 2).
    fn warm_start(&mut self, log_hyperparameters: Vec<f64>) -> PyResult<()> {
        self.inner
            .warm_start(&log_hyperparameters)
            .map_err(to_py_err)
    }

    /// `n` trials: a list of dicts `id`, `x`, `source`, `info` (the suggestion: `kappa`,
    /// `mean`, `std`, `acquisition`, `lower95`, `upper95`, and `p_fall` with a fall model;
    /// `None` for a trial offered again)
    /// and `state` (the optimizer state to journal; `None` if there is nothing new).
    /// Ctrl-C stops it promptly with `KeyboardInterrupt`, handing out nothing: the next call
    /// returns the same trials.
    fn ask<'py>(&mut self, py: Python<'py>, n: usize) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let checkpoint = self.inner.ask_checkpoint();
        let inner = &mut self.inner;
        let run = run_interruptibly(py, |stop| inner.ask_with_interrupt(n, stop));
        if let (Some(_), Ok(_)) = (&run.signal, &run.result) {
            // The batch completed as the signal arrived: the signal wins, nothing is handed out.
            self.inner.undo_ask(checkpoint);
        }
        let asked = finish(run)?;
        let mut out = Vec::with_capacity(asked.len());
        for a in asked {
            let d = PyDict::new(py);
            d.set_item("id", a.id)?;
            d.set_item("x", PyArray1::from_vec(py, a.x))?;
            d.set_item("source", a.source.name())?;
            match &a.suggestion {
                Some(s) => {
                    let info = PyDict::new(py);
                    info.set_item("kappa", s.kappa)?;
                    info.set_item("mean", s.mean)?;
                    info.set_item("std", s.std)?;
                    info.set_item("acquisition", s.acquisition)?;
                    info.set_item("lower95", s.band95.0)?;
                    info.set_item("upper95", s.band95.1)?;
                    if let Some(p) = s.p_fall {
                        info.set_item("p_fall", p)?;
                    }
                    d.set_item("info", info)?;
                }
                None => d.set_item("info", py.None())?,
            }
            match &a.state {
                Some(s) => d.set_item("state", state_dict(py, s)?)?,
                None => d.set_item("state", py.None())?,
            }
            out.push(d);
        }
        Ok(out)
    }

    /// Id of the open trial at exactly `x`, `None` if none (an error if several share it).
    fn open_trial_at(&self, x: Vec<f64>) -> PyResult<Option<u64>> {
        self.inner.open_trial_at(&x).map_err(to_py_err)
    }

    /// A new trial for a point nobody asked for; returns its id.
    fn add_trial(&mut self, x: Vec<f64>, source: &str) -> PyResult<u64> {
        self.inner.add_trial(&x, source).map_err(to_py_err)
    }

    /// Re-create a journaled trial (resume).
    fn restore_trial(&mut self, id: u64, x: Vec<f64>, source: &str) -> PyResult<()> {
        self.inner.restore_trial(id, &x, source).map_err(to_py_err)
    }

    /// After the last `restore_trial`: mark the initial-design points they used.
    fn restored_design(&mut self) {
        self.inner.restored_design()
    }

    /// End a resume: the last recorded optimizer state, and re-offer open trials;
    /// `corrected_after`: a correction was recorded after that state.
    #[pyo3(signature = (state=None, corrected_after=false))]
    fn finish_restore(
        &mut self,
        py: Python<'_>,
        state: Option<&Bound<'_, PyDict>>,
        corrected_after: bool,
    ) -> PyResult<()> {
        let st = state.map(state_from).transpose()?;
        let inner = &mut self.inner;
        py.detach(|| inner.finish_restore(st.as_ref(), corrected_after))
            .map_err(to_py_err)
    }

    /// The result of open trial `id`: `y` (None or non-finite = failed), a reason, and
    /// optionally `falls = (k, m)`: k of its m runs fell.
    #[pyo3(signature = (id, y, reason=None, replay=false, falls=None))]
    fn tell(
        &mut self,
        id: u64,
        y: Option<f64>,
        reason: Option<String>,
        replay: bool,
        falls: Option<(u32, u32)>,
    ) -> PyResult<()> {
        self.inner
            .tell(id, outcome(y, reason, falls)?, replay)
            .map_err(to_py_err)
    }

    /// `(X (n, d) row-major list, k, m)`: the falls reported by finished trials, in tell order.
    fn fall_data(&self) -> (Vec<f64>, Vec<u32>, Vec<u32>) {
        self.inner.fall_data()
    }

    /// Withdraw the result of finished trial `id`.
    fn retract(&mut self, id: u64) -> PyResult<()> {
        self.inner.retract(id).map_err(to_py_err)
    }

    /// Replace the result of finished trial `id`.
    #[pyo3(signature = (id, y, reason=None, falls=None))]
    fn amend(
        &mut self,
        id: u64,
        y: Option<f64>,
        reason: Option<String>,
        falls: Option<(u32, u32)>,
    ) -> PyResult<()> {
        self.inner
            .amend(id, outcome(y, reason, falls)?)
            .map_err(to_py_err)
    }

    /// Give up open trial `id`.
    fn abandon(&mut self, id: u64) -> PyResult<()> {
        self.inner.abandon(id).map_err(to_py_err)
    }

    /// Record one run of open trial `id`.
    #[pyo3(signature = (id, y, reason=None))]
    fn add_run(&mut self, id: u64, y: Option<f64>, reason: Option<String>) -> PyResult<()> {
        self.inner
            .add_run(id, outcome(y, reason, None)?)
            .map_err(to_py_err)
    }

    /// Every trial as a dict (`id`, `x`, `source`, `status`, `y`, `reason`, `runs`).
    fn trials<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .ledger()
            .trials()
            .iter()
            .map(|t| trial_dict(py, t))
            .collect()
    }

    /// Trial `id` as a dict.
    fn trial<'py>(&self, py: Python<'py>, id: u64) -> PyResult<Bound<'py, PyDict>> {
        trial_dict(py, self.inner.trial(id).map_err(to_py_err)?)
    }

    /// Ids of the open trials, oldest first.
    fn open_ids(&self) -> Vec<u64> {
        self.inner.open_ids()
    }

    /// `(ids, values)`: what the model was told per finished trial, in order.
    fn model_values(&self) -> (Vec<u64>, Vec<f64>) {
        self.inner.model_values().iter().copied().unzip()
    }

    /// Value a failed trial is told at under `on_error="penalize"` now.
    fn penalty(&self) -> f64 {
        self.inner.penalty()
    }

    /// `(x, mean, std)` of the evaluated point with the lowest posterior mean.
    fn recommend<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, f64)> {
        let inner = &mut self.inner;
        let r = finish(run_interruptibly(py, |stop| {
            inner.recommend_with_interrupt(stop)
        }))?;
        Ok((PyArray1::from_vec(py, r.x), r.mean, r.std))
    }

    /// `P(fall | x)` of the fall model at points X (m, d); NaN without a fall model or fall
    /// data.
    fn fall_probability<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let xs = rows(&x, self.inner.dim(), "X")?;
        let inner = &mut self.inner;
        let p = finish(run_interruptibly(py, |stop| {
            inner.fall_probability_with_interrupt(&xs, stop)
        }))?;
        Ok(PyArray1::from_vec(py, p))
    }

    /// Posterior mean and std (user units) at points X (m, d).
    fn predict<'py>(
        &mut self,
        py: Python<'py>,
        x: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<MeanStd<'py>> {
        let xs = rows(&x, self.inner.dim(), "X")?;
        let inner = &mut self.inner;
        let (m, s) = finish(run_interruptibly(py, |stop| {
            inner.predict_with_interrupt(&xs, stop)
        }))?;
        Ok((PyArray1::from_vec(py, m), PyArray1::from_vec(py, s)))
    }

    /// Resume state as a dict (`None` before the first fit).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.inner.state().map(|s| state_dict(py, &s)).transpose()
    }

    /// The fitted model as a dict: `log_hyperparameters`, `X_unit` (n, d), `y_model` (n,),
    /// `lo`, `width`, `transform` (kind, shift, scale), `kernel`; `None` before any data.
    fn model<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let kernel = self.inner.optimizer().config().kernel.name();
        let (lo, width) = {
            let (l, w) = self.inner.optimizer().scaling();
            (l.to_vec(), w.to_vec())
        };
        // Fit (interruptibly) first; the second call only reads the up-to-date model.
        let inner = &mut self.inner;
        finish(run_interruptibly(py, |stop| {
            inner.model_with_interrupt(stop).map(|_| ())
        }))?;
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

/// The Python outcome of an interruptible call: the signal handler's exception if one was
/// raised (whatever the work returned), else the work's result.
fn finish<T>(run: Interruptible<T>) -> PyResult<T> {
    match run.signal {
        Some(e) => Err(e),
        None => run.result.map_err(to_py_err),
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyConfig>()?;
    m.add_class::<PyStudy>()?;
    Ok(())
}
