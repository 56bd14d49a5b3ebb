"""Running a producer ahead of its consumer, on a thread of its own and within a bound in simulated seconds:
the drive (physics, render, LiDAR, truth) goes on simulating while the loop waits for a training cycle's head,
and the loop still sees exactly the sequence it would have made itself (the drive never reads the loop)."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")


class _Failed:
    """What the producer raised, queued after the items it made before."""

    def __init__(self, error: BaseException) -> None:
        self.error = error


class _Ahead:
    """The state the two threads share, under one condition."""

    def __init__(self, ahead_s: float) -> None:
        self.cond = threading.Condition()
        self.items: deque = deque()
        self.ahead_s = ahead_s
        self.taken_t: float | None = None
        """Stamp of the item the consumer took last (None before its first)."""
        self.first_t: float | None = None
        self.done = self.stop = False

    def room_for(self, t: float) -> bool:
        """May an item stamped ``t`` be made now: within ``ahead_s`` of what the consumer took last?"""
        base = self.taken_t if self.taken_t is not None else self.first_t
        return base is None or t - base <= self.ahead_s


def _produce(items: Iterable[T], stamp: Callable[[T], float], s: _Ahead) -> None:
    it = iter(items)
    try:
        for item in it:
            t = stamp(item)
            with s.cond:
                if s.first_t is None:
                    s.first_t = t
                while not s.stop and not s.room_for(t):
                    s.cond.wait()
                if s.stop:
                    return
                s.items.append(item)
                s.cond.notify_all()
    except BaseException as e:  # handed to the consumer, which raises it where the sequence broke
        with s.cond:
            s.items.append(_Failed(e))
    finally:
        close = getattr(it, "close", None)
        if close is not None:
            close()
        with s.cond:
            s.done = True
            s.cond.notify_all()


def read_ahead(items: Iterable[T], ahead_s: float, stamp: Callable[[T], float]) -> Iterator[T]:
    """``items`` in order, made on a thread of their own and queued up to ``ahead_s`` (simulated seconds, by
    ``stamp``) beyond the one the caller took last (the next one is made, then held back); 0 makes them on the
    caller's thread, as a plain loop would. What the producer raises is raised here after the items made
    before it; leaving early stops the producer."""
    if ahead_s < 0:
        raise ValueError(f"ahead_s must be >= 0, got {ahead_s}")
    if ahead_s == 0:
        yield from items
        return
    s = _Ahead(ahead_s)
    thread = threading.Thread(target=_produce, args=(items, stamp, s), name="alter-sim-drive", daemon=True)
    thread.start()
    try:
        while True:
            with s.cond:
                while not s.items and not s.done:
                    s.cond.wait()
                if not s.items:
                    return
                item = s.items.popleft()
                if isinstance(item, _Failed):
                    raise item.error
                s.taken_t = stamp(item)
                s.cond.notify_all()
            yield item
    finally:
        with s.cond:
            s.stop = True
            s.cond.notify_all()
        thread.join()
