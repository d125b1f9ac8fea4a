"""Signals during long Rust calls: the exception a signal handler raises while a study call
runs comes out of that call unchanged, and the interrupted call leaves the run as it was."""

import os
import signal
import threading

import numpy as np
import pytest
from gaitbo import BayesOpt


class Stop(Exception):
    """Raised by the test's signal handler."""


def _opt():
    rng = np.random.default_rng(5)
    X = rng.uniform(0, 1, (250, 2))
    y = np.cos(3 * X.sum(1))
    return BayesOpt([(0, 1)] * 2, n_init=0, seed=9, prior_data=(X, y))


@pytest.mark.skipif(not hasattr(signal, "SIGUSR1"), reason="needs SIGUSR1")
def test_a_handlers_exception_stops_a_batch_and_the_batch_is_withdrawn():
    expected = np.asarray(_opt().ask(3))
    opt = _opt()
    raised = []

    def handler(signum, frame):
        raised.append(Stop("from the handler"))
        raise raised[-1]

    old = signal.signal(signal.SIGUSR1, handler)
    try:
        # The batch (a MAP refit, then three acquisition searches) takes well over 0.05 s.
        threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGUSR1)).start()
        with pytest.raises(Stop) as info:
            opt.ask(3)
    finally:
        signal.signal(signal.SIGUSR1, old)
    assert info.value is raised[0]  # the handler's exception itself
    assert opt.trials() == []  # no trial of the batch stayed in the ledger
    np.testing.assert_array_equal(np.asarray(opt.ask(3)), expected)
    assert [t["id"] for t in opt.trials()] == [0, 1, 2]
