//! Bindings for `rmp_sim`: rhythmic motor primitives, their fits, the demonstration and the
//! three-link biped, wrapped by `gaitbo.rmp`. Nothing here calls back into Python; the walk
//! releases the GIL.

use bo_core::Error;
use nalgebra::{Vector2, Vector3};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rmp_sim::biped::BipedParams;
use rmp_sim::controller::{Controller, References};
use rmp_sim::demo::{DemoConfig, make_demonstration};
use rmp_sim::frequency::analyze;
use rmp_sim::lwr::{FitSpec, fit_least_squares, fit_lwr};
use rmp_sim::primitive::{Rhythmic, default_width};
use rmp_sim::walk::{WalkConfig, walk};

use crate::convert::to_py_err;

fn rows(x: &PyReadonlyArray2<'_, f64>) -> Vec<Vec<f64>> {
    x.as_array()
        .rows()
        .into_iter()
        .map(|r| r.to_vec())
        .collect()
}

fn to2<'py, const K: usize>(py: Python<'py>, v: &[[f64; K]]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((v.len(), K), |(i, j)| v[i][j]).into_pyarray(py)
}

fn vec3(name: &'static str, x: &PyReadonlyArray1<'_, f64>) -> PyResult<Vector3<f64>> {
    let v = x.as_array();
    if v.len() != 3 {
        return Err(to_py_err(Error::invalid(
            name,
            format!("need 3 values (theta1, theta2, theta3), got {}", v.len()),
        )));
    }
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn count(name: &'static str, v: i64) -> PyResult<usize> {
    usize::try_from(v)
        .map_err(|_| to_py_err(Error::invalid(name, format!("must be >= 0, got {v}"))))
}

/// The paper's demonstration: `(t (n,), noisy (3, n), clean (3, n))`, channels left leg,
/// right leg, torso (rad).
#[pyfunction]
#[pyo3(signature = (seed, amplitude, torso, period, dt, cycles, noise))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn rmp_demonstration<'py>(
    py: Python<'py>,
    seed: u64,
    amplitude: f64,
    torso: f64,
    period: f64,
    dt: f64,
    cycles: i64,
    noise: f64,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
)> {
    let cfg = DemoConfig {
        amplitude,
        torso,
        period,
        dt,
        cycles: count("cycles", cycles)?,
        noise,
    };
    let d = make_demonstration(&cfg, seed).map_err(to_py_err)?;
    let n = d.t.len();
    let noisy = Array2::from_shape_fn((3, n), |(c, k)| d.noisy[c][k]);
    let clean = Array2::from_shape_fn((3, n), |(c, k)| d.clean[c][k]);
    Ok((
        Array1::from_vec(d.t).into_pyarray(py),
        noisy.into_pyarray(py),
        clean.into_pyarray(py),
    ))
}

/// Frequency analysis of `y` (channels, samples): dict with `period`, `baseline`,
/// `amplitude`, `cos_coef`, `sin_coef`.
#[pyfunction]
fn rmp_analyze<'py>(
    py: Python<'py>,
    y: PyReadonlyArray2<'py, f64>,
    dt: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let sp = analyze(&rows(&y), dt).map_err(to_py_err)?;
    let d = PyDict::new(py);
    d.set_item("period", sp.period)?;
    d.set_item("baseline", Array1::from_vec(sp.baseline).into_pyarray(py))?;
    d.set_item("amplitude", Array1::from_vec(sp.amplitude).into_pyarray(py))?;
    d.set_item("cos_coef", Array1::from_vec(sp.cos_coef).into_pyarray(py))?;
    d.set_item("sin_coef", Array1::from_vec(sp.sin_coef).into_pyarray(py))?;
    Ok(d)
}

#[allow(clippy::too_many_arguments)]
fn primitive(
    weights: &PyReadonlyArray1<'_, f64>,
    tau: f64,
    g: f64,
    r: f64,
    alpha_z: f64,
    beta_z: Option<f64>,
    h: Option<f64>,
) -> PyResult<Rhythmic> {
    let w = weights.as_array().to_vec();
    let h = h.unwrap_or_else(|| default_width(w.len()));
    Rhythmic::with_gains(w, tau, g, r, alpha_z, beta_z.unwrap_or(alpha_z / 4.0), h)
        .map_err(to_py_err)
}

/// Roll out one primitive (eq. 11): `(q, qd, qdd)` at `t_k = k dt`, `k < n`.
#[pyfunction]
#[pyo3(signature = (weights, tau, g, r, q0, qd0, phi0, dt, n, alpha_z=25.0, beta_z=None, h=None, substeps=2))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn rmp_rollout<'py>(
    py: Python<'py>,
    weights: PyReadonlyArray1<'py, f64>,
    tau: f64,
    g: f64,
    r: f64,
    q0: f64,
    qd0: f64,
    phi0: f64,
    dt: f64,
    n: i64,
    alpha_z: f64,
    beta_z: Option<f64>,
    h: Option<f64>,
    substeps: i64,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let p = primitive(&weights, tau, g, r, alpha_z, beta_z, h)?;
    let ro = p
        .rollout(
            q0,
            qd0,
            phi0,
            dt,
            count("n", n)?,
            count("substeps", substeps)?,
        )
        .map_err(to_py_err)?;
    Ok((
        Array1::from_vec(ro.q).into_pyarray(py),
        Array1::from_vec(ro.qd).into_pyarray(py),
        Array1::from_vec(ro.qdd).into_pyarray(py),
    ))
}

/// Fit the weights of one primitive to the series `y` (rad, every `dt` s):
/// `method` "lwr" (locally weighted regression) or "least_squares".
#[pyfunction]
#[pyo3(signature = (y, dt, n_basis, tau, g, r, alpha_z=25.0, beta_z=None, h=None, phi0=0.0, method="lwr"))]
#[allow(clippy::too_many_arguments)]
fn rmp_fit<'py>(
    py: Python<'py>,
    y: PyReadonlyArray1<'py, f64>,
    dt: f64,
    n_basis: i64,
    tau: f64,
    g: f64,
    r: f64,
    alpha_z: f64,
    beta_z: Option<f64>,
    h: Option<f64>,
    phi0: f64,
    method: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let n_basis = count("n_basis", n_basis)?;
    let spec = FitSpec {
        n_basis,
        tau,
        g,
        r,
        alpha_z,
        beta_z: beta_z.unwrap_or(alpha_z / 4.0),
        h: h.unwrap_or_else(|| default_width(n_basis)),
        phi0,
    };
    let y = y.as_array().to_vec();
    let w = match method {
        "lwr" => fit_lwr(&y, dt, &spec),
        "least_squares" => fit_least_squares(&y, dt, &spec),
        other => Err(Error::invalid(
            "method",
            format!("must be 'lwr' or 'least_squares', got {other:?}"),
        )),
    }
    .map_err(to_py_err)?;
    Ok(Array1::from_vec(w).into_pyarray(py))
}

/// Walk the biped on the limit cycles of three primitives (rows of `weights`: left leg,
/// right leg, torso) with shared `tau`; returns a dict of the outcome and the recording.
#[pyfunction]
#[pyo3(signature = (weights, tau, g, r, alpha_z=25.0, beta_z=None, h=None, kp=1600.0, kd=80.0,
    max_steps=30, dt=1e-3, theta1_dot0=1.0, max_step_time=3.0, min_hip_height=0.7,
    max_torso=1.3962634015954636, mid_stance=0.75, record_every=10, n_grid=512, settle_cycles=6))]
#[allow(clippy::too_many_arguments)]
fn biped_walk<'py>(
    py: Python<'py>,
    weights: PyReadonlyArray2<'py, f64>,
    tau: f64,
    g: PyReadonlyArray1<'py, f64>,
    r: PyReadonlyArray1<'py, f64>,
    alpha_z: f64,
    beta_z: Option<f64>,
    h: Option<f64>,
    kp: f64,
    kd: f64,
    max_steps: i64,
    dt: f64,
    theta1_dot0: f64,
    max_step_time: f64,
    min_hip_height: f64,
    max_torso: f64,
    mid_stance: f64,
    record_every: i64,
    n_grid: i64,
    settle_cycles: i64,
) -> PyResult<Bound<'py, PyDict>> {
    let w = rows(&weights);
    let (g, r) = (g.as_array().to_vec(), r.as_array().to_vec());
    if w.len() != 3 || g.len() != 3 || r.len() != 3 {
        return Err(to_py_err(Error::invalid(
            "weights",
            format!(
                "need 3 rows (left, right, torso) and 3 baselines/amplitudes, got {}, {}, {}",
                w.len(),
                g.len(),
                r.len()
            ),
        )));
    }
    let beta = beta_z.unwrap_or(alpha_z / 4.0);
    let nb = w[0].len();
    let hh = h.unwrap_or_else(|| default_width(nb));
    let mut prims = Vec::new();
    for c in 0..3 {
        prims.push(
            Rhythmic::with_gains(w[c].clone(), tau, g[c], r[c], alpha_z, beta, hh)
                .map_err(to_py_err)?,
        );
    }
    let cfg = WalkConfig {
        max_steps: count("max_steps", max_steps)?,
        dt,
        theta1_dot0,
        max_step_time,
        min_hip_height,
        max_torso,
        mid_stance,
        record_every: count("record_every", record_every)?,
    };
    let (n_grid, settle) = (
        count("n_grid", n_grid)?,
        count("settle_cycles", settle_cycles)?,
    );
    let res = py
        .detach(|| {
            let refs =
                References::from_primitives(&prims[0], &prims[1], &prims[2], n_grid, settle)?;
            let ctrl = Controller::new(refs, kp, kd)?;
            walk(&BipedParams::default(), &ctrl, &cfg)
        })
        .map_err(to_py_err)?;
    let d = PyDict::new(py);
    d.set_item("steps", res.steps)?;
    d.set_item("fell", res.fell)?;
    d.set_item("reason", res.reason)?;
    d.set_item("duration", res.duration)?;
    d.set_item("distance", res.distance)?;
    d.set_item("max_torque", res.max_torque)?;
    d.set_item(
        "step_times",
        Array1::from_vec(res.step_times).into_pyarray(py),
    )?;
    d.set_item(
        "step_lengths",
        Array1::from_vec(res.step_lengths).into_pyarray(py),
    )?;
    d.set_item(
        "post_impact_speed",
        Array1::from_vec(res.post_impact_speed).into_pyarray(py),
    )?;
    d.set_item("t", Array1::from_vec(res.t).into_pyarray(py))?;
    d.set_item("q", to2(py, &res.q))?;
    d.set_item("q_physical", to2(py, &res.q_physical))?;
    d.set_item("q_reference", to2(py, &res.q_reference))?;
    d.set_item("u", to2(py, &res.u))?;
    d.set_item("points", to2(py, &res.points))?;
    d.set_item(
        "stance_left",
        Array1::from_vec(res.stance_left).into_pyarray(py),
    )?;
    Ok(d)
}

/// Swing-phase accelerations `q''` (rad/s^2) of the default biped.
#[pyfunction]
fn biped_accel<'py>(
    py: Python<'py>,
    q: PyReadonlyArray1<'py, f64>,
    qd: PyReadonlyArray1<'py, f64>,
    u: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (q, qd) = (vec3("q", &q)?, vec3("qd", &qd)?);
    let u = u.as_array();
    if u.len() != 2 {
        return Err(to_py_err(Error::invalid(
            "u",
            format!("need 2 torques, got {}", u.len()),
        )));
    }
    let a = BipedParams::default()
        .accel(&q, &qd, &Vector2::new(u[0], u[1]))
        .map_err(to_py_err)?;
    Ok(Array1::from_vec(a.iter().copied().collect()).into_pyarray(py))
}

/// Total energy (J) of the default biped, stance foot at height 0.
#[pyfunction]
fn biped_energy(q: PyReadonlyArray1<'_, f64>, qd: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
    Ok(BipedParams::default().energy(&vec3("q", &q)?, &vec3("qd", &qd)?))
}

/// Impact map of the default biped: `(q_plus, qd_plus)` after relabelling.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn biped_impact<'py>(
    py: Python<'py>,
    q: PyReadonlyArray1<'py, f64>,
    qd: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
    let imp = BipedParams::default()
        .impact(&vec3("q", &q)?, &vec3("qd", &qd)?)
        .map_err(to_py_err)?;
    Ok((
        Array1::from_vec(imp.q.iter().copied().collect()).into_pyarray(py),
        Array1::from_vec(imp.qd.iter().copied().collect()).into_pyarray(py),
    ))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(rmp_demonstration, m)?)?;
    m.add_function(wrap_pyfunction!(rmp_analyze, m)?)?;
    m.add_function(wrap_pyfunction!(rmp_rollout, m)?)?;
    m.add_function(wrap_pyfunction!(rmp_fit, m)?)?;
    m.add_function(wrap_pyfunction!(biped_walk, m)?)?;
    m.add_function(wrap_pyfunction!(biped_accel, m)?)?;
    m.add_function(wrap_pyfunction!(biped_energy, m)?)?;
    m.add_function(wrap_pyfunction!(biped_impact, m)?)?;
    Ok(())
}
