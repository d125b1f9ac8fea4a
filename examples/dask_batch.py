"""A batch run on a Dask cluster: ``minimize(..., batch_size=q, executor=...)``.

A ``distributed.LocalCluster`` stands in for a real cluster; for one, replace it by
``Client("tcp://scheduler-host:8786")`` (see docs/scaling.md). The GP fit and the choice of
points run here, in the client; only the evaluations go to the workers, ``q`` at a time.

    python examples/dask_batch.py --out results/dask            # 4 workers, 40 evaluations
    python examples/dask_batch.py --out /tmp/dask --quick       # 2 workers, 8 (tests)
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import gaitbo
import numpy as np
from gaitbo import testfns


def objective(x: np.ndarray) -> tuple[float, dict]:
    """An 'expensive' evaluation: Hartmann-3 plus a short sleep; returns (value, info)."""
    time.sleep(0.05)
    return float(testfns.hartmann3(x)), {"worker_pid": os.getpid()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/dask"), help="output folder")
    ap.add_argument("--evals", type=int, help="evaluation budget (40; --quick: 8)")
    ap.add_argument("--workers", type=int, help="Dask workers = batch size (4; --quick: 2)")
    ap.add_argument("--processes", action="store_true", help="worker processes (default: threads)")
    ap.add_argument("--quick", action="store_true", help="small budget (also GAITBO_QUICK=1)")
    args = ap.parse_args(argv)
    quick = args.quick or os.environ.get("GAITBO_QUICK") == "1"
    n_evals = args.evals or (8 if quick else 40)
    q = args.workers or (2 if quick else 4)
    args.out.mkdir(parents=True, exist_ok=True)
    journal = args.out / "journal.jsonl"
    journal.unlink(missing_ok=True)

    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(
        n_workers=q,
        threads_per_worker=1,
        processes=args.processes,
        # Threads in this process by default: no ports; worker processes listen on loopback.
        **({"host": "127.0.0.1"} if args.processes else {}),
        dashboard_address=None,
    )
    with cluster, Client(cluster) as client:
        res = gaitbo.minimize(
            objective,
            testfns.hartmann3.bounds,
            n_evals=n_evals,
            seed=0,
            batch_size=q,  # evaluations in flight at once
            executor=client.get_executor(),
            journal=journal,
            timeout=120,  # a slower evaluation becomes a failed trial
        )
    wall = time.perf_counter() - t0
    summary = {
        "evaluations": res.nfev,
        "failed": res.n_failed,
        "workers": q,
        "x": res.x.tolist(),
        "fun": res.fun,
        "f_opt": testfns.hartmann3.f_opt,
        "wall_s": wall,
    }
    (args.out / "result.json").write_text(json.dumps(summary, indent=2))
    print(
        f"{res.nfev} evaluations on {q} Dask workers in {wall:.1f} s: "
        f"recommended {np.round(res.x, 3).tolist()} ({res.fun:.4f}; optimum "
        f"{testfns.hartmann3.f_opt:.4f})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
