"""The LiDAR-only baseline: the same voxel map, features and cost, ray cast from the camera with the map as
of the image's time (no future data, no trimming). It learns nothing."""

from __future__ import annotations

import numpy as np

from alter.frames import LIDAR, CameraImage, Prediction


class LidarOnly:
    """The learner interface of ``AlterPipeline`` around the pipeline's LiDAR-only view."""

    publication_delay_s = float("inf")
    """Labels never change what it predicts."""

    def add_label(self, image: CameraImage, cost: np.ndarray, now: float) -> None:
        return None

    def predict(self, image: CameraImage, now: float, lidar_view) -> Prediction:
        return Prediction(image.t, lidar_view(), LIDAR)
