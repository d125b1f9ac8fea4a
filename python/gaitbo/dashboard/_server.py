"""The dashboard's web server: Python's ``http.server`` with server-sent events.

Routes (GET and HEAD only; every other method is refused with 405, the server is read-only):

- ``/``: the page (HTML; its script and style come from ``/static/``);
- ``/static/dashboard.js``, ``/static/dashboard.css``: the page's code, shipped in the package;
- ``/snapshot.json``: the current snapshot (see :func:`gaitbo.dashboard.build_snapshot`);
- ``/events``: a ``text/event-stream`` that sends the snapshot at once and again each time the
  journal changes (the page needs no reload).

A watcher thread polls the journal's size and modification time every ``poll`` seconds and
rebuilds the snapshot when they change; a journal that cannot be read for a moment (being
replaced, a corrupt line) keeps the last good snapshot on the page with a warning.
"""

from __future__ import annotations

import ipaddress
import json
import os
import socket
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from gaitbo.dashboard._data import PredictionCache, build_snapshot
from gaitbo.dashboard._page import page_html, static_file

KEEPALIVE_SECONDS = 15.0
"""An SSE comment line is sent this often so proxies and browsers keep the stream open."""

#: Content-Security-Policy of every response: the page may load only from this server, so a
#: stray external URL would be blocked by the browser rather than fetched.
CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)


def is_loopback(host: str) -> bool:
    """True if ``host`` names only this machine (``localhost``, 127.0.0.0/8, ``::1``)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 (http.server's name)
        if self.server.dashboard.verbose:
            sys.stderr.write(f"gaitbo dashboard: {self.address_string()} {format % args}\n")

    def _send(self, status: int, body: bytes, ctype: str, head_only: bool = False) -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("Content-Security-Policy", CSP)
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if not head_only:
            self.wfile.write(body)

    def do_HEAD(self) -> None:  # noqa: N802 (http.server's name)
        self._route(head_only=True)

    def do_GET(self) -> None:  # noqa: N802
        self._route(head_only=False)

    def _refuse(self) -> None:
        self._send(405, b"read-only: GET only\n", "text/plain; charset=utf-8")

    do_POST = do_PUT = do_DELETE = do_PATCH = _refuse  # noqa: N815

    def _route(self, head_only: bool) -> None:
        path = self.path.split("?", 1)[0]
        dash = self.server.dashboard
        if path in ("/", "/index.html"):
            self._send(200, page_html(dash.title()).encode(), "text/html; charset=utf-8", head_only)
        elif path.startswith("/static/"):
            found = static_file(path[len("/static/") :])
            if found is None:
                self._send(404, b"not found\n", "text/plain; charset=utf-8", head_only)
            else:
                self._send(200, found[0], found[1], head_only)
        elif path == "/snapshot.json":
            self._send(200, dash.snapshot_bytes(), "application/json", head_only)
        elif path == "/events" and not head_only:
            self._events()
        else:
            self._send(404, b"not found\n", "text/plain; charset=utf-8", head_only)

    def _events(self) -> None:
        dash = self.server.dashboard
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Content-Security-Policy", CSP)
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        sent = -1
        last = time.monotonic()
        try:
            while not dash.stopping.is_set():
                version, body = dash.wait_for_change(sent, timeout=1.0)
                if version != sent:
                    self.wfile.write(b"event: snapshot\ndata: " + body + b"\n\n")
                    self.wfile.flush()
                    sent, last = version, time.monotonic()
                elif time.monotonic() - last > KEEPALIVE_SECONDS:
                    self.wfile.write(b": keep-alive\n\n")
                    self.wfile.flush()
                    last = time.monotonic()
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError):
            return  # the page was closed


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True
    dashboard: Dashboard


class Dashboard:
    """A running dashboard of one journal: ``start()`` binds and serves in background threads,
    ``url`` is where to point a browser, ``stop()`` shuts it down.

    ``host`` must be a loopback address unless ``allow_remote`` (then anyone who can reach the
    port can read the journal). ``port=0`` picks a free port. ``poll`` is the journal-watch
    interval in seconds (default 0.25). The journal is never written.
    """

    def __init__(
        self,
        journal: str | os.PathLike[str],
        space: Any = None,
        *,
        host: str = "127.0.0.1",
        port: int = 8765,
        allow_remote: bool = False,
        poll: float = 0.25,
        verbose: bool = False,
    ) -> None:
        if not is_loopback(host) and not allow_remote:
            raise ValueError(
                f"--host: {host!r} is not a loopback address; pass --allow-remote to serve other "
                "machines (anyone who can reach the port can then read the journal)"
            )
        if not isinstance(port, int) or not 0 <= port <= 65535:
            raise ValueError(f"--port: need an integer 0-65535, got {port!r}")
        if poll <= 0:
            raise ValueError(f"poll: need a number > 0, got {poll!r}")
        self.journal = Path(journal)
        self.space = space
        self.host, self.port = host, port
        self.poll = float(poll)
        self.verbose = verbose
        self.stopping = threading.Event()
        self._cond = threading.Condition()
        self._version = 0
        self._body = b"null"
        self._snapshot: dict[str, Any] | None = None
        self._stat: tuple[int, int, int] | None = None
        self._cache = PredictionCache()
        self._animations: dict[tuple[float, ...], Any] = {}
        self._server: _Server | None = None
        self._threads: list[threading.Thread] = []
        self.refresh()  # the first snapshot, so a bad journal fails before anything binds
        if self._snapshot is None:
            raise ValueError(f"--journal: cannot read {self.journal}: {self._error}")

    # ------------------------------------------------------------------ state
    _error: str = ""

    def title(self) -> str:
        return f"gaitbo dashboard: {self.journal.name}"

    def snapshot(self) -> dict[str, Any] | None:
        """The current snapshot (``None`` before the first successful read)."""
        with self._cond:
            return self._snapshot

    def snapshot_bytes(self) -> bytes:
        with self._cond:
            return self._body

    def wait_for_change(self, seen: int, timeout: float) -> tuple[int, bytes]:
        """Block until the snapshot's version differs from ``seen`` (or ``timeout`` s)."""
        with self._cond:
            if self._version == seen:
                self._cond.wait(timeout)
            return self._version, self._body

    def _stat_key(self) -> tuple[int, int, int] | None:
        try:
            st = os.stat(self.journal)
        except OSError:
            return None
        return (st.st_ino, st.st_size, st.st_mtime_ns)

    def refresh(self) -> bool:
        """Re-read the journal now if it changed; returns True if the snapshot changed."""
        key = self._stat_key()
        if key is not None and key == self._stat:
            return False
        try:
            snap = build_snapshot(
                self.journal,
                self.space,
                cache=self._cache,
                animation_cache=self._animations,
            )
        except (OSError, ValueError) as exc:
            self._error = str(exc)
            if self._snapshot is None:
                return False
            snap = dict(self._snapshot)
            snap["warnings"] = [
                f"cannot read the journal now ({exc}); showing the last good read"
            ] + [w for w in self._snapshot.get("warnings", []) if "last good read" not in w]
            snap["stale"] = True
        self._stat = key
        body = json.dumps(snap, allow_nan=False, separators=(",", ":")).encode()
        with self._cond:
            self._snapshot = snap
            self._body = body
            self._version += 1
            self._cond.notify_all()
        return True

    def _watch(self) -> None:
        while not self.stopping.wait(self.poll):
            try:
                self.refresh()
            except Exception as exc:  # noqa: BLE001 (a watcher must survive anything)
                sys.stderr.write(f"gaitbo dashboard: refresh failed: {exc!r}\n")

    # ------------------------------------------------------------------ serving
    @property
    def url(self) -> str:
        """``http://HOST:PORT/`` of the running server."""
        host = self.host if ":" not in self.host else f"[{self.host}]"
        return f"http://{host}:{self.port}/"

    def start(self) -> Dashboard:
        """Bind and serve in background threads; returns ``self``."""
        family = socket.AF_INET6 if ":" in self.host else socket.AF_INET
        cls = type("_Server", (_Server,), {"address_family": family})
        try:
            server = cls((self.host, self.port), _Handler)
        except OSError as exc:
            if self.port and exc.errno in (98, 48, 10048):  # EADDRINUSE on Linux/macOS/Windows
                raise ValueError(
                    f"--port: {self.port} is in use on {self.host}; choose another or --port 0"
                ) from None
            raise ValueError(
                f"--host/--port: cannot listen on {self.host}:{self.port}: {exc}"
            ) from None
        server.dashboard = self
        self._server = server
        self.port = int(server.server_address[1])
        for target, name in ((server.serve_forever, "http"), (self._watch, "watch")):
            th = threading.Thread(target=target, name=f"gaitbo-dashboard-{name}", daemon=True)
            th.start()
            self._threads.append(th)
        return self

    def stop(self) -> None:
        """Stop serving and watching (open event streams end within a second)."""
        self.stopping.set()
        with self._cond:
            self._cond.notify_all()
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
        for th in self._threads:
            th.join(timeout=5)

    def __enter__(self) -> Dashboard:
        return self.start()

    def __exit__(self, *exc: Any) -> None:
        self.stop()
