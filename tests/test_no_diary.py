"""``tools/check_diary.py``: the repository reads as a product, not as a record of the work.

The checker's own rules are tested on small texts (what it must find, what it must allow);
the last test runs it on every tracked file, as ``make lint`` does.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECKER = ROOT / "tools" / "check_diary.py"

sys.path.insert(0, str(CHECKER.parent))
import check_diary  # noqa: E402

# The phrases are assembled from pieces so that this file does not itself contain them.
S, R, ISS = "sess" + "ion", "rou" + "nd", "iss" + "ue"

MUST_FIND = [
    (f"Measured in {S} 7 at load 5.", "numbered-session"),
    (f"re-run ({S} 9) with the same result", "numbered-session"),
    (f"seeds 3-7 were added in {S}s 3-5", "numbered-session"),
    (f"the {S}-5 section", "numbered-session"),
    (f"on this {S}'s machine", "relative-session"),
    (f"as measured in the previous {S}", "relative-session"),
    (f"the {R} 2 fixes", "numbered-round"),
    ("a spr" + "int of work", "numbered-round"),
    ("sto" + "p 3 of the plan", "numbered-round"),
    (f"Fox benchmark (GitHub {ISS} 4): BO vs random", "issue-number"),
    (f"the targets of {ISS} #7", "issue-number"),
    ("the performance work (#7)", "issue-number"),
    (f"The acceptance test of the {ISS}: 60 s", "work-item"),
    ("three hel" + "pers worked on it", "helper"),
    ("the le" + "ad engineer asked", "who"),
    ("an age" + "nt ran it", "who"),
    ("tod" + "ay's default", "when"),
    ("work carr" + "ied over from before", "when"),
]

MUST_ALLOW = [
    f"gaitbo {S} --space space.toml --journal trials.jsonl",
    f"`gaitbo suggest/observe/status/{S}`",
    f"A journal started by `gaitbo suggest`/`{S}`",
    f"The trial this {S} measures next, claimed: a free pending one",
    f"so a {S} closed after run 2 of 3 resumes at run 3",
    f"the next {S} continues at run 3 of the same trial",
    "the fix in optuna#332 and scikit-optimize#1097",
    f"https://github.com/optuna/optuna/{ISS}s/332",
    'colors = ["#8e44ad", "#566573"]',
    ".s-ground { stroke: #555; stroke-width: 2; }",
    "  // ------------------------------------------------------------------ hel" + "pers",
    "    # -- hel" + "pers for the subclasses",
    f"A value is in a {S}'s ``measurement`` record",
    f"with --force even if a {S} claims it (that {S} must then say so)",
    "[2. How fast](#2-how-fast-is-one-iteration)",
    "in a hel" + "per thread while the main thread waits",
    "the hel" + "pers `gp_default_prior()` / `gp_default_bounds()`",
    "Weight carr" + "ied by each leg spring when standing",
    "rounded to 3 digits; round-off of the solve",
    f"J. Mach. Learn. Res., vol. 12, {ISS} 3",
    f"the {ISS} of scale: a length-scale of 2.7 box widths",
]


@pytest.mark.parametrize(("text", "rule"), MUST_FIND)
def test_finds_diary_phrase(text, rule):
    hits = check_diary.scan_text(text, "x.md")
    assert hits and {h.rule for h in hits} == {rule}, hits


@pytest.mark.parametrize("text", MUST_ALLOW)
def test_allows_product_and_external_references(text):
    assert check_diary.scan_text(text, "x.md") == []


def test_cli_prints_file_line_phrase_and_fails(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text(f"# Title\n\nFine.\nMeasured in {S} 8 (load 4).\n", encoding="utf-8")
    binary = tmp_path / "img.png"
    binary.write_bytes(b"\x89PNG\0\0" + f"{S} 3".encode())  # binary files are skipped
    p = subprocess.run(
        [sys.executable, str(CHECKER), str(doc), str(binary)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert p.returncode == 1
    assert p.stdout.splitlines() == [f"doc.md:4: {S} 8  [numbered-session]"]
    clean = tmp_path / "clean.md"
    clean.write_text("What it does, the default, the unit.\n", encoding="utf-8")
    p = subprocess.run([sys.executable, str(CHECKER), str(clean)], capture_output=True, text=True)
    assert (p.returncode, p.stdout) == (0, "")


def test_repository_has_no_diary_phrases():
    p = subprocess.run([sys.executable, str(CHECKER)], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, "diary phrases (rewrite as product text):\n" + p.stdout
