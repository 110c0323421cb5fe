"""Robot descriptions: where the lidar is and how its points reach the body frame.

Two descriptions share one interface, :meth:`scan_to_body`, so that :func:`pfslam.run` treats them alike:

* :class:`ThorHead` — the THOR humanoid of the study. The body frame sits at the centre of mass,
  0.93 m above the ground (x forward, z up). The head is 0.33 m above it and turns by the neck yaw
  about the body z axis, then by the head pitch about the head y axis (positive looks down). The lidar
  is 0.15 m above the head::

      T_body_lidar = T_body_head(neck_yaw_rad, head_pitch_rad) @ T_head_lidar

* :class:`PlanarLaser` — a laser on a fixed planar mount (the Freiburg robots): no joints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import rot_y, rot_z, transform

F64 = NDArray[np.float64]

#: ``R_head_optical``: a camera's optical axes (x right, y down, z forward) in the head frame (x forward,
#: y left, z up).
R_HEAD_OPTICAL: F64 = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def scan_points_in_sensor(ranges_m: ArrayLike, angles_rad: ArrayLike) -> F64:
    """Beam end points in the sensor frame (x forward, y left, z up).

    Parameters
    ----------
    ranges_m : (..., B) array_like of float
    angles_rad : (B,) array_like of float
        Beam angles, counter-clockwise from the sensor's x axis.

    Returns
    -------
    (..., B, 3) ndarray of float64

    Examples
    --------
    >>> scan_points_in_sensor([2.0], [np.pi / 2]).round(6).tolist()
    [[0.0, 2.0, 0.0]]
    """
    r = np.asarray(ranges_m, dtype=np.float64)
    a = np.asarray(angles_rad, dtype=np.float64)
    return np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(r)], axis=-1)


@dataclass(frozen=True)
class ThorHead:
    """The THOR humanoid's head chain (the study's Fig. 1). Lengths in metres."""

    com_height_m: float = 0.93
    head_above_com_m: float = 0.33
    lidar_above_head_m: float = 0.15
    has_joints: bool = True
    kinect_above_head_m: float = 0.07

    def T_head_kinect(self) -> F64:
        """``(4, 4)`` the RGB-D camera's depth optical frame (x right, y down, z forward) in the head frame.

        The course's Kinect sits 0.07 m above the head and looks along the head's x axis.
        """
        return transform(R_HEAD_OPTICAL, np.array([0.0, 0.0, self.kinect_above_head_m]))

    def T_body_head(self, neck_yaw_rad: ArrayLike, head_pitch_rad: ArrayLike) -> F64:
        """``(..., 4, 4)`` head pose in the body frame for the given joint angles."""
        r = rot_z(neck_yaw_rad) @ rot_y(head_pitch_rad)
        return transform(r, np.array([0.0, 0.0, self.head_above_com_m]))

    def T_head_lidar(self) -> F64:
        """``(4, 4)`` lidar pose in the head frame: a fixed 0.15 m lift."""
        return transform(np.eye(3), np.array([0.0, 0.0, self.lidar_above_head_m]))

    def T_body_lidar(self, neck_yaw_rad: ArrayLike, head_pitch_rad: ArrayLike) -> F64:
        """``(..., 4, 4)`` lidar pose in the body frame."""
        return self.T_body_head(neck_yaw_rad, head_pitch_rad) @ self.T_head_lidar()

    def scan_to_body(
        self,
        ranges_m: ArrayLike,
        angles_rad: ArrayLike,
        joints_rad: ArrayLike | None,
    ) -> F64:
        """Beam end points of one scan in the body frame.

        Parameters
        ----------
        ranges_m : (B,) array_like of float
        angles_rad : (B,) array_like of float
        joints_rad : (2,) array_like of float
            ``[neck_yaw_rad, head_pitch_rad]`` at the scan's time stamp.

        Returns
        -------
        (B, 3) ndarray of float64
            Points in the body frame; ``z + com_height_m`` is the height above the ground.
        """
        if joints_rad is None:
            raise ValueError("ThorHead.scan_to_body needs the joint angles [neck_yaw_rad, head_pitch_rad]")
        j = np.asarray(joints_rad, dtype=np.float64)
        T = self.T_body_lidar(j[0], j[1])
        p = scan_points_in_sensor(ranges_m, angles_rad)
        return p @ T[:3, :3].T + T[:3, 3]

    def lidar_origin_in_body(self, joints_rad: ArrayLike | None) -> F64:
        """``(3,)`` position of the lidar in the body frame (the apex of the scan polygon)."""
        j = np.zeros(2) if joints_rad is None else np.asarray(joints_rad, dtype=np.float64)
        return self.T_body_lidar(j[0], j[1])[:3, 3]


@dataclass(frozen=True)
class PlanarLaser:
    """A laser on a fixed planar mount: ``mount_x_m, mount_y_m, mount_yaw_rad`` in the base frame.

    The body frame is the robot's base frame; points get ``z = 0`` and ``com_height_m`` is the
    nominal height of the scan plane, so that no point counts as a floor hit.
    """

    mount_x_m: float = 0.0
    mount_y_m: float = 0.0
    mount_yaw_rad: float = 0.0
    com_height_m: float = 0.3
    has_joints: bool = False

    def scan_to_body(
        self,
        ranges_m: ArrayLike,
        angles_rad: ArrayLike,
        joints_rad: ArrayLike | None = None,
    ) -> F64:
        """Beam end points in the base frame, ``(B, 3)``; ``joints_rad`` is ignored."""
        p = scan_points_in_sensor(ranges_m, np.asarray(angles_rad, dtype=np.float64) + self.mount_yaw_rad)
        p[..., 0] += self.mount_x_m
        p[..., 1] += self.mount_y_m
        return p

    def lidar_origin_in_body(self, joints_rad: ArrayLike | None = None) -> F64:
        """``(3,)`` position of the laser in the base frame."""
        return np.array([self.mount_x_m, self.mount_y_m, 0.0])

    def mount_pose(self) -> F64:
        """``(3,)`` the laser's planar pose in the base frame, ``[x_m, y_m, yaw_rad]``: a base pose
        composed with it (:func:`pfslam.geometry.se2_compose`) is the laser's pose."""
        return np.array([self.mount_x_m, self.mount_y_m, self.mount_yaw_rad])


Robot = ThorHead | PlanarLaser
