"""``gaitbo lqr`` (the paper's Section 3.1 experiment) end to end in its CI-sized mode."""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from gaitbo.experiments import lqr
from gaitbo.problems import StochasticLQR


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("lqr")
    rc = lqr.main(["--quick", "--out", str(out), "--workers", "2", "--seed", "3"])
    return rc, out


def test_quick_run_writes_every_output(quick_run):
    rc, out = quick_run
    assert rc == 0
    for name in (
        "table1.json",
        "table1.csv",
        "table1.md",
        "fig3_best_so_far.png",
        "fig3_regret.png",
        "fig4_one_run.png",
        "fig3_curves.csv",
        "fig4_one_run.csv",
        "summary.json",
    ):
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    # PNG signature: the figures are real images.
    for name in ("fig3_best_so_far.png", "fig3_regret.png", "fig4_one_run.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_quick_run_numbers_are_sane(quick_run):
    _, out = quick_run
    summary = json.loads((out / "summary.json").read_text())
    table = json.loads((out / "table1.json").read_text())
    s = summary["settings"]
    assert (s["runs"], s["evals"], s["n_init"], s["n_test"]) == (4, 40, 15, 100)
    assert summary["wall_time_s"] > 0
    assert len(summary["per_run"]) == 4
    f_opt = StochasticLQR().f_opt
    assert table["f_opt_exact"] == pytest.approx(f_opt)
    p = StochasticLQR()
    for r in summary["per_run"]:
        assert math.isfinite(r["regret"])
        # The regret is recomputed here from the recommended gain with the exact recursion.
        assert r["regret"] == pytest.approx(p.expected_log_cost(r["x_rec"]) - f_opt, abs=1e-12)
        assert r["regret"] > -1e-6  # L* minimizes the expected cost
        # Best evaluated <= recommended (the recommendation is one of the evaluated gains).
        assert r["regret_best_evaluated"] <= r["regret"] + 1e-12
        assert np.all(np.abs(r["x_rec"]) <= 2.0)
    # The analytic gain's 100-rollout mean agrees with the exact log expected cost (noise std
    # 0.1 / sqrt(100) plus a Jensen gap of about var/2 = 0.005).
    assert abs(table["analytic"]["mean"] - f_opt) < 0.05
    assert table["regret_exact"]["mean"] == pytest.approx(
        np.mean([r["regret"] for r in summary["per_run"]])
    )
    rows = list(csv.reader((out / "table1.csv").read_text().splitlines()))
    assert rows[0][0] == "row" and [r[0] for r in rows[1:3]] == ["analytic", "bo"]
    fig4 = list(csv.DictReader((out / "fig4_one_run.csv").read_text().splitlines()))
    assert len(fig4) == 40
    bo_rows = [r for r in fig4 if r["source"] == "bo"]
    assert len(bo_rows) == 25
    for r in bo_rows:
        lo, med, hi = float(r["lower95"]), float(r["pred_median"]), float(r["upper95"])
        assert lo <= med <= hi


def test_runs_are_reproducible_and_independent():
    a = lqr.run_one(0, 5, 20, 15, 10, {"output_transform": "log-log-tail"})
    b = lqr.run_one(0, 5, 20, 15, 10, {"output_transform": "log-log-tail"})
    c = lqr.run_one(1, 5, 20, 15, 10, {"output_transform": "log-log-tail"})
    assert a["curves"]["observed"] == b["curves"]["observed"]
    assert a["x_rec"] == b["x_rec"]
    assert a["curves"]["observed"][:15] != c["curves"]["observed"][:15]


def test_add_parser_registers_the_subcommand():
    parser = argparse.ArgumentParser(prog="gaitbo")
    sub = parser.add_subparsers(dest="command")
    lqr.add_parser(sub)
    args = parser.parse_args(["lqr", "--runs", "3", "--evals", "30", "--out", "x"])
    assert args.func is lqr.run
    assert (args.runs, args.evals, args.out, args.seed) == (3, 30, "x", 0)
    with pytest.raises(SystemExit):
        parser.parse_args(["lqr", "--runs", "0"])


def test_bad_settings_exit_2_with_one_line_naming_them(tmp_path, capsys):
    argv = ["--runs", "1", "--evals", "10", "--n-init", "11", "--out", str(tmp_path)]
    assert lqr.main(argv) == 2
    err = capsys.readouterr().err
    assert "--n-init" in err and len(err.strip().splitlines()) == 1, err
    assert lqr.main(["--quick", "--output-transform", "nope", "--out", str(tmp_path)]) == 2
    assert "output_transform" in capsys.readouterr().err


def test_lengthscale_prior_flag(capsys):
    parser = argparse.ArgumentParser()
    lqr.add_parser(parser.add_subparsers())
    # The default is the prior docs/lqr.md's numbers were measured with, as the page states it.
    doc = (Path(__file__).resolve().parents[1] / "docs" / "lqr.md").read_text(encoding="utf-8")
    m = re.search(r"`--lengthscale-prior ([\d.]+),([\d.]+)`, the default of the command", doc)
    assert m, "docs/lqr.md no longer states the default of --lengthscale-prior"
    documented = (float(m[1]), float(m[2]))
    assert parser.parse_args(["lqr"]).lengthscale_prior == lqr.LENGTHSCALE_PRIOR == documented
    assert parser.parse_args(["lqr", "--lengthscale-prior", "0.3,0.5"]).lengthscale_prior == (
        0.3,
        0.5,
    )
    for bad in ["0.3", "0,1", "0.3,-1", "a,b"]:
        with pytest.raises(SystemExit):
            parser.parse_args(["lqr", "--lengthscale-prior", bad])
        assert "--lengthscale-prior" in capsys.readouterr().err
