"""`Hub`: the latest of everything the page shows, with change versions, for many readers.

Writers (Zenoh callbacks, the frame encoder) `put` a named item or `log` an event; each
change takes the next version number and wakes the readers. A reader (one per browser
connection) remembers the last version it sent and asks `changes_since(v)`: it gets only
the newest value of each item (latest-only, so a slow browser skips frames instead of
building a backlog) plus every logged event it has not seen (errors are never skipped
while fewer than `events_kept` arrive between two reads).
"""

from __future__ import annotations

import threading
from collections import deque
from typing import Any


class Hub:
    """Versioned latest values (`put`) and a bounded event log (`log`)."""

    def __init__(self, events_kept: int = 200) -> None:
        self._cond = threading.Condition()
        self._version = 0
        self._items: dict[str, tuple[int, Any]] = {}
        self._events: deque[tuple[int, str, Any]] = deque(maxlen=events_kept)

    @property
    def version(self) -> int:
        with self._cond:
            return self._version

    def put(self, name: str, value: Any) -> int:
        """Replace item `name`; returns the new version."""
        with self._cond:
            self._version += 1
            self._items[name] = (self._version, value)
            self._cond.notify_all()
            return self._version

    def log(self, kind: str, value: Any) -> int:
        """Append an event of `kind`; returns its version."""
        with self._cond:
            self._version += 1
            self._events.append((self._version, kind, value))
            self._cond.notify_all()
            return self._version

    def get(self, name: str, default: Any = None) -> Any:
        with self._cond:
            entry = self._items.get(name)
            return default if entry is None else entry[1]

    def events(self, kind: str) -> list[Any]:
        with self._cond:
            return [value for _, k, value in self._events if k == kind]

    def changes_since(self, seen: int, timeout_s: float) -> tuple[int, list[tuple[str, Any]]]:
        """Wait up to `timeout_s` for a version above `seen`; returns (version, [(name, value)]).

        Items come first (each once, newest value, in the order of their last change: a
        reader sees what was put together in the order it was put), then events in order.
        """
        with self._cond:
            self._cond.wait_for(lambda: self._version > seen, timeout=timeout_s)
            changed = sorted((v, name, value) for name, (v, value) in self._items.items() if v > seen)
            items = [(name, value) for _, name, value in changed]
            events = [(kind, value) for v, kind, value in self._events if v > seen]
            return self._version, items + events
