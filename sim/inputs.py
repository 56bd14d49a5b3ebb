"""Checking values a user hands the simulator's Python API (the environment's arguments and options, fault
specs): each check returns the clean value or raises a one-line ValueError naming the argument, the rule and
what was given."""

from __future__ import annotations

import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np


def show(value: Any, limit: int = 60) -> str:
    """``repr(value)`` on one line of at most ``limit`` characters, for error messages."""
    try:
        text = " ".join(repr(value).split())
    except Exception:  # a hostile __repr__ (or a 5000-digit int) must not hide the real error
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _interval(lo: float, hi: float, open_lo: bool) -> str:
    """'in [0, 1]', '> 0', '>= 0' or '' for the bounds of ``check_number``."""
    if np.isfinite(hi):
        return f" in {'(' if open_lo else '['}{lo:g}, {hi:g}]"
    return f" {'>' if open_lo else '>='} {lo:g}" if np.isfinite(lo) else ""


def check_number(name: str, value: Any, lo: float = -np.inf, hi: float = np.inf, *, open_lo: bool = False,
                 unit: str = "") -> float:
    """``value`` as a float; a ValueError naming ``name`` unless it is a real number (not a bool), finite and
    in [lo, hi] ((lo, hi] with ``open_lo``). ``unit`` is only for the message."""
    unit = f" ({unit})" if unit else ""
    if not isinstance(value, numbers.Real) or isinstance(value, bool):
        raise ValueError(f"{name}: must be a number{unit}, got {type(value).__name__} {show(value)}")
    try:
        x = float(value)
    except OverflowError:  # an int too large for a float
        x = np.inf
    if not np.isfinite(x) or x > hi or x < lo or (open_lo and x == lo):
        raise ValueError(f"{name}: must be a finite number{_interval(lo, hi, open_lo)}{unit}, got {show(value)}")
    return x


def check_fields(where: str, spec: Mapping, known: tuple[str, ...], required: tuple[str, ...]) -> None:
    """A ValueError naming ``where`` on a key of ``spec`` outside ``known`` or a missing ``required`` one."""
    for key in spec:
        if not isinstance(key, str) or key not in known:
            raise ValueError(f"{where}: unknown field {show(key)} (known: {', '.join(known)})")
    for key in required:
        if key not in spec:
            raise ValueError(f"{where}: missing field '{key}' (required: {', '.join(required)})")
