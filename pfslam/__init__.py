"""pfslam: particle-filter SLAM for a head-mounted 2-D lidar (THOR) and planar lidars.

The pipeline, data flowing top to bottom through the modules:

``logs`` (read a log) → ``scans`` (classify the beams) → ``motion`` (predict) → ``likelihood``
(weights; or ``frontend.proposal``, scan matching) → ``mapping`` (the log-odds map) → ``resample`` →
``backend`` (loop closure) → ``slam`` (``ParticleSlam.update`` and the loop ``run``) → ``eval`` /
``export`` / ``plotting``. Each step is built from its own section of ``config.SlamConfig``;
``profiles`` holds the named compositions.
"""

__version__ = "0.1.0"

__all__ = ["run", "ParticleSlam", "SlamConfig", "SlamResult", "PROFILES", "__version__"]


def __getattr__(name: str) -> object:
    # lazy: `import pfslam` stays cheap (no numba compile, no OpenCV) until the filter is used
    if name in ("run", "ParticleSlam", "SlamConfig", "SlamResult", "PROFILES"):
        from . import slam

        return getattr(slam, name)
    raise AttributeError(f"module 'pfslam' has no attribute {name!r}")
