"""Wall time per stage of the closed loop, measured by wrapping the methods each stage runs in (for the loop
benchmark; nothing else installs it). Time is exclusive: a stage called inside another (the LiDAR-only view
inside inference, the encoder inside training) is counted once, for the innermost stage."""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field


@dataclass
class StageClock:
    """Accumulated exclusive wall seconds and call counts per stage name."""

    now: Callable[[], float] = time.perf_counter
    seconds: dict[str, float] = field(default_factory=dict)
    calls: dict[str, int] = field(default_factory=dict)
    _stack: list[list] = field(default_factory=list)
    """[stage, time it last resumed] of the stages running now, innermost last."""

    def enter(self, stage: str) -> None:
        now = self.now()
        if self._stack:
            self._charge(self._stack[-1], now)
        self._stack.append([stage, now])
        self.calls[stage] = self.calls.get(stage, 0) + 1

    def leave(self) -> None:
        now = self.now()
        self._charge(self._stack.pop(), now)
        if self._stack:
            self._stack[-1][1] = now

    def _charge(self, frame: list, now: float) -> None:
        self.seconds[frame[0]] = self.seconds.get(frame[0], 0.0) + now - frame[1]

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
        """Each stage's fraction of ``total_s`` wall seconds, largest first."""
        return {k: round(v / total_s, 4) for k, v in sorted(self.seconds.items(), key=lambda kv: -kv[1])}
