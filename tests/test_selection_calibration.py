"""The calibration rule on embeddings whose geometry is known: two environments a known angle apart, views
that vary a little within each, and degenerate views farther out."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from alter.model.ensemble import cosine_distance
from alter.selection_calibration import CalibrationError, calibrate

DIM = 1280


def _around(direction: torch.Tensor, n: int, spread: float, rng: np.random.Generator) -> torch.Tensor:
    """``n`` unit rows scattered ``spread`` (radians, about) around ``direction``."""
    noise = torch.from_numpy(rng.normal(0, spread / np.sqrt(DIM), (n, DIM))).float()
    rows = direction + noise
    return rows / rows.norm(dim=1, keepdim=True)


def _unit(seed: int) -> torch.Tensor:
    v = torch.from_numpy(np.random.default_rng(seed).normal(size=DIM)).float()
    return v / v.norm()


def _tilted(a: torch.Tensor, b: torch.Tensor, angle: float) -> torch.Tensor:
    """The unit vector ``angle`` radians from ``a`` towards ``b``."""
    ortho = b - (a @ b) * a
    return np.cos(angle) * a + np.sin(angle) * ortho / ortho.norm()


def test_thresholds_fall_in_the_gaps_the_rule_names():
    rng = np.random.default_rng(0)
    a, b, c = _unit(1), _unit(2), _unit(3)
    hill = _tilted(a, b, 0.9)
    envs = {"forest": [_around(a, 30, 0.2, rng), _around(a, 30, 0.2, rng)],
            "hill": [_around(hill, 30, 0.2, rng), _around(hill, 30, 0.2, rng)]}
    black = _tilted(a, c, 1.45)
    cal = calibrate(envs, {"black": [_around(black, 30, 0.05, rng)]})
    assert cal.within_max < cal.cd_new < cal.between_min
    assert cal.cd_new == pytest.approx((cal.within_max + cal.between_min) / 2, abs=1e-3)
    gap = 1 - np.cos(0.9)  # the two environments' centres lie this far apart
    assert cal.between_min == pytest.approx(gap, abs=0.05)
    assert cal.novel_max < cal.cd_lidar < cal.degenerate_min["black"] and cal.uncaught == ()
    bank = torch.cat(envs["hill"])
    assert cosine_distance(envs["forest"][0][:8], bank) > cal.cd_new  # forest on hill's head: a new head


def test_overlapping_environments_are_refused_and_close_degenerate_views_reported():
    rng = np.random.default_rng(1)
    a = _unit(1)
    same = {"forest": [_around(a, 30, 0.3, rng)], "hill": [_around(a, 30, 0.3, rng)]}
    with pytest.raises(CalibrationError, match="overlap"):
        calibrate(same, {})
    with pytest.raises(CalibrationError, match="two environments"):
        calibrate({"forest": same["forest"]}, {})
    far = {"forest": same["forest"], "hill": [_around(_tilted(a, _unit(2), 1.0), 30, 0.3, rng)]}
    near_forest = _around(a, 20, 0.3, rng)  # a 'degenerate' view that looks like forest: cannot be caught
    cal = calibrate(far, {"mud": [near_forest]})
    assert cal.uncaught == ("mud",) and cal.cd_lidar > cal.novel_max
