"""What the dashboard and the report show, computed from a journal: one JSON-ready snapshot.

Everything here only reads. The journal's bytes are copied once per snapshot into a private
temporary folder, and the model is rebuilt from that copy, so nothing can append to (or
repair) the journal, and the table, the model and the predictions all describe the same
bytes even while another process is writing.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gaitbo.journal import Contents, Trial, read_journal

Z95 = 1.959963984540054  # two-sided 95% normal quantile
SLICE_POINTS = 61
"""Grid points of each one-dimensional posterior slice."""
ONE_STEP_LIMIT = 150
"""Most recent finished trials whose one-step prediction a snapshot computes (each costs one
replay of the journal up to that trial, so a journal of thousands of trials would take
minutes); older trials show no predicted interval. A live dashboard keeps what it computed."""
ANIMATION_SECONDS = 6.0
"""Length of the simulated walk of the recommended Fox gait shown as an animation, s."""
ANIMATION_FPS = 25
"""Frames per second of that animation."""


# --------------------------------------------------------------------------- the model


def _model_from_journal(path: str | os.PathLike[str], upto: int | None = None) -> Any:
    """The optimizer of the run recorded in journal ``path``, rebuilt read-only; ``None`` when
    the journal holds no observation to fit a model on.

    ``upto=None``: the model after every finished trial (the current model). ``upto=k``: the
    model as it stood when trial ``k`` was handed out (its ``ask`` record, with the
    hyperparameters of the fit that chose it), i.e. the model that predicted trial ``k``'s
    value before it was measured; a trial told without an ``ask`` (user data) gets the model
    of the records before its ``tell``. Prior data of a lab journal (``lab.prior``) are part
    of the model in both cases.

    This is the only function that turns a journal into a model. It uses the public
    :meth:`gaitbo.BayesOpt.resume` with ``read_only=True`` on copies in a private temporary
    folder (never on ``path`` itself), and callers use only ``predict``, ``recommend``,
    ``trials()`` and ``model`` of the result (``ask`` and ``tell`` would raise).
    """
    from gaitbo import BayesOpt

    raw = Path(path).read_bytes()
    lines = raw.split(b"\n")
    if raw and not raw.endswith(b"\n"):
        lines = lines[:-1]  # a torn last line: read_journal skips it too
    keep: list[bytes] = []
    header: dict[str, Any] = {}
    lab: dict[str, Any] | None = None
    for line in lines:
        if not line.strip():
            continue
        try:
            rec = json.loads(line.decode("utf-8"))
        except ValueError:
            continue  # only the last line can be torn; read_journal has judged the rest
        kind = rec.get("type")
        if kind == "header":
            header = rec
            lab = rec.get("lab")
        elif kind == "lab":
            lab = rec
        if upto is not None and kind == "tell" and rec.get("id") == upto:
            break  # a trial told without an ask: the records before its result
        keep.append(line)
        if upto is not None and kind == "ask" and rec.get("id") == upto:
            break
    prior = (lab or {}).get("prior") or {}
    overrides: dict[str, Any] = {}
    if prior.get("y"):
        overrides["prior_data"] = (np.asarray(prior["X"], float), np.asarray(prior["y"], float))
    n_told = sum(1 for line in keep if b'"tell"' in line)
    if not header or (n_told == 0 and not overrides):
        return None
    with tempfile.TemporaryDirectory(prefix="gaitbo-dashboard-") as tmp:
        copy = os.path.join(tmp, "journal.jsonl")
        with open(copy, "wb") as fh:
            fh.write(b"\n".join(keep) + b"\n")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # read warnings are reported with the snapshot
            opt = BayesOpt.resume(copy, read_only=True, **overrides)
    if opt.n_evaluated == 0 and not overrides:
        return None
    return opt


def _predict(opt: Any, gp: Any, X: np.ndarray) -> dict[str, np.ndarray]:
    """Posterior at ``X`` ((m, d), user units), in the minimizer's units: ``mean``, ``std``
    of the latent objective (the engine's delta-method std), and ``std_meas``, the std of a
    new *measurement* there: the model's noise variance added in model units and mapped back
    with the same local slope of the output transform."""
    mean, std = opt.predict(X)
    mean = np.asarray(mean, dtype=float)
    std = np.asarray(std, dtype=float)
    u = (np.atleast_2d(X) - gp.input_lo_) / gp.input_width_
    _, sd_model = gp.predict(u, return_std=True)
    _, sd_model_noisy = gp.predict(u, return_std=True, include_noise=True)
    slope = np.where(sd_model > 1e-12, std / np.maximum(sd_model, 1e-300), np.nan)
    fallback = abs(float(gp.output_transform_.get("scale", 1.0)))
    slope = np.where(np.isfinite(slope), slope, fallback)
    return {"mean": mean, "std": std, "std_meas": slope * np.asarray(sd_model_noisy, float)}


# --------------------------------------------------------------------------- objective


def _fox_journal(contents: Contents) -> bool:
    """A journal of ``gaitbo fox`` (the simulator): Fox's parameters and bounds, and trials
    that carry the simulator's ``mean_velocity``."""
    from gaitbo import fox

    space = contents.header.get("space", {})
    if list(space.get("names") or []) != list(fox.PARAMETER_NAMES):
        return False
    if not np.array_equal(np.asarray(space.get("bounds"), float), fox.BOUNDS):
        return False
    return (
        any("mean_velocity" in (t.info or {}) for t in contents.finished) or not contents.finished
    )


def _setup(contents: Contents, space: Any) -> dict[str, Any]:
    """Parameters (name, low, high, unit) and objective (name, unit, direction, runs, sign)."""
    from gaitbo.lab import Space

    jspace = Space.from_journal(contents)
    fox_run = contents.lab is None and _fox_journal(contents)
    use = jspace
    if contents.lab is None and space is not None:
        use = space
    params = [
        {"name": p.name, "low": p.low, "high": p.high, "unit": p.unit, "description": p.description}
        for p in use.parameters
    ]
    o = use.objective
    objective = {
        "name": o.name,
        "unit": o.unit,
        "direction": o.direction,
        "runs": o.runs,
        "sign": o.sign,
    }
    if fox_run and space is None:
        objective = {
            "name": "walking speed (eq. 13)",
            "unit": "m/s",
            "direction": "maximize",
            "runs": 3,
            "sign": -1.0,
        }
        params = [dict(p, unit="paper deg" if i < 4 else "") for i, p in enumerate(params)]
    return {"parameters": params, "objective": objective, "fox": fox_run}


def check_space(contents: Contents, space: Any, where: str = "--space") -> None:
    """Raise ``ValueError`` (naming ``where``) if ``space`` does not describe the journal's
    parameters and bounds."""
    hs = contents.header.get("space", {})
    names = list(hs.get("names") or [])
    bounds = [[float(a), float(b)] for a, b in (hs.get("bounds") or [])]
    if names != list(space.names) or bounds != [[float(a), float(b)] for a, b in space.bounds]:
        raise ValueError(
            f"{where}: {space.source} has parameters {space.names} with bounds {space.bounds}, "
            f"but the journal was recorded with {names} and {bounds}"
        )


def _value(trial: Trial, sign: float) -> float | None:
    """A finished trial's value in the user's direction (``info.measured`` of a lab trial)."""
    if trial.status != "ok" or trial.y is None:
        return None
    m = (trial.info or {}).get("measured")
    if isinstance(m, (int, float)) and math.isfinite(float(m)):
        return float(m)
    return sign * float(trial.y)


def _runs(trial: Trial) -> int | None:
    runs = (trial.info or {}).get("runs")
    if isinstance(runs, list):
        return len(runs) + sum(1 for m in trial.measurements if m.get("status") != "ok")
    if trial.measurements:
        return len(trial.measurements)
    return None


def _falls(trial: Trial) -> int | None:
    """Falls of a trial: the ``k`` of its reported ``falls=(k, m)``, else ``info.falls`` (Fox)
    or the failed runs of a lab trial measured run by run (an operator records a fall as a
    failed run); ``None`` when unknown."""
    if trial.falls is not None:
        return int(trial.falls[0])
    f = (trial.info or {}).get("falls")
    if isinstance(f, (int, float)) and not isinstance(f, bool):
        return int(f)
    if trial.measurements:
        return sum(1 for m in trial.measurements if m.get("status") != "ok")
    return None


def _interval(mean: float, std: float, sign: float) -> tuple[float, float, float]:
    """``(mean, lo, hi)`` in the user's direction of a minimizer-unit ``mean ± 1.96 std``."""
    a, b = sign * (mean - Z95 * std), sign * (mean + Z95 * std)
    return sign * mean, min(a, b), max(a, b)


def _finite(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


# --------------------------------------------------------------------------- snapshot


class PredictionCache:
    """One-step-ahead predictions already computed, keyed by the journal (its ``created``
    stamp) and the trial's ``ask`` record: a finished trial's prediction never changes in an
    append-only journal, so a live dashboard computes one model per new trial."""

    def __init__(self) -> None:
        self.store: dict[tuple[Any, ...], dict[str, float] | None] = {}


def one_step_predictions(
    path: str | os.PathLike[str],
    cache: PredictionCache | None = None,
    limit: int | None = None,
) -> dict[int, dict[str, float] | None]:
    """For every finished trial of journal ``path``: what the model predicted for it before it
    was measured, in the minimizer's units (``mean``, latent ``std``, measurement ``std_meas``),
    or ``None`` where no model existed yet (the first trial of a run without prior data).

    ``mean ± 1.96 std_meas`` is the 95% predictive interval of the measurement (the model's
    measurement noise included); ``mean ± 1.96 std`` the 95% band of the mean value.
    ``limit``: compute only the last ``limit`` finished trials (in the order their results
    arrived; the others get ``None``); default: all.
    """
    contents = read_journal(path)
    return _one_step(path, contents, cache or PredictionCache(), limit)


def _one_step(
    path: str | os.PathLike[str],
    contents: Contents,
    cache: PredictionCache,
    limit: int | None = None,
) -> dict[int, dict[str, float] | None]:
    created = contents.header.get("created")
    out: dict[int, dict[str, float] | None] = {}
    order = contents.in_tell_order
    recent = None if limit is None else {t.id for t in order[max(0, len(order) - limit) :]}
    for t in contents.finished:
        key = (created, t.id, t.asked, tuple(t.x))
        if key not in cache.store and recent is not None and t.id not in recent:
            out[t.id] = None
            continue
        if key not in cache.store:
            pred = None
            opt = _model_from_journal(path, upto=t.id)
            if opt is not None:
                gp = opt.model
                if gp is not None:
                    p = _predict(opt, gp, np.asarray([t.x], dtype=float))
                    pred = {k: float(v[0]) for k, v in p.items()}
            cache.store[key] = pred
        out[t.id] = cache.store[key]
    return out


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def build_snapshot(
    journal: str | os.PathLike[str],
    space: Any = None,
    *,
    cache: PredictionCache | None = None,
    animation: bool = True,
    animation_cache: dict[tuple[float, ...], Any] | None = None,
) -> dict[str, Any]:
    """Everything the page shows about ``journal``, as JSON-ready data (see docs/dashboard.md).

    ``space``: a :class:`gaitbo.lab.Space` for a journal without a lab set-up (its units and
    objective); it must match the journal's parameters and bounds. ``cache`` keeps the
    one-step predictions between calls. Values are in the objective's direction (a walking
    speed to maximize is shown as measured, not negated). Raises ``FileNotFoundError`` if the
    journal is missing and ``ValueError`` if it is not a journal.
    """
    src = Path(journal)
    raw = src.read_bytes()
    cache = cache or PredictionCache()
    with tempfile.TemporaryDirectory(prefix="gaitbo-dashboard-") as tmp:
        copy = os.path.join(tmp, "journal.jsonl")
        with open(copy, "wb") as fh:
            fh.write(raw)
        try:
            contents = read_journal(copy)
        except ValueError as exc:
            raise ValueError(str(exc).replace(copy, str(src))) from None
        if space is not None:
            check_space(contents, space)
        setup = _setup(contents, space)
        snap = _snapshot(copy, contents, setup, cache)
    snap["journal"] = str(src)
    snap["read_at"] = _now()
    snap["bytes"] = len(raw)
    snap["warnings"] = [w.replace(copy, str(src)) for w in snap["warnings"]]
    snap["animation"] = None
    if setup["fox"] and animation and snap["recommendation"] is not None:
        x = tuple(snap["recommendation"]["x"])
        store = animation_cache if animation_cache is not None else {}
        if x not in store:
            store.clear()
            store[x] = _fox_animation(x)
        snap["animation"] = store[x]
    return snap


def _snapshot(
    path: str, contents: Contents, setup: dict[str, Any], cache: PredictionCache
) -> dict[str, Any]:
    obj = setup["objective"]
    sign = float(obj["sign"])
    maximize = obj["direction"] == "maximize"
    warn = list(contents.warnings)
    preds: dict[int, dict[str, float] | None] = {}
    opt = gp = None
    try:
        preds = _one_step(path, contents, cache, ONE_STEP_LIMIT)
        opt = _model_from_journal(path)
        gp = opt.model if opt is not None else None
    except (ValueError, RuntimeError) as exc:
        warn.append(f"model: could not rebuild the model from the journal ({exc})")
        opt = gp = None

    trials = []
    best_val: float | None = None
    best_id: int | None = None
    best_curve: list[float | None] = []
    inside = n_pred = 0
    for t in contents.trials:
        v = _value(t, sign)
        row: dict[str, Any] = {
            "id": t.id,
            "source": t.source,
            "status": t.status,
            "reason": t.reason,
            "value": v,
            "runs": _runs(t),
            "falls": _falls(t),
            "falls_reported": None if t.falls is None else [int(t.falls[0]), int(t.falls[1])],
            "duration": _finite(t.duration),
            "asked": t.asked,
            "told": t.told,
            "x": [float(a) for a in t.x],
            "measurements": len(t.measurements),
            "prediction": None,
            "inside": None,
        }
        p = preds.get(t.id)
        if p is not None:
            m, lo, hi = _interval(p["mean"], p["std_meas"], sign)
            _, llo, lhi = _interval(p["mean"], p["std"], sign)
            row["prediction"] = {"mean": m, "lo": lo, "hi": hi, "lo_latent": llo, "hi_latent": lhi}
            if v is not None and all(map(math.isfinite, (lo, hi))):
                row["inside"] = bool(lo <= v <= hi)
                inside += row["inside"]
                n_pred += 1
        if t.finished:
            if v is not None and (best_val is None or (v > best_val if maximize else v < best_val)):
                best_val, best_id = v, t.id
            best_curve.append(best_val)
        else:
            best_curve.append(None)
        row["best_so_far"] = best_curve[-1]
        trials.append(row)

    finished = contents.finished
    snap: dict[str, Any] = {
        "format": "gaitbo-dashboard",
        "version": 1,
        "parameters": setup["parameters"],
        "objective": obj,
        "fox": setup["fox"],
        "lab": contents.lab is not None,
        "created": contents.header.get("created"),
        "gaitbo": contents.header.get("gaitbo"),
        "config": dict(getattr(contents, "config", None) or contents.header.get("config") or {}),
        "trials": trials,
        "n_trials": len(contents.trials),
        "n_finished": len(finished),
        "n_failed": sum(1 for t in finished if t.status == "failed"),
        "n_pending": len(contents.pending),
        "n_retracted": sum(1 for t in contents.trials if t.status == "retracted"),
        "n_prior": len((((contents.lab or {}).get("prior") or {}).get("y")) or []),
        "best": None if best_id is None else {"trial": best_id, "value": best_val},
        "calibration": {
            "inside": inside,
            "n": n_pred,
            "without_prediction": sum(1 for t in finished if preds.get(t.id) is None),
        },
        "recommendation": None,
        "pending": [],
        "slices": [],
        "fall_model": None,
        "model": None,
        "warnings": warn,
    }
    if opt is None or gp is None:
        snap["pending"] = [
            {"id": t.id, "source": t.source, "x": list(t.x), "asked": t.asked, "prediction": None}
            for t in contents.pending
        ]
        return snap

    x_rec, _, _ = opt.recommend()
    p_rec = _predict(opt, gp, np.asarray([x_rec], dtype=float))
    m, lo, hi = _interval(float(p_rec["mean"][0]), float(p_rec["std"][0]), sign)
    _, plo, phi = _interval(float(p_rec["mean"][0]), float(p_rec["std_meas"][0]), sign)
    rec_id = _trial_at(finished, x_rec, contents)
    fall_model = _fall_model(contents, opt)
    p_fall_rec = None
    if fall_model is not None:
        p_fall_rec = _finite(opt.fall_probability(np.asarray([x_rec], dtype=float))[0])
    snap["recommendation"] = {
        "trial": rec_id,
        "x": [float(a) for a in x_rec],
        "mean": m,
        "std": float(p_rec["std"][0]),
        "lo": lo,
        "hi": hi,
        "lo_measurement": plo,
        "hi_measurement": phi,
        "p_fall": p_fall_rec,
    }
    pend = contents.pending
    if pend:
        pp = _predict(opt, gp, np.asarray([t.x for t in pend], dtype=float))
    for i, t in enumerate(pend):
        pm, plo, phi = _interval(float(pp["mean"][i]), float(pp["std_meas"][i]), sign)
        snap["pending"].append(
            {
                "id": t.id,
                "source": t.source,
                "x": [float(a) for a in t.x],
                "asked": t.asked,
                "measurements": len(t.measurements),
                "prediction": {"mean": pm, "lo": plo, "hi": phi},
            }
        )
    snap["slices"] = _slices(
        opt, gp, x_rec, setup["parameters"], contents, sign, fall_model is not None
    )
    if fall_model is not None and any(s["p_fall"] is not None for s in snap["slices"]):
        snap["fall_model"] = fall_model
    hyp = gp.hyperparameters
    width = np.asarray(gp.input_width_, dtype=float)
    noise_std = math.sqrt(max(float(p_rec["std_meas"][0]) ** 2 - float(p_rec["std"][0]) ** 2, 0.0))
    snap["model"] = {
        "observations": int(len(gp.X_train_)),
        "kernel": (getattr(contents, "config", None) or contents.header.get("config") or {}).get(
            "kernel"
        ),
        "output_transform": gp.output_transform_.get("kind"),
        "lengthscales": [float(a) for a in np.asarray(hyp["lengthscales"]) * width],
        "noise_std": noise_std,
    }
    return snap


def _trial_at(trials: Sequence[Trial], x: np.ndarray, contents: Contents) -> int | None:
    """The id of the trial evaluated at ``x`` (to 1e-9 of the box's width: the engine maps
    points through the unit cube and back), or ``None`` (a prior-data point)."""
    if not trials:
        return None
    b = np.asarray(contents.header.get("space", {}).get("bounds"), dtype=float)
    width = b[:, 1] - b[:, 0] if b.ndim == 2 and len(b) == len(x) else np.ones(len(x))
    X = np.asarray([t.x for t in trials], dtype=float)
    dist = np.max(np.abs(X - x) / width, axis=1)
    i = int(np.argmin(dist))
    return trials[i].id if dist[i] <= 1e-9 else None


def _fall_model(contents: Contents, opt: Any) -> dict[str, Any] | None:
    """What the page says about the run's fall model, or ``None`` when it has nothing to show:
    no finished trial reported ``falls=(k, m)``, or the run's ``fall_model`` is ``"none"``.

    ``kind``: the ``fall_model`` setting; ``trials``/``runs``/``falls``: how many finished
    trials reported falls, over how many runs, with how many falls (what it was fitted on);
    ``recommend_fall_risk``: the P(fall) per run the recommendation must not exceed when an
    evaluated gait meets it."""
    reported = [t.falls for t in contents.finished if t.falls is not None]
    config = getattr(contents, "config", None) or contents.header.get("config") or {}
    kind = config.get("fall_model", "gp-logit")
    if not reported or kind in (None, "none"):
        return None
    limit = _finite(getattr(opt, "recommend_fall_risk", config.get("recommend_fall_risk")))
    return {
        "kind": str(kind),
        "trials": len(reported),
        "runs": int(sum(m for _, m in reported)),
        "falls": int(sum(k for k, _ in reported)),
        "recommend_fall_risk": limit,
    }


def _slices(
    opt: Any,
    gp: Any,
    x_rec: np.ndarray,
    params: Sequence[dict[str, Any]],
    contents: Contents,
    sign: float,
    with_falls: bool = False,
) -> list[dict[str, Any]]:
    """One-dimensional posterior slices through the recommendation, one per parameter: the
    model's mean, its 95% band of the mean value and the 95% predictive interval of a
    measurement along that parameter with the others held at the recommendation.

    ``with_falls``: also the fall model's P(fall) per run on the same grid (``p_fall``, a list
    with ``None`` where the model gives no number); ``p_fall`` is ``None`` otherwise, or when
    the fall model gives no number anywhere (not fitted yet)."""
    d = len(x_rec)
    grids = []
    for i, p in enumerate(params[:d]):
        g = np.linspace(float(p["low"]), float(p["high"]), SLICE_POINTS)
        g = np.unique(np.append(g, x_rec[i]))
        grids.append(g)
    X = np.concatenate([np.tile(x_rec, (len(g), 1)) for g in grids])
    row = 0
    for i, g in enumerate(grids):
        X[row : row + len(g), i] = g
        row += len(g)
    p = _predict(opt, gp, X)
    pf = None
    if with_falls:
        pf = np.asarray(opt.fall_probability(X), dtype=float)
        if not np.isfinite(pf).any():
            pf = None
    out = []
    row = 0
    xs = np.asarray([t.x for t in contents.finished], dtype=float).reshape(-1, d)
    for i, g in enumerate(grids):
        sl = slice(row, row + len(g))
        row += len(g)
        mean, std, sm = p["mean"][sl], p["std"][sl], p["std_meas"][sl]
        a, b = sign * (mean - Z95 * std), sign * (mean + Z95 * std)
        c, e = sign * (mean - Z95 * sm), sign * (mean + Z95 * sm)
        out.append(
            {
                "name": params[i]["name"],
                "unit": params[i].get("unit", ""),
                "x": [float(v) for v in g],
                "mean": [float(v) for v in sign * mean],
                "lo": [float(v) for v in np.minimum(a, b)],
                "hi": [float(v) for v in np.maximum(a, b)],
                "lo_measurement": [float(v) for v in np.minimum(c, e)],
                "hi_measurement": [float(v) for v in np.maximum(c, e)],
                "at": float(x_rec[i]),
                "evaluated": [float(v) for v in xs[:, i]],
                "p_fall": None if pf is None else [_finite(v) for v in pf[sl]],
            }
        )
    return out


def _fox_animation(x: Sequence[float]) -> dict[str, Any]:
    """A simulated walk of gait ``x`` for the stick-figure animation: hip, knees, feet (m) and
    foot contacts at :data:`ANIMATION_FPS`, seed :data:`gaitbo.fox.CHECK_SEED`."""
    from gaitbo import fox

    run = fox.simulate(list(x), seed=fox.CHECK_SEED, record=True, duration=ANIMATION_SECONDS)
    t = np.asarray(run.t, dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0 / ANIMATION_FPS
    step = max(1, int(round(1.0 / (ANIMATION_FPS * dt))))
    idx = np.arange(0, len(t), step)

    def r(a: Any) -> list[Any]:
        return np.round(np.asarray(a, dtype=float)[idx], 4).tolist()

    return {
        "fps": 1.0 / (dt * step),
        "seed": fox.CHECK_SEED,
        "duration": ANIMATION_SECONDS,
        "speed": float(run.mean_velocity),
        "fell": bool(run.fell),
        "fall_time": _finite(run.fall_time),
        "t": r(t),
        "hip": r(run.trunk_xy),
        "knees": r(run.knees),
        "feet": r(run.feet),
        "contacts": np.asarray(run.contacts, dtype=bool)[idx].astype(int).tolist(),
    }
