"""A cap on what a block of code may allocate, so a fuzzed input that would eat the machine's memory fails
its test with a MemoryError instead (the address-space limit, raised back when the block ends)."""

from __future__ import annotations

import contextlib
import resource
from collections.abc import Iterator

GIB = 2**30


def _address_space_bytes() -> int:
    """This process's current virtual size (bytes), from /proc."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[0]) * resource.getpagesize()


@contextlib.contextmanager
def memory_cap(extra_bytes: int = GIB) -> Iterator[None]:
    """Within the block, allocations beyond ``extra_bytes`` over the current virtual size raise MemoryError."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = _address_space_bytes() + extra_bytes
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
