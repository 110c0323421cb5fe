"""The THOR simulator: worlds (data files) → walk → 3-D lidar → odometry → course-format files."""
