"""A live dashboard of a run and a shareable report, both read from the run's journal.

``gaitbo dashboard --journal J`` serves a page on ``http://127.0.0.1:8765/`` that updates the
moment a trial lands in the journal (server-sent events; no reload): the trial table, the
value of every trial with the interval the model predicted for it, the best so far, the
pending trial, the recommendation with its uncertainty, one-dimensional posterior slices
through the recommendation, and for a ``gaitbo fox`` journal the recommended gait walking.
``gaitbo report --journal J -o report.html`` writes the same views as one self-contained HTML
file. Both work offline (the page's script and style ship in this package; nothing is fetched
from anywhere else) and never write the journal. See ``docs/dashboard.md``.

Python API: :func:`build_snapshot` (the numbers the page shows, as JSON-ready data),
:func:`one_step_predictions` (what the model predicted for each trial before it was measured),
:class:`Dashboard` (the server, for embedding and tests) and :func:`write_report`.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from gaitbo.dashboard._data import (
    ANIMATION_FPS,
    ANIMATION_SECONDS,
    SLICE_POINTS,
    PredictionCache,
    build_snapshot,
    one_step_predictions,
)
from gaitbo.dashboard._page import report_html
from gaitbo.dashboard._server import Dashboard, is_loopback

__all__ = [
    "ANIMATION_FPS",
    "ANIMATION_SECONDS",
    "SLICE_POINTS",
    "Dashboard",
    "PredictionCache",
    "build_snapshot",
    "is_loopback",
    "one_step_predictions",
    "report_html",
    "write_report",
]


def write_report(
    journal: str | os.PathLike[str],
    out: str | os.PathLike[str],
    space: Any = None,
) -> Path:
    """Write the report of ``journal`` to ``out`` (one HTML file with its style, script and
    data inline) and return its path. ``space``: a :class:`gaitbo.lab.Space` giving units and
    the objective to a journal that has none."""
    snap = build_snapshot(journal, space)
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(report_html(snap, f"gaitbo report: {Path(journal).name}"), encoding="utf-8")
    return path
