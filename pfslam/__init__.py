"""pfslam: particle-filter SLAM for a head-mounted 2-D lidar (THOR) and planar lidars.

The pipeline, data flowing top to bottom through the modules:

``logs`` (read a log) → ``motion`` (predict) → ``likelihood`` (map correlation) → ``resample`` →
``grid`` (log-odds map) → ``slam`` (the loop) → ``metrics`` / ``export`` / ``plotting``.
"""

__version__ = "0.1.0"

__all__ = ["run", "SlamConfig", "SlamResult", "PROFILES", "__version__"]


def __getattr__(name: str) -> object:
    # lazy: `import pfslam` stays cheap (no numba compile, no OpenCV) until the filter is used
    if name in ("run", "SlamConfig", "SlamResult", "PROFILES"):
        from . import slam

        return getattr(slam, name)
    raise AttributeError(f"module 'pfslam' has no attribute {name!r}")
