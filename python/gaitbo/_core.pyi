"""Type stubs for the compiled extension ``gaitbo._core`` (private: import from ``gaitbo``)."""

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

__version__: str

# ---- direct ------------------------------------------------------------
def direct(
    fun: Callable[[npt.NDArray[np.float64]], Any],
    bounds: Sequence[tuple[float, float]],
    *,
    max_evals: int | None = None,
    max_iter: int = 1000,
    eps: float = 1e-4,
    locally_biased: bool = False,
    f_min: float | None = None,
    f_min_rtol: float = 1e-4,
    vol_tol: float = 1e-16,
    len_tol: float = 1e-6,
    rule: str = "scipy",
    vectorized: bool = False,
) -> dict[str, Any]:
    """DIRECT / DIRECT-L; keys x, fun, nfev, nit, status, success, message.

    With ``vectorized=True`` ``fun`` takes an ``(m, d)`` array and returns ``m`` values."""

def testfn_names() -> list[str]:
    """Names of the benchmark functions, in registry order."""

class TestFunction:
    """A benchmark function with known optimum (evaluated in Rust)."""

    def __init__(self, name: str, dim: int | None = None) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def f_opt(self) -> float: ...
    @property
    def bounds(self) -> npt.NDArray[np.float64]:
        """Shape (dim, 2): rows (lo, hi)."""
    @property
    def x_opt(self) -> npt.NDArray[np.float64]:
        """Shape (k, dim): all global minimizers."""
    def __call__(self, x: npt.ArrayLike) -> float: ...

# ---- gp ------------------------------------------------------------
def gp_default_prior() -> list[float]:
    """Default MAP prior: [mean, std] of log l, then of log s_f^2, then of log s_w^2."""

def gp_default_bounds() -> list[tuple[float, float]]:
    """Default (lower, upper) bounds: length-scale, signal variance, noise variance."""

def kernel_names() -> list[str]:
    """Names of the registered kernels, in registration order (what ``kernel=`` accepts)."""

class GpModel:
    """Exact GP posterior (bo_core::gp::GaussianProcess); wrapped by gaitbo.GaussianProcess."""

    def __init__(
        self,
        x: NDArray[np.float64],
        y: NDArray[np.float64],
        kernel: str,
        lengthscales: NDArray[np.float64],
        signal_variance: float,
        noise_variance: float,
        mean: str = "zero",
        mean_value: float = 0.0,
    ) -> None: ...
    def optimize(
        self,
        prior: list[float] | None,
        bounds: list[tuple[float, float]],
        restarts: int = 5,
        seed: int = 0,
    ) -> dict[str, Any]: ...
    def set_prior(self, prior: list[float] | None) -> None: ...
    def predict(
        self, x: NDArray[np.float64], include_noise: bool = False
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def predict_with_gradients(
        self, x: NDArray[np.float64]
    ) -> tuple[float, float, NDArray[np.float64], NDArray[np.float64]]: ...
    def add_observation(self, x: NDArray[np.float64], y: float) -> None: ...
    def set_hyperparameters(
        self, lengthscales: NDArray[np.float64], signal_variance: float, noise_variance: float
    ) -> None: ...
    def log_marginal_likelihood(self) -> float: ...
    def log_posterior(self) -> float: ...
    def log_marginal_likelihood_gradient(self) -> NDArray[np.float64]: ...
    def log_posterior_gradient(self) -> NDArray[np.float64]: ...
    @property
    def log_hyperparameters(self) -> NDArray[np.float64]: ...
    @property
    def lengthscales(self) -> NDArray[np.float64]: ...
    @property
    def signal_variance(self) -> float: ...
    @property
    def noise_variance(self) -> float: ...
    @property
    def mean_value(self) -> float: ...
    @property
    def jitter(self) -> float: ...
    @property
    def n(self) -> int: ...
    @property
    def dim(self) -> int: ...
    @property
    def kernel(self) -> str: ...
    @property
    def x_train(self) -> NDArray[np.float64]: ...
    @property
    def y_train(self) -> NDArray[np.float64]: ...

# ---- lbfgs ------------------------------------------------------------
def lbfgs_minimize(
    fun: Callable[[npt.NDArray[np.float64]], Any],
    x0: npt.NDArray[np.float64],
    jac: bool,
    bounds: Sequence[tuple[float, float]] | None,
    m: int,
    gtol: float,
    ftol: float,
    max_iter: int,
    max_fev: int,
) -> dict[str, Any]:
    """L-BFGS-B (bo_core::lbfgs). `fun(x) -> (f, grad ndarray[n] float64)` if jac else
    `-> float`; bounds use +-inf for a missing side. Returns a dict with keys x, fun, jac,
    grad_norm, nit, nfev, njev, status, success, message. Use gaitbo.lbfgs instead."""
    ...

# ---- lqr ------------------------------------------------------------
class StochasticLqr:
    """The stochastic LQR of Calandra et al. (2014), Section 3.1 (bo_core::lqr)."""

    def __init__(
        self,
        a: npt.NDArray[np.float64] | None = None,
        b: npt.NDArray[np.float64] | None = None,
        q: npt.NDArray[np.float64] | None = None,
        r: npt.NDArray[np.float64] | None = None,
        w: npt.NDArray[np.float64] | None = None,
        horizon: int = 1000,
        bounds: npt.NDArray[np.float64] | None = None,
    ) -> None: ...
    def evaluate(self, theta: npt.NDArray[np.float64], seed: int) -> float: ...
    def evaluate_many(
        self, thetas: npt.NDArray[np.float64], seeds: npt.NDArray[np.uint64]
    ) -> npt.NDArray[np.float64]: ...
    def expected_cost(self, theta: npt.NDArray[np.float64]) -> float: ...
    def log_expected_cost(self, theta: npt.NDArray[np.float64]) -> float: ...
    def expected_log_cost(self, theta: npt.NDArray[np.float64]) -> float: ...
    def spectral_radius(self, theta: npt.NDArray[np.float64]) -> float: ...
    def optimal_gain(self) -> npt.NDArray[np.float64]: ...
    def optimal_theta(self) -> npt.NDArray[np.float64]: ...
    def riccati_solution(self) -> npt.NDArray[np.float64]: ...
    @property
    def bounds(self) -> npt.NDArray[np.float64]: ...
    @property
    def dim(self) -> int: ...
    @property
    def state_dim(self) -> int: ...
    @property
    def control_dim(self) -> int: ...
    @property
    def horizon(self) -> int: ...
    @property
    def A(self) -> npt.NDArray[np.float64]: ...
    @property
    def B(self) -> npt.NDArray[np.float64]: ...
    @property
    def Q(self) -> npt.NDArray[np.float64]: ...
    @property
    def R(self) -> npt.NDArray[np.float64]: ...
    @property
    def W(self) -> npt.NDArray[np.float64]: ...

# ---- fox ------------------------------------------------------------------
def fox_simulate(
    params: Sequence[float], seed: int, options: dict[str, Any] | None = None
) -> dict[str, Any]: ...
def fox_simulate_batch(
    params: Sequence[Sequence[float]],
    seeds: Sequence[int],
    options: dict[str, Any] | None = None,
) -> list[dict[str, Any]]: ...
def fox_parameters() -> list[tuple[str, str, float, float, str]]: ...
def fox_hand_tuned() -> list[float]: ...
def fox_run_seed(seed: int, i: int) -> int: ...
def fox_defaults() -> dict[str, Any]: ...

# ---- optimizer ------------------------------------------------------------
class Config:
    """Every setting of a run (``bo_core::settings``); see ``gaitbo.Config``."""

    def __init__(
        self,
        *,
        acquisition: str = "gp-ucb",
        kappa: float | None = None,
        delta: float = 0.1,
        n_init: int | None = None,
        init: str = "uniform",
        seed: int | None = None,
        on_error: str = "penalize",
        kernel: str = "se_ard",
        refit_every: int = 1,
        refit_growth: float = 0.0,
        warm_refit_max_iter: int = 0,
        kappa_scale: float | None = None,
        output_transform: str = "auto",
        direct_evals_per_dim: int = 250,
        lbfgs_starts: int = 5,
        min_noise_variance: float = 1e-06,
        lengthscale_prior: str | Sequence[float] | None = None,
        noise_prior: str | Sequence[float] | None = None,
        fall_model: str = "gp-logit",
        fall_weight: bool | None = None,
        max_fall_risk: float | None = None,
        fall_prior_risk: float | None = None,
        recommend_fall_risk: float = 0.1,
        safe_points: Sequence[Sequence[float]] | None = None,
    ) -> None: ...
    def replace(self, **settings: Any) -> Config: ...
    def get(self, name: str) -> Any: ...
    def __getattr__(self, name: str) -> Any: ...
    def to_dict(self) -> dict[str, Any]: ...
    def diff(self, other: Config) -> list[tuple[str, Any, Any]]: ...
    @staticmethod
    def from_journal(config: dict[str, Any], version: int) -> Config: ...
    @staticmethod
    def fields() -> list[tuple[str, str, str]]: ...
    @staticmethod
    def version() -> int: ...

class Study:
    """A run with its trial ledger (Rust core); use ``gaitbo.BayesOpt``."""

    def __init__(self, bounds: NDArray[np.float64], config: Config) -> None: ...
    @property
    def config(self) -> Config: ...
    @property
    def dim(self) -> int: ...
    def n_obs(self) -> int: ...
    def n_evaluated(self) -> int: ...
    def add_prior(self, x: Sequence[float], y: float) -> None: ...
    def warm_start(self, log_hyperparameters: Sequence[float]) -> None: ...
    def ask(self, n: int) -> list[dict[str, Any]]: ...
    def open_trial_at(self, x: Sequence[float]) -> int | None: ...
    def add_trial(self, x: Sequence[float], source: str) -> int: ...
    def restore_trial(self, id: int, x: Sequence[float], source: str) -> None: ...
    def restored_design(self) -> None: ...
    def finish_restore(
        self, state: dict[str, Any] | None = None, corrected_after: bool = False
    ) -> None: ...
    def tell(
        self,
        id: int,
        y: float | None,
        reason: str | None = None,
        replay: bool = False,
        falls: tuple[int, int] | None = None,
    ) -> None: ...
    def fall_data(self) -> tuple[list[float], list[int], list[int]]:
        """``(X, k, m)``: points (n, d) row-major, falls and runs of the trials that reported
        falls, in tell order."""
    def retract(self, id: int) -> None: ...
    def amend(
        self,
        id: int,
        y: float | None,
        reason: str | None = None,
        falls: tuple[int, int] | None = None,
    ) -> None: ...
    def abandon(self, id: int) -> None: ...
    def add_run(self, id: int, y: float | None, reason: str | None = None) -> None: ...
    def trials(self) -> list[dict[str, Any]]: ...
    def trial(self, id: int) -> dict[str, Any]: ...
    def open_ids(self) -> list[int]: ...
    def model_values(self) -> tuple[list[int], list[float]]: ...
    def penalty(self) -> float: ...
    def recommend(self) -> tuple[NDArray[np.float64], float, float]: ...
    def fall_probability(self, x: NDArray[np.float64]) -> NDArray[np.float64]: ...
    def predict(
        self, x: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
    def state(self) -> dict[str, Any] | None: ...
    def model(self) -> dict[str, Any] | None: ...

# --- rhythmic motor primitives and the three-link biped (crates/gaitbo-py/src/rmp.rs) ---
def rmp_demonstration(
    seed: int,
    amplitude: float,
    torso: float,
    period: float,
    dt: float,
    cycles: int,
    noise: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def rmp_analyze(y: NDArray[np.float64], dt: float) -> dict[str, Any]: ...
def rmp_rollout(
    weights: NDArray[np.float64],
    tau: float,
    g: float,
    r: float,
    q0: float,
    qd0: float,
    phi0: float,
    dt: float,
    n: int,
    alpha_z: float = 25.0,
    beta_z: float | None = None,
    h: float | None = None,
    substeps: int = 2,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def rmp_fit(
    y: NDArray[np.float64],
    dt: float,
    n_basis: int,
    tau: float,
    g: float,
    r: float,
    alpha_z: float = 25.0,
    beta_z: float | None = None,
    h: float | None = None,
    phi0: float = 0.0,
    method: str = "lwr",
) -> NDArray[np.float64]: ...
def biped_walk(
    weights: NDArray[np.float64],
    tau: float,
    g: NDArray[np.float64],
    r: NDArray[np.float64],
    alpha_z: float = 25.0,
    beta_z: float | None = None,
    h: float | None = None,
    kp: float = 1600.0,
    kd: float = 80.0,
    max_steps: int = 30,
    dt: float = 1e-3,
    theta1_dot0: float = 1.0,
    max_step_time: float = 3.0,
    min_hip_height: float = 0.7,
    max_torso: float = 1.3962634015954636,
    mid_stance: float = 0.75,
    record_every: int = 10,
    n_grid: int = 512,
    settle_cycles: int = 6,
) -> dict[str, Any]: ...
def biped_accel(
    q: NDArray[np.float64], qd: NDArray[np.float64], u: NDArray[np.float64]
) -> NDArray[np.float64]: ...
def biped_energy(q: NDArray[np.float64], qd: NDArray[np.float64]) -> float: ...
def biped_impact(
    q: NDArray[np.float64], qd: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
