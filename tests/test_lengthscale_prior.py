"""``lengthscale_prior``: the log-normal MAP prior on the length-scales (unit-cube units)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from gaitbo import BayesOpt, minimize


def _smooth(x):
    x = np.asarray(x, float)
    return float(np.sin(3.0 * x[0]) + 0.5 * np.cos(2.0 * x[1]))


def _fit(lengthscale_prior, n=15, seed=3):
    opt = BayesOpt([(0.0, 2.0)] * 2, n_init=n, seed=seed, lengthscale_prior=lengthscale_prior)
    for _ in range(n):
        x = opt.ask()
        opt.tell(x, _smooth(x))
    return opt


@pytest.mark.parametrize(
    "bad", ["wide", (0.0, 1.0), (0.5,), (0.5, -1.0), (math.nan, 1.0), (0.5, math.inf), 3.0]
)
def test_bad_lengthscale_prior_names_the_argument(bad):
    with pytest.raises(ValueError, match="lengthscale_prior"):
        BayesOpt([(0.0, 1.0)], seed=0, lengthscale_prior=bad)
    with pytest.raises(ValueError, match="lengthscale_prior"):
        minimize(_smooth, [(0.0, 1.0)] * 2, n_evals=3, seed=0, lengthscale_prior=bad)


def test_a_tight_prior_pins_the_map_lengthscales():
    # A prior of log std 0.01 around 0.05 (box units) dominates the likelihood of 15 points:
    # the MAP length-scales sit at its median, far from what the data alone choose.
    free = _fit(None).model.hyperparameters["lengthscales"]
    pinned = _fit((0.05, 0.01)).model.hyperparameters["lengthscales"]
    np.testing.assert_allclose(pinned, 0.05, rtol=0.05)
    assert np.all(free > 0.2), free


def test_dim_scaled_is_hvarfner_et_al():
    # Hvarfner, Hellsten & Nardi (ICML 2024): log l ~ N(sqrt(2) + log(d)/2, 3), by hand for
    # d = 1, 8, 20: exp(1.41421) = 4.1133, exp(2.45393) = 11.6334, exp(2.91208) = 18.3956.
    # (the medians themselves are checked in bo_core::settings' tests)
    # and it reaches the fit: longer length-scales than the default prior on the same data
    wide = _fit("dim-scaled").model.hyperparameters["lengthscales"]
    default = _fit(None).model.hyperparameters["lengthscales"]
    assert np.all(wide >= default), (wide, default)


def test_prior_is_recorded_in_the_journal_and_resumed(tmp_path):
    path = tmp_path / "j.jsonl"
    straight = BayesOpt([(0.0, 2.0)] * 2, n_init=2, seed=1, lengthscale_prior=(0.3, 0.5))
    opt = BayesOpt([(0.0, 2.0)] * 2, n_init=2, seed=1, journal=path, lengthscale_prior=(0.3, 0.5))
    for _ in range(4):
        x = opt.ask()
        opt.tell(x, _smooth(x))
        xs = straight.ask()
        straight.tell(xs, _smooth(xs))
    again = BayesOpt.resume(path)
    assert again.lengthscale_prior == [0.3, 0.5]
    np.testing.assert_array_equal(again.ask(), straight.ask())


def _noisy_3d_lengthscales(prior, seed, n=40):
    # One strong input and two weaker ones, noise std 0.3 (about a third of the signal's).
    rng = np.random.default_rng(seed)
    opt = BayesOpt([(0.0, 1.0)] * 3, n_init=n, seed=seed, lengthscale_prior=prior)
    for _ in range(n):
        x = opt.ask()
        y = np.sin(6 * x[0]) + 0.4 * np.cos(5 * x[1]) + 0.4 * np.cos(5 * x[2])
        opt.tell(x, float(y + 0.3 * rng.standard_normal()))
    return opt.model.hyperparameters["lengthscales"]


def test_the_default_is_narrow_under_noise_and_wide_when_deterministic():
    # The default is exactly (0.3, 0.5) when the noise is estimated, (0.5, 1) when the
    # objective is declared deterministic: the same asks as the explicit pairs.
    def asks(**kw):
        opt = BayesOpt([(0.0, 2.0)] * 2, n_init=3, seed=4, **kw)
        xs = []
        for _ in range(8):
            x = opt.ask()
            opt.tell(x, _smooth(x))
            xs.append(x)
        return np.array(xs)

    np.testing.assert_array_equal(asks(), asks(lengthscale_prior=(0.3, 0.5)))
    det = {"min_noise_variance": 1e-14}
    np.testing.assert_array_equal(asks(**det), asks(lengthscale_prior=(0.5, 1.0), **det))
    assert not np.array_equal(asks(), asks(lengthscale_prior=(0.5, 1.0)))


def test_under_noise_the_default_keeps_weak_inputs_relevant():
    # The failure the narrow default prevents: with the noise variance free, the wide prior
    # lets the fit lengthen a weaker input's length-scale (explaining its effect as noise).
    narrow = [_noisy_3d_lengthscales(None, s).max() for s in range(6)]
    wide = [_noisy_3d_lengthscales((0.5, 1.0), s).max() for s in range(6)]
    assert sum(n < w for n, w in zip(narrow, wide)) >= 4, (narrow, wide)
    assert np.mean(narrow) < 0.85 * np.mean(wide), (narrow, wide)


@pytest.mark.parametrize(
    "bad", ["wide", "12", (0.0, 1.0), (1e-2,), (1e-2, -1.0), (math.nan, 1.0), 3.0]
)
def test_bad_noise_prior_names_the_argument(bad):
    with pytest.raises(ValueError, match="noise_prior"):
        BayesOpt([(0.0, 1.0)], seed=0, noise_prior=bad)
    with pytest.raises(ValueError, match="noise_prior"):
        minimize(_smooth, [(0.0, 1.0)] * 2, n_evals=3, seed=0, noise_prior=bad)


def test_a_tight_noise_prior_pins_the_map_noise_and_is_journaled(tmp_path):
    # Noisy data (std 0.3 on a signal of std ~0.8): the default prior lets the data choose a
    # noise variance well above 1e-3; a prior of log std 0.01 around 1e-3 holds it there.
    free = _noisy_fit(None, 0.3, 25, 0).model.hyperparameters["noise_variance"]
    path = tmp_path / "j.jsonl"
    pinned = _noisy_fit((1e-3, 0.01), 0.3, 25, 0, journal=path)
    assert pinned.model.hyperparameters["noise_variance"] == pytest.approx(1e-3, rel=0.05)
    assert free > 1e-2, free
    again = BayesOpt.resume(path)
    assert again.noise_prior == [1e-3, 0.01]
    np.testing.assert_array_equal(again.ask(), pinned.ask())


def _noisy_fit(noise_prior, sd, n, seed, journal=None):
    rng = np.random.default_rng(seed)
    opt = BayesOpt(
        [(0.0, 2.0)] * 2, n_init=n, seed=seed + 3, noise_prior=noise_prior, journal=journal
    )
    for _ in range(n):
        x = opt.ask()
        opt.tell(x, _smooth(x) + sd * float(rng.standard_normal()))
    return opt


def test_noise_prior_low_is_the_documented_pair_and_is_journaled(tmp_path):
    path = tmp_path / "j.jsonl"
    low = _noisy_fit("low", 0.1, 20, 0, journal=path)
    pair = _noisy_fit((1e-3, 0.5), 0.1, 20, 0)
    again = BayesOpt.resume(path)
    assert low.noise_prior == again.noise_prior == "low"
    for key, value in pair.model.hyperparameters.items():
        np.testing.assert_array_equal(low.model.hyperparameters[key], value)
    x = pair.ask()
    np.testing.assert_array_equal(low.ask(), x)
    np.testing.assert_array_equal(again.ask(), x)
    with pytest.raises(ValueError, match="noise_prior.*quiet"):
        BayesOpt([(0.0, 1.0)], noise_prior="quiet")


def test_noise_prior_low_is_wrong_for_a_noisy_objective():
    # Why "low" is not the default (docs/design/priors.md, "The noise prior"): noise std 0.6 on a
    # signal of std ~0.8, 25 points. The default prior finds a noise variance of the order of
    # the truth (0.16-0.44 over seeds 0-9); "low" holds it at 1e-3 (at most 6e-3).
    for seed in range(3):
        free = _noisy_fit(None, 0.6, 25, seed).model.hyperparameters["noise_variance"]
        low = _noisy_fit("low", 0.6, 25, seed).model.hyperparameters["noise_variance"]
        assert free > 0.1, (seed, free)
        assert low < 0.01, (seed, low)
