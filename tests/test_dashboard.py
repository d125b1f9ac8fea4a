"""The dashboard and the report: their numbers against the journal, read-only, offline.

The browser test drives Debian's headless ``chromium`` with ``chromium-driver`` through
selenium: the page must load without console errors and without any request that leaves
localhost, show the journal's trials and best value, show an appended trial within 2 s, and
render something (a screenshot with pixel variance). The report is opened in the same browser
with the network switched off. Without chromium the browser tests are skipped, except in CI
(``CI=true``), where they fail.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import gaitbo
import numpy as np
import pytest
from gaitbo.dashboard import Dashboard, build_snapshot, one_step_predictions, write_report
from gaitbo.journal import Journal, read_journal

Z95 = 1.959963984540054
IN_CI = os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def bowl(x) -> float:
    """A cheap 2-D objective (minimum 0.1 at (0.3, -0.2))."""
    return float((x[0] - 0.3) ** 2 + 0.5 * (x[1] + 0.2) ** 2 + 0.1)


def make_journal(path: Path, n: int = 6, seed: int = 0) -> Path:
    gaitbo.minimize(bowl, [(-1.0, 1.0), (-1.0, 1.0)], n_evals=n, n_init=3, seed=seed, journal=path)
    return path


def fingerprint(path: Path) -> tuple[str, int]:
    return hashlib.sha256(path.read_bytes()).hexdigest(), os.stat(path).st_mtime_ns


# --------------------------------------------------------------------------- the numbers


def test_snapshot_matches_the_journal(tmp_path):
    j = make_journal(tmp_path / "run.jsonl")
    contents = read_journal(j)
    snap = build_snapshot(j)
    assert [t["id"] for t in snap["trials"]] == [t.id for t in contents.trials]
    assert [t["value"] for t in snap["trials"]] == [t.y for t in contents.trials]
    best = min(contents.finished, key=lambda t: t.y)
    assert snap["best"] == {"trial": best.id, "value": best.y}
    assert snap["n_finished"] == 6 and snap["n_pending"] == 0
    assert snap["objective"]["direction"] == "minimize"
    # The recommendation is the optimizer's own.
    x, mean, std = gaitbo.BayesOpt.resume(j).recommend()
    rec = snap["recommendation"]
    np.testing.assert_allclose(rec["x"], x, rtol=0, atol=0)
    assert rec["mean"] == pytest.approx(mean, rel=1e-12)
    assert rec["std"] == pytest.approx(std, rel=1e-12)
    assert rec["lo"] == pytest.approx(mean - Z95 * std) and rec["hi"] == pytest.approx(
        mean + Z95 * std
    )
    assert rec["lo_measurement"] <= rec["lo"] and rec["hi_measurement"] >= rec["hi"]
    at = [t for t in contents.finished if t.id == rec["trial"]]
    assert len(at) == 1 and np.allclose(at[0].x, x, rtol=0, atol=1e-12)
    # One slice per parameter, through the recommendation, the band around the mean.
    assert [s["name"] for s in snap["slices"]] == ["x0", "x1"]
    for i, s in enumerate(snap["slices"]):
        k = s["x"].index(s["at"])
        assert s["at"] == rec["x"][i]
        assert s["mean"][k] == pytest.approx(rec["mean"], rel=1e-9)
        assert all(a <= m <= b for a, m, b in zip(s["lo"], s["mean"], s["hi"]))
    json.dumps(snap, allow_nan=False)  # what the server sends must be strict JSON


def test_one_step_predictions_are_the_ones_the_run_made(tmp_path):
    # The model rebuilt for trial k from the journal predicts exactly what the optimizer
    # predicted when it chose trial k (minimize's history), so the bands on the page and in
    # Fig. 8 are the run's own.
    j = tmp_path / "run.jsonl"
    res = gaitbo.minimize(bowl, [(-1.0, 1.0), (-1.0, 1.0)], n_evals=9, n_init=3, seed=2, journal=j)
    preds = one_step_predictions(j)
    assert preds[0] is None  # no observation before the first trial
    for h in res.history:
        if h["id"] == 0:
            continue
        p = preds[h["id"]]
        assert p["mean"] == pytest.approx(h["mean"], rel=1e-9, abs=1e-12)
        assert p["std"] == pytest.approx(h["std"], rel=1e-9, abs=1e-12)
        assert p["std_meas"] > p["std"]


def test_long_journals_predict_only_their_latest_trials(tmp_path, monkeypatch):
    from gaitbo.dashboard import _data

    j = make_journal(tmp_path / "run.jsonl", n=6)
    monkeypatch.setattr(_data, "ONE_STEP_LIMIT", 3)
    snap = build_snapshot(j)
    assert [t["prediction"] is not None for t in snap["trials"]] == [False] * 3 + [True] * 3
    assert snap["calibration"]["n"] == 3 and snap["calibration"]["without_prediction"] == 3


def test_predictive_interval_covers_95_percent_of_measurements():
    # The interval the page and Fig. 8 draw is the model's predictive interval of a
    # measurement (noise included): on a smooth 1-D function measured with Gaussian noise
    # (std 0.1) it must contain between 85% and 99% of the measurements of the BO-chosen
    # trials it was made for (6 runs x 21 BO trials; measured: 113 of 126 = 89.7%).
    inside = total = 0
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)

        def f(x, rng=rng):
            return float(np.sin(2.0 * x[0]) + rng.normal(0.0, 0.1))

        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            j = Path(tmp) / "run.jsonl"
            gaitbo.minimize(
                f, [(-3.0, 3.0)], n_evals=25, n_init=4, seed=seed, journal=j,
                output_transform="standardize",
            )  # fmt: skip
            preds = one_step_predictions(j)
            for t in read_journal(j).finished:
                p = preds[t.id]
                if t.source != "bo" or p is None:
                    continue
                total += 1
                inside += abs(t.y - p["mean"]) <= Z95 * p["std_meas"]
    assert total == 126
    assert 0.85 <= inside / total <= 0.99, (inside, total)


def test_lab_journal_shows_values_as_measured_with_units(tmp_path):
    from gaitbo.lab import main as lab_main

    space = tmp_path / "space.toml"
    space.write_text(
        '[parameters.hip]\nlow = 140\nhigh = 180\nunit = "deg"\n\n[parameters.duty]\nlow = 0\n'
        'high = 1\n\n[objective]\nname = "walking speed"\nunit = "m/s"\ndirection = "maximize"'
        "\nruns = 2\n\n[optimizer]\nseed = 3\nn_init = 2\n"
    )
    j = str(tmp_path / "lab.jsonl")
    values = [0.31, 0.42, 0.27]
    for v in values:
        assert lab_main(["suggest", "--space", str(space), "--journal", j]) == 0
        assert lab_main(["observe", "--journal", j, "--runs", str(v - 0.01), str(v + 0.01)]) == 0
    assert lab_main(["suggest", "--journal", j]) == 0  # one pending
    snap = build_snapshot(j)
    assert snap["objective"]["unit"] == "m/s" and snap["objective"]["direction"] == "maximize"
    assert [p["unit"] for p in snap["parameters"]] == ["deg", ""]
    done = [t for t in snap["trials"] if t["status"] == "ok"]
    assert [t["value"] for t in done] == pytest.approx(values)
    assert [t["runs"] for t in done] == [2, 2, 2]
    assert snap["best"]["value"] == pytest.approx(0.42)
    assert snap["n_pending"] == 1 and len(snap["pending"]) == 1
    # The maximized value's recommendation is reported in the user's direction.
    assert 0.2 < snap["recommendation"]["mean"] < 0.5


def test_fox_journal_gets_speed_and_an_animation(tmp_path):
    from gaitbo.experiments.fox import run_bo

    j = tmp_path / "fox.jsonl"
    run_bo(evals=4, seed=0, journal=j)
    snap = build_snapshot(j)
    assert snap["fox"] is True
    assert snap["objective"]["unit"] == "m/s" and snap["objective"]["direction"] == "maximize"
    speeds = [t.info["speed"] for t in read_journal(j).in_tell_order]
    assert [t["value"] for t in snap["trials"]] == pytest.approx(speeds, rel=1e-12)
    assert [t["falls"] for t in snap["trials"]] == [t.info["falls"] for t in read_journal(j).trials]
    a = snap["animation"]
    assert a is not None and len(a["t"]) == len(a["hip"]) == len(a["feet"]) > 5
    assert a["fps"] == pytest.approx(25.0)
    # The walk runs to the end of the window, or to the fall (the recording stops there).
    assert a["t"][-1] == pytest.approx(a["fall_time"] if a["fell"] else 6.0, abs=0.1)


def test_space_file_must_match_the_journal(tmp_path):
    from gaitbo.lab import parse_space

    j = make_journal(tmp_path / "run.jsonl", n=3)
    ok = parse_space(
        {"parameters": {"x0": {"low": -1, "high": 1, "unit": "mm"}, "x1": {"low": -1, "high": 1}},
         "objective": {"name": "cost", "unit": "J", "direction": "minimize"}}, "s.toml",
    )  # fmt: skip
    snap = build_snapshot(j, ok)
    assert snap["parameters"][0]["unit"] == "mm" and snap["objective"]["unit"] == "J"
    bad = parse_space(
        {"parameters": {"x0": {"low": 0, "high": 1}}, "objective": {"direction": "minimize"}},
        "bad.toml",
    )
    with pytest.raises(ValueError, match=r"--space: bad.toml has parameters \['x0'\]"):
        build_snapshot(j, bad)


# --------------------------------------------------------------------------- read-only, torn


def test_dashboard_and_report_never_write_the_journal(tmp_path):
    j = make_journal(tmp_path / "run.jsonl")
    with open(j, "ab") as fh:
        fh.write(b'{"type":"tell","id":6,"x":[0.1')  # a torn last line: must stay as it is
    before = fingerprint(j)
    listing = sorted(os.listdir(tmp_path))
    build_snapshot(j)
    write_report(j, tmp_path / "out" / "report.html")
    with Dashboard(j, port=0, poll=0.05):
        time.sleep(0.3)
    assert fingerprint(j) == before
    assert sorted(os.listdir(tmp_path)) == sorted(listing + ["out"])  # no .torn, no .lock


def test_server_survives_a_torn_last_line_and_sees_the_repair(tmp_path):
    j = make_journal(tmp_path / "run.jsonl", n=4)
    with Dashboard(j, port=0, poll=0.05) as dash:
        with open(j, "ab") as fh:
            fh.write(b'{"type":"tell","id":4,"x":[0.2,')  # a writer died mid-line
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline and not dash.snapshot()["warnings"]:
            time.sleep(0.05)
        snap = dash.snapshot()
        assert any("torn" in w for w in snap["warnings"]), snap["warnings"]
        assert snap["n_finished"] == 4
        Journal(j).tell(4, [0.25, -0.2], 0.05, source="user")  # moves the torn bytes aside
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline and dash.snapshot()["n_finished"] < 5:
            time.sleep(0.05)
        snap = dash.snapshot()
        assert snap["n_finished"] == 5 and snap["best"] == {"trial": 4, "value": 0.05}
        assert not any("torn" in w for w in snap["warnings"])


def test_server_routes_are_read_only(tmp_path):
    j = make_journal(tmp_path / "run.jsonl", n=3)
    with Dashboard(j, port=0) as dash:
        url = dash.url
        with urllib.request.urlopen(url) as r:
            page = r.read().decode()
            assert "default-src 'none'" in r.headers["Content-Security-Policy"]
        assert '<script src="/static/dashboard.js">' in page
        with urllib.request.urlopen(url + "snapshot.json") as r:
            assert json.loads(r.read())["n_finished"] == 3
        for path in ("static/../_data.py", "static/nope.js", "journal.jsonl", "../"):
            with pytest.raises(urllib.error.HTTPError) as e:
                urllib.request.urlopen(url + path)
            assert e.value.code == 404, path
            e.value.close()
        req = urllib.request.Request(url + "snapshot.json", data=b"{}", method="POST")
        with pytest.raises(urllib.error.HTTPError) as e:
            urllib.request.urlopen(req)
        assert e.value.code == 405
        e.value.close()
        with urllib.request.urlopen(url + "events", timeout=5) as r:
            assert r.headers["Content-Type"] == "text/event-stream"
            assert r.readline() == b"event: snapshot\n"
            assert json.loads(r.readline()[len(b"data: ") :])["n_finished"] == 3


def test_remote_host_needs_the_flag(tmp_path):
    j = make_journal(tmp_path / "run.jsonl", n=3)
    with pytest.raises(ValueError, match=r"--host: '0.0.0.0' is not a loopback address"):
        Dashboard(j, host="0.0.0.0", port=0)
    with pytest.raises(ValueError, match=r"--port: need an integer 0-65535, got 70000"):
        Dashboard(j, port=70000)


# --------------------------------------------------------------------------- command line


def gaitbo_cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "gaitbo.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


PORT_ERROR = "--port: need an integer 0-65535 (0 picks a free port), got "


@pytest.mark.parametrize(
    "args, needle, code",
    [
        # A journal problem is exit status 3, as for every lab command.
        (["--journal", "{tmp}/missing.jsonl"], "journal {tmp}/missing.jsonl: does not exist", 3),
        (["--journal", "{tmp}/notes.txt"], "journal {tmp}/notes.txt, line 1: is not a gaitbo", 3),
        (["--journal", "{tmp}"], "journal {tmp}: is a directory, not a journal file", 3),
        (["--journal", "{j}", "--port", "http"], PORT_ERROR + "'http'", 2),
        (["--journal", "{j}", "--port", "-1"], PORT_ERROR + "'-1'", 2),
        (["--journal", "{j}", "--host", "192.0.2.1"], "--host: '192.0.2.1' is not a loopback", 2),
        (
            ["--journal", "{j}", "--space", "{tmp}/no.toml"],
            "--space: space: file '{tmp}/no.toml'",
            2,
        ),
    ],
)
def test_dashboard_bad_arguments_give_one_line_and_their_exit_status(
    tmp_path, capsys, args, needle, code
):
    from gaitbo.cli import main

    j = make_journal(tmp_path / "run.jsonl", n=3) if "{j}" in " ".join(args) else None
    (tmp_path / "notes.txt").write_text("these are not trials\n")
    fill = {"tmp": str(tmp_path), "j": str(j)}
    capsys.readouterr()
    assert main(["dashboard", *[a.format(**fill) for a in args]]) == code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if not ln.startswith("gaitbo dashboard: reading")]
    assert len(lines) == 1, err
    assert lines[0].startswith("gaitbo dashboard: error: ") and needle.format(**fill) in lines[0]


def test_dashboard_port_0_prints_the_url_and_a_port_in_use_is_refused(tmp_path):
    j = make_journal(tmp_path / "run.jsonl", n=3)
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "gaitbo.cli", "dashboard", "--journal", str(j), "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        m = re.search(r"(http://127\.0\.0\.1:(\d+)/)", line)
        assert m, line
        with urllib.request.urlopen(m.group(1) + "snapshot.json", timeout=10) as r:
            assert json.loads(r.read())["n_trials"] == 3
        p = gaitbo_cli("dashboard", "--journal", str(j), "--port", m.group(2))
        assert p.returncode == 2
        assert f"--port: {m.group(2)} is in use on 127.0.0.1" in p.stderr.splitlines()[-1]
    finally:
        proc.terminate()
        proc.communicate(timeout=10)


def test_report_command_writes_one_self_contained_file(tmp_path):
    j = make_journal(tmp_path / "run.jsonl")
    out = tmp_path / "report.html"
    p = gaitbo_cli("report", "--journal", str(j), "-o", str(out))
    assert p.returncode == 0, p.stderr
    text = out.read_text()
    # Nothing to fetch: no src/href to anything but inline data, no url(...) in the style.
    assert not re.search(r"""(?:src|href)\s*=\s*["'](?!data:)""", text)
    style = re.search(r"<style>(.*?)</style>", text, re.S).group(1)
    assert "url(" not in style and "@import" not in style
    assert not re.search(r"url\(\s*['\"]?(?:https?:|//)", text)
    assert re.findall(r"https?://[^\s\"'<>]+", text) == ["http://www.w3.org/2000/svg"]
    snap = json.loads(
        re.search(
            r'<script type="application/json" id="gaitbo-snapshot">(.*?)</script>', text, re.S
        ).group(1)
    )
    assert snap["n_finished"] == 6 and snap["best"]["value"] == min(
        t.y for t in read_journal(j).finished
    )
    p = gaitbo_cli("report", "--journal", str(tmp_path / "nope.jsonl"))
    assert p.returncode == 3 and p.stderr.strip().count("\n") == 0
    assert "nope.jsonl: does not exist (--journal)" in p.stderr


# --------------------------------------------------------------------------- the browser


def _chrome():
    """A headless Chromium (Debian's ``chromium`` + ``chromium-driver``) with console and
    network logging; skipped without them, except in CI where that is a failure."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        webdriver = None
    missing = [
        n for n, ok in (("chromium", chromium), ("chromedriver", driver), ("selenium", webdriver))
        if not ok
    ]  # fmt: skip
    if missing:
        msg = (
            f"browser test needs {', '.join(missing)} "
            "(apt-get install chromium chromium-driver; pip install selenium)"
        )
        if IN_CI:
            pytest.fail(msg + " -- required in CI")
        pytest.skip(msg)
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1280,1400", "--no-first-run", "--disable-extensions"):  # fmt: skip
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    # An explicit driver: selenium must not look for (or download) one itself.
    return webdriver.Chrome(service=Service(executable_path=driver), options=opts)


def _requests(driver) -> list[str]:
    urls = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            urls.append(msg["params"]["request"]["url"])
    return urls


def _severe(driver) -> list[dict]:
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


def _wait(driver, predicate, timeout: float):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = driver.execute_script(predicate)
        if v:
            return time.monotonic() - t0
        time.sleep(0.05)
    return None


ROWS = (
    "return Array.from(document.querySelectorAll('#trials tbody tr')).map(r => "
    "[Number(r.dataset.trialId), r.dataset.status, r.querySelector('td.value').dataset.value])"
)
BEST = "var e = document.getElementById('best-value'); return e && e.dataset.value"


def _check_page(driver, contents) -> None:
    rows = driver.execute_script(ROWS)
    assert sorted(r[0] for r in rows) == [t.id for t in contents.trials]
    by_id = {t.id: t for t in contents.trials}
    for tid, status, value in rows:
        assert status == by_id[tid].status
        assert float(value) == by_id[tid].y
    best = min(t.y for t in contents.finished)
    assert float(driver.execute_script(BEST)) == best


def _not_blank(png: bytes) -> float:
    from PIL import Image

    im = np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float)
    return float(im.std())


def test_dashboard_in_a_real_browser(tmp_path):
    j = make_journal(tmp_path / "run.jsonl", n=6)
    driver = _chrome()
    try:
        with Dashboard(j, port=0, poll=0.1) as dash:
            driver.get(dash.url)
            assert _wait(driver, "return document.body.dataset.rendered", 10) is not None
            _check_page(driver, read_journal(j))
            # A trial lands (told directly, as a lab would): on the page within 2 s.
            x = [0.29, -0.21]
            nxt = read_journal(j).next_id
            Journal(j).tell(nxt, x, 0.0999, source="user")
            t0 = time.monotonic()
            seen = _wait(
                driver,
                f"return document.querySelector('#trials tr[data-trial-id=\"{nxt}\"]') !== null "
                "&& document.getElementById('best-value').dataset.value === '0.0999'",
                5,
            )
            assert seen is not None and time.monotonic() - t0 <= 2.0, seen
            _check_page(driver, read_journal(j))
            png = driver.get_screenshot_as_png()
            (tmp_path / "dashboard.png").write_bytes(png)
            assert _not_blank(png) > 20.0
            assert (
                driver.execute_script("return document.querySelectorAll('svg.chart').length") >= 3
            )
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
        _check_page(driver, read_journal(j))
        offline = driver.execute_async_script(
            "var done = arguments[0]; fetch('http://127.0.0.1:9/').then("
            "() => done('online'), () => done('offline'));"
        )
        assert offline == "offline"  # the network really was off
        png = driver.get_screenshot_as_png()
        assert _not_blank(png) > 20.0
        urls = [u for u in _requests(driver) if not u.startswith("http://127.0.0.1:9/")]
        assert all(u.startswith("file:") or u.startswith("data:") for u in urls), urls
        assert not [e for e in _severe(driver) if "127.0.0.1:9" not in e["message"]]
    finally:
        driver.quit()


def test_snapshot_numbers_are_finite_or_null(tmp_path):
    # The page formats null as a dash; a NaN would break strict JSON (and the event stream).
    j = tmp_path / "run.jsonl"
    opt = gaitbo.BayesOpt([(-1.0, 1.0)], n_init=2, seed=0, journal=j)
    for _ in range(3):
        x = opt.ask()
        opt.tell(x, None, failed=True, reason="fell") if x[0] > 0.5 else opt.tell(x, float(x[0]))
    opt.ask()  # pending
    snap = build_snapshot(j)
    text = json.dumps(snap, allow_nan=False)
    assert "NaN" not in text and math.isfinite(snap["best"]["value"])
