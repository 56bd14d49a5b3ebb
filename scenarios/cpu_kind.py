"""Run a command as if on the other kind of CPU this project meets: an AVX-512 + AMX machine capped, library
by library, to the AVX2 instruction set of the AMD machines (no AVX-512, no AMX, no AVX-VNNI). Every library
that picks its kernels at run time is told so by its own switch; torch's precision 'auto' then resolves to
fp32 as it does there (``alter.model.device.amx_in_use``).

    python -m scenarios.cpu_kind avx2 pytest -q      # make test-avx2

Not capped (no run-time switch found): Embree inside Open3D (ray casts) and MuJoCo (physics)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

AVX2_ONLY = {
    "ATEN_CPU_CAPABILITY": "avx2",  # torch's own kernels
    "ONEDNN_MAX_CPU_ISA": "AVX2",  # oneDNN: convolutions, and bf16 / AMX
    "MKL_ENABLE_INSTRUCTIONS": "AVX2",  # MKL: torch's matrix products
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",  # NumPy's dispatched loops
    "OPENBLAS_CORETYPE": "Zen",  # NumPy's and SciPy's OpenBLAS
    "LP_NATIVE_VECTOR_WIDTH": "256",  # Mesa's llvmpipe, which renders the camera
}
"""The environment that caps an AVX-512 machine to AVX2 (each variable is read when its library loads);
``env_for`` adds OpenCV's, which depends on the CPU's features."""
KINDS = {"avx2": AVX2_ONLY, "native": {}}


OPENCV_FEATURES = {"AVX512-SKX": {"avx512f", "avx512cd", "avx512bw", "avx512dq", "avx512vl"},
                   "AVX512-CLX": {"avx512_vnni"}, "AVX512-CNL": {"avx512ifma", "avx512vbmi"},
                   "AVX512-ICL": {"avx512_vbmi2", "avx512_bitalg", "avx512_vpopcntdq"}, "AVX_VNNI": {"avx_vnni"}}
"""OpenCV's dispatched features beyond AVX2, by the ``/proc/cpuinfo`` flags that mark each."""


def cpu_flags(cpuinfo: Path = Path("/proc/cpuinfo")) -> set[str] | None:
    """The CPU's feature flags, or None where ``/proc/cpuinfo`` cannot be read."""
    try:
        line = next((s for s in cpuinfo.read_text().splitlines() if s.startswith("flags")), None)
    except OSError:
        return None
    return None if line is None else set(line.split(":", 1)[1].split())


def opencv_disable(flags: set[str] | None) -> str:
    """The value of ``OPENCV_CPU_DISABLE``: the features beyond AVX2 that this CPU has (OpenCV prints a warning
    on stderr for each one named that it lacks), every one where the flags are unknown."""
    return ",".join(f for f, need in OPENCV_FEATURES.items() if flags is None or need <= flags)


def env_for(kind: str) -> dict[str, str]:
    """The variables that make this machine compute as ``kind`` ('avx2' or 'native')."""
    if kind not in KINDS:
        raise ValueError(f"CPU kind must be one of {', '.join(KINDS)}, got {kind!r}")
    env = dict(KINDS[kind])
    disable = opencv_disable(cpu_flags()) if kind == "avx2" else ""
    return {**env, "OPENCV_CPU_DISABLE": disable} if disable else env


def main(argv: list[str]) -> int:
    if len(argv) < 2 or argv[0] not in KINDS:
        print(f"usage: python -m scenarios.cpu_kind {{{','.join(KINDS)}}} COMMAND [ARGS...]", file=sys.stderr)
        return 2
    os.execvpe(argv[1], argv[1:], {**os.environ, **env_for(argv[0])})
    return 0  # not reached


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
