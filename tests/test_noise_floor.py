"""``min_noise_variance``: the lower bound of the MAP noise variance (standardized units).

The default floor (1e-6) suits measured objectives; a deterministic one can lower it so that
the model may interpolate. Checked on the fitted hyperparameters, not on timings or regret.
"""

import math

import numpy as np
import pytest
from gaitbo import BayesOpt, minimize


def _smooth(x):
    x = np.asarray(x, dtype=float)
    return float(np.sin(3.0 * x[0]) + np.cos(2.0 * x[1]) + 0.5 * x[0] * x[1])


def _fitted_noise(opt):
    return float(opt.model.hyperparameters["noise_variance"])


def _run(fun, floor, n=25, seed=0):
    kw = {} if floor is None else {"min_noise_variance": floor}
    # The log tail throughout: with a deterministic floor "auto" would switch to the log-log
    # tail, and this test is about the floor, not the transform.
    opt = BayesOpt(
        [(0.0, 2.0)] * 2,
        n_init=6,
        seed=seed,
        direct_evals_per_dim=60,
        output_transform="log-tail",
        **kw,
    )
    for _ in range(n):
        x = opt.ask()
        opt.tell(x, fun(x))
    return opt


@pytest.mark.parametrize("bad", [0.0, -1e-9, math.nan, math.inf, 100.0, "1e-8", True])
def test_bad_min_noise_variance_names_the_argument(bad):
    with pytest.raises(ValueError, match="min_noise_variance"):
        BayesOpt([(0.0, 1.0)], seed=0, min_noise_variance=bad)
    with pytest.raises(ValueError, match="min_noise_variance"):
        minimize(_smooth, [(0.0, 1.0)] * 2, n_evals=3, seed=0, min_noise_variance=bad)


def test_default_floor_holds_and_a_lower_one_lets_deterministic_data_interpolate():
    default = _fitted_noise(_run(_smooth, None))
    low = _fitted_noise(_run(_smooth, 1e-14))
    assert default >= 1e-6 * (1 - 1e-9)
    assert low < 1e-7, low  # more than an order of magnitude below the default floor


def test_low_floor_still_finds_the_noise_of_noisy_data():
    rng = np.random.default_rng(3)

    def noisy(x):
        return _smooth(x) + 0.2 * float(rng.standard_normal())

    # Noise std 0.2 against an output std of about 0.7: a standardized noise variance of
    # order 0.1, far above the floor, which therefore must not be what the MAP estimate hits.
    assert _fitted_noise(_run(noisy, 1e-14, n=30)) > 1e-3


def test_floor_is_recorded_in_the_journal_and_resumed(tmp_path):
    path = tmp_path / "j.jsonl"
    opt = BayesOpt([(0.0, 2.0)] * 2, n_init=2, seed=1, journal=path, min_noise_variance=1e-12)
    for _ in range(3):
        x = opt.ask()
        opt.tell(x, _smooth(x))
    again = BayesOpt.resume(path)
    assert again.min_noise_variance == 1e-12
