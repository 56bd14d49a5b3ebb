"""Model selection's thresholds calibrated to an encoder on some data, by a rule fixed before any result:

- **CD_new** (spawn a head) lies halfway between the farthest a window of an environment gets from its own
  environment's bank (its other logs, or its own log without the frames near the window) and the nearest a
  window of one environment gets to another environment's bank. With no gap, no threshold separates the
  environments and calibration fails.
- **CD_LiDAR** (fall back) lies halfway between the farthest a valid window gets from the nearest bank of the
  other environments (what a first drive through a new environment shows) and the nearest a degenerate window
  (black, mud, glare) gets to any bank, over the degenerate kinds that lie beyond the valid windows; a kind
  that does not is reported as one the threshold cannot catch.

Windows are the learner's: ``train_window`` frames for CD_new (the validation frames a buffer is judged by),
``infer_window`` for CD_LiDAR (the recent frames inference compares). Distances are ``cosine_distance``'s.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch

from alter.model.ensemble import cosine_distance

LOW_MARGIN = 0.05
"""CD_LiDAR above the valid bound when no degenerate kind lies beyond it (every kind is then uncaught)."""


class CalibrationError(ValueError):
    """Data on which the rule gives no threshold (one environment only, or environments that overlap)."""


@dataclass(frozen=True)
class Calibration:
    """The thresholds and the measurements they were read from (cosine distances, dimensionless)."""

    cd_new: float
    cd_lidar: float
    within_max: float
    within_env: str
    between_min: float
    between_pair: tuple[str, str]
    novel_max: float
    novel_env: str
    degenerate_min: dict[str, float] = field(default_factory=dict)
    uncaught: tuple[str, ...] = ()
    windows: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


def windows(frames: torch.Tensor, size: int, step: int) -> list[tuple[int, int]]:
    """(start, end) of every ``size`` consecutive rows starting each ``step`` rows (one window if shorter)."""
    starts = range(0, max(len(frames) - size, 0) + 1, step)
    return [(s, min(s + size, len(frames))) for s in starts]


def _within(logs: list[torch.Tensor], size: int, step: int, exclude: int) -> list[float]:
    """Distances of each log's windows to its environment's bank: the other logs, or (one log) the log's
    frames more than ``exclude`` rows away from the window."""
    out = []
    for i, log in enumerate(logs):
        others = [x for j, x in enumerate(logs) if j != i]
        others_bank = torch.cat(others) if others else None
        for s, e in windows(log, size, step):
            if others_bank is not None:
                bank = others_bank
            else:
                keep = torch.ones(len(log), dtype=torch.bool)
                keep[max(s - exclude, 0):e + exclude] = False
                bank = log[keep]
            if len(bank):
                out.append(cosine_distance(log[s:e], bank))
    return out


def _nearest(query: torch.Tensor, banks: dict[str, torch.Tensor], size: int, step: int) -> list[float]:
    """Per window of ``query``, its distance to the nearest of ``banks``."""
    return [min(cosine_distance(query[s:e], b) for b in banks.values()) for s, e in windows(query, size, step)]


def _cd_new(envs: dict[str, list[torch.Tensor]], banks: dict[str, torch.Tensor], size: int, step: int,
            exclude: int) -> tuple[float, str, float, tuple[str, str]]:
    """(farthest within, its environment, nearest between, its (query, bank) pair); CalibrationError without
    a gap."""
    within = {k: _within(v, size, step, exclude) for k, v in envs.items()}
    if not any(within.values()):
        raise CalibrationError("no window has a bank of its own environment to compare with: record longer logs "
                               "or two logs of each environment")
    w_env = max((k for k in within if within[k]), key=lambda k: max(within[k]))
    w_max = max(within[w_env])
    between = {(a, b): min(d for x in envs[a] for d in _nearest(x, {b: banks[b]}, size, step))
               for a in envs for b in envs if a != b}
    pair = min(between, key=between.get)
    if w_max >= between[pair]:
        raise CalibrationError(f"the environments overlap: a window of {w_env} lies {w_max:.3f} from its own bank, "
                               f"one of {pair[0]} {between[pair]:.3f} from {pair[1]}'s: no CD_new separates them")
    return w_max, w_env, between[pair], pair


def _novel(envs: dict[str, list[torch.Tensor]], banks: dict[str, torch.Tensor], size: int, step: int
           ) -> tuple[float, str]:
    """The farthest a window gets from the nearest bank of the other environments, and its environment."""
    novel = {k: max(max(_nearest(x, {o: b for o, b in banks.items() if o != k}, size, step)) for x in v)
             for k, v in envs.items()}
    worst = max(novel, key=novel.get)
    return novel[worst], worst


def calibrate(envs: dict[str, list[torch.Tensor]], degenerate: dict[str, list[torch.Tensor]],
              train_window: int = 8, infer_window: int = 10, step: int = 4, exclude: int = 10) -> Calibration:
    """The thresholds for environments ``envs`` (name -> embeddings of each of its logs, (N,D) rows in time
    order) and degenerate views of the same logs (kind -> embeddings), by the module's rule."""
    envs = {k: [x for x in v if len(x)] for k, v in envs.items()}
    envs = {k: v for k, v in envs.items() if v}
    if len(envs) < 2:
        raise CalibrationError(f"calibration needs logs of two environments at least, got {len(envs)} "
                               f"({', '.join(envs) or 'none'})")
    banks = {k: torch.cat(v) for k, v in envs.items()}
    w_max, w_env, b_min, pair = _cd_new(envs, banks, train_window, step, exclude)
    n_max, n_env = _novel(envs, banks, infer_window, step)
    deg = {k: min(min(_nearest(x, banks, infer_window, step)) for x in v) for k, v in degenerate.items() if v}
    beyond = [d for d in deg.values() if d > n_max]
    cd_lidar = (n_max + min(beyond)) / 2 if beyond else min(n_max + LOW_MARGIN, 1.0)
    counts = {k: sum(len(windows(x, train_window, step)) for x in v) for k, v in envs.items()}
    return Calibration(round((w_max + b_min) / 2, 3), round(float(cd_lidar), 3), w_max, w_env, b_min, pair, n_max,
                       n_env, deg, tuple(sorted(k for k, d in deg.items() if d <= cd_lidar)), counts)
