"""Plot a finished run from its journal with ``gaitbo.plotting``.

Reads the journal of any run (``minimize(..., journal=...)``, ``BayesOpt(journal=...)`` or the
lab commands), replays it into a fresh model trial by trial, and draws

- ``best_so_far.png``: the best value observed after each evaluation (the paper's Fig. 3 for
  one run), and
- ``predicted_band.png``: each observed value with the 95% band the model predicted at that
  point *before* it was evaluated (the paper's Figs. 4 and 8).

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
from gaitbo.journal import read_journal
from gaitbo.plotting import plot_best_so_far, plot_predicted_band


def replay_predictions(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Observed values of the finished trials (in result order) and the model's prediction
    (mean, std) at each one from the trials before it (NaN for the first)."""
    contents = read_journal(path)
    space, config = contents.header["space"], dict(contents.header["config"])
    config.pop("seed", None)
    trials = contents.in_tell_order
    # A model with the run's settings, fed the trials one at a time (no journal: read only).
    opt = gaitbo.BayesOpt(space["bounds"], names=space["names"], seed=0, **config)
    y, mean, std = [], [], []
    for t in trials:
        if opt.X.shape[0] > 0:
            m, s = opt.predict(np.asarray([t.x]))
            mean.append(float(m[0]))
            std.append(float(s[0]))
        else:
            mean.append(np.nan)
            std.append(np.nan)
        y.append(np.nan if t.y is None else t.y)
        opt.tell(t.x, t.y, failed=t.status == "failed", reason=t.reason)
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
    plot_best_so_far(best[None, :], args.out / "best_so_far.png", band="none", title="one run")
    plot_predicted_band(y, mean, std, args.out / "predicted_band.png", title=str(journal))
    inside = np.abs(y - mean) <= 1.96 * std
    summary = {
        "journal": str(journal),
        "evaluations": len(y),
        "best": float(best[-1]),
        "inside_predicted_95": int(np.sum(inside)),
        "predicted": int(np.sum(np.isfinite(mean))),
        "figures": ["best_so_far.png", "predicted_band.png"],
    }
    (args.out / "plot_run.json").write_text(json.dumps(summary, indent=2))
    print(
        f"{len(y)} evaluations, best {best[-1]:.4g}; {summary['inside_predicted_95']} of "
        f"{summary['predicted']} observations inside the predicted 95% band; figures in {args.out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
