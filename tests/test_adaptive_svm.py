"""The Adaptive SVM's patch features and patch labels."""

from __future__ import annotations

import numpy as np

from alter.adaptive_svm import patch_classes
from alter.patch_features import N_FEATURES, patch_features


def test_patch_features_separate_colour_and_texture():
    rng = np.random.default_rng(0)
    img = np.zeros((32, 64, 3), np.uint8)
    img[:, :32] = (40, 140, 40)  # flat green
    img[:, 32:] = rng.integers(0, 255, (32, 32, 3))  # busy texture
    f = patch_features(img)
    assert f.shape == (4, 8, N_FEATURES) and np.all(np.isfinite(f))
    flat, busy = f[:, :4].reshape(-1, N_FEATURES), f[:, 4:].reshape(-1, N_FEATURES)
    assert np.allclose(flat[:, 1], 140 / 255) and np.allclose(flat[:, 6:12], 0, atol=1e-6)
    assert busy[:, 12:20].mean() > 5 * flat[:, 12:20].mean() + 1e-3
    np.testing.assert_allclose(f[:, 0, -1], (np.arange(4) + 0.5) / 4)


def test_patch_classes_take_the_majority_of_labelled_pixels():
    cost = np.full((8, 24), np.nan, np.float32)
    cost[:, :8] = 1.0
    cost[:5, 8:16], cost[5:, 8:16] = 9.0, 5.0
    cost[0, 16:18] = 5.0  # 2 of 64 labelled: too few
    np.testing.assert_array_equal(patch_classes(cost, 8, 0.25), [[0, 2, -1]])
