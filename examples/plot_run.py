"""Plot a finished run from its journal with ``gaitbo.plotting``.

Reads the journal of any run (``minimize(..., journal=...)``, ``BayesOpt(journal=...)`` or the
lab commands) and draws

- ``best_so_far.png``: the best value observed after each evaluation (the paper's Fig. 3 for
  one run), and
- ``predicted_band.png``: each observed value with the 95% interval the model predicted for
  that measurement *before* it was evaluated, the model's measurement noise included (the
  paper's Figs. 4 and 8); the legend says how many values fall outside their interval.

The predictions come from :func:`gaitbo.dashboard.one_step_predictions`, which rebuilds each
step's model from the journal with the hyperparameters the run used (read only: the journal
is never written).

    python examples/plot_run.py results/own/journal.jsonl --out results/own
    python examples/plot_run.py --out /tmp/plot --quick     # makes a small run first (tests)
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import gaitbo
import numpy as np
from gaitbo import testfns
from gaitbo.dashboard import one_step_predictions
from gaitbo.journal import read_journal
from gaitbo.plotting import interval_share, plot_best_so_far, plot_predicted_band

Z95 = 1.959963984540054


def replay_predictions(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Observed values of the finished trials (in result order), and the model's prediction
    of each measurement made before it: mean and std with the measurement noise (NaN where no
    model existed yet, e.g. the first trial)."""
    trials = read_journal(path).in_tell_order
    preds = one_step_predictions(path)
    y, mean, std = [], [], []
    for t in trials:
        p = preds.get(t.id)
        mean.append(np.nan if p is None else p["mean"])
        std.append(np.nan if p is None else p["std_meas"])
        y.append(np.nan if t.y is None else t.y)
    return np.asarray(y), np.asarray(mean), np.asarray(std)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("journal", type=Path, nargs="?", help="journal of a finished run")
    ap.add_argument("--out", type=Path, default=Path("results/plot"), help="output folder")
    ap.add_argument("--quick", action="store_true", help="small budget (also GAITBO_QUICK=1)")
    args = ap.parse_args(argv)
    quick = args.quick or os.environ.get("GAITBO_QUICK") == "1"
    args.out.mkdir(parents=True, exist_ok=True)
    journal = args.journal
    if journal is None:  # no run given: make one (Branin, 10 or 30 evaluations)
        journal = args.out / "journal.jsonl"
        journal.unlink(missing_ok=True)
        f = testfns.branin
        gaitbo.minimize(f, f.bounds, n_evals=10 if quick else 30, seed=1, journal=journal)

    y, mean, std = replay_predictions(journal)
    best = np.fmin.accumulate(np.where(np.isnan(y), np.inf, y))
    name = Path(journal).name
    plot_best_so_far(
        best[None, :], args.out / "best_so_far.png", band="none", title=f"best so far: {name}"
    )
    plot_predicted_band(
        y,
        mean,
        std,
        args.out / "predicted_band.png",
        band="predictive",
        title=f"each value and its predicted interval: {name}",
    )
    inside, predicted = interval_share(y, mean - Z95 * std, mean + Z95 * std)
    summary = {
        "journal": str(journal),
        "evaluations": len(y),
        "best": float(best[-1]),
        "inside_predicted_95": inside,
        "predicted": predicted,
        "figures": ["best_so_far.png", "predicted_band.png"],
    }
    (args.out / "plot_run.json").write_text(json.dumps(summary, indent=2))
    print(
        f"{len(y)} evaluations, best {best[-1]:.4g}; {inside} of {predicted} observations "
        f"inside their predicted 95% interval (noise included); figures in {args.out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
