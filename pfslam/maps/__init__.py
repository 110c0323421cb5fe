"""Per-particle maps: fixed tiles in one reference-counted pool, copied on write (Rao-Blackwellization).

* :mod:`pfslam.maps.tiles` — :class:`~pfslam.maps.tiles.TiledMaps`: ``N`` maps as ``(N, TR, TC)`` tables
  of tile ids into one pool of ``T × T`` tiles (hit counts, miss counts and the likelihood field of the
  hits); resampling copies tables, a write copies a tile only while another map shares it; numba
  kernels read (the scan likelihood, the hill climb) and write (ray tracing) through the tables.
"""

from .tiles import TiledMaps, TileStats

__all__ = ["TiledMaps", "TileStats"]
