"""gaitbo.GaussianProcess against scikit-learn (fixed hyperparameters and maximum likelihood),
against its own many-restart optimum (MAP), closed forms, finite differences and bad input."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gaitbo._gp import GaussianProcess, default_bounds, default_prior, kernel_names
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, Matern, WhiteKernel
from sklearn.gaussian_process.kernels import ConstantKernel as C

LS_B = (1e-3, 1e3)
SF_B = (1e-4, 1e4)
SW_B = (1e-6, 1e2)


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


#: scikit-learn's form of every kernel the engine registers (a new kernel needs its line here).
SK_BASE = {
    "se_ard": RBF,
    "matern52": lambda *a, **k: Matern(*a, nu=2.5, **k),
    "matern32": lambda *a, **k: Matern(*a, nu=1.5, **k),
}
KERNELS = list(kernel_names())


def sk_kernel(kind, ls, sf2, sw2, fixed=True):
    b = "fixed" if fixed else None
    base = SK_BASE[kind]
    if fixed:
        return C(sf2, b) * base(ls, b) + WhiteKernel(sw2, b)
    return C(sf2, SF_B) * base(ls, LS_B) + WhiteKernel(sw2, SW_B)


def data(seed, n=50, d=3, noise=0.1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(size=(n, d))
    y = np.sin(3 * X[:, 0]) + X[:, 1] ** 2 - X[:, -1] + noise * rng.normal(size=n)
    return X, y


@pytest.mark.parametrize("kind", KERNELS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fixed_hyperparameters_match_sklearn(kind, seed):
    X, y = data(seed)
    rng = np.random.default_rng(100 + seed)
    ls = rng.uniform(0.2, 1.5, size=3)
    sf2, sw2 = rng.uniform(0.5, 2.0), rng.uniform(1e-3, 0.1)
    gp = GaussianProcess(
        kernel=kind, lengthscales=ls, signal_variance=sf2, noise_variance=sw2, optimize=False
    ).fit(X, y)
    sk = GaussianProcessRegressor(
        sk_kernel(kind, ls, sf2, sw2), optimizer=None, alpha=0.0, normalize_y=False
    ).fit(X, y)
    Xq = rng.uniform(-0.1, 1.1, size=(40, 3))
    mu_sk, std_sk = sk.predict(Xq, return_std=True)  # includes the WhiteKernel noise
    mu, std_noisy = gp.predict(Xq, return_std=True, include_noise=True)
    assert rel(mu, mu_sk) < 1e-8
    assert rel(std_noisy, std_sk) < 1e-8
    # Latent f: sklearn's variance minus the white noise.
    _, std_f = gp.predict(Xq, return_std=True)
    assert rel(std_f**2, std_sk**2 - sw2) < 1e-8
    assert rel(gp.log_marginal_likelihood(), sk.log_marginal_likelihood_value_) < 1e-8
    assert np.array_equal(gp.predict(Xq), mu)
    # Gradient of the LML against sklearn's (sklearn's theta is the same log space, in the
    # order [log s_f^2, log l_1..l_d, log s_w^2]).
    sk_free = GaussianProcessRegressor(
        sk_kernel(kind, ls, sf2, sw2, fixed=False), optimizer=None, alpha=0.0
    ).fit(X, y)
    lml, g_sk = sk_free.log_marginal_likelihood(sk_free.kernel_.theta, eval_gradient=True)
    g = gp.log_marginal_likelihood_gradient()
    g_ours_sk_order = np.concatenate([[g[3]], g[:3], [g[4]]])
    assert np.allclose(g_ours_sk_order, g_sk, rtol=1e-7, atol=1e-9)
    h = gp.hyperparameters
    assert np.array_equal(h["lengthscales"], ls)
    assert h["signal_variance"] == sf2 and h["noise_variance"] == sw2
    assert gp.jitter_ == 0.0


def problems():
    rng = np.random.default_rng(42)
    X1 = rng.uniform(size=(30, 2))
    y1 = np.sin(5 * X1[:, 0]) * np.cos(3 * X1[:, 1]) + 0.05 * rng.normal(size=30)
    X2 = rng.uniform(size=(50, 3))
    y2 = X2 @ np.array([1.0, -2.0, 0.5]) + np.sin(8 * X2[:, 2]) + 0.2 * rng.normal(size=50)
    X3 = rng.uniform(size=(40, 1))
    y3 = 0.3 * np.sin(10 * X3[:, 0]) + 1.0 * rng.normal(size=40)  # noise-dominated
    return [(X1, y1), (X2, y2), (X3, y3)]


@pytest.mark.parametrize("kind", KERNELS)
@pytest.mark.parametrize("idx", [0, 1, 2])
def test_maximum_likelihood_matches_or_beats_sklearn(kind, idx):
    X, y = problems()[idx]
    d = X.shape[1]
    sk = GaussianProcessRegressor(
        sk_kernel(kind, np.ones(d), 1.0, 1e-2, fixed=False),
        alpha=0.0,
        normalize_y=False,
        n_restarts_optimizer=9,
        random_state=0,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # sklearn's ConvergenceWarning at bounds
        sk.fit(X, y)
    gp = GaussianProcess(
        kernel=kind,
        prior=None,
        lengthscale_bounds=LS_B,
        signal_variance_bounds=SF_B,
        noise_variance_bounds=SW_B,
    ).fit(X, y)
    ours = gp.log_marginal_likelihood()
    assert ours >= sk.log_marginal_likelihood_value_ - 1e-3, (
        ours,
        sk.log_marginal_likelihood_value_,
    )
    assert gp.log_posterior() == ours
    # And our value is a real likelihood: sklearn evaluates the same number at our theta.
    th = gp.log_hyperparameters_
    sk_theta = np.concatenate([[th[d]], th[:d], [th[d + 1]]])
    assert abs(sk.log_marginal_likelihood(sk_theta) - ours) < 1e-8 * abs(ours) + 1e-10


@pytest.mark.parametrize("kind", KERNELS)
@pytest.mark.parametrize("idx", [0, 1, 2])
def test_map_default_restarts_reach_best_of_fifty(kind, idx):
    X, y = problems()[idx]
    y = (y - y.mean()) / y.std()  # the setting the defaults are made for
    gp5 = GaussianProcess(kernel=kind).fit(X, y)
    gp50 = GaussianProcess(kernel=kind, restarts=50, seed=7).fit(X, y)
    assert gp5.log_posterior() >= gp50.log_posterior() - 1e-3
    assert gp5.log_posterior() > gp5.log_marginal_likelihood() - 50  # prior is finite
    report = gp5.fit_report_
    assert report is not None and len(report["restart_log_posteriors"]) == 5
    assert abs(report["log_posterior"] - gp5.log_posterior()) < 1e-9


def test_map_log_posterior_is_lml_plus_gaussian_log_prior():
    X, y = problems()[1]
    gp = GaussianProcess(restarts=2).fit(X, (y - y.mean()) / y.std())
    th = gp.log_hyperparameters_
    p = default_prior()
    lp = 0.0
    for j, t in enumerate(th):
        key = "lengthscale" if j < 3 else ("signal_variance" if j == 3 else "noise_variance")
        med, s = p[key]
        lp += -0.5 * ((t - np.log(med)) / s) ** 2 - np.log(s * np.sqrt(2 * np.pi))
    assert abs(gp.log_posterior() - (gp.log_marginal_likelihood() + lp)) < 1e-9
    b = default_bounds()
    assert all(b["lengthscale"][0] <= v <= b["lengthscale"][1] for v in np.exp(th[:3]))


def test_add_observation_matches_full_fit():
    X, y = data(3, n=41)
    kw = dict(
        lengthscales=[0.4, 0.6, 0.8], signal_variance=1.2, noise_variance=1e-3, optimize=False
    )
    gp = GaussianProcess(**kw).fit(X[:30], y[:30])
    for i in range(30, 41):
        gp.add_observation(X[i], y[i])
    full = GaussianProcess(**kw).fit(X, y)
    Xq = np.random.default_rng(0).uniform(size=(25, 3))
    m1, s1 = gp.predict(Xq, return_std=True)
    m2, s2 = full.predict(Xq, return_std=True)
    assert np.max(np.abs(m1 - m2)) < 1e-10 and np.max(np.abs(s1 - s2)) < 1e-10
    assert abs(gp.log_marginal_likelihood() - full.log_marginal_likelihood()) < 1e-9
    assert np.array_equal(gp.X_train_, X) and np.array_equal(gp.y_train_, y)


def test_constant_mean_is_the_gls_estimate_and_fixed_mean_shifts():
    X, y = data(4, n=30)
    y = y + 5.0
    ls, sf2, sw2 = np.array([0.5, 0.5, 0.5]), 1.0, 0.01
    kw = dict(lengthscales=ls, signal_variance=sf2, noise_variance=sw2, optimize=False)
    gp = GaussianProcess(mean="constant", **kw).fit(X, y)
    K = C(sf2) * RBF(ls)
    Kmat = K(X) + sw2 * np.eye(30)
    ki_y, ki_1 = np.linalg.solve(Kmat, y), np.linalg.solve(Kmat, np.ones(30))
    c = ki_y.sum() / ki_1.sum()
    assert abs(gp.mean_value_ - c) < 1e-9
    # A fixed mean c equals a zero-mean GP on y - c, shifted back.
    fixed = GaussianProcess(mean=2.5, **kw).fit(X, y)
    zero = GaussianProcess(mean="zero", **kw).fit(X, y - 2.5)
    Xq = np.random.default_rng(1).uniform(size=(10, 3))
    assert np.allclose(fixed.predict(Xq), zero.predict(Xq) + 2.5, rtol=0, atol=1e-12)
    assert abs(fixed.log_marginal_likelihood() - zero.log_marginal_likelihood()) < 1e-10


def test_predict_with_gradients_matches_finite_differences():
    X, y = data(5, n=40)
    gp = GaussianProcess(kernel="matern52", restarts=2).fit(X, y)
    x = np.array([0.3, 0.6, 0.2])
    mu, var, dmu, dvar = gp.predict_with_gradients(x)
    m_b, s_b = gp.predict(x[None, :], return_std=True)
    assert abs(m_b[0] - mu) < 1e-12 and abs(s_b[0] ** 2 - var) < 1e-12
    h = 1e-6
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        mp, sp = gp.predict((x + e)[None, :], return_std=True)
        mm, sm = gp.predict((x - e)[None, :], return_std=True)
        assert abs((mp[0] - mm[0]) / (2 * h) - dmu[i]) < 1e-6 * max(1.0, abs(dmu[i]))
        assert abs((sp[0] ** 2 - sm[0] ** 2) / (2 * h) - dvar[i]) < 1e-6 * max(1.0, abs(dvar[i]))


def test_degenerate_data_gives_finite_predictions():
    X = np.full((1000, 2), 0.5)
    y = np.tile([0.0, 1.0], 500)
    gp = GaussianProcess(noise_variance=1e-16, optimize=False).fit(X, y)
    assert gp.jitter_ > 0
    mu, std = gp.predict(np.random.default_rng(0).uniform(size=(50, 2)), return_std=True)
    assert np.all(np.isfinite(mu)) and np.all(np.isfinite(std)) and np.all(std >= 0)
    one = GaussianProcess().fit([[0.2, 0.4]], [1.0])
    assert np.all(np.isfinite(one.predict([[0.2, 0.4], [0.9, 0.1]], return_std=True)[1]))
    flat = GaussianProcess(mean="constant").fit(
        np.random.default_rng(1).uniform(size=(20, 2)), np.full(20, 3.0)
    )
    assert np.allclose(flat.predict([[0.5, 0.5]]), 3.0)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: GaussianProcess().fit(np.zeros(5), np.zeros(5)), "X"),
        (lambda: GaussianProcess().fit([[0.0, np.nan]], [1.0]), "X"),
        (lambda: GaussianProcess().fit([[0.0, 1.0]], [np.inf]), "y"),
        (lambda: GaussianProcess().fit(np.zeros((3, 2)), np.zeros(4)), "y"),
        (lambda: GaussianProcess().fit(np.zeros((0, 2)), np.zeros(0)), "X"),
        (lambda: GaussianProcess(kernel="rbf").fit([[0.0]], [1.0]), "kernel"),
        (lambda: GaussianProcess(mean="linear").fit([[0.0]], [1.0]), "mean"),
        (lambda: GaussianProcess(lengthscales=[1.0, 2.0]).fit([[0.0]], [1.0]), "lengthscales"),
        (
            lambda: GaussianProcess(lengthscales=[-1.0], optimize=False).fit([[0.0]], [1.0]),
            "lengthscales",
        ),
        (
            lambda: GaussianProcess(noise_variance=0.0, optimize=False).fit([[0.0]], [1.0]),
            "noise_variance",
        ),
        (lambda: GaussianProcess(restarts=0).fit([[0.0]], [1.0]), "restarts"),
        (lambda: GaussianProcess(prior={"lengthscale": (-1.0, 1.0)}).fit([[0.0]], [1.0]), "prior"),
        (lambda: GaussianProcess(prior={"noise": (1.0, 1.0)}).fit([[0.0]], [1.0]), "prior"),
        (
            lambda: GaussianProcess(lengthscale_bounds=(2.0, 1.0)).fit([[0.0]], [1.0]),
            "lengthscale_bounds",
        ),
        (lambda: GaussianProcess().fit([[0.0]], [1.0]).predict([[0.0, 1.0]]), "X"),
        (lambda: GaussianProcess().fit([[0.0]], [1.0]).predict([[np.nan]]), "X"),
        (lambda: GaussianProcess().fit([[0.0]], [1.0]).predict([0.0]), "X"),
        (lambda: GaussianProcess().fit([[0.0]], [1.0]).add_observation([0.0, 1.0], 1.0), "x"),
        (lambda: GaussianProcess().fit([[0.0]], [1.0]).add_observation([np.nan], 1.0), "x"),
        (lambda: GaussianProcess().fit([[0.0]], [1.0]).add_observation([0.5], np.nan), "y"),
        (lambda: GaussianProcess().fit([[0.0]], [1.0]).predict_with_gradients([0.0, 1.0]), "x"),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_not_fitted_and_warm_start():
    with pytest.raises(RuntimeError, match="not fitted"):
        GaussianProcess().predict([[0.0]])
    X, y = problems()[0]
    y = (y - y.mean()) / y.std()
    gp = GaussianProcess(warm_start=True, restarts=1).fit(X[:25], y[:25])
    first = gp.log_hyperparameters_
    gp.fit(X, y)
    # The warm refit began at the previous optimum and ended near it.
    assert np.max(np.abs(gp.log_hyperparameters_ - first)) < 1.5
    assert gp.fit_report_["nfev"] >= 1


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 25),
    d=st.integers(1, 4),
    seed=st.integers(0, 2**31 - 1),
    kind=st.sampled_from(KERNELS),
    dup=st.booleans(),
)
def test_property_fixed_hyperparameters_match_sklearn(n, d, seed, kind, dup):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(n, d))
    if dup and n > 1:
        X[-1] = X[0]  # a repeated input
    y = rng.normal(size=n) * rng.uniform(0.1, 10)
    ls = rng.uniform(0.1, 3.0, size=d)
    sf2 = float(rng.uniform(0.1, 10))
    sw2 = float(sf2 * rng.uniform(1e-3, 0.5))
    gp = GaussianProcess(
        kernel=kind, lengthscales=ls, signal_variance=sf2, noise_variance=sw2, optimize=False
    ).fit(X, y)
    sk = GaussianProcessRegressor(sk_kernel(kind, ls, sf2, sw2), optimizer=None, alpha=0.0).fit(
        X, y
    )
    Xq = np.vstack([rng.uniform(-3, 3, size=(7, d)), X[:2]])
    mu, std = gp.predict(Xq, return_std=True, include_noise=True)
    mu_sk, std_sk = sk.predict(Xq, return_std=True)
    scale = max(1.0, float(np.max(np.abs(y))))
    assert np.allclose(mu, mu_sk, rtol=1e-8, atol=1e-9 * scale)
    assert np.allclose(std, std_sk, rtol=1e-7, atol=1e-9)
    assert abs(gp.log_marginal_likelihood() - sk.log_marginal_likelihood_value_) <= 1e-8 * max(
        1.0, abs(sk.log_marginal_likelihood_value_)
    )
    _, std_f = gp.predict(Xq, return_std=True)
    assert np.all(std_f >= 0) and np.all(std_f <= np.sqrt(sf2) * (1 + 1e-12))


def test_every_registered_kernel_has_a_scikit_learn_reference():
    assert KERNELS[:2] == ["se_ard", "matern52"] and "matern32" in KERNELS
    assert set(SK_BASE) == set(KERNELS)


@pytest.mark.parametrize("kind", KERNELS)
def test_every_registered_kernel_runs_bayesopt_and_minimize(kind, tmp_path):
    from gaitbo import BayesOpt, minimize
    from gaitbo.journal import read_journal

    def f(x):
        return float(np.sum((np.asarray(x) - 0.3) ** 2))

    res = minimize(f, [(0.0, 1.0)] * 2, n_evals=8, kernel=kind, seed=0, journal=tmp_path / "j")
    assert res.success and res.model.kernel == kind and res.optimizer.kernel == kind
    assert read_journal(tmp_path / "j").header["config"]["kernel"] == kind
    # The model the run reports is the engine's: its prediction at the evaluated points (in
    # model units) reproduces what BayesOpt predicts there (user units, transformed back).
    opt = BayesOpt.resume(tmp_path / "j", read_only=True)
    u = (res.x_iters - res.model.input_lo_) / res.model.input_width_
    assert np.allclose(np.argsort(res.model.predict(u)), np.argsort(opt.predict(res.x_iters)[0]))


def test_the_kernel_reaches_the_engine():
    # The same observations under each kernel give a different posterior: no kernel name is
    # silently mapped onto another.
    from gaitbo import BayesOpt

    X = np.random.default_rng(3).uniform(size=(6, 2))
    means = []
    for kind in KERNELS:
        opt = BayesOpt([(0.0, 1.0)] * 2, kernel=kind, seed=0, n_init=0)
        for x in X:
            opt.tell(x, float(np.sin(4 * x[0]) + x[1]))
        means.append(opt.predict([[0.5, 0.5], [0.9, 0.1]])[0])
    for i in range(len(KERNELS)):
        for j in range(i):
            assert not np.allclose(means[i], means[j], rtol=0, atol=1e-9), (KERNELS[i], KERNELS[j])


def test_an_unknown_kernel_is_refused_naming_every_known_one():
    from gaitbo import BayesOpt

    for make in (
        lambda: BayesOpt([(0.0, 1.0)], kernel="matern12"),
        lambda: GaussianProcess(kernel="matern12").fit([[0.0]], [1.0]),
    ):
        with pytest.raises(ValueError, match="kernel") as info:
            make()
        assert "matern12" in str(info.value)
        assert all(k in str(info.value) for k in KERNELS), str(info.value)
