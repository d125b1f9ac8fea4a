"""Reference values for `crates/bo-core/tests/classifier.rs` from scikit-learn.

scikit-learn's `GaussianProcessClassifier` (binary, Laplace approximation, logit link,
zero prior mean, kernel `ConstantKernel * RBF`) with fixed hyperparameters (`optimizer=None`)
on a small seeded data set: the latent mode at the training points, the approximate log
marginal likelihood and its gradient in the log-hyperparameters, the latent mean and variance
at a few query points and `predict_proba`. The output is Rust source, pasted into the test.

Run: `python crates/bo-core/tests/data/gpc_reference.py` (needs numpy and scikit-learn).
"""

import numpy as np
import sklearn
from sklearn.gaussian_process import GaussianProcessClassifier
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

SIGNAL_VARIANCE = 2.5
LENGTHSCALES = [0.3, 0.6]


def data() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """16 training points in the unit square with 0/1 labels, and 5 query points."""
    rng = np.random.RandomState(0)
    x = rng.uniform(size=(16, 2))
    p = 1.0 / (1.0 + np.exp(-(4.0 * (x[:, 0] - 0.5) + 2.0 * np.sin(5.0 * x[:, 1]))))
    y = (rng.uniform(size=16) < p).astype(int)
    xq = rng.uniform(size=(5, 2))
    return x, y, xq


def rust_array(name: str, values: np.ndarray) -> str:
    """A Rust `pub const` array; floats in their shortest round-trip form (`repr`)."""
    kind = "f64" if values.dtype.kind == "f" else "u32"
    body = ", ".join(repr(v) for v in values.tolist())
    return f"pub const {name}: [{kind}; {values.size}] = [{body}];"


def main() -> None:
    x, y, xq = data()
    fixed = ConstantKernel(SIGNAL_VARIANCE, "fixed") * RBF(LENGTHSCALES, "fixed")
    gpc = GaussianProcessClassifier(kernel=fixed, optimizer=None).fit(x, y)
    est = gpc.base_estimator_
    mean, var = est.latent_mean_and_variance(xq)
    proba = gpc.predict_proba(xq)[:, 1]
    # The gradient needs free hyperparameters; theta = [log s_f^2, log l_1, log l_2].
    free = ConstantKernel(SIGNAL_VARIANCE) * RBF(LENGTHSCALES)
    gpc_free = GaussianProcessClassifier(kernel=free, optimizer=None).fit(x, y)
    _, grad = gpc_free.log_marginal_likelihood(gpc_free.kernel_.theta, eval_gradient=True)
    lines = [
        "/// Reference values printed by `crates/bo-core/tests/data/gpc_reference.py`",
        f"/// (scikit-learn {sklearn.__version__}, numpy {np.__version__}): "
        f'`GaussianProcessClassifier(ConstantKernel({SIGNAL_VARIANCE}, "fixed") *',
        f'/// RBF({LENGTHSCALES}, "fixed"), optimizer=None)`, binary Laplace, logit link, '
        "zero prior mean.",
        "mod sklearn_reference {",
        rust_array("X", x.ravel()),
        rust_array("Y", y.astype(np.uint32)),
        rust_array("XQ", xq.ravel()),
        "/// The latent mode at the training points (`base_estimator_.f_cached`).",
        rust_array("MODE", est.f_cached),
        "/// `log_marginal_likelihood_value_`.",
        f"pub const LML: f64 = {float(gpc.log_marginal_likelihood_value_)!r};",
        "/// `[∂/∂log s_f², ∂/∂log l_1, ∂/∂log l_2]` of the LML, scikit-learn's θ order.",
        rust_array("GRAD_LOG_SF2_L1_L2", np.asarray(grad)),
        "/// `latent_mean_and_variance(XQ)`.",
        rust_array("LATENT_MEAN", mean),
        rust_array("LATENT_VAR", var),
        "/// `predict_proba(XQ)[:, 1]`.",
        rust_array("PROBA", proba),
        "}",
    ]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
