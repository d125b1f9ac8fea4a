"""gaitbo: Bayesian optimization for robot gaits and controllers.

A Rust core (Gaussian processes with MAP hyperparameters, GP-UCB, DIRECT, L-BFGS-B) behind a
small Python front, reproducing Calandra et al., "Bayesian Gait Optimization for Bipedal
Locomotion" (2014).

Main entry points: :func:`minimize` (a loop over your objective), :class:`BayesOpt` (ask/tell,
for experiments outside Python's control), :class:`GaussianProcess`, and the inner optimizers
:func:`lbfgs` and :func:`direct`.
"""

from gaitbo import fox, journal, lab, plotting, problems, rmp, testfns
from gaitbo._bayesopt import BayesOpt, Config, Trial, TrialBatch
from gaitbo._core import __version__
from gaitbo._direct import direct
from gaitbo._gp import GaussianProcess, kernel_names
from gaitbo._lbfgs import lbfgs
from gaitbo._minimize import minimize
from gaitbo._result import OptimizeResult
from gaitbo.problems import StochasticLQR

__all__ = [
    "BayesOpt",
    "Config",
    "GaussianProcess",
    "OptimizeResult",
    "StochasticLQR",
    "Trial",
    "TrialBatch",
    "__version__",
    "direct",
    "fox",
    "journal",
    "kernel_names",
    "lab",
    "lbfgs",
    "minimize",
    "plotting",
    "problems",
    "rmp",
    "testfns",
]
