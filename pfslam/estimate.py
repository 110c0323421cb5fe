"""The pose estimate of a weighted particle set: the study's heaviest particle, or the weighted mean."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .likelihood import weights_from_log

F64 = NDArray[np.float64]


def estimate_heaviest(poses: F64, log_w: F64) -> F64:
    """The study's estimate: a copy of the particle with the largest weight ``(3,)``."""
    return poses[int(np.argmax(log_w))].copy()


def estimate_mean(poses: F64, log_w: F64) -> F64:
    """The weighted mean pose ``(3,)``; the heading averaged on the circle.

    >>> estimate_mean(np.array([[0.0, 0.0, 3.1], [2.0, 0.0, -3.1]]), np.log([0.5, 0.5])).round(4).tolist()
    [1.0, 0.0, 3.1416]
    """
    w = weights_from_log(log_w)
    x, y = float(w @ poses[:, 0]), float(w @ poses[:, 1])
    yaw = math.atan2(float(w @ np.sin(poses[:, 2])), float(w @ np.cos(poses[:, 2])))
    return np.array([x, y, yaw])


ESTIMATORS = {"heaviest": estimate_heaviest, "mean": estimate_mean}
"""The estimators by name, as :class:`pfslam.config.EstimateConfig` names them (``method``)."""
