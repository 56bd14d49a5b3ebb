"""What the label process beside the loop runs before it labels: its thread pools. It lives in a module of its
own, importing only the labeler's side, because the process imports the module of the function it runs
first: from ``closed_loop`` it loaded torch and MuJoCo as well, 660 MB resident where it needs about half."""

from __future__ import annotations

from alter.raycast import set_cast_threads
from scenarios.blas_threads import single_threaded_blas


def label_process_threads() -> None:
    """Thread pools of a label process beside the loop: one BLAS thread, one Open3D thread."""
    single_threaded_blas()
    set_cast_threads(1)
