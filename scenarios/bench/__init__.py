"""``alter-sim bench``: measured speeds and memory, printed as JSON (never asserted in tests): the simulator
(``simulation.py``), labelling (``labelling.py``), learning (``learn.py``), the environment (``gym.py``) and
the whole closed loop (``loop.py``), a sweep on each backend (``sweep.py``); ``common.py`` holds what they share."""

from __future__ import annotations

import json
from pathlib import Path

from sim.output_dir import json_output


def run_bench(what: str, json_path: Path | None, quick: bool = False, scenario: str = "forest_seq1",
              seconds: float | None = None, speed_mps: float | None = None, label_process: bool = True,
              methods: tuple[str, ...] | None = ("alter",), recipe: str | None = None) -> int:
    """Run a benchmark, print its JSON and optionally write it to ``json_path``."""
    if what == "loop":
        from scenarios.bench.loop import bench_loop

        partial = None if json_path is None else json_path.with_name(json_path.stem + ".partial.json")
        if partial is not None:
            partial.parent.mkdir(parents=True, exist_ok=True)
        figures = bench_loop(scenario, seconds, quick=quick, speed_mps=speed_mps, partial=partial,
                             label_process=label_process, methods=methods, recipe=recipe)
        if partial is not None:
            partial.unlink(missing_ok=True)
    elif what == "learn":
        from scenarios.bench.learn import bench_learn

        figures = bench_learn(quick=quick)
    elif what == "sweep":
        from scenarios.bench.sweep import bench_sweep

        figures = bench_sweep(quick=quick)
    elif what == "gym":
        from scenarios.bench.gym import bench_gym

        figures = bench_gym(quick=quick)
    else:
        from scenarios.bench.labelling import bench_labels
        from scenarios.bench.simulation import bench_sim

        figures = {"sim": bench_sim, "labels": bench_labels}[what](quick=quick)
    text = json.dumps(figures, indent=2)
    print(text)
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json_output(figures))
    return 0
