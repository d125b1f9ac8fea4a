"""Ask/tell around an experiment that Python does not control: an external process.

Each trial runs a separate program (here a small Python script run with ``sys.executable``,
standing in for a robot controller, a simulator binary or a training job). The program gets
the parameters on its command line and prints the measured cost; a non-zero exit status or
unreadable output is a failed trial. Every ask and tell goes to the journal as it happens, so
the loop can be stopped and started again at any point.

    python examples/ask_tell_external.py --out results/external          # 20 trials
    python examples/ask_tell_external.py --out /tmp/external --quick     # 8 trials (tests)
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import gaitbo
import numpy as np
from gaitbo.journal import read_journal

# The "experiment": a program of its own. It fails (exit status 3) in one corner of the box,
# like a robot that falls over, and otherwise prints a cost with its minimum at (0.7, 0.2).
EXPERIMENT = """\
import math, sys
a, b = float(sys.argv[1]), float(sys.argv[2])
if a < 0.1 and b > 0.9:
    sys.exit(3)
print(f"cost {(a - 0.7) ** 2 + 2 * (b - 0.2) ** 2 + 0.1 * math.sin(9 * a):.6f}")
"""


def run_experiment(x: np.ndarray) -> tuple[float | None, str | None]:
    """Run the external program; (cost, None) or (None, reason it failed)."""
    p = subprocess.run(
        [sys.executable, "-c", EXPERIMENT, *(f"{v:.17g}" for v in x)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    if p.returncode != 0:
        return None, f"exit status {p.returncode}"
    try:
        return float(p.stdout.split()[-1]), None
    except (IndexError, ValueError):
        return None, f"unreadable output {p.stdout!r}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/external"), help="output folder")
    ap.add_argument("--trials", type=int, help="trials in total (20; --quick: 8)")
    ap.add_argument("--quick", action="store_true", help="small budget (also GAITBO_QUICK=1)")
    args = ap.parse_args(argv)
    quick = args.quick or os.environ.get("GAITBO_QUICK") == "1"
    n_trials = args.trials or (8 if quick else 20)
    args.out.mkdir(parents=True, exist_ok=True)
    journal = args.out / "journal.jsonl"

    # An existing journal is resumed: finished trials are kept, a pending one is asked again.
    opt = gaitbo.BayesOpt([(0.0, 1.0), (0.0, 1.0)], names=["a", "b"], seed=3, journal=journal)
    while opt.n_evaluated < n_trials:
        x = opt.ask()
        cost, reason = run_experiment(x)
        if cost is None:
            opt.tell(x, failed=True, reason=reason)
            outcome = f"failed ({reason})"
        else:
            opt.tell(x, cost)
            outcome = f"{cost:.6f}"
        print(f"trial {opt.n_evaluated - 1}: x = {np.round(x, 3).tolist()} -> {outcome}")

    x_best, mean, std = opt.recommend()
    contents = read_journal(journal)
    summary = {
        "x": x_best.tolist(),
        "posterior_mean": mean,
        "posterior_std": std,
        "finished": len(contents.finished),
        "failed": sum(t.status == "failed" for t in contents.finished),
    }
    (args.out / "result.json").write_text(json.dumps(summary, indent=2))
    print(f"recommended {np.round(x_best, 3).tolist()}: {mean:.4f} +/- {std:.4f}; {summary}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
