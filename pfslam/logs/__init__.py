"""Readers and writers of robot logs; every reader returns one :class:`~pfslam.logs.log.ScanLog`.

:func:`open_log` is the one entry point for a planar log file: it picks the reader by the file's
suffix (``.clf`` CARMEN; ``.bag`` ROS 1; ``.db3``, ``.mcap`` or a bag folder ROS 2).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError
from .log import ScanLog

__all__ = ["LOG_SUFFIXES", "ScanLog", "open_log"]

#: The suffixes :func:`open_log` reads (a ROS 2 bag may also be given as its folder).
LOG_SUFFIXES = (".clf", ".bag", ".db3", ".mcap")


def open_log(
    path: str | os.PathLike[str],
    *,
    angle_convention: str | None = None,
    range_max_m: float | None = None,
    scan_topic: str | None = None,
    odom_topic: str | None = None,
    laser: str | None = None,
) -> ScanLog:
    """Read a planar laser log with the reader for its suffix.

    Parameters
    ----------
    path : path-like
        A CARMEN ``.clf``, a ROS 1 ``.bag``, a ROS 2 ``.db3`` / ``.mcap`` file or bag folder.
    angle_convention : {"bag", "degree"} or None
        ``None`` keeps each reader's default (the bag's stored angles; the ``"bag"`` convention for
        CARMEN FLASER lines).
    range_max_m : float, optional
        Override the stored range maximum (readings at or above it are "no return").
    scan_topic, odom_topic : str, optional
        Bags only, when the bag has more than one LaserScan / Odometry topic.
    laser : str, optional
        CARMEN only: ``"FLASER"``, ``"ROBOTLASER1"`` or ``"RAWLASER"``.

    Raises
    ------
    InputError
        An unknown suffix, a missing file, or what the reader refuses.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    is_bag_dir = p.is_dir() and (p / "metadata.yaml").exists()
    if suffix not in LOG_SUFFIXES and not is_bag_dir:
        raise InputError(f"{p}: unknown log type {suffix or '(no suffix)'!r}; pfslam reads {', '.join(LOG_SUFFIXES)} "
                         "(and ROS 2 bag folders)")  # fmt: skip
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if suffix == ".clf":
        if scan_topic is not None or odom_topic is not None:
            raise InputError(f"{p}: --scan-topic and --odom-topic are for bags, not CARMEN logs")
        from .carmen import read_clf

        return read_clf(p, laser=laser, angle_convention="bag" if angle_convention is None else angle_convention,
                        range_max_m=range_max_m)  # fmt: skip
    if laser is not None:
        raise InputError(f"{p}: laser= is for CARMEN logs, not bags")
    from .rosbag import read_bag

    return read_bag(p, scan_topic=scan_topic, odom_topic=odom_topic, angle_convention=angle_convention,
                    range_max_m=range_max_m)  # fmt: skip
