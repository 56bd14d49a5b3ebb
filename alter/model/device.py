"""Where the model runs and at what precision: CUDA when present, else the CPU; bf16 autocast where the
hardware does bf16 matrix products natively (CUDA, or a CPU with AMX tiles), fp32 otherwise."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

import torch

PRECISIONS = ("auto", "fp32", "bf16")


def default_device() -> torch.device:
    """CUDA when a GPU is visible, else the CPU."""
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def amx_in_use() -> bool:
    """Whether torch's CPU kernels may use AMX: the CPU has its tiles and neither ``ATEN_CPU_CAPABILITY``
    (torch's kernels below AVX-512) nor ``ONEDNN_MAX_CPU_ISA`` (oneDNN's) caps the ISA below them. The caps
    are how an AMX machine stands in for an AVX2-only one, so 'auto' must follow them."""
    if not getattr(torch.cpu, "_is_amx_tile_supported", lambda: False)():
        return False
    if not torch.backends.cpu.get_cpu_capability().startswith("AVX512"):
        return False
    cap = os.environ.get("ONEDNN_MAX_CPU_ISA", os.environ.get("DNNL_MAX_CPU_ISA", "DEFAULT")).upper()
    return cap in ("DEFAULT", "ALL") or "AMX" in cap  # avx512_core_amx, avx10_1_512_amx, ...


def bf16_native(device: torch.device) -> bool:
    """True where bf16 autocast is fast: CUDA with bf16 support, or a CPU whose kernels use AMX tiles."""
    if device.type == "cuda":
        return torch.cuda.is_bf16_supported()
    return amx_in_use()


def resolve_precision(precision: str, device: torch.device) -> str:
    """'auto' -> 'bf16' where native, else 'fp32'; other values are checked and passed through."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision == "auto":
        return "bf16" if bf16_native(device) else "fp32"
    return precision


@contextlib.contextmanager
def autocast(precision: str, device: torch.device) -> Iterator[None]:
    """Autocast to bf16 inside the block when ``precision`` resolves to bf16."""
    enabled = resolve_precision(precision, device) == "bf16"
    with torch.autocast(device.type, dtype=torch.bfloat16, enabled=enabled):
        yield


def arithmetic(precision: str, device: torch.device) -> dict[str, str | int]:
    """What decides a run's last digits: the precision 'auto' resolves to, the kernels' instruction set and the
    torch thread count. Runs that differ in it differ in the numbers (a few hundredths of mIoU once online
    training has amplified them), so pretrained heads are cached per arithmetic and runs record theirs."""
    isa = "cuda" if device.type == "cuda" else torch.backends.cpu.get_cpu_capability().lower()
    if device.type == "cpu" and amx_in_use():
        isa += "+amx"
    return {"precision": resolve_precision(precision, device), "isa": isa, "torch_threads": torch.get_num_threads()}
