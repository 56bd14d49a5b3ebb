"""Every hostile command-line input of issue 21 (``scenarios/input_cases.py``), each in a fresh process as a
user would type it: the exit code it must give, one line on stderr, no traceback, the user's data intact.
Their times and peak memory are measured by ``python -m scenarios.input_audit`` (docs/inputs.md)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from scenarios.input_audit import run_case
from scenarios.input_cases import CASES

COMMAND_LINE = [c for c in CASES if not c.name.startswith("env ") and c.expect == 2]
"""The environment's cases are tests/test_env_inputs.py's; the one valid run is tests/test_outputs.py's."""


@pytest.mark.parametrize("case", COMMAND_LINE, ids=[c.name for c in COMMAND_LINE])
def test_hostile_input_is_refused_on_one_line(case):
    with tempfile.TemporaryDirectory() as tmp:
        r = run_case(case, Path(tmp))
    assert r["exit"] == case.expect and r["lines"] == 1 and not r["traceback"], r
    assert r["kept"], f"{case.name}: the user's data changed"
