"""The one grid convention of pfslam, and the OpenCV adapter.

A grid is ``rows × cols`` square cells of side ``resolution_m``. Cell ``(row, col)`` covers the
half-open box ``x ∈ [x_min_m + col·res, x_min_m + (col+1)·res)``,
``y ∈ [y_min_m + row·res, y_min_m + (row+1)·res)``: rows grow with y and columns with x, so that
``plt.imshow(grid, origin="lower", extent=spec.extent)`` shows it the right way up.
:meth:`GridSpec.world_to_cell` and :meth:`GridSpec.cell_to_world` are the only conversions.

OpenCV draws with points ``(x, y) = (col, row)``; :func:`fill_polygon` is the single place where
that flip happens.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]


@dataclass(frozen=True)
class GridSpec:
    """Placement of a ``rows × cols`` grid in the world (metres).

    Examples
    --------
    >>> spec = GridSpec(resolution_m=0.5, x_min_m=-1.0, y_min_m=0.0, rows=4, cols=4)
    >>> spec.world_to_cell([[-1.0, 0.0], [0.99, 1.9]]).tolist()
    [[0, 0], [3, 3]]
    >>> spec.cell_to_world([[0, 0]]).tolist()
    [[-0.75, 0.25]]
    """

    resolution_m: float
    x_min_m: float
    y_min_m: float
    rows: int
    cols: int

    def __post_init__(self) -> None:
        if not (self.resolution_m > 0):
            raise ValueError(f"resolution_m must be positive, got {self.resolution_m}")
        if self.rows < 1 or self.cols < 1:
            raise ValueError(f"a grid needs at least one cell, got {self.rows} x {self.cols}")

    @classmethod
    def centred(cls, resolution_m: float, half_width_m: float) -> GridSpec:
        """A square grid of ``2·ceil(half_width_m / res) + 1`` cells with (0, 0) in its centre cell.

        >>> GridSpec.centred(0.05, 20.0).shape
        (801, 801)
        """
        n = int(np.ceil(half_width_m / resolution_m - 1e-9))
        side = 2 * n + 1
        x0 = -(n + 0.5) * resolution_m
        return cls(resolution_m, x0, x0, side, side)

    @classmethod
    def covering(cls, resolution_m: float, xy_min_m: ArrayLike, xy_max_m: ArrayLike, margin_m: float = 0.0) -> GridSpec:
        """The smallest grid aligned to multiples of ``resolution_m`` holding a box plus a margin."""
        lo = np.floor((np.asarray(xy_min_m, dtype=np.float64) - margin_m) / resolution_m) * resolution_m
        hi = np.asarray(xy_max_m, dtype=np.float64) + margin_m
        cols, rows = (np.floor((hi - lo) / resolution_m).astype(int) + 1).tolist()
        return cls(resolution_m, float(lo[0]), float(lo[1]), int(rows), int(cols))

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return (self.rows, self.cols)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` in metres, for ``plt.imshow(..., origin="lower")``."""
        r = self.resolution_m
        return (self.x_min_m, self.x_min_m + self.cols * r, self.y_min_m, self.y_min_m + self.rows * r)

    def world_to_cell(self, xy_m: ArrayLike) -> I64:
        """Cells ``(..., 2)`` as ``[row, col]`` holding world points ``(..., 2)`` ``[x_m, y_m]``.

        Points outside the grid get indices outside ``[0, rows) × [0, cols)``; see :meth:`contains`.
        """
        p = np.asarray(xy_m, dtype=np.float64)
        col = np.floor((p[..., 0] - self.x_min_m) / self.resolution_m)
        row = np.floor((p[..., 1] - self.y_min_m) / self.resolution_m)
        return np.stack([row, col], axis=-1).astype(np.int64)

    def cell_to_world(self, cells: ArrayLike) -> F64:
        """Centres ``(..., 2)`` ``[x_m, y_m]`` of cells ``(..., 2)`` ``[row, col]``."""
        c = np.asarray(cells, dtype=np.float64)
        x = self.x_min_m + (c[..., 1] + 0.5) * self.resolution_m
        y = self.y_min_m + (c[..., 0] + 0.5) * self.resolution_m
        return np.stack([x, y], axis=-1)

    def contains(self, cells: ArrayLike) -> NDArray[np.bool_]:
        """``(...,)`` mask of cells ``[row, col]`` inside the half-open bounds."""
        c = np.asarray(cells)
        return (c[..., 0] >= 0) & (c[..., 0] < self.rows) & (c[..., 1] >= 0) & (c[..., 1] < self.cols)

    def grown(self, rows_before: int, rows_after: int, cols_before: int, cols_after: int) -> GridSpec:
        """The same grid with whole cells added on each side (the world position of every old cell is kept)."""
        r = self.resolution_m
        return GridSpec(
            r,
            self.x_min_m - cols_before * r,
            self.y_min_m - rows_before * r,
            self.rows + rows_before + rows_after,
            self.cols + cols_before + cols_after,
        )


def fill_polygon(shape: tuple[int, int], cells: ArrayLike) -> NDArray[np.bool_]:
    """Mask of the cells inside (and on the border of) a polygon given by its vertex cells.

    This is the only place where pfslam hands OpenCV its ``(x, y) = (col, row)`` points.

    Parameters
    ----------
    shape : (rows, cols)
    cells : (M, 2) array_like of int
        Polygon vertices as ``[row, col]``, in order; they may lie outside the grid (clipped).

    Returns
    -------
    (rows, cols) ndarray of bool

    Examples
    --------
    >>> fill_polygon((5, 5), [[0, 0], [0, 2], [2, 2]]).astype(int)
    array([[1, 1, 1, 0, 0],
           [0, 1, 1, 0, 0],
           [0, 0, 1, 0, 0],
           [0, 0, 0, 0, 0],
           [0, 0, 0, 0, 0]])
    """
    mask = np.zeros(shape, dtype=np.uint8)
    c = np.asarray(cells, dtype=np.int64)
    if len(c) == 0:
        return mask.astype(bool)
    # OpenCV uses int32 coordinates; keep far-away vertices in range without changing the polygon much.
    pts = np.clip(c[:, ::-1], -(2**20), 2**20).astype(np.int32).reshape(1, -1, 2)
    cv2.drawContours(mask, [pts], contourIdx=0, color=1, thickness=cv2.FILLED)
    return mask.astype(bool)
