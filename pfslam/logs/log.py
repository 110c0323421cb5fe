"""One in-memory log: scans, beam angles, odometry at each scan, joints, and the robot that took it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..geometry import se2_relative, wrap_angle
from ..robot import Robot

F64 = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class ScanLog:
    """A laser log with odometry, as every reader returns it.

    Attributes
    ----------
    stamps_s : (K,) ndarray of float64
        Scan time stamps, seconds, strictly increasing.
    ranges_m : (K, B) ndarray of float32
        Ranges in metres. ``NaN`` or values outside ``[range_min_m, range_max_m)`` are invalid;
        values ``>= range_max_m`` are "no return" (free space along the beam, no hit).
    angles_rad : (B,) or (K, B) ndarray of float64
        Beam angles in the sensor frame, counter-clockwise from its x axis: one row for every scan, or,
        when the geometry varies per scan (an interlaced laser whose ``angle_min`` cycles, scans of
        180 and 181 beams), one row per scan, a scan with fewer beams padded with ``NaN`` angles and
        ``NaN`` ranges. :meth:`beam_angles` gives scan ``k``'s row either way.
    odom_pose : (K, 3) ndarray of float64
        Odometry pose ``[x_m, y_m, yaw_rad]`` of the body in the odometry frame at each scan stamp,
        yaw unwrapped (continuous). Row 0 is where dead reckoning starts.
    range_min_m, range_max_m : float
        Valid range limits of the sensor.
    robot : ThorHead or PlanarLaser
        How scan points reach the body frame.
    joints_rad : (K, 2) ndarray of float64 or None
        ``[neck_yaw_rad, head_pitch_rad]`` at each scan stamp (THOR); ``None`` for a fixed mount.
    name : str
        Short name for figures and file names (``data_0``, ``intel``...).
    info : dict
        What the reader repaired or skipped, with counts: ``info["repairs"]`` (count per defect class,
        :mod:`pfslam.logs.repair`) and ``info["warnings"]`` (one sentence per defect found, which the
        command line prints once), besides reader-specific keys.
    """

    stamps_s: F64
    ranges_m: NDArray[np.float32]
    angles_rad: F64
    odom_pose: F64
    range_min_m: float
    range_max_m: float
    robot: Robot
    joints_rad: F64 | None = None
    name: str = "log"
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        k = len(self.stamps_s)
        if k == 0:
            raise ValueError(f"{self.name}: the log has no scans")
        if self.ranges_m.ndim != 2 or self.ranges_m.shape[0] != k:
            raise ValueError(f"{self.name}: ranges_m has shape {self.ranges_m.shape}, expected ({k}, B)")
        b = self.ranges_m.shape[1]
        if self.angles_rad.shape not in ((b,), (k, b)):
            raise ValueError(f"{self.name}: angles_rad has shape {self.angles_rad.shape}, expected ({b},) or ({k}, {b})")
        if self.odom_pose.shape != (k, 3):
            raise ValueError(f"{self.name}: odom_pose has shape {self.odom_pose.shape}, expected ({k}, 3)")
        if not np.all(np.isfinite(self.odom_pose)):
            raise ValueError(f"{self.name}: odom_pose has non-finite values")
        if k > 1 and not np.all(np.diff(self.stamps_s) > 0):
            bad = int(np.argmin(np.diff(self.stamps_s)))
            raise ValueError(
                f"{self.name}: scan time stamps must increase strictly; stamp {bad + 1} "
                f"({self.stamps_s[bad + 1]!r}) follows {self.stamps_s[bad]!r}"
            )
        if self.robot.has_joints:
            if self.joints_rad is None or self.joints_rad.shape != (k, 2):
                got = None if self.joints_rad is None else self.joints_rad.shape
                raise ValueError(f"{self.name}: this robot needs joints_rad of shape ({k}, 2), got {got}")
        if not (0 <= self.range_min_m < self.range_max_m):
            raise ValueError(f"{self.name}: bad range limits [{self.range_min_m}, {self.range_max_m})")

    def __len__(self) -> int:
        return len(self.stamps_s)

    @property
    def per_scan_angles(self) -> bool:
        """Whether the beam angles vary per scan (``angles_rad`` is ``(K, B)``)."""
        return self.angles_rad.ndim == 2

    def beam_angles(self, k: int) -> F64:
        """``(B,)`` beam angles of scan ``k``, radians (``NaN`` for padding beams of a shorter scan)."""
        return self.angles_rad[k] if self.angles_rad.ndim == 2 else self.angles_rad

    @property
    def duration_s(self) -> float:
        """Time from the first to the last scan."""
        return float(self.stamps_s[-1] - self.stamps_s[0])

    def odom_delta(self) -> F64:
        """``(K, 3)`` odometry increments in the odometry frame (the study's ``Δμ``); row 0 is zero."""
        d = np.zeros_like(self.odom_pose)
        d[1:] = np.diff(self.odom_pose, axis=0)
        d[1:, 2] = wrap_angle(d[1:, 2])
        return d

    def odom_increment_body(self) -> F64:
        """``(K, 3)`` motion since the previous scan in the previous body frame (SE(2)); row 0 is zero."""
        d = np.zeros_like(self.odom_pose)
        d[1:] = se2_relative(self.odom_pose[:-1], self.odom_pose[1:])
        return d

    def laser_mount(self) -> F64 | None:
        """``(3,)`` the laser's fixed planar pose in the body frame, ``[x_m, y_m, yaw_rad]``
        (:meth:`pfslam.robot.PlanarLaser.mount_pose`): what the benchmark relations need
        (:func:`pfslam.eval.metrics.relation_errors`, ``mount``). ``None`` for a head-mounted lidar
        (THOR), whose pose in the body frame moves with the joints: relations are then the body's.
        """
        mount = getattr(self.robot, "mount_pose", None)
        return None if mount is None else mount()

    def slice(self, start: int, stop: int | None = None) -> ScanLog:
        """The scans ``start:stop`` as a new log (odometry kept in the same frame)."""
        s = slice(start, stop)
        return ScanLog(
            stamps_s=self.stamps_s[s],
            ranges_m=self.ranges_m[s],
            angles_rad=self.angles_rad[s] if self.angles_rad.ndim == 2 else self.angles_rad,
            odom_pose=self.odom_pose[s],
            range_min_m=self.range_min_m,
            range_max_m=self.range_max_m,
            robot=self.robot,
            joints_rad=None if self.joints_rad is None else self.joints_rad[s],
            name=self.name,
            info=dict(self.info),
        )
