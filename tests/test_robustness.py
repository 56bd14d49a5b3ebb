"""The robustness scores of a sweep: resilience rate and corruption error, by their definitions, on figures
whose answers are known; a (scenario, seed, kind) with a severity missing is left out rather than half-counted."""

from __future__ import annotations

import pytest

from scenarios.robustness import heat_map, markdown, scores
from scenarios.sweep_spec import RunSpec, SweepSpec

SPEC = SweepSpec.model_validate({
    "name": "r", "scenarios": ["a", "b"], "reference": {"faults": []},
    "parameters": {"faults.0.type": ["mud", "dust"], "faults.0.severity": [0.5, 1.0]},
    "robustness": {"kind": "faults.0.type", "severity": "faults.0.severity", "levels": {"light": 0.5}}})


def _metrics(alter: float, lidar: float) -> dict:
    return {"scenario": {"methods": ["alter", "lidar_only"]},
            "methods": {"alter": {"miou_h": alter}, "lidar_only": {"miou_h": lidar}}}


def _run(stem: str, kind: str | None = None, sev: float | None = None) -> RunSpec:
    values = () if kind is None else (("faults.0.type", kind), ("faults.0.severity", sev))
    return RunSpec(stem, 0, values, {}, f"{stem}-{kind}-{sev}", reference=kind is None)


def test_resilience_and_corruption_error_follow_their_definitions(tmp_path):
    runs = [_run("a"), _run("a", "mud", 0.5), _run("a", "mud", 1.0), _run("a", "dust", 0.5), _run("a", "dust", 1.0),
            _run("b"), _run("b", "mud", 0.5)]  # b's mud at 1.0 never finished: b is left out of mud
    got = {runs[0].run_id: _metrics(0.8, 0.6), runs[1].run_id: _metrics(0.6, 0.6), runs[2].run_id: _metrics(0.4, 0.6),
           runs[3].run_id: _metrics(0.8, 0.3), runs[4].run_id: _metrics(0.8, 0.2),
           runs[5].run_id: _metrics(0.5, 0.5), runs[6].run_id: _metrics(0.1, 0.1)}
    s = scores(SPEC, runs, got)
    assert s["resilience"]["alter"]["mud"] == pytest.approx((0.6 + 0.4) / 2 / 0.8)
    assert s["resilience"]["lidar_only"]["mud"] == pytest.approx(1.0)
    assert s["resilience"]["lidar_only"]["dust"] == pytest.approx((0.3 + 0.2) / 2 / 0.6)
    assert s["corruption_error"]["alter"]["mud"] == pytest.approx((0.4 + 0.6) / (0.4 + 0.4))
    assert s["corruption_error"]["alter"]["dust"] == pytest.approx((0.2 + 0.2) / (0.7 + 0.8))
    assert s["corruption_error"]["lidar_only"]["dust"] == pytest.approx(1.0)
    assert s["pairs"]["alter"] == {"mud": 1, "dust": 1}
    text = markdown(SPEC, s)
    assert "| ALTER | 0.625 | 1.000 | 0.812 |" in text and "light (0.5)" in text
    assert heat_map(s, tmp_path / "rr.png").stat().st_size > 5_000


def test_each_named_window_is_scored_apart_with_the_gain_of_adaptation():
    """Scored in one evaluation window, the figures are that window's; the gain is ALTER minus the same heads
    unadapted, averaged over the severities."""
    spec = SweepSpec.model_validate({**SPEC.model_dump(), "robustness": {
        **SPEC.robustness.model_dump(), "windows": {"during": 0, "after": 1}}})

    def windowed(during: tuple[float, float], after: tuple[float, float]) -> dict:
        return {"scenario": {"methods": ["alter", "alter_no_adapt"]}, "methods": {
            m: {"miou_h": 0.0, "windows": [{"miou_h": during[i]}, {"miou_h": after[i]}]}
            for i, m in enumerate(("alter", "alter_no_adapt"))}}

    runs = [_run("a"), _run("a", "mud", 0.5), _run("a", "mud", 1.0)]
    got = {runs[0].run_id: windowed((0.8, 0.6), (0.9, 0.6)), runs[1].run_id: windowed((0.4, 0.5), (0.6, 0.6)),
           runs[2].run_id: windowed((0.2, 0.3), (0.5, 0.5))}
    after = scores(spec, runs, got, window=1)
    assert after["resilience"]["alter"]["mud"] == pytest.approx((0.6 + 0.5) / 2 / 0.9)
    assert after["gain"] == {"mud": pytest.approx(0.0)} and after["gain_clean"] == pytest.approx(0.3)
    assert scores(spec, runs, got, window=0)["gain"]["mud"] == pytest.approx(-0.1)
    assert "### Adaptation's gain" in markdown(spec, after, "after (evaluation window 1)")


def test_a_window_the_scenarios_lack_is_refused_before_running():
    from scenarios.sweep_spec import SweepError, expand

    spec = SweepSpec.model_validate({
        "name": "r", "scenarios": ["ci_robust_forest"], "reference": {"faults": []},
        "set": {"faults": [{"type": "mud", "start_s": 6, "end_s": 20}]},
        "parameters": {"faults.0.type": ["mud"], "faults.0.severity": [1.0]},
        "robustness": {"kind": "faults.0.type", "severity": "faults.0.severity", "windows": {"after": 1}}})
    with pytest.raises(SweepError, match="robustness.windows: names evaluation window 1, but the scenario has 1"):
        expand(spec, "r.yaml")
