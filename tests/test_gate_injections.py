"""A gate that cannot fail is a defect: each deliberate regression (``scenarios/gate_inject.py``) run through
the gate must fail it. Slow (six gate runs): ``make test-all``, or ``alter-sim gate --inject all``."""

from __future__ import annotations

import pytest

from scenarios import gate, gate_inject


@pytest.mark.slow
@pytest.mark.parametrize("name", list(gate_inject.INJECTIONS))
def test_an_injected_regression_fails_the_gate(tmp_path, name):
    r = gate_inject.inject(name, gate.load_baseline(), tmp_path, log=lambda s: None)
    assert gate_inject.caught(r), f"{name} ({r['what']}) passed the gate"


def test_every_injection_is_a_valid_change_of_every_gate_scenario():
    from scenarios.schema import load_scenario

    assert len(gate_inject.INJECTIONS) >= 5
    for what, overrides in gate_inject.INJECTIONS.values():
        for name in gate.GATE_SCENARIOS:
            plain, changed = load_scenario(name), load_scenario(name, overrides=overrides)
            assert plain != changed, what
    with pytest.raises(ValueError, match="unknown regression"):
        gate_inject.resolve(["no_such_thing"])
