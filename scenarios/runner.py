"""``alter-sim run``: one scenario, every method on the same drive, scored against truth, written as a run
directory (metrics.json, report.md, plots, sample frames). The directory appears only when the run has
finished: it is written under a temporary name and renamed into place."""

from __future__ import annotations

import dataclasses
import json
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from alter.frames import LIDAR
from alter.learner import LearnerConfig
from alter.model.device import arithmetic
from alter.model.encoder import FrozenEncoder
from alter.model.ensemble import EnsembleConfig
from alter.model.frame_cache import FrameCache, ModelInput
from alter.model.trainer import TrainConfig
from scenarios.closed_loop import FrameRecord, run_drive
from scenarios.methods import ALTER_FAMILY, METHODS, is_start_run, online, start_run
from scenarios.metrics import Scorer, fill_each, frame_miou
from scenarios.pretrained import SHAPING_CODE, code_fingerprint, pretrained_heads
from scenarios.returns import returns
from scenarios.schema import Scenario, Training
from scenarios.starts import average_starts
from scenarios.world_setup import drive_spec_for, faults_for, label_config_for, world_for
from sim.output_dir import write_atomically

F15_S = 15.0
RUN_CODE = SHAPING_CODE + ("scenarios/**/*.py", "scenarios/catalog/*.yaml", "scenarios/selection/*.yaml",
                          "scenarios/recipes/*.yaml")
"""The source whose fingerprint a run records (``metrics.json`` ``code``): everything that can change its figures."""


def train_config(t: Training) -> TrainConfig:
    """A scenario's ``training`` (its recipe applied) as the trainer's settings."""
    return TrainConfig(steps_per_cycle=t.steps_per_cycle, train_seconds=t.train_seconds, precision=t.precision,
                       batch_frames=t.batch_frames)


def learner_config(sc: Scenario) -> LearnerConfig:
    t, sel = sc.training, sc.selection
    return LearnerConfig(train=train_config(t), decoder_widths=tuple(t.decoder_widths),
                         ensemble=EnsembleConfig(cd_new=sel.cd_new, cd_lidar=sel.cd_lidar),
                         inference_window_s=sel.inference_window_s, straddle=sel.straddle, serve=sel.serve,
                         lidar_beyond=sel.lidar_beyond, usable_frames=sel.usable_frames,
                         model_selection=sel.model_selection,
                         lidar_fallback=sel.lidar_fallback, seed=sc.seed)


def pretrain_config(sc: Scenario) -> LearnerConfig:
    """The learner settings of offline pretraining: the run's, with the pretraining step budget and every
    step on the whole buffer (offline, nothing bounds its time, and smaller batches made worse starting
    heads: docs/benchmarks.md)."""
    cfg = learner_config(sc)
    return dataclasses.replace(cfg, train=dataclasses.replace(
        cfg.train, steps_per_cycle=sc.training.pretrain_steps_per_cycle, train_seconds=None, batch_frames=None))


def build_learners(sc: Scenario, cache: FrameCache, log=print, progress: bool = True) -> dict:
    """One learner per online method of the scenario (``scenarios/methods.py``; the labels need none), and
    one per further pretrained head for a method run from each (named by ``start_run``)."""
    cfg = learner_config(sc)
    heads = (pretrained_heads(sc.pretrained, cache, pretrain_config(sc), log, progress, label_config_for(sc))
             if sc.pretrained else None)
    learners = {}
    for m in online(sc.methods):
        if METHODS[m].each_start and heads and len(heads) > 1 and sc.ablation_starts == "each":
            learners |= {start_run(m, k): METHODS[m].make(sc, cache, cfg, [h]) for k, h in enumerate(heads)}
        else:
            learners[m] = METHODS[m].make(sc, cache, cfg, heads)
    return learners


@dataclass
class Timeline:
    """What the report plots: per frame, time, segment, each method's mIoU and ALTER-family sources."""

    t: list[float] = field(default_factory=list)
    segment: list[int] = field(default_factory=list)
    miou: dict[str, list[float | None]] = field(default_factory=dict)
    source: dict[str, list[str]] = field(default_factory=dict)


BRIEF = ("miou_10", "miou_h", "lidar_fallback_fraction", "frames")
"""The figures kept of a part of a run (a fault's phase, an evaluation window)."""


def _brief(scorer: Scorer) -> dict:
    return average_starts({m: {k: v for k, v in s.items() if k in BRIEF} for m, s in scorer.summary().items()})


class RunScoring:
    """Scores frames as they come (and the labels when they arrive), keeps the timeline and samples."""

    def __init__(self, sc: Scenario, n_samples: int = 4, shadows: tuple[str, ...] = ()) -> None:
        """``shadows``: the start runs beside the scenario's methods (scored, not plotted)."""
        self.sc = sc
        self.scorer = Scorer(list(sc.methods), shadows=shadows)
        self.timeline = Timeline()
        self.entry: dict[int, float] = {}
        self.light_changes = [e.at_s for e in sc.light_events()]
        """A light or weather change starts an F15 window as entering a segment does."""
        self.pending: dict[float, tuple] = {}
        self.label_methods = [m for m in sc.methods if METHODS[m].reference]
        """The references of this run: its near-to-far labels, scored when they become ready."""
        self.samples: list[dict] = []
        self.sample_times = self._sample_times(n_samples)
        self.first_head: dict[str, float | None] = {m: None for m in sc.methods if m in ALTER_FAMILY}
        handed = online(sc.methods)
        self.fault_scores = [{"during": Scorer(handed, shadows=shadows), "after_15s": Scorer(handed, shadows=shadows)}
                             for _ in sc.faults]
        self.rest = Scorer(handed, shadows=shadows)
        self.windows = [Scorer(list(sc.methods), shadows=shadows) for _ in sc.evaluation] if len(sc.evaluation) > 1 \
            else []
        """Each evaluation window scored on its own, where there are several."""

    def _sample_times(self, n: int) -> list[float]:
        w = self.sc.evaluation
        return list(np.linspace(w[0].start_s + 1.0, w[-1].end_s - 6.0, n))

    def evaluated(self, t: float) -> bool:
        return any(w.start_s <= t < w.end_s for w in self.sc.evaluation)

    def on_frame(self, f: FrameRecord) -> None:
        t = f.image.t
        self.entry.setdefault(f.segment, t)
        in_f15 = t - self.entry[f.segment] < F15_S or any(0 <= t - s < F15_S for s in self.light_changes)
        tl = self.timeline
        tl.t.append(t)
        tl.segment.append(f.segment)
        filled = fill_each({m: p.cost for m, p in f.predictions.items()})
        for m, p in f.predictions.items():
            if is_start_run(m):
                continue
            tl.miou.setdefault(m, []).append(frame_miou(filled[m], f.truth))
            if m in self.first_head:
                tl.source.setdefault(m, []).append(p.source)
                if p.source != LIDAR and self.first_head[m] is None:
                    self.first_head[m] = t
        self._score_fault_phases(f, t, filled)
        if not self.evaluated(t):
            return
        costs, sources = {m: p.cost for m, p in f.predictions.items()}, {m: p.source for m, p in f.predictions.items()}
        self.scorer.add(f.truth, costs, in_f15, sources, filled)
        self._score_window(t, f.truth, costs, in_f15, sources, filled)
        rows = next(iter(f.predictions.values())).cost.shape[0] if f.predictions else f.truth.traversability.shape[0]
        keep = self.sample_times and abs(t - self.sample_times[0]) < 0.5 / self.sc.camera.hz + 1e-9
        if keep:
            self.sample_times.pop(0)
            self.samples.append({"t": t, "image": f.image.image[:rows], "truth": f.truth.traversability[:rows],
                                 "costs": {m: p.cost for m, p in f.predictions.items()},
                                 "sources": {m: p.source for m, p in f.predictions.items()},
                                 "miou": {m: v[-1] for m, v in tl.miou.items()}})
        if self.label_methods:
            self.pending[t] = (f.truth, in_f15)

    def _score_window(self, t: float, truth, costs: dict, in_f15: bool, sources: dict | None = None,
                      filled: dict | None = None) -> None:
        """A frame scored again in the evaluation window it lies in (where there are several)."""
        for w, scorer in zip(self.sc.evaluation, self.windows, strict=False):
            if w.start_s <= t < w.end_s:
                scorer.add(truth, costs, in_f15, sources, filled)

    def _score_fault_phases(self, f: FrameRecord, t: float, filled: dict) -> None:
        """Every frame during a fault or in the 15 s after it; evaluated frames clear of all faults: rest."""
        costs = {m: p.cost for m, p in f.predictions.items()}
        sources = {m: p.source for m, p in f.predictions.items()}
        hit = False
        for fault, scores in zip(self.sc.faults, self.fault_scores, strict=True):
            phase = "during" if fault.start_s <= t < fault.end_s else (
                "after_15s" if fault.end_s <= t < fault.end_s + 15.0 else None)
            if phase is not None:
                scores[phase].add(f.truth, costs, False, sources, filled)
                hit = True
        if not hit and self.evaluated(t):
            self.rest.add(f.truth, costs, False, sources, filled)

    def fault_summary(self) -> dict:
        return {"windows": [{**f.spec(), **{ph: _brief(sc) for ph, sc in scores.items()},
                             "switches": self.switches(f.start_s, f.end_s)}
                            for f, scores in zip(self.sc.faults, self.fault_scores, strict=True)],
                "rest": _brief(self.rest)}

    def window_summary(self) -> dict[str, list[dict]]:
        """Per method, each evaluation window's figures (empty with one window: the run's own are its)."""
        briefs = [_brief(scorer) for scorer in self.windows]
        return {m: [{"start_s": w.start_s, "end_s": w.end_s, **b.get(m, {})}
                    for w, b in zip(self.sc.evaluation, briefs, strict=True)] for m in (briefs[0] if briefs else {})}

    def switches(self, start_s: float, end_s: float) -> dict[str, dict]:
        """Per ALTER-family method: the camera frame of the fault (1 = its first) that LiDAR first served
        (None: never during it) and the seconds from the fault's end to the first frame a visual head served
        (None: not before the drive ended)."""
        t = np.asarray(self.timeline.t)
        out = {}
        for m, sources in self.timeline.source.items():
            lidar = np.asarray(sources) == LIDAR
            during = lidar[(t >= start_s) & (t < end_s)]
            head_after = t[(t >= end_s) & ~lidar]
            out[m] = {"lidar_from_frame": int(np.argmax(during)) + 1 if during.any() else None,
                      "visual_head_after_s": round(float(head_after[0] - end_s), 2) if len(head_after) else None}
        return out

    def on_labels(self, labels) -> None:
        """Near-to-far labels that became ready: score the evaluated ones as the reference methods."""
        for image, label in labels:
            truth = self.pending.pop(image.t, None)
            if truth is None:
                continue
            costs = dict.fromkeys(self.label_methods, label.cost)
            self.scorer.add(truth[0], costs, truth[1])
            self._score_window(image.t, truth[0], costs, truth[1])
            for s in self.samples:
                if s["t"] == image.t:
                    s["costs"].update(dict.fromkeys(self.label_methods, label.cost))


def run_scenario(sc: Scenario, out_dir: Path, scenario_file: str = "", progress: bool = True,
                 observe: Callable[[FrameRecord], None] | None = None, label_process: bool = False,
                 rerun=None) -> dict:
    """Run a validated scenario and write its run directory; returns the metrics. ``observe`` sees every
    frame after it is scored (the loop benchmark samples memory there); ``label_process`` labels in a process
    beside the loop (the same metrics, faster on 2 cores or more); ``rerun`` (a ``scenarios.rerun_log.RerunLog``)
    records the run as it goes."""
    from scenarios.report import write_report

    torch.manual_seed(sc.seed)
    t_start = time.perf_counter()
    log = tqdm.write if progress else (lambda s: None)
    cache = FrameCache(FrozenEncoder(), ModelInput(sc.camera.width, sc.camera.height), precision=sc.training.precision)
    learners = build_learners(sc, cache, log, progress)
    scoring = RunScoring(sc, shadows=tuple(m for m in learners if is_start_run(m)))
    bar = tqdm(total=round(sc.seconds, 1), unit="sim s", disable=not progress, desc=sc.name,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}] {postfix}")
    world = world_for(sc)
    wall0 = time.perf_counter()

    def on_frame(f: FrameRecord) -> None:
        scoring.on_frame(f)
        bar.n = round(f.image.t, 1)
        src = f.predictions["alter"].source if "alter" in f.predictions else "-"
        bar.set_postfix_str(f"RTF {f.image.t / max(time.perf_counter() - wall0, 1e-9):.2f}, ALTER: {src}")
        if observe is not None:
            observe(f)
        if rerun is not None:
            t = f.image.t
            rerun.frame(f, {m: v[-1] for m, v in scoring.timeline.miou.items()},
                        {f"{i}_{w.type}": w.start_s <= t < w.end_s for i, w in enumerate(sc.faults)})

    def on_labels(labels) -> None:
        scoring.on_labels(labels)
        if rerun is not None:
            rerun.labels(labels)

    result = run_drive(world, sc.seconds, learners, drive_spec_for(sc), on_frame, faults_for(sc), keep=False,
                       on_labels=on_labels, label_process=label_process, label_config=label_config_for(sc),
                       tap=rerun)
    bar.close()
    sim_s = result.sim_s
    wall = time.perf_counter() - t_start
    drive_wall = time.perf_counter() - wall0
    metrics = {"scenario": sc.model_dump(mode="json"), "scenario_file": scenario_file, "seed": sc.seed,
               "sim_s": round(sim_s, 2), "wall_s": round(wall, 1),
               "realtime_factor": round(sim_s / max(drive_wall, 1e-9), 3), "machine": platform.machine(),
               "arithmetic": arithmetic(sc.training.precision, cache.device),
               "code": code_fingerprint(RUN_CODE)[:16], "methods": average_starts(scoring.scorer.summary())}
    if sc.faults:
        metrics["faults"] = scoring.fault_summary()
    for m, windows in scoring.window_summary().items():
        metrics["methods"][m]["windows"] = windows
    for m, t in scoring.first_head.items():
        metrics["methods"][m]["time_to_first_usable_head_s"] = None if t is None else round(t, 2)
    for m in ALTER_FAMILY:
        if m in learners:
            metrics["methods"][m]["heads_created"] = learners[m].ensemble.next_id
            metrics["methods"][m]["straddled_buffers_s"] = [round(t, 1) for t in learners[m].straddled]
            metrics["methods"][m]["returns"] = returns(scoring.timeline.t, scoring.timeline.segment,
                                                       scoring.timeline.source.get(m, []),
                                                       [seg.biome for seg in sc.route])
            metrics["methods"][m]["cycles"] = [{"t": round(c.t_ready, 1), "head": c.head_id, "new": c.new_head,
                                                "distances": [round(d, 3) for d in c.distances],
                                                "usable_loss": round(c.usable_loss, 3)} for c in learners[m].cycles]
    write_atomically(out_dir, lambda tmp: write_report(tmp, sc, metrics, scoring))
    return metrics


def metrics_json(metrics: dict) -> str:
    return json.dumps(metrics, indent=2, sort_keys=False) + "\n"
