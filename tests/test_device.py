"""Precision 'auto' and the arithmetic a run records follow the instruction-set caps that let an AMX machine
stand in for an AVX2-only one (``ATEN_CPU_CAPABILITY``, ``ONEDNN_MAX_CPU_ISA``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

PROBE = ("import json, torch; from alter.model.device import arithmetic; "
         "print(json.dumps(arithmetic('auto', torch.device('cpu'))))")


def _arithmetic(**env: str) -> dict:
    out = subprocess.run([sys.executable, "-c", PROBE], env={**os.environ, **env}, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


def test_capped_instruction_sets_resolve_auto_to_fp32():
    for caps in ({"ATEN_CPU_CAPABILITY": "avx2"}, {"ONEDNN_MAX_CPU_ISA": "AVX2"}):
        a = _arithmetic(**caps)
        assert a["precision"] == "fp32" and "amx" not in a["isa"], (caps, a)
    assert _arithmetic(ATEN_CPU_CAPABILITY="avx2")["isa"] == "avx2"


def test_auto_is_bf16_exactly_where_amx_is_in_use():
    a = _arithmetic()
    assert (a["precision"] == "bf16") == a["isa"].endswith("+amx"), a
