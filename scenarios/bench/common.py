"""What every benchmark shares: peak memory, progress lines on stderr, median timings."""

from __future__ import annotations

import resource
import sys
import time
from statistics import median


def peak_rss_mb() -> float:
    """Peak resident memory of this process (MiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def say(text: str) -> None:
    """A progress line on stderr (stdout carries only the JSON)."""
    print(f"bench: {text}", file=sys.stderr, flush=True)


def timed(fn, repeats: int) -> tuple[float, object]:
    """Median wall time (ms) of ``repeats`` calls and the last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return median(times), out
