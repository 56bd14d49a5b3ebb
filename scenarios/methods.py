"""The methods a scenario compares, one entry each: how to build it, its family, its name and colour in
reports, and whether it is a reference (scored, but not an online method a frame is handed to). Adding a
method is one entry here; the schema, the runner and the reports read this table."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

Factory = Callable[[Any, Any, Any, Any], Any]
"""(scenario, frame cache, learner config, pretrained heads or None) -> a learner with ``predict``/``add_*``."""


@dataclass(frozen=True)
class Method:
    display: str
    colour: str
    make: Factory | None
    """None for a reference method: the run's near-to-far labels, scored as if they were predictions."""
    alter_family: bool = False
    """ALTER or an ablation of it: its source (head or LiDAR) and heads are reported."""
    in_samples: bool = False
    """Shown as a column of the report's sample frames."""
    trains_heads: bool = False
    """Trains decoder heads online (what the loop benchmark sets against the machine's arithmetic)."""
    each_start: bool = False
    """Adapts one head without model selection: with several pretrained heads it runs from each and its
    figures are their mean (the paper's protocol for such methods, Sec. V-C; scenario ``ablation_starts``)."""
    supervised: bool = False
    """Trained offline on the perfect truth of the scenario's ``supervised_from`` drives (by default its
    ``pretrained`` ones), never adapted: it runs only where a scenario names it, having such drives."""

    @property
    def reference(self) -> bool:
        return self.make is None


def _alter(**changes) -> Factory:
    def make(sc, cache, cfg, heads):
        from alter.learner import AlterLearner

        return AlterLearner(cache, dataclasses.replace(cfg, **changes), heads)
    return make


def _lidar_only(sc, cache, cfg, heads):
    from alter.lidar_only import LidarOnly

    return LidarOnly()


def _offline_supervised(sc, cache, cfg, heads):
    """The paper's GANAV rows in spirit: ALTER's network trained offline on truth, one head, no adaptation,
    no model selection and no LiDAR fallback (an image model alone)."""
    from alter.learner import AlterLearner
    from scenarios.pretrained import supervised_heads

    head = supervised_heads(sc, cache)
    return AlterLearner(cache, dataclasses.replace(cfg, adapt=False, model_selection=False, lidar_fallback=False),
                        head)


def _adaptive_svm(sc, cache, cfg, heads):
    from alter.adaptive_svm import AdaptiveSvm, SvmConfig

    return AdaptiveSvm(SvmConfig(seed=sc.seed))


METHODS: dict[str, Method] = {
    "alter": Method("ALTER", "C0", _alter(), alter_family=True, in_samples=True, trains_heads=True),
    "alter_no_ms": Method("ALTER w/o model selection", "C1", _alter(model_selection=False), alter_family=True,
                          trains_heads=True, each_start=True),
    "alter_no_adapt": Method("ALTER w/o adaptation", "C2", _alter(adapt=False), alter_family=True),
    "lidar_only": Method("LiDAR-only", "C3", _lidar_only, in_samples=True),
    "adaptive_svm": Method("Adaptive SVM", "C4", _adaptive_svm),
    "offline_supervised": Method("Offline supervised (truth)", "C5", _offline_supervised, supervised=True),
    "ssl_labels": Method("Self-supervised labels*", "C7", None, in_samples=True),
}
ALTER_FAMILY = tuple(n for n, m in METHODS.items() if m.alter_family)
DEFAULT_METHODS = tuple(n for n, m in METHODS.items() if not m.supervised)
"""What a scenario that names no methods runs: every method that needs no drives of truth."""
REFERENCES = tuple(n for n, m in METHODS.items() if m.reference)
LABELS = {n: m.display for n, m in METHODS.items()}
COLOURS = {n: m.colour for n, m in METHODS.items()}


START = "@start"
"""Joins a method and the pretrained head it starts from: ``alter_no_ms@start1`` is a second run of it."""


def start_run(method: str, head: int) -> str:
    """The name under which ``method`` runs from pretrained head ``head`` (head 0 keeps the method's name)."""
    return method if head == 0 else f"{method}{START}{head}"


def is_start_run(name: str) -> bool:
    return START in name


def online(methods: list[str]) -> list[str]:
    """The methods of a run that are handed frames (not references)."""
    return [m for m in methods if not METHODS[m].reference]
