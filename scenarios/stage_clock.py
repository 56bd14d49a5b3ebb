"""Wall time per stage of the closed loop, measured by wrapping the methods each stage runs in (for the loop
benchmark; nothing else installs it). Time is exclusive: a stage called inside another (the LiDAR-only view
inside inference, the encoder inside training) is counted once, for the innermost stage. Each thread keeps
its own stack; stages run on threads other than the one that made the clock (the label worker) are summed
apart, in ``background``, since they overlap the loop's own time."""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field


@dataclass
class StageClock:
    """Accumulated exclusive wall seconds and call counts per stage name."""

    now: Callable[[], float] = time.perf_counter
    seconds: dict[str, float] = field(default_factory=dict)
    """The making thread's stages."""
    calls: dict[str, int] = field(default_factory=dict)
    background: dict[str, float] = field(default_factory=dict)
    """Stages run on other threads."""
    background_calls: dict[str, int] = field(default_factory=dict)
    _main: int = field(default_factory=threading.get_ident)
    _stacks: dict[int, list[list]] = field(default_factory=dict)
    """Per thread, [stage, time it last resumed] of the stages running now, innermost last."""

    def _books(self) -> tuple[list[list], dict[str, float], dict[str, int]]:
        me = threading.get_ident()
        stack = self._stacks.setdefault(me, [])
        return (stack, self.seconds, self.calls) if me == self._main else (stack, self.background,
                                                                            self.background_calls)

    def enter(self, stage: str) -> None:
        now = self.now()
        stack, seconds, calls = self._books()
        if stack:
            _charge(seconds, stack[-1], now)
        stack.append([stage, now])
        calls[stage] = calls.get(stage, 0) + 1

    def leave(self) -> None:
        now = self.now()
        stack, seconds, _ = self._books()
        _charge(seconds, stack.pop(), now)
        if stack:
            stack[-1][1] = now

    def wrap(self, fn, stage: str):
        """``fn`` with its calls charged to ``stage``."""
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            self.enter(stage)
            try:
                return fn(*args, **kwargs)
            finally:
                self.leave()

        return timed

    @contextmanager
    def installed(self, targets: list[tuple[object, str, str]]) -> Iterator[StageClock]:
        """Wrap each ``(owner, attribute, stage)`` (a class's method or a module's function) for the duration
        of the block, restoring the originals after it."""
        originals = [(owner, name, owner.__dict__[name]) for owner, name, _ in targets]
        try:
            for (owner, name, stage), (_, _, fn) in zip(targets, originals, strict=True):
                setattr(owner, name, self.wrap(fn, stage))
            yield self
        finally:
            for owner, name, fn in reversed(originals):
                setattr(owner, name, fn)

    def shares(self, total_s: float) -> dict[str, float]:
        """Each of the making thread's stages' fraction of ``total_s`` wall seconds, largest first."""
        return {k: round(v / total_s, 4) for k, v in sorted(self.seconds.items(), key=lambda kv: -kv[1])}


def _charge(seconds: dict[str, float], frame: list, now: float) -> None:
    seconds[frame[0]] = seconds.get(frame[0], 0.0) + now - frame[1]
