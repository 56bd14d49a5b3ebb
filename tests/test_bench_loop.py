"""The loop benchmark's parts: exclusive stage accounting, patching that always restores, the stretched
scenario of a long drive, the memory trend; the whole benchmark on the smoke scenario is slow."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

import pytest

from scenarios.bench.limits import decoder_step, matmul_gflops, ray_cast_rate
from scenarios.bench.loop import STAGES, MemoryTrace, children_rss_mb, loop_scenario
from scenarios.schema import ScenarioError, load_scenario
from scenarios.stage_clock import StageClock


class Ticker:
    """A fake clock advanced by hand (so the accounting is checked exactly, not timed)."""

    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class Work:
    def __init__(self, tick: Ticker) -> None:
        self.tick = tick

    def outer(self) -> str:
        self.tick.t += 2.0
        self.inner()
        self.tick.t += 1.0
        return "done"

    def inner(self) -> None:
        self.tick.t += 5.0

    def broken(self) -> None:
        raise KeyError("boom")


def test_nested_stages_are_charged_exclusively():
    tick = Ticker()
    clock = StageClock(now=tick)
    with clock.installed([(Work, "outer", "a"), (Work, "inner", "b")]):
        assert Work(tick).outer() == "done"
        Work(tick).inner()
    assert clock.seconds == {"a": 3.0, "b": 10.0}
    assert clock.calls == {"a": 1, "b": 2}
    assert clock.shares(13.0) == {"b": round(10 / 13, 4), "a": round(3 / 13, 4)}


def test_patches_are_restored_even_when_the_block_raises():
    originals = Work.outer, Work.broken
    clock = StageClock(now=Ticker())
    with pytest.raises(KeyError), clock.installed([(Work, "outer", "a"), (Work, "broken", "b")]):
        Work(Ticker()).broken()
    assert (Work.outer, Work.broken) == originals
    assert clock.calls == {"b": 1} and not any(clock._stacks.values())


def test_stages_on_another_thread_are_kept_apart():
    tick = Ticker()
    clock = StageClock(now=tick)
    with clock.installed([(Work, "outer", "a"), (Work, "inner", "b")]):
        worker = threading.Thread(target=Work(tick).outer)
        worker.start()
        worker.join()
        Work(tick).inner()
    assert clock.seconds == {"b": 5.0} and clock.calls == {"b": 1}
    assert clock.background == {"a": 3.0, "b": 5.0} and clock.background_calls == {"a": 1, "b": 1}


def test_a_longer_drive_stretches_route_and_windows():
    base = loop_scenario("forest_seq1", None)
    long = loop_scenario("forest_seq1", 1.5 * base.seconds)  # longer at 12 m/s: more tiles than MuJoCo renders
    assert base.methods == ["alter"] and long.methods == ["alter"]
    assert math.isclose(long.seconds, 1.5 * base.seconds)
    assert math.isclose(sum(s.length_m for s in long.route), long.seconds * long.speed_mps)
    assert math.isclose(long.evaluation[0].end_s, 1.5 * base.evaluation[0].end_s)
    with pytest.raises(ScenarioError, match="terrain tiles"):
        loop_scenario("forest_seq1", 4 * base.seconds)
    slow = loop_scenario("forest_seq1", 600.0, speed_mps=3.0)
    assert slow.speed_mps == 3.0 and math.isclose(sum(s.length_m for s in slow.route), 1800.0)


def test_the_methods_flag_picks_the_scenarios_methods_or_a_list():
    assert loop_scenario("forest_seq1", None, methods=None).methods == load_scenario("forest_seq1").methods
    assert loop_scenario("forest_seq1", None, methods=("lidar_only", "alter")).methods == ["lidar_only", "alter"]
    for bad, says in (("alter,nope", "unknown method 'nope'"), ("alter,alter", "names a method twice")):
        r = subprocess.run([sys.executable, "-m", "scenarios.cli", "bench", "loop", "--methods", bad],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_the_limit_probes_measure_what_they_say():
    """A decoder step's FLOPs grow with its frames; the probes give positive rates."""
    one, two = (decoder_step(256, 64, n, "fp32", 1, repeats=1) for n in (1, 2))
    assert 1.9 < two["gflop"] / one["gflop"] < 2.1 and one["s"] > 0
    assert matmul_gflops("fp32", 1, n=128, seconds=0.05) > 0.1 and ray_cast_rate(1, rays=2000) > 1e4


def test_a_bad_speed_is_a_clean_error_naming_the_flag():
    with pytest.raises(ScenarioError, match=r"--speed 1.0: speed_mps: Input should be greater than 1"):
        loop_scenario("forest_seq1", 1800.0, 1.0)
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "bench", "loop", "--seconds", "60", "--speed", "0.5"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_memory_trend_is_fitted_on_the_second_half():
    trace = MemoryTrace(every_s=1.0)
    for i in range(40):
        rss = 500.0 if i < 20 else 500.0 + 0.5 * (i - 20)  # flat while filling... then +0.5 MiB/s
        trace.t.append(float(i))
        trace.mb.append(rss + 200.0)
        trace.children_mb.append(200.0)  # a flat label process beside it
    assert trace.growth_mb_per_min() == pytest.approx(30.0)
    figures = trace.figures()
    assert figures["rss_growth_mb_per_min_loop_process"] == pytest.approx(30.0)
    assert figures["rss_growth_mb_per_min_label_process"] == pytest.approx(0.0, abs=1e-9)
    assert trace.children_peak_mb == 200.0
    flat = MemoryTrace(every_s=1.0)
    for i in range(10):
        flat(SimpleNamespace(image=SimpleNamespace(t=i * 0.5)))
    assert flat.t == [0.0, 1.0, 2.0, 3.0, 4.0] and len(flat.mb) == 5


def test_memory_trace_so_far_is_kept_on_disk(tmp_path):
    partial = tmp_path / "soak.partial.json"
    trace = MemoryTrace(every_s=1.0, partial=partial)
    for i in range(3):
        trace(SimpleNamespace(image=SimpleNamespace(t=float(i))))
        kept = json.loads(partial.read_text())["rss_mb_over_time"]
        assert [s["t_s"] for s in kept] == [float(k) for k in range(i + 1)] and kept[-1]["rss_mb"] > 0


@pytest.mark.slow
def test_bench_loop_prints_every_stage(tmp_path):
    out = tmp_path / "loop.json"
    r = subprocess.run([sys.executable, "-m", "scenarios.cli", "bench", "loop", "--quick", "--json", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    figures = json.loads(out.read_text())
    assert set(figures["stage_share"]) == set(STAGES)
    assert sum(figures["stage_share"].values()) == pytest.approx(1.0, abs=0.01)
    assert figures["stage_calls"]["render"] > 0 and figures["stage_calls"]["training"] > 0
    assert figures["realtime_factor"] > 0 and figures["peak_rss_mb"] > 0
    assert figures["limiting_stage"] in STAGES
    assert figures["label_process"] is True and figures["label_process_cpu_s_per_sim_s"] > 0
    assert figures["label_process_rss_mb_max"] > 0
    assert not (tmp_path / "loop.partial.json").exists(), "the partial trace is removed once the run completes"


def test_a_childs_memory_is_counted_while_it_runs():
    """The label process's memory enters the bench's trace: a child holding 64 MiB adds at least that much."""
    before = children_rss_mb()  # other children of the test process (multiprocessing's resource tracker)
    child = subprocess.Popen([sys.executable, "-c", "import sys; x = b'x' * (64 * 2**20); sys.stdin.read()"],
                             stdin=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 30
        while children_rss_mb() < before + 64 and time.monotonic() < deadline:
            time.sleep(0.1)
        assert children_rss_mb() >= before + 64
    finally:
        child.communicate(b"")
    assert children_rss_mb() < before + 8
