"""A delay line: items put in at clock `t` come out once the clock reaches `t + delay`.

The sim delays its images with it (`[transport] image_delay_s`): in real time on the
monotonic clock [s], in lockstep on the frame counter (the delay rounded to whole frames,
so a run repeats). First in, first out; a zero delay passes items straight through.
"""

from __future__ import annotations

from collections import deque
from typing import Generic, TypeVar

T = TypeVar("T")


class DelayLine(Generic[T]):
    """Items in order, each released `delay` after it was put (same clock as `put`'s `now`)."""

    def __init__(self, delay: float) -> None:
        self.delay = delay
        self._items: deque[tuple[float, T]] = deque()

    def put(self, now: float, item: T) -> None:
        self._items.append((now + self.delay, item))

    def take_due(self, now: float) -> list[T]:
        """Every item whose time has come, oldest first."""
        out = []
        while self._items and self._items[0][0] <= now + 1e-9:
            out.append(self._items.popleft()[1])
        return out

    @property
    def next_due(self) -> float | None:
        """When the oldest waiting item comes out (None: nothing waits)."""
        return self._items[0][0] if self._items else None

    def clear(self) -> None:
        self._items.clear()
