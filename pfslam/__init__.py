"""pfslam: particle-filter SLAM for a head-mounted 2-D lidar (THOR) and planar lidars.

The pipeline, data flowing top to bottom through the modules:

``logs`` (read a log) → ``motion`` (predict) → ``likelihood`` (map correlation) → ``resample`` →
``grid`` (log-odds map) → ``slam`` (the loop) → ``metrics`` / ``export`` / ``plotting``.
"""

__version__ = "0.1.0"
