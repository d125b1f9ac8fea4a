"""A run that crashes mid-evaluation and resumes from its journal, losing nothing.

1. A child process runs ``gaitbo.minimize`` with a journal and is killed (SIGKILL, as hard as
   a power cut for the process) in the middle of evaluation ``--crash-at``.
2. This process reads the journal: the finished evaluations, and the one that was running as
   *pending*.
3. ``minimize`` with the same journal continues: the pending point is evaluated first, no
   finished one again, up to the budget.
4. The trials are compared with an uninterrupted run with the same seed: they are the same.

    python examples/resume_journal.py --out results/resume           # 25 evaluations
    python examples/resume_journal.py --out /tmp/resume --quick      # 10 evaluations (tests)
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import gaitbo
import numpy as np
from gaitbo import testfns
from gaitbo.journal import read_journal

FUN = testfns.branin  # deterministic, so both runs see the same values


def run(journal: Path, n_evals: int, crash_at: int | None = None) -> gaitbo.OptimizeResult:
    calls = [0]

    def objective(x: np.ndarray) -> float:
        calls[0] += 1
        if crash_at is not None and calls[0] == crash_at:
            os.kill(os.getpid(), signal.SIGKILL)  # dies mid-evaluation: no tell is written
        return float(FUN(x))

    return gaitbo.minimize(objective, FUN.bounds, n_evals=n_evals, seed=7, journal=journal)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/resume"), help="output folder")
    ap.add_argument("--evals", type=int, help="evaluation budget (25; --quick: 10)")
    ap.add_argument("--crash-at", type=int, help="evaluation during which the child dies")
    ap.add_argument("--quick", action="store_true", help="small budget (also GAITBO_QUICK=1)")
    ap.add_argument("--child", type=Path, help=argparse.SUPPRESS)  # internal: the crashing run
    args = ap.parse_args(argv)
    quick = args.quick or os.environ.get("GAITBO_QUICK") == "1"
    n_evals = args.evals or (10 if quick else 25)
    crash_at = args.crash_at or (n_evals // 2 + 1)
    if args.child is not None:
        run(args.child, n_evals, crash_at=crash_at)
        return 1  # not reached: the child is killed first

    args.out.mkdir(parents=True, exist_ok=True)
    journal = args.out / "journal.jsonl"
    journal.unlink(missing_ok=True)
    child = subprocess.run(
        [sys.executable, __file__, "--child", str(journal), "--evals", str(n_evals)]
        + ["--crash-at", str(crash_at)]
    )
    assert child.returncode == -signal.SIGKILL, child.returncode
    before = read_journal(journal)
    print(
        f"after the crash: {len(before.finished)} finished, {len(before.pending)} pending "
        f"(trial {[t.id for t in before.pending]}, x = {before.pending[0].x})"
    )

    resumed = run(journal, n_evals)  # the same call, the same journal: it continues
    after = read_journal(journal)
    reference = run(args.out / "uninterrupted.jsonl", n_evals)
    (args.out / "uninterrupted.jsonl").unlink()

    kept = all(
        np.array_equal(a.x, b.x) and a.y == b.y
        for a, b in zip(before.finished, after.trials[: len(before.finished)])
    )
    same = np.array_equal(resumed.x_iters, reference.x_iters)
    summary = {
        "evaluations": resumed.nfev,
        "finished_before_crash": len(before.finished),
        "pending_at_crash": [t.id for t in before.pending],
        "pending_reoffered_first": bool(
            np.array_equal(after.trials[len(before.finished)].x, before.pending[0].x)
        ),
        "finished_trials_kept": kept,
        "same_as_uninterrupted": bool(same),
        "x": resumed.x.tolist(),
        "fun": resumed.fun,
    }
    (args.out / "result.json").write_text(json.dumps(summary, indent=2))
    print(
        f"resumed to {resumed.nfev} evaluations; finished trials kept: {kept}; "
        f"same trials as an uninterrupted run: {same}"
    )
    return 0 if kept and same and summary["pending_reoffered_first"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
