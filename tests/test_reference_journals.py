"""The engine's behaviour is pinned by journals recorded with ``tests/data/record_journals.py``.

Every case is run again here and its journal compared record by record with the recorded one:
the points asked (and their source and optimizer state) and the values told must be identical
to the last bit. Wall-clock fields (``time``, ``duration``, ``created``, run times inside
``info``) and the header's form may differ.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(DATA))

import record_journals  # noqa: E402

CLOCK_KEYS = {"time", "duration", "created", "wall_time", "eval_time", "ask_time"}


def _strip(value):
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in CLOCK_KEYS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _records(path: Path) -> list[dict]:
    recs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return [_strip(r) for r in recs if r.get("type") != "header"]


@pytest.mark.parametrize("case", ["lqr", "fox", *record_journals.CASES])
def test_journal_identical_to_recorded(case, tmp_path):
    path = tmp_path / f"{case}.jsonl"
    record_journals.record(path, case)
    got, want = _records(path), _records(DATA / "journals" / f"{case}.jsonl")
    assert len(got) == len(want)
    for i, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"{case}: record {i + 1} differs"
