"""Readers and writers of robot logs; every reader returns one :class:`~pfslam.logs.log.ScanLog`."""

from .log import ScanLog

__all__ = ["ScanLog"]
