"""The THOR simulator: worlds (data files) → walk → 3-D lidar → odometry → course-format files.

``simulate(dataset, out_dir, seed=0, joint_dir=None, force=False) -> Path`` and
``load_dataset(root, dataset) -> (ScanLog, Truth)`` live in :mod:`pfslam.sim.make`; they are also
reachable here (imported on first use, so that ``import pfslam.sim.truth`` stays light).
"""

from __future__ import annotations

from typing import Any

__all__ = ["simulate", "load_dataset"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import make

        return getattr(make, name)
    raise AttributeError(f"module 'pfslam.sim' has no attribute {name!r}")
