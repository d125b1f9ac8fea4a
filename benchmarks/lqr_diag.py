"""Where does the LQR regret come from? One line per seed: regret of the recommendation, of the
best evaluated gain (exact), of the best observation; the recommendation regret after 50/100/150
evaluations. Usage:
    python benchmarks/lqr_diag.py "range(16)" "dict(output_transform='log-log-tail')"
(keywords of gaitbo.BayesOpt; evaluation k of seed s uses noise seed 1000 s + k + 1)."""

import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def one(args):
    seed, kw, n_evals = args
    from gaitbo import BayesOpt
    from gaitbo.problems import StochasticLQR

    p = StochasticLQR()
    fo = p.f_opt
    opt = BayesOpt(np.asarray(p.bounds), n_init=15, seed=seed, journal=None, **kw)
    X, Y, T = [], [], []
    asks = []
    checks = {}
    t0 = time.time()
    for k in range(n_evals):
        a = time.perf_counter()
        x = opt.ask()
        asks.append(time.perf_counter() - a)
        y = p.evaluate(x, seed=1000 * seed + k + 1)
        opt.tell(x, y)
        X.append(x)
        Y.append(y)
        T.append(p.expected_log_cost(x))
        if k + 1 in (50, 100, 150, n_evals):
            xr, m, s = opt.recommend()
            checks[k + 1] = p.expected_log_cost(xr) - fo
    el = time.time() - t0
    T = np.array(T)
    Y = np.array(Y)
    xr, m, s = opt.recommend()
    return dict(
        seed=seed,
        rec=p.expected_log_cost(xr) - fo,
        best_true=T.min() - fo,
        best_obs=T[np.argmin(Y)] - fo,
        checks=checks,
        nstable=int((T < 10).sum()),
        time=el,
        ask_med=float(np.median(asks[15:])) * 1e3,
        rec_mean=m - fo,
    )


if __name__ == "__main__":
    seeds = eval(sys.argv[1])
    kw = eval(sys.argv[2]) if len(sys.argv) > 2 else {}
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 215
    with ProcessPoolExecutor(2) as ex:
        rs = list(ex.map(one, [(s, kw, n) for s in seeds]))
    for r in rs:
        checks = " ".join(f"{k}:{v:.3f}" for k, v in r["checks"].items())
        print(
            f"seed {r['seed']}: rec {r['rec']:.4f} best_true {r['best_true']:.4f} "
            f"best_obs {r['best_obs']:.4f} postmean-fopt {r['rec_mean']:+.3f} checks {checks} "
            f"stable {r['nstable']} t {r['time']:.0f}s ask {r['ask_med']:.0f}ms"
        )
    rec = np.array([r["rec"] for r in rs])
    bt = np.array([r["best_true"] for r in rs])
    print(
        f"{kw}: rec mean {rec.mean():.4f} median {np.median(rec):.4f} | "
        f"best_true mean {bt.mean():.4f}"
    )
