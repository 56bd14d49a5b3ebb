"""One thread for the BLAS libraries that NumPy, SciPy and OpenCV bundle, in every process of the harness.

The loop's matrix products are small ((N,3) @ (3,3)), so a second BLAS thread gains nothing, while OpenBLAS
keeps its workers spinning after each call, and on two cores they take the CPU from Open3D's ray casting
and MuJoCo's renderer: one camera frame's truth went from 0.19 s to 0.07 s and a 20 s drive with labels
from 42 s to 32 s with one BLAS thread (same labels, byte for byte). Torch's own thread pool is left alone.
"""

from __future__ import annotations

from threadpoolctl import threadpool_limits


def single_threaded_blas() -> None:
    """Limit every BLAS loaded so far to one thread for the rest of the process. Call it again once the
    heavy modules are imported: SciPy and OpenCV load OpenBLAS copies of their own, with a thread per core,
    and NumPy's was back at two threads after they loaded (in the loop benchmark its server thread then spun
    0.12 core-s per simulated second)."""
    threadpool_limits(limits=1, user_api="blas")  # applied now; nothing restores it
