"""Ground truth of a simulated data set, and its file format (``truth.npz``).

Everything is expressed in the **map frame**: the frame of the true body pose at the first scan, which
is also where the filter and dead reckoning start (``[0, 0, 0]``). So estimated and true poses and
maps compare directly, with no alignment.

``truth.npz`` holds:

===================  ===============  ======================================================
key                  shape, dtype     meaning
===================  ===============  ======================================================
``stamps_s``         (K,) float64     scan time stamps (same as the lidar file's ``t``)
``pose``             (K, 3) float64   true body pose ``[x_m, y_m, yaw_rad]`` at each scan, map frame
``grid``             (5,) float64     ``[resolution_m, x_min_m, y_min_m, rows, cols]`` (GridSpec)
``occupied``         (R, C) bool      cells covered by any wall or obstacle of the world
``observed``         (R, C) bool      occupied cells hit by at least one noise-free beam from the true path
===================  ===============  ======================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..grid import GridSpec


@dataclass(frozen=True, eq=False)
class Truth:
    """Ground truth of one simulated data set (map frame; see the module docstring)."""

    stamps_s: NDArray[np.float64]
    pose: NDArray[np.float64]
    grid: GridSpec
    occupied: NDArray[np.bool_]
    observed: NDArray[np.bool_]

    def save(self, path: str | Path) -> None:
        """Write ``truth.npz`` (uncompressed arrays, compressed grids)."""
        g = self.grid
        np.savez_compressed(
            path,
            stamps_s=self.stamps_s,
            pose=self.pose,
            grid=np.array([g.resolution_m, g.x_min_m, g.y_min_m, g.rows, g.cols], dtype=np.float64),
            occupied=self.occupied,
            observed=self.observed,
        )

    @classmethod
    def load(cls, path: str | Path) -> Truth:
        """Read ``truth.npz`` written by :meth:`save`, with a clear error for a missing key."""
        with np.load(path) as z:
            missing = {"stamps_s", "pose", "grid", "occupied", "observed"} - set(z.files)
            if missing:
                raise ValueError(f"{path}: missing {sorted(missing)}")
            g = z["grid"]
            grid = GridSpec(float(g[0]), float(g[1]), float(g[2]), int(g[3]), int(g[4]))
            truth = cls(z["stamps_s"], z["pose"], grid, z["occupied"].astype(bool), z["observed"].astype(bool))
        if truth.pose.shape != (len(truth.stamps_s), 3):
            raise ValueError(f"{path}: pose has shape {truth.pose.shape}, expected ({len(truth.stamps_s)}, 3)")
        if truth.occupied.shape != grid.shape or truth.observed.shape != grid.shape:
            raise ValueError(f"{path}: grids do not have the shape {grid.shape} given by 'grid'")
        return truth
