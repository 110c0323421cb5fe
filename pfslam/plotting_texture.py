"""Figures of the texture map (chapter 10 and ``pfslam run``'s ``texture.png``).

A module of its own beside :mod:`pfslam.plotting` (same conventions: plain :class:`~matplotlib.figure.Figure`,
optional ``ax``, maps in the ROS convention — x to the right, y up, ``origin="lower"``), so that the
texture figures do not grow the shared plotting module while it is being reworked.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from .grid import GridSpec
from .plotting import TRACK_COLOUR, TRUTH_COLOUR, _axes

if TYPE_CHECKING:
    from .texture import TextureMap

UNOBSERVED_RGB = (40, 40, 40)


def _crop(ax: Axes, grid: GridSpec, mask: np.ndarray, margin_m: float = 1.0) -> None:
    rr, cc = np.nonzero(mask)
    if len(rr) == 0:
        return
    lo = grid.cell_to_world(np.array([[rr.min(), cc.min()]]))[0] - margin_m
    hi = grid.cell_to_world(np.array([[rr.max(), cc.max()]]))[0] + margin_m
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])


def rgb_grid_image(rgb: ArrayLike, mask: ArrayLike, background: tuple[int, int, int] = UNOBSERVED_RGB) -> np.ndarray:
    """``(rows, cols, 3)`` uint8 for ``imshow(origin="lower")``: ``rgb`` where ``mask``, else ``background``."""
    a = np.asarray(rgb, dtype=np.float64)
    m = np.asarray(mask, dtype=bool)
    img = np.empty(m.shape + (3,), dtype=np.uint8)
    img[:] = np.asarray(background, dtype=np.uint8)
    img[m] = np.clip(np.rint(a[m]), 0, 255).astype(np.uint8)
    return img


def plot_texture_map(tmap: TextureMap, track: ArrayLike | None = None, truth_track: ArrayLike | None = None,
                     ax: Axes | None = None, title: str | None = None, crop: bool = True) -> Figure:
    """A texture map (observed cells in colour, the rest dark), with the trajectory in green.

    Parameters
    ----------
    tmap : TextureMap
    track : (K, 2+) array_like of float, optional — the poses the map was made from
    truth_track : (K, 2+) array_like of float, optional — the true path, cyan dashed
    ax : Axes, optional
    title : str, optional
    crop : bool — zoom to the observed cells plus 1 m
    """
    fig, ax = _axes(ax, figsize=(8.0, 6.0))
    ax.imshow(rgb_grid_image(tmap.rgb, tmap.observed), origin="lower", extent=tmap.grid.extent, interpolation="nearest")
    if truth_track is not None:
        t = np.asarray(truth_track)
        ax.plot(t[:, 0], t[:, 1], "--", color=TRUTH_COLOUR, lw=0.8, label="truth")
    if track is not None:
        t = np.asarray(track)
        ax.plot(t[:, 0], t[:, 1], color=TRACK_COLOUR, lw=0.8, label="trajectory")
    if crop:
        _crop(ax, tmap.grid, tmap.observed)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return fig


def plot_true_texture(grid: GridSpec, true_rgb: ArrayLike, floor: ArrayLike, ax: Axes | None = None,
                      title: str | None = "true floor texture") -> Figure:
    """The true floor texture on the map grid (non-floor cells dark)."""
    fig, ax = _axes(ax, figsize=(8.0, 6.0))
    ax.imshow(rgb_grid_image(true_rgb, floor), origin="lower", extent=grid.extent, interpolation="nearest")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return fig


def plot_texture_error(tmap: TextureMap, true_rgb: ArrayLike, floor: ArrayLike, ax: Axes | None = None,
                       title: str | None = None, vmax: float = 60.0) -> Figure:
    """Per-cell colour error ``|rgb - truth|`` (Euclidean, 0–255 units) over the observed floor cells."""
    fig, ax = _axes(ax, figsize=(8.0, 6.0))
    sel = tmap.observed & np.asarray(floor, dtype=bool)
    err = np.full(tmap.grid.shape, np.nan)
    err[sel] = np.linalg.norm(tmap.rgb[sel].astype(np.float64) - np.asarray(true_rgb, dtype=np.float64)[sel], axis=-1)
    im = ax.imshow(err, origin="lower", extent=tmap.grid.extent, cmap="magma", vmin=0.0, vmax=vmax,
                   interpolation="nearest")
    fig.colorbar(im, ax=ax, label="colour error (0–255 units)", shrink=0.8)
    _crop(ax, tmap.grid, sel)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title:
        ax.set_title(title)
    return fig


def plot_rgbd_frame(rgb: ArrayLike, depth_m: ArrayLike, floor_mask: ArrayLike | None = None,
                    title: str | None = None, depth_max_m: float = 4.5) -> Figure:
    """One RGB-D frame: the colour image, the depth image (missing readings white) and optionally
    the depth pixels kept as floor."""
    n = 3 if floor_mask is not None else 2
    fig = Figure(figsize=(4.0 * n, 3.0), layout="constrained")
    axs = fig.subplots(1, n)
    axs[0].imshow(np.asarray(rgb))
    axs[0].set_title("colour")
    d = np.asarray(depth_m, dtype=np.float64)
    im = axs[1].imshow(np.where(d > 0, d, np.nan), cmap="viridis", vmin=0.0, vmax=depth_max_m)
    fig.colorbar(im, ax=axs[1], label="depth (m)", shrink=0.8)
    axs[1].set_title("depth (missing: blank)")
    if floor_mask is not None:
        axs[2].imshow(np.asarray(floor_mask), cmap="gray")
        axs[2].set_title("depth pixels on the floor")
    for a in axs:
        a.set_xticks([])
        a.set_yticks([])
    if title:
        fig.suptitle(title)
    return fig
