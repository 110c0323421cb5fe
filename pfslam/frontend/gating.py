"""When an update is due: every few scans (the study), or after enough motion (GMapping).

:class:`UpdateGate` is built from a :class:`~pfslam.config.GatingConfig`. With a scan count, the update
falls on every ``every_scans``-th scan (the study's ``it % 2 == 0`` with ``it = k + 1``). With motion
thresholds (GMapping's ``linearUpdate`` / ``angularUpdate``), it accumulates the body-frame odometry
since the last update and falls due once the translation reaches ``travel_m`` or the heading change
reaches ``turn_rad``; the accumulated motion is then handed to the motion model's noise and reset.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..geometry import se2_compose

if TYPE_CHECKING:
    from ..config import GatingConfig

F64 = NDArray[np.float64]


class UpdateGate:
    """Whether scan ``k`` is an update (see the module docstring).

    >>> from pfslam.config import GatingConfig
    >>> gate = UpdateGate(GatingConfig(travel_m=1.0))
    >>> [gate.due(k, np.array([0.4, 0.0, 0.0])) for k in range(1, 6)]
    [False, False, True, False, False]
    >>> UpdateGate(GatingConfig(every_scans=2)).due(1, np.zeros(3))
    True
    """

    def __init__(self, config: GatingConfig) -> None:
        self.config = config
        self.by_motion = config.by_motion
        self.travel_m = math.inf if config.travel_m is None else config.travel_m
        self.turn_rad = math.inf if config.turn_rad is None else config.turn_rad
        self.moved = np.zeros(3)
        """Body-frame motion since the last update (motion gating only)."""
        self.moved_at_update = np.zeros(3)
        """What :attr:`moved` was when the last update fell due."""

    def due(self, k: int, increment_body: F64) -> bool:
        """Whether scan ``k`` (0-based; the increment is the odometry since scan ``k - 1``) is an update."""
        if not self.by_motion:
            return (k + 1) % self.config.every_scans == 0
        self.moved = se2_compose(self.moved, increment_body)
        dist = math.hypot(self.moved[0], self.moved[1])
        if dist >= self.travel_m or abs(self.moved[2]) >= self.turn_rad:
            self.moved_at_update, self.moved = self.moved, np.zeros(3)
            return True
        return False
