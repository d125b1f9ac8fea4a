"""One run state: the settings live once (in Rust), trials have ids, results cannot be lost,
misattributed or silently changed."""

from __future__ import annotations

import ast
import inspect
import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from gaitbo import BayesOpt, Config, Trial, minimize
from gaitbo._bayesopt import DEFAULTS, SETTINGS
from gaitbo.journal import read_journal

PKG = Path(__file__).resolve().parents[1] / "python" / "gaitbo"
ROOT = PKG.parents[1]


def _quad(x):
    x = np.asarray(x, dtype=float)
    return float(np.sum((x - 0.3) ** 2))


# ---------------------------------------------------------------------- one configuration
def test_every_default_is_the_rust_one_in_signatures_stubs_and_reference():
    assert set(DEFAULTS) == set(SETTINGS)
    for fn in (BayesOpt.__init__, minimize):
        params = inspect.signature(fn).parameters
        for name in SETTINGS:
            assert params[name].default == DEFAULTS[name], (fn.__name__, name)
    # The stub of gaitbo._core.Config lists the same settings with the same defaults.
    tree = ast.parse((PKG / "_core.pyi").read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Config")
    init = next(n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name == "__init__")
    stub = {a.arg: ast.literal_eval(d) for a, d in zip(init.args.kwonlyargs, init.args.kw_defaults)}
    assert stub == DEFAULTS
    # The reference shows each setting with its default in BayesOpt's signature.
    ref = (ROOT / "docs" / "reference.md").read_text()
    section = ref.split("### `gaitbo.BayesOpt` (class)")[1].split("\n### ")[0]
    for name in SETTINGS:
        assert f"{name}={DEFAULTS[name]!r}" in section, name


@pytest.mark.parametrize(
    "name, bad", [("kappa", -1.0), ("n_init", 2.5), ("acquisition", "foo"), ("delta", 1.5)]
)
def test_settings_are_checked_once_in_rust_and_named(name, bad):
    makers = (
        lambda kw: Config(**kw),
        lambda kw: BayesOpt([(0.0, 1.0)], **kw),
        lambda kw: minimize(_quad, [(0.0, 1.0)], n_evals=2, **kw),
    )
    for make in makers:
        with pytest.raises(ValueError, match=f"`{name}`") as info:
            make({name: bad})
        assert repr(bad).strip("'") in str(info.value)
    with pytest.raises(TypeError, match="unknown setting"):
        BayesOpt([(0.0, 1.0)], kapa=1.0)


def test_gp_ucb_with_a_fixed_kappa_is_ucb_with_that_kappa():
    a = BayesOpt([(0.0, 1.0)] * 2, acquisition="gp-ucb", kappa=2.0, seed=0, n_init=2)
    b = BayesOpt([(0.0, 1.0)] * 2, acquisition="ucb", kappa=2.0, seed=0, n_init=2)
    for _ in range(4):
        xa, xb = a.ask(), b.ask()
        np.testing.assert_array_equal(xa, xb)
        a.tell(xa, _quad(xa))
        b.tell(xb, _quad(xb))
    assert a.history[-1]["kappa"] == 2.0


def test_config_object_and_keywords_are_the_same_thing(tmp_path):
    cfg = Config(kernel="matern52", n_init=2, seed=4)
    a = BayesOpt([(0.0, 1.0)], config=cfg)
    b = BayesOpt([(0.0, 1.0)], kernel="matern52", n_init=2, seed=4)
    assert a.config == b.config and a.kernel == "matern52"
    assert cfg.replace(seed=5).seed == 5 and cfg.seed == 4


# ---------------------------------------------------------------------- structure
def _modules():
    for path in sorted(PKG.rglob("*.py")):
        yield path, ast.parse(path.read_text())


def _own_private_names(tree: ast.AST) -> set[str]:
    """Private names a module defines itself (functions, classes, attributes it assigns)."""
    own = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            own.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            own.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            own.add(node.id)
    return {n for n in own if n.startswith("_")}


def _foreign_modules(tree: ast.AST) -> set[str]:
    """Names bound to modules from outside the package (``argparse``, ``np``, ...)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {
                (a.asname or a.name).split(".")[0] for a in node.names if "gaitbo" not in a.name
            }
    return out


def test_no_module_uses_another_modules_private_names():
    offences = []
    for path, tree in _modules():
        own, foreign = _own_private_names(tree), _foreign_modules(tree)
        for node in ast.walk(tree):
            is_own = isinstance(node, ast.ImportFrom) and (node.module or "").startswith("gaitbo")
            if is_own:
                for alias in node.names:
                    private = alias.name.startswith("_") and not alias.name.endswith("__")
                    if private and not node.module.endswith("gaitbo"):
                        offences.append(f"{path.name}: from {node.module} import {alias.name}")
            if isinstance(node, ast.Attribute) and node.attr.startswith("_"):
                if node.attr.endswith("__") or node.attr in own:
                    continue
                if isinstance(node.value, ast.Name) and node.value.id in foreign:
                    continue  # another library's business
                offences.append(f"{path.name}:{node.lineno}: .{node.attr}")
    assert offences == []


def test_no_import_cycle_inside_the_package():
    names = {
        ".".join(("gaitbo", *p.relative_to(PKG).with_suffix("").parts)).removesuffix(".__init__")
        for p, _ in _modules()
    }
    edges: dict[str, set[str]] = {}
    for path, tree in _modules():
        mod = ".".join(("gaitbo", *path.relative_to(PKG).with_suffix("").parts))
        mod = mod.removesuffix(".__init__")
        deps = edges.setdefault(mod, set())
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            for t in targets:
                if t in names and t != mod and t != "gaitbo":
                    deps.add(t)
    edges.pop("gaitbo", None)  # the package's __init__ re-exports; it is no module's dependency
    seen: dict[str, int] = {}

    def visit(m: str, stack: list[str]) -> None:
        if seen.get(m) == 1:
            raise AssertionError("import cycle: " + " -> ".join([*stack, m]))
        if seen.get(m) == 2:
            return
        seen[m] = 1
        for dep in sorted(edges.get(m, ())):
            visit(dep, [*stack, m])
        seen[m] = 2

    for m in sorted(edges):
        visit(m, [])


# ---------------------------------------------------------------------- trials and ids
def test_ask_returns_trials_with_ids_and_tell_attributes_by_id(tmp_path):
    opt = BayesOpt([(0.0, 1.0)] * 2, n_init=3, seed=1, journal=tmp_path / "j.jsonl")
    a, b = opt.ask(), opt.ask()
    assert isinstance(a, Trial) and (a.id, b.id) == (0, 1) and a.source == "init"
    assert (a * 1).id is None  # a derived array is a plain point
    opt.tell(b, 2.0)  # out of order: attributed by id
    opt.tell(a, 1.0)
    got = {t["id"]: t["y"] for t in opt.trials()}
    assert got == {0: 1.0, 1: 2.0}
    batch = opt.ask(2)
    assert batch.shape == (2, 2) and batch.ids == [2, 3]
    opt.tell(id=3, y=5.0)
    with pytest.raises(ValueError, match="already ok"):
        opt.tell(id=3, y=6.0)
    with pytest.raises(ValueError, match="handed out at"):
        opt.tell(batch[0] + 0.01, 1.0, id=2)


def test_prior_data_inside_the_bounds_count_toward_the_initial_design():
    X = np.array([[0.1, 0.2], [0.8, 0.4]])
    opt = BayesOpt([(0.0, 1.0)] * 2, n_init=3, seed=0, prior_data=(X, [1.0, 2.0]))
    sources = []
    for _ in range(3):
        t = opt.ask()
        sources.append(t.source)
        opt.tell(t, _quad(t))
    assert sources == ["init", "bo", "bo"]


# ---------------------------------------------------------------------- objectives and results
@pytest.mark.parametrize(
    "value", [np.array([0.5]), np.array(0.5), np.float32(0.5), np.array([[0.5]])]
)
def test_one_element_results_are_scalars(value):
    res = minimize(lambda x: value, [(0.0, 1.0)], n_evals=3, seed=0)
    assert res.success and res.fun_best_observed == 0.5


@pytest.mark.parametrize(
    "value, kind",
    [(None, "NoneType"), ((1.0, 5), "tuple"), (np.ones(2), "shape (2,)"), ("broken", "str")],
)
def test_a_result_of_the_wrong_type_fails_at_the_first_evaluation(value, kind, tmp_path):
    path = tmp_path / "j.jsonl"
    with pytest.raises(
        TypeError, match="trial 0: objective: need a number, got .*" + re.escape(kind)
    ):
        minimize(lambda x: value, [(0.0, 1.0)], n_evals=3, seed=0, journal=path)
    c = read_journal(path)
    assert [t.status for t in c.trials] == ["pending"]  # offered again on resume


def test_a_run_whose_every_trial_failed_says_so_and_why(tmp_path):
    def broken(x):
        raise OSError("robot unplugged")

    res = minimize(broken, [(0.0, 1.0)], n_evals=3, seed=0)
    assert not res.success and "robot unplugged" in res.message
    assert res.x is None and res.fun is None
    assert res.fun_best_observed is None and res.x_best_observed is None
    assert res.nfev == 3 and res.n_failed == 3
    with pytest.raises(ValueError, match="no successful trial yet; last failure: OSError"):
        res.optimizer.recommend()


# ---------------------------------------------------------------------- settings on resume
def test_resuming_with_other_settings_is_refused_unless_asked_for(tmp_path):
    path = tmp_path / "j.jsonl"
    minimize(_quad, [(0.0, 1.0)] * 2, n_evals=4, n_init=3, seed=2, journal=path)
    for change in ({"kernel": "matern52"}, {"n_init": 5}, {"acquisition": "ei"}):
        with pytest.raises(ValueError, match=f"{next(iter(change))}: journal .* given"):
            minimize(_quad, [(0.0, 1.0)] * 2, n_evals=6, journal=path, **change)
    # Unchanged settings are fine, named or not.
    minimize(_quad, [(0.0, 1.0)] * 2, n_evals=5, n_init=3, journal=path)
    res = minimize(
        _quad, [(0.0, 1.0)] * 2, n_evals=7, journal=path, kernel="matern52", allow_changes=True
    )
    assert res.optimizer.kernel == "matern52"
    recs = [json.loads(line) for line in path.read_text().splitlines()]
    changes = [r for r in recs if r["type"] == "config"]
    assert len(changes) == 1 and changes[0]["changes"]["kernel"] == ["se_ard", "matern52"]
    again = BayesOpt.resume(path)  # later resumes use the journaled change
    assert again.kernel == "matern52" and again.n_evaluated == 7


# ---------------------------------------------------------------------- corrections
def test_retract_and_amend_correct_the_model_and_survive_a_resume(tmp_path):
    path = tmp_path / "j.jsonl"
    opt = BayesOpt([(0.0, 1.0)], n_init=4, seed=3, journal=path)
    for _ in range(4):
        t = opt.ask()
        opt.tell(t, _quad(t))
    opt.tell(opt.ask(), 10.0)  # a typo: meant 0.10
    opt.amend(4, 0.10)
    opt.retract(1, reason="sensor glitch")
    assert [t["status"] for t in opt.trials()] == ["ok", "retracted", "ok", "ok", "ok"]
    assert opt.y.tolist() == [opt.trial(i)["y"] for i in (0, 2, 3, 4)]
    assert opt.y[-1] == 0.10
    nxt = opt.ask()
    again = BayesOpt.resume(path)
    np.testing.assert_array_equal(again.y, opt.y)
    np.testing.assert_array_equal(again.ask(), nxt)  # the pending trial is offered again


# ---------------------------------------------------------------------- processes
_HOLD = textwrap.dedent(
    """
    import sys, time
    from gaitbo import minimize
    def slow(x):
        print("EVAL", flush=True)
        time.sleep(30)
        return 0.0
    minimize(slow, [(0.0, 1.0)], n_evals=3, seed=0, journal=sys.argv[1])
    """
)


def test_a_second_process_on_a_running_journal_is_refused(tmp_path):
    path = tmp_path / "j.jsonl"
    first = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert first.stdout.readline().strip() == "EVAL"
        second = subprocess.run(
            [sys.executable, "-c", _HOLD, str(path)], capture_output=True, text=True, timeout=60
        )
        assert second.returncode != 0
        assert f"journal {path} is in use by process {first.pid}" in second.stderr
        assert "EVAL" not in second.stdout  # it evaluated nothing
    finally:
        first.kill()
        first.wait()
        first.stdout.close()
    # Once the first is gone the journal resumes, and its pending trial is offered again.
    opt = BayesOpt.resume(path)
    assert [t["status"] for t in opt.trials()] == ["pending"]


_FIT = textwrap.dedent(
    """
    import time, numpy as np
    from gaitbo import GaussianProcess
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (1500, 6))
    y = np.sin(X.sum(1)) + 0.1 * rng.standard_normal(len(X))
    gp = GaussianProcess(restarts=20)
    print("FITTING", flush=True)
    try:
        gp.fit(X, y)
    except KeyboardInterrupt:
        print("INTERRUPTED", time.monotonic(), flush=True)
        raise
    print("DONE", flush=True)
    """
)


def test_ctrl_c_stops_a_long_gp_fit_within_a_second():
    proc = subprocess.Popen(
        [sys.executable, "-c", _FIT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "FITTING"
    time.sleep(1.0)  # inside the Rust fit by now
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    line = proc.stdout.readline().split()
    proc.kill()
    proc.communicate(timeout=30)
    assert line and line[0] == "INTERRUPTED", line
    assert float(line[1]) - sent < 1.0


def test_owner_lock_is_per_process_so_a_notebook_can_reopen(tmp_path):
    path = tmp_path / "j.jsonl"
    a = BayesOpt([(0.0, 1.0)], seed=0, journal=path)
    b = BayesOpt([(0.0, 1.0)], seed=0, journal=path)  # same process: not refused
    a.close()
    b.close()
    assert os.path.exists(str(path) + ".owner")


# ---------------------------------------------------------------------- falls
def test_falls_are_an_outcome_of_the_trial_journaled_and_resumed(tmp_path):
    path = tmp_path / "j.jsonl"

    def walk(x):
        return _quad(x), {"falls": (int(x[0] > 0.5), 3), "speed": 0.4}

    minimize(walk, [(0.0, 1.0)], n_evals=4, seed=0, journal=path)
    c = read_journal(path)
    assert [t.falls for t in c.trials] == [(int(t.x[0] > 0.5), 3) for t in c.trials]
    assert all("falls" not in t.info and t.info["speed"] == 0.4 for t in c.trials)
    opt = BayesOpt.resume(path)
    assert [t["falls"] for t in opt.trials()] == [t.falls for t in c.trials]
    opt.amend(0, 1.0, falls=(3, 3))
    assert BayesOpt.resume(path, read_only=True).trial(0)["falls"] == (3, 3)
    for bad in [(4, 3), (1, 0), (-1, 2), (1.0, 3), "1/3"]:
        with pytest.raises(ValueError, match="falls"):
            opt.tell(opt.ask(), 1.0, falls=bad)
