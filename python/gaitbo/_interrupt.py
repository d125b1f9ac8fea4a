"""Long Rust calls that Ctrl-C can stop.

The Rust core releases the GIL during long work (a MAP fit, an acquisition search). Run in
the main thread, such a call would hold off ``KeyboardInterrupt`` until it returns; run here,
it executes in a daemon thread while the main thread waits in short slices, so Ctrl-C raises
at once. Callers run the call on a copy of their Rust object and keep the result only when
the call returns, so an interrupted call leaves nothing half-changed; the abandoned thread
finishes on its own and its result is dropped.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

__all__ = ["call_interruptibly"]

#: How often (seconds) the waiting main thread wakes up to let Python run signal handlers.
SLICE = 0.05


def call_interruptibly(fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)``, with Ctrl-C raising ``KeyboardInterrupt`` within ~``SLICE`` seconds."""
    if threading.current_thread() is not threading.main_thread():
        return fn(*args)  # signals reach the main thread only
    box: dict[str, Any] = {}
    done = threading.Event()

    def run() -> None:
        try:
            box["result"] = fn(*args)
        except BaseException as exc:  # re-raised in the waiting thread
            box["error"] = exc
        finally:
            done.set()

    # Daemon: a process that exits after Ctrl-C must not wait for the Rust call.
    threading.Thread(target=run, name="gaitbo-core", daemon=True).start()
    while not done.wait(SLICE):
        pass
    if "error" in box:
        raise box["error"]
    return box["result"]
