"""What the benchmark harnesses share: their results as JSON lines, one record per run,
appended durably so that an interrupted campaign resumes with the same command; the seed
arguments; the commit a record was measured at."""

from __future__ import annotations

import json
import os
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def read(paths: Any) -> list[dict[str, Any]]:
    """Every record of the JSON-lines files ``paths``, in order; a line torn by a kill (not
    JSON) is skipped."""
    recs = []
    for path in paths:
        for line in Path(path).read_text().splitlines():
            if line.strip():
                try:
                    recs.append(json.loads(line))
                except json.JSONDecodeError:
                    pass
    return recs


def append(path: str | os.PathLike[str], rec: dict[str, Any]) -> None:
    """Append ``rec`` as one line to ``path`` durably (creating its folder): an exclusive lock
    keeps concurrent writers' lines whole, a line cut by a kill is ended first, and the file
    is fsynced before returning."""
    import fcntl

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        fh.seek(0, os.SEEK_END)
        if fh.tell() > 0:
            fh.seek(fh.tell() - 1)
            torn = fh.read(1) != "\n"  # a line cut by a kill: end it, keep this record whole
            fh.seek(0, os.SEEK_END)
            if torn:
                fh.write("\n")
        fh.write(json.dumps(rec) + "\n")
        fh.flush()
        os.fsync(fh.fileno())


def parse_seeds(text: str) -> list[int]:
    """``3-7`` -> 3..7; ``1,4,5`` -> those; ``4`` -> seed 4 alone."""
    try:
        out: list[int] = []
        for part in text.split(","):
            a, sep, b = part.partition("-")
            out.extend(range(int(a), int(b) + 1) if sep else [int(a)])
    except ValueError:
        raise ValueError(f"seeds: expected A-B, a comma list or one seed, got {text!r}") from None
    if not out or min(out) < 0:
        raise ValueError(f"seeds: expected non-negative seeds, got {text!r}")
    return out


def seed_text(seeds: list[int]) -> str:
    """Seeds as a report states them: ``0-19`` for a range, else a comma list."""
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])
    return ", ".join(map(str, seeds))


@lru_cache(maxsize=1)
def commit() -> str:
    """The short hash of the checkout's HEAD, ``"unknown"`` outside a git checkout."""
    try:
        r = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        )
        return r.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
