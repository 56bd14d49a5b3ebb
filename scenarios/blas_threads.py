"""One thread for the BLAS libraries that NumPy, SciPy and OpenCV bundle, in every process of the harness.

The loop's matrix products are small ((N,3) @ (3,3)), so a second BLAS thread gains nothing, while OpenBLAS
keeps its workers spinning after each call, and on two cores they take the CPU from Open3D's ray casting
and MuJoCo's renderer: one camera frame's truth went from 0.19 s to 0.07 s and a 20 s drive with labels
from 42 s to 32 s with one BLAS thread (same labels, byte for byte). Torch's own thread pool is left alone.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits

_limits: list = []


def single_threaded_blas() -> None:
    """Limit every loaded BLAS to one thread for the rest of the process (idempotent)."""
    if not _limits:
        _limits.append(threadpool_limits(limits=1, user_api="blas"))
