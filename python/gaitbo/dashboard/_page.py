"""The page's HTML, script and style, shipped in the package (``gaitbo/dashboard/static``).

The live page links its script and style from the server; the report inlines both and its
snapshot, so it is one file that needs nothing else (no network, no server).
"""

from __future__ import annotations

import html
import json
from functools import cache
from importlib import resources
from typing import Any

#: Files the server may send from ``static/``, with their content types.
STATIC_TYPES = {
    "dashboard.js": "text/javascript; charset=utf-8",
    "dashboard.css": "text/css; charset=utf-8",
}

#: Content-Security-Policy of the report: inline script and style only, nothing fetched.
REPORT_CSP = (
    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:"
)


@cache
def _read(name: str) -> str:
    return (resources.files("gaitbo.dashboard") / "static" / name).read_text(encoding="utf-8")


def static_file(name: str) -> tuple[bytes, str] | None:
    """``(body, content type)`` of a file of the page, or ``None`` if there is no such file."""
    ctype = STATIC_TYPES.get(name)
    if ctype is None:
        return None
    return _read(name).encode("utf-8"), ctype


def _fill(title: str, head: str, body_end: str) -> str:
    page = _read("index.html")
    return (
        page.replace("{{TITLE}}", html.escape(title))
        .replace("{{HEAD}}", head)
        .replace("{{BODY_END}}", body_end)
    )


def page_html(title: str) -> str:
    """The live page: its script reads ``snapshot.json`` and ``events`` from its server."""
    return _fill(
        title,
        '<link rel="stylesheet" href="/static/dashboard.css">',
        '<script src="/static/dashboard.js"></script>',
    )


def _script_json(obj: Any) -> str:
    """JSON that is safe inside a ``<script>`` element (no ``</script>`` or ``<!--``)."""
    text = json.dumps(obj, allow_nan=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def report_html(snapshot: dict[str, Any], title: str) -> str:
    """One self-contained HTML file: the page with its style, script and ``snapshot`` inline."""
    css = _read("dashboard.css")
    js = _read("dashboard.js").replace("</", "<\\/")
    head = (
        f'<meta http-equiv="Content-Security-Policy" content="{REPORT_CSP}">\n'
        f"<style>\n{css}</style>"
    )
    body_end = (
        '<script type="application/json" id="gaitbo-snapshot">'
        + _script_json(snapshot)
        + "</script>\n<script>\n"
        + js
        + "</script>"
    )
    return _fill(title, head, body_end)
