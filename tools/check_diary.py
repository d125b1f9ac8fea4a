#!/usr/bin/env python3
"""Find phrases that describe how the work on gaitbo was organised instead of the product.

A reader of the code, the docs, the tests, the benchmarks or the changelog wants to know what
gaitbo does, its defaults and units, and where the evidence is; not in which numbered round
of work a number was measured, which work item asked for it, or who ran what. This script
scans every file git tracks (text files only; binary files such as PNGs are skipped) and
prints one line per hit::

    path:line: phrase  [rule]

and exits with status 1 if there is any hit, 0 otherwise, 2 on a usage error.

Usage::

    python tools/check_diary.py              # every tracked file of the repository
    python tools/check_diary.py FILE ...     # only these files
    python tools/check_diary.py --rules      # the rules and what each allows

What is allowed, by context (see ``RULES``): the product's ``gaitbo session`` command and the
operator's interactive session at the robot (lines that speak of ``gaitbo session``, a
``session`` prompt, journal or trial), references to other projects' trackers written as
``project#number`` (``optuna#332``) or as a URL, hex colours (``"#566573"``), a "helper"
that is a thread or a function, and the physical sense of "carried" (a load carried by a
leg). Literature references (volume/issue numbers of a journal paper) are allowed on lines
that name a volume. This script and its test are not scanned (``EXEMPT``): they have to name
the phrases they look for.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

#: Bytes read to decide whether a file is text (a NUL byte in them means binary).
SNIFF_BYTES = 8192

#: Files not scanned: this script and its test, which have to name the phrases they look for.
EXEMPT = {"tools/check_diary.py", "tests/test_no_diary.py"}

#: Folders skipped when the tree is walked without git (build output, caches, results).
SKIP_DIRS = {
    ".git",
    "target",
    "results",
    "__pycache__",
    ".venv",
    "venv",
    "node_modules",
    ".pytest_cache",
    ".ruff_cache",
    ".hypothesis",
    "build",
    "dist",
}


@dataclass(frozen=True)
class Rule:
    """One kind of diary phrase.

    ``pattern`` finds a candidate (case-insensitive); the candidate is allowed if any of
    ``allow_line`` matches anywhere on its line, or if any of ``allow_span`` matches a
    stretch of the line that contains the candidate.
    """

    name: str
    pattern: str
    allow_line: tuple[str, ...] = ()
    allow_span: tuple[str, ...] = ()
    why: str = ""


# The operator's interactive session at the robot is a product concept: `gaitbo session`,
# its prompt, its journal, a trial measured in one session and resumed in the next.
_LAB_SESSION = (
    r"gaitbo session",
    r"`session`",
    r"``session``",
    r"suggest/session",
    r"suggest/observe/status/session",
    r"\bcmd_session\b",
    r"\b_session_trial\b",
    r"\bSession\(",
    r"interactive session",
)

RULES: tuple[Rule, ...] = (
    Rule(
        "numbered-session",
        r"\bsessions?[ -]\d+|\bsession-\d|\(sessions?\b[^)]*\d",
        why="a numbered session of work (session, a number)",
    ),
    Rule(
        "relative-session",
        r"\b(this|that|previous|earlier|later|last|past|prior|same) sessions?\b"
        r"(?!\s+(closed|prompt))|\bsession's\b",
        allow_line=_LAB_SESSION
        + (r"\b(trials?|operators?|prompt|claims?|claimed|journal|measurements?)\b",),
        why="a session of work named relative to the present one; the lab session (a line "
        "about trials, the operator, the prompt or the journal) is allowed",
    ),
    Rule(
        "numbered-round",
        r"\brounds?[ -]\d+|\brounds? of work\b|\bstop[ -]\d+\b|\bsprints?\b",
        why="a numbered round or stop of work, rounds of work, a sprint",
    ),
    Rule(
        "issue-number",
        r"\b(github )?issues?[ _]?#?\d+|\b(PR|pull request)[ ]?#?\d+|(?<![\w&/#.\-])#\d+\b",
        allow_line=(r"\bvol(ume)?\.?\s*\d+",),
        allow_span=(
            r"[\"']#[0-9a-fA-F]{3,8}[\"']",  # a colour
            r"https?://\S+",
            r"\(#\d+-[\w-]+\)",  # a Markdown anchor: [2. How fast](#2-how-fast)
            r"[:\s]#[0-9a-fA-F]{3,8}\s*;",  # a CSS colour: stroke: #555;
        ),
        why="a reference to this project's tracker (issue or PR and a number, a bare hash and "
        "number); another project's (optuna#332) and URLs are allowed",
    ),
    Rule(
        "work-item",
        r"\b(the|this|that) issue('s)?\b(?! (of|with|is|here|that|when|was))"
        r"|\bacceptance (criteri\w*|test|bound|target)s?\b|^#+\s*acceptance\b",
        why="'the issue' (a work item), 'acceptance criteria' of a work item",
    ),
    Rule(
        "helper",
        r"\bhelpers?\b",
        allow_line=(r"\bthreads?\b",),
        allow_span=(
            r"\bhelpers? (function|functions|method|methods|script|scripts|class|classes)\b",
            r"\bhelpers? `",
            r"-{2,}\s*helpers?\b",  # a code section header: // ------ helpers, # -- helpers for
        ),
        why="a person who did part of the work; a helper thread or function is allowed",
    ),
    Rule(
        "who",
        r"\bagents?\b|\b(the|our) lead\b|\blead engineers?\b|\bthe lead's\b",
        allow_span=(r"\buser[- ]agent\b",),
        why="who did the work (an agent, the lead engineer)",
    ),
    Rule(
        "when",
        r"\btoday'?s?\b|\btonight\b|\byesterday\b|\bcarried (over|forward)\b|\bcarry[- ]over\b",
        why="time relative to the work (the present day, work carried over)",
    ),
)

_COMPILED = [
    (
        r,
        re.compile(r.pattern, re.IGNORECASE | re.MULTILINE),
        [re.compile(a, re.IGNORECASE) for a in r.allow_line],
        [re.compile(a, re.IGNORECASE) for a in r.allow_span],
    )
    for r in RULES
]


@dataclass(frozen=True)
class Hit:
    """A diary phrase at ``path``:``line`` (1-based)."""

    path: str
    line: int
    phrase: str
    rule: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.phrase}  [{self.rule}]"


def scan_text(text: str, path: str = "<text>") -> list[Hit]:
    """All hits in ``text`` (the contents of ``path``), in line order."""
    hits: list[Hit] = []
    for no, line in enumerate(text.splitlines(), start=1):
        for rule, pat, allow_line, allow_span in _COMPILED:
            if not pat.search(line):
                continue
            if any(a.search(line) for a in allow_line):
                continue
            spans = [m.span() for a in allow_span for m in a.finditer(line)]
            for m in pat.finditer(line):
                s, e = m.span()
                if any(a <= s and e <= b for a, b in spans):
                    continue
                hits.append(Hit(path, no, m.group(0).strip(), rule.name))
    return hits


def read_text(path: Path) -> str | None:
    """The file's text, or None for a binary or non-UTF-8 file."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    if b"\0" in data[:SNIFF_BYTES]:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def tracked_files(root: Path) -> list[str]:
    """Files git tracks under ``root`` (relative paths), or a walk of the tree without git."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z"], cwd=root, capture_output=True, check=True
        ).stdout.decode("utf-8")
        return [p for p in out.split("\0") if p and (root / p).is_file()]
    except (OSError, subprocess.CalledProcessError):
        files = []
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = [d for d in dirnames if d not in SKIP_DIRS]
            for f in filenames:
                files.append(os.path.relpath(os.path.join(dirpath, f), root))
        return sorted(files)


def scan_files(paths: list[str], root: Path) -> list[Hit]:
    """Hits in every text file of ``paths`` (relative to ``root`` or absolute)."""
    hits: list[Hit] = []
    for p in paths:
        text = read_text(root / p)
        if text is not None:
            hits.extend(scan_text(text, p))
    return hits


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="*", help="files to scan (default: every tracked file)")
    parser.add_argument("--rules", action="store_true", help="print the rules and exit")
    args = parser.parse_args(argv)
    if args.rules:
        for r in RULES:
            print(f"{r.name}: {r.why}\n    pattern: {r.pattern}")
        return 0
    root = Path(__file__).resolve().parent.parent
    if args.files:
        missing = [f for f in args.files if not Path(f).is_file()]
        if missing:
            print(f"check_diary: no such file: {', '.join(missing)}", file=sys.stderr)
            return 2
        hits = scan_files([os.path.abspath(f) for f in args.files], Path("/"))
        hits = [Hit(os.path.relpath(h.path), h.line, h.phrase, h.rule) for h in hits]
    else:
        hits = scan_files([p for p in tracked_files(root) if p not in EXEMPT], root)
    for h in hits:
        print(h)
    if hits:
        n_files = len({h.path for h in hits})
        print(f"check_diary: {len(hits)} diary phrase(s) in {n_files} file(s)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
