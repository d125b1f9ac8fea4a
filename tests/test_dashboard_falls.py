"""The fall model on the dashboard and in the report: P(fall) per run along the slices.

A 2-D toy where every run of a gait with ``x0 > 0.5`` falls (``falls=(3, 3)``) and every run
of the others walks (``falls=(0, 3)``): the snapshot's P(fall) along each slice must be the
resumed optimizer's own ``fall_probability`` at the slice's points, the page must draw it
(read back from the drawn curves in headless Chromium) with the falls column ``k/m``, the
report must show the same numbers with the network off, and a journal without falls (or a
run with ``fall_model="none"``) must show no P(fall) at all.
"""

from __future__ import annotations

from pathlib import Path

import gaitbo
import numpy as np
import pytest
from gaitbo.dashboard import Dashboard, build_snapshot, write_report
from gaitbo.journal import read_journal
from test_dashboard import _chrome, _not_blank, _requests, _severe, _wait, make_journal

BOUNDS = [(0.0, 1.0), (0.0, 1.0)]


def value(x) -> float:
    """A bowl with its minimum (0.05) at (0.45, 0.5), next to the falling half x0 > 0.5."""
    return float((x[0] - 0.45) ** 2 + (x[1] - 0.5) ** 2 + 0.05)


def falls_of(x) -> tuple[int, int]:
    return (3 if x[0] > 0.5 else 0, 3)


def make_falls_journal(path: Path, n: int = 10, seed: int = 1, **settings) -> Path:
    opt = gaitbo.BayesOpt(BOUNDS, n_init=4, seed=seed, journal=path, **settings)
    for _ in range(n):
        x = opt.ask()
        opt.tell(x, value(x), falls=falls_of(x))
    return path


def slice_points(snap: dict, i: int) -> np.ndarray:
    """The points of slice ``i``: its grid along parameter ``i``, the others at the
    recommendation."""
    sl = snap["slices"][i]
    X = np.tile(np.asarray(snap["recommendation"]["x"], float), (len(sl["x"]), 1))
    X[:, i] = sl["x"]
    return X


def test_snapshot_p_fall_is_the_fall_models_along_the_slices(tmp_path):
    j = make_falls_journal(tmp_path / "falls.jsonl")
    snap = build_snapshot(j)
    opt = gaitbo.BayesOpt.resume(j, read_only=True)
    contents = read_journal(j)
    fm = snap["fall_model"]
    reported = [t.falls for t in contents.finished]
    assert fm == {
        "kind": "gp-logit",
        "trials": 10,
        "runs": 30,
        "falls": sum(k for k, _ in reported),
        "recommend_fall_risk": opt.recommend_fall_risk,
    }
    assert 0 < fm["falls"] < 30  # the toy has gaits that fall and gaits that walk
    for i, sl in enumerate(snap["slices"]):
        expected = opt.fall_probability(slice_points(snap, i))
        assert len(sl["p_fall"]) == len(sl["x"]) > 60
        np.testing.assert_allclose(sl["p_fall"], expected, rtol=1e-12, atol=0)
    # Along x0 the model has learnt the falling half; along x1 (at the recommended x0, which
    # walks) it stays low.
    p0 = np.asarray(snap["slices"][0]["p_fall"])
    x0 = np.asarray(snap["slices"][0]["x"])
    assert p0[x0 >= 0.8].min() > 0.5 and p0[x0 <= 0.2].max() < 0.5
    rec = snap["recommendation"]
    assert rec["x"][0] <= 0.5
    assert rec["p_fall"] == pytest.approx(opt.fall_probability([rec["x"]])[0], rel=1e-12)
    k = snap["slices"][0]["x"].index(rec["x"][0])
    assert snap["slices"][0]["p_fall"][k] == pytest.approx(rec["p_fall"], rel=1e-12)
    by_id = {t.id: t for t in contents.trials}
    for row in snap["trials"]:
        assert row["falls_reported"] == list(by_id[row["id"]].falls)
        assert row["falls"] == by_id[row["id"]].falls[0]


def test_no_p_fall_without_falls_or_without_a_fall_model(tmp_path):
    plain = build_snapshot(make_journal(tmp_path / "plain.jsonl", n=6))
    assert plain["fall_model"] is None and plain["recommendation"]["p_fall"] is None
    assert all(s["p_fall"] is None for s in plain["slices"]) and plain["slices"]
    assert all(t["falls_reported"] is None for t in plain["trials"])
    off = build_snapshot(make_falls_journal(tmp_path / "off.jsonl", n=6, fall_model="none"))
    assert off["fall_model"] is None and off["recommendation"]["p_fall"] is None
    assert all(s["p_fall"] is None for s in off["slices"])
    # The falls the trials reported are still data for the table.
    assert [t["falls_reported"][1] for t in off["trials"]] == [3] * 6


# --------------------------------------------------------------------------- the browser

PFALL = (
    "return Array.from(document.querySelectorAll('svg.p-fall')).map(s => {"
    "var p = s.querySelector('path.s-pfall'); return [s.dataset.parameter, s.dataset.at,"
    " s.dataset.pFallAt || null, p.dataset.x, p.dataset.y, p.getAttribute('d').split('L').length,"
    " s.getBoundingClientRect().height]; })"
)
FALLS_COLUMN = (
    "return Array.from(document.querySelectorAll('#trials tbody tr')).map(r => "
    "[Number(r.dataset.trialId), r.querySelector('td.falls').textContent])"
)


def _check_p_fall(driver, j: Path) -> None:
    """The page's P(fall) curves against the resumed optimizer's fall model."""
    opt = gaitbo.BayesOpt.resume(j, read_only=True)
    x_rec, _, _ = opt.recommend()
    curves = driver.execute_script(PFALL)
    assert [c[0] for c in curves] == ["x0", "x1"]
    for i, (_, at, p_at, xs, ys, n_vertices, height) in enumerate(curves):
        assert float(at) == x_rec[i] and height > 50
        grid = np.asarray([float(v) for v in xs.split()])
        shown = np.asarray([float(v) for v in ys.split()])
        assert n_vertices == len(grid) > 60  # every point is drawn
        X = np.tile(x_rec, (len(grid), 1))
        X[:, i] = grid
        np.testing.assert_allclose(shown, opt.fall_probability(X), rtol=1e-12, atol=0)
        for k in (0, len(grid) // 2, len(grid) - 1):  # a few by hand, as a reader would
            assert shown[k] == pytest.approx(float(opt.fall_probability([X[k]])[0]), rel=1e-12)
        assert float(p_at) == pytest.approx(float(opt.fall_probability([x_rec])[0]), rel=1e-12)
    card = driver.execute_script("return document.getElementById('rec-p-fall').dataset.value")
    assert float(card) == pytest.approx(float(opt.fall_probability([x_rec])[0]), rel=1e-12)
    falls = {t.id: t.falls for t in read_journal(j).trials}
    assert sorted(driver.execute_script(FALLS_COLUMN)) == [
        [tid, f"{k}/{m}"] for tid, (k, m) in sorted(falls.items())
    ]


def test_p_fall_panels_in_a_real_browser(tmp_path):
    j = make_falls_journal(tmp_path / "falls.jsonl")
    plain = make_journal(tmp_path / "plain.jsonl", n=6)
    driver = _chrome()
    try:
        with Dashboard(j, port=0, poll=0.1) as dash:
            driver.get(dash.url)
            assert _wait(driver, "return document.body.dataset.rendered", 10) is not None
            _check_p_fall(driver, j)
            png = driver.get_screenshot_as_png()
            (tmp_path / "dashboard_falls.png").write_bytes(png)
            assert _not_blank(png) > 20.0
            urls = _requests(driver)
            assert urls and all(u.startswith(dash.url) or u.startswith("data:") for u in urls), urls
            assert not _severe(driver)

        # A journal without falls: slices, but no P(fall) anywhere.
        with Dashboard(plain, port=0, poll=0.1) as dash:
            driver.get(dash.url)
            assert _wait(driver, "return document.body.dataset.rendered", 10) is not None
            shown = driver.execute_script(
                "return [document.querySelectorAll('#panel-slices svg.chart').length,"
                " document.querySelectorAll('svg.p-fall, .s-pfall').length,"
                " document.getElementById('rec-p-fall') === null,"
                " document.body.textContent.indexOf('P(fall)') < 0]"
            )
            assert shown == [2, 0, True, True]
            urls = _requests(driver)
            assert urls and all(u.startswith(dash.url) or u.startswith("data:") for u in urls), urls
            assert not _severe(driver)

        # The report: same browser, network off, same numbers.
        report = write_report(j, tmp_path / "report.html")
        driver.set_network_conditions(
            offline=True, latency=0, download_throughput=0, upload_throughput=0
        )
        driver.get(report.as_uri())
        assert _wait(driver, "return document.body.dataset.rendered", 10) is not None
        _check_p_fall(driver, j)
        assert _not_blank(driver.get_screenshot_as_png()) > 20.0
        urls = _requests(driver)
        assert all(u.startswith("file:") or u.startswith("data:") for u in urls), urls
        assert not _severe(driver)
    finally:
        driver.quit()
