"""Figures that the book and the command line share.

Every function builds on a plain :class:`matplotlib.figure.Figure` (no pyplot state, so it works under
any backend, Agg included, and figures never pile up in a long run) and returns the figure. Pass
``ax`` to draw into an existing axes instead; the returned figure is then that axes' figure.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from numpy.typing import ArrayLike

from .geometry import wrap_angle
from .grid import GridSpec

#: Colours of the three paths, the same in every figure.
TRACK_COLOUR = "tab:green"  # the study draws its trajectory in green
DEAD_RECKONING_COLOUR = "tab:red"
TRUTH_COLOUR = "tab:cyan"

#: A drawn occupancy map is at least this many pixels wide (the figure is rendered and saved at a
#: resolution that gives it), and at most about :data:`MAP_MAX_WIDTH_PX` (beyond that, walls are
#: thickened for display instead: see :func:`plot_slam_map`).
MAP_MIN_WIDTH_PX = 1000
MAP_MAX_WIDTH_PX = 1600
#: A wall is drawn at least this many pixels thick.
MAP_WALL_PX = 3.0


def _axes(ax: Axes | None, figsize: tuple[float, float] = (7.0, 6.0)) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.get_figure()
        assert isinstance(fig, Figure)
        return fig, ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


def logodds_image(logodds: ArrayLike, clip: float = 10.0) -> np.ndarray:
    """Display values in ``[0, 1]``: the occupancy probability ``1 / (1 + exp(−l))`` of clipped log-odds.

    This is the study's display (``plt.imshow(p, cmap="gray")``): free cells black, occupied white,
    unknown mid-gray. The book draws maps in the ROS convention instead (:func:`occupancy_image`);
    ``plot_slam_map(..., style="study")`` shows this one.

    >>> logodds_image([[-100.0, 0.0, 100.0]]).round(4).tolist()
    [[0.0, 0.5, 1.0]]
    """
    lo = np.clip(np.asarray(logodds, dtype=np.float64), -clip, clip)
    return 1.0 / (1.0 + np.exp(-lo))


def occupancy_image(
    logodds: ArrayLike,
    occupied_above: float = 0.0,
    free_below: float = 0.0,
    thicken_cells: int = 0,
) -> np.ndarray:
    """Gray levels in ``[0, 1]`` of a log-odds map in the ROS convention (``map_saver``'s pixel values).

    Occupied cells (log-odds above ``occupied_above``) black 0, free cells (below ``free_below``) white
    254/255, the rest unknown gray 205/255: the colours of a ``map_server`` map in RViz. The defaults
    draw the map's own decision: occupied where the filter counts a cell occupied
    (``MapConfig.occupied_threshold``, 0), free where the evidence says free, gray where there is none.
    (:func:`pfslam.export.write_map_pgm_yaml` classifies with ``map_saver``'s probability thresholds
    instead, 0.65 and 0.196, which with the study's ±log 4 steps call a cell free after two passes.)

    Parameters
    ----------
    logodds : (R, C) array_like of float
    occupied_above, free_below : float
        Log-odds thresholds, ``free_below <= occupied_above``.
    thicken_cells : int
        For display only: occupied cells also blacken their neighbours up to this many cells away
        (a square dilation), so that one-cell walls stay visible when a cell is smaller than a pixel.

    Returns
    -------
    (R, C) ndarray of float
        Rows as in pfslam (row 0 = lowest ``y``): show with ``origin="lower"``, ``cmap="gray"``,
        ``vmin=0``, ``vmax=1``.

    >>> (occupancy_image([[5.0, -5.0, 0.0]]) * 255).round().tolist()
    [[0.0, 254.0, 205.0]]
    """
    from .export import PGM_FREE, PGM_OCCUPIED, PGM_UNKNOWN

    if free_below > occupied_above:
        raise ValueError(f"need free_below <= occupied_above, got {free_below} > {occupied_above}")
    if thicken_cells < 0:
        raise ValueError(f"thicken_cells must be >= 0, got {thicken_cells}")
    lo = np.asarray(logodds, dtype=np.float64)
    wall = lo > occupied_above
    if thicken_cells > 0:
        from scipy import ndimage

        k = 2 * int(thicken_cells) + 1
        wall = ndimage.binary_dilation(wall, structure=np.ones((k, k), dtype=bool))
    pixels = np.full(lo.shape, PGM_UNKNOWN, dtype=np.float64)
    pixels[lo < free_below] = PGM_FREE
    pixels[wall] = PGM_OCCUPIED
    return pixels / 255.0


# Every map image drawn by plot_slam_map, with what update_slam_map needs to redraw it the same way.
_MAP_IMAGES: weakref.WeakKeyDictionary[AxesImage, dict[str, Any]] = weakref.WeakKeyDictionary()


def _map_values(lo: np.ndarray, style: dict[str, Any]) -> np.ndarray:
    k = int(style["thicken_cells"])
    pool = int(style.get("pool_cells", 1))
    if style["style"] == "study":
        img = logodds_image(lo)
        if pool > 1:
            img = _pool_blocks(img, pool, np.max, fill=0.5)  # white walls win a block
        if k > 0:
            from scipy import ndimage

            img = ndimage.grey_dilation(img, size=(2 * k + 1, 2 * k + 1))  # white walls thickened
        return img
    if pool > 1:  # classify, keep each block's strongest evidence (occupied, then free), then thicken
        code = np.zeros(lo.shape, dtype=np.uint8)  # 0 unknown, 1 free, 2 occupied
        code[lo < style["free_below"]] = 1
        code[lo > style["occupied_above"]] = 2
        code = _pool_blocks(code, pool, np.max, fill=0)
        return occupancy_image(np.array([0.0, -1.0, 1.0], dtype=np.float32)[code], 0.5, -0.5, k)
    return occupancy_image(lo, style["occupied_above"], style["free_below"], k)


def _pool_blocks(img: np.ndarray, f: int, reduce: Any, fill: float) -> np.ndarray:
    """``img`` (R, C) reduced over ``f × f`` blocks from its first cell (padded with ``fill`` at the far
    edges): shape ``(ceil(R / f), ceil(C / f))``."""
    r, c = img.shape
    rp, cp = -(-r // f) * f, -(-c // f) * f
    if (rp, cp) != (r, c):
        pad = np.full((rp, cp), fill, dtype=img.dtype)
        pad[:r, :c] = img
        img = pad
    return reduce(img.reshape(rp // f, f, cp // f, f), axis=(1, 3))


def _map_extent(grid: GridSpec, shape: tuple[int, int], pool: int) -> tuple[float, float, float, float]:
    """Extent of a map image of ``shape`` pooled by ``pool`` from ``grid`` (the padding past its far edges)."""
    x0, _, y0, _ = grid.extent
    return (x0, x0 + shape[1] * pool * grid.resolution_m, y0, y0 + shape[0] * pool * grid.resolution_m)


def holds_map(fig: Figure) -> bool:
    """Whether ``fig`` holds an occupancy map drawn by :func:`plot_slam_map` (saved at ``fig.dpi`` then)."""
    return any(im in _MAP_IMAGES for ax in fig.axes for im in ax.get_images())


def _map_resolution(fig: Figure, ax: Axes, view_w_m: float, view_h_m: float, resolution_m: float,
                    min_width_px: float = MAP_MIN_WIDTH_PX) -> tuple[int, int]:
    """Raise ``fig``'s dpi so that the map is wide enough; return how many cells each image pixel pools
    (cells smaller than a pixel are pooled before drawing, not left to the renderer, which would hold
    several full-size copies of a large map) and how many pooled cells walls are thickened by."""
    fig_w_in, fig_h_in = fig.get_size_inches()
    pos = ax.get_position()
    ax_w_in, ax_h_in = pos.width * fig_w_in, pos.height * fig_h_in
    map_w_in = max(1e-3, min(ax_w_in, ax_h_in * view_w_m / max(view_h_m, 1e-9)))  # aspect "equal"
    cells = max(1.0, view_w_m / resolution_m)
    want_dpi = max(min_width_px / fig_w_in, MAP_WALL_PX * cells / map_w_in)
    cap_dpi = max(fig.dpi, max(MAP_MAX_WIDTH_PX, min_width_px) / fig_w_in)
    dpi = max(float(fig.dpi), min(want_dpi, cap_dpi))
    if dpi > fig.dpi:
        fig.set_dpi(dpi)
    px_per_cell = map_w_in * dpi / cells
    pool = max(1, int(np.floor(1.0 / px_per_cell)))
    px_per_cell *= pool
    return pool, 0 if px_per_cell >= MAP_WALL_PX else int(np.ceil((MAP_WALL_PX / px_per_cell - 1.0) / 2.0))


def plot_slam_map(
    logodds: ArrayLike,
    grid: GridSpec,
    track: ArrayLike | None = None,
    dead_reckoning: ArrayLike | None = None,
    truth: ArrayLike | None = None,
    ax: Axes | None = None,
    title: str | None = None,
    crop_margin_m: float | None = 1.0,
    occupied_above: float = 0.0,
    free_below: float = 0.0,
    style: str = "ros",
    view_m: tuple[float, float, float, float] | None = None,
    min_width_px: float = MAP_MIN_WIDTH_PX,
) -> Figure:
    """An occupancy map in the ROS convention, with the estimated path and, when known, truth and odometry.

    Every map of the book, the report and ``pfslam run`` (``map.png``) is drawn here. Free cells are
    white, occupied black, unknown gray, as ``map_server`` and RViz show a map (:func:`occupancy_image`).
    The view is cropped to what was seen, and the figure's resolution is raised until the map is at
    least :data:`MAP_MIN_WIDTH_PX` pixels wide and a cell at least :data:`MAP_WALL_PX` pixels (up to
    about :data:`MAP_MAX_WIDTH_PX` pixels: beyond that, walls are thickened for display only, the map
    itself is never changed). :func:`pfslam.report.save_figure` saves such a figure at its resolution.

    Parameters
    ----------
    logodds : (R, C) array_like of float
        Map on ``grid`` (row 0 = lowest ``y``), shown with ``origin="lower"`` and ``grid.extent``.
    grid : GridSpec
    track : (K, 2+) array_like of float, optional
        Estimated body positions ``[x_m, y_m, ...]``, green.
    dead_reckoning : (K, 2+) array_like of float, optional
        The odometry-only path, red dashed.
    truth : (K, 2+) array_like of float, optional
        The true path, cyan.
    ax : Axes, optional
        Draw into this axes (its figure's dpi may be raised).
    title : str, optional
    crop_margin_m : float or None
        Show only the mapped cells (log-odds ≠ 0) and the paths, plus this margin; ``None`` shows the
        whole grid (which grows in chunks and is mostly unknown).
    occupied_above, free_below : float
        Log-odds thresholds of the classification (:func:`occupancy_image`): by default the filter's
        own, occupied above 0 (``MapConfig.occupied_threshold``), free below 0.
    style : {"ros", "study"}
        ``"study"`` draws the study's display instead (:func:`logodds_image`: free black, occupied
        white), for the one figure that compares the two.
    view_m : (x_min, x_max, y_min, y_max), optional
        Show this window instead (metres; a zoom): the resolution and the wall thickening follow it.
    min_width_px : float
        The figure's width in pixels is raised to at least this. Lower it only where a figure is
        rendered many times (an animation's frames); walls stay at least :data:`MAP_WALL_PX` thick.

    Returns
    -------
    Figure
    """
    if style not in ("ros", "study"):
        raise ValueError(f"style must be 'ros' or 'study', got {style!r}")
    lo = np.asarray(logodds)
    if lo.shape != grid.shape:
        raise ValueError(f"logodds has shape {lo.shape}, but its grid is {grid.shape}")
    fig, ax = _axes(ax)
    x0, x1, y0, y1 = grid.extent
    if crop_margin_m is not None:
        seen = lo != 0
        rows, cols = np.flatnonzero(seen.any(axis=1)), np.flatnonzero(seen.any(axis=0))
        del seen  # the bounding box of the seen cells, without listing them (a large map has millions)
        corners = np.array([[rows[0], cols[0]], [rows[-1], cols[-1]]]) if len(rows) else np.empty((0, 2), dtype=int)
        xy = [grid.cell_to_world(corners)]
        xy += [np.asarray(p, dtype=np.float64)[:, :2] for p in (track, dead_reckoning, truth) if p is not None]
        pts = np.concatenate(xy)
        if len(pts):
            lo_xy, hi_xy = pts.min(axis=0) - crop_margin_m, pts.max(axis=0) + crop_margin_m
            x0, y0 = max(x0, lo_xy[0]), max(y0, lo_xy[1])
            x1, y1 = min(x1, hi_xy[0]), min(y1, hi_xy[1])
    if view_m is not None:
        x0, x1, y0, y1 = (float(v) for v in view_m)
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"view_m must be (x_min, x_max, y_min, y_max) with max > min, got {view_m}")
    pool, thicken = _map_resolution(fig, ax, x1 - x0, y1 - y0, grid.resolution_m, min_width_px)
    look = {"style": style, "occupied_above": occupied_above, "free_below": free_below, "thicken_cells": thicken,
            "pool_cells": pool}
    values = _map_values(lo, look)
    image = ax.imshow(values, origin="lower", extent=_map_extent(grid, values.shape, pool), cmap="gray", vmin=0.0,
                      vmax=1.0, interpolation="nearest")
    _MAP_IMAGES[image] = look
    for path, colour, label, line in (
        (truth, TRUTH_COLOUR, "ground truth", "-"),
        (dead_reckoning, DEAD_RECKONING_COLOUR, "dead reckoning", "--"),
        (track, TRACK_COLOUR, "estimate", "-"),
    ):
        if path is not None:
            p = np.asarray(path, dtype=np.float64)
            ax.plot(p[:, 0], p[:, 1], line, color=colour, lw=1.2, label=label)
    if track is not None or dead_reckoning is not None or truth is not None:
        ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    if title is not None:
        ax.set_title(title)
    return fig


def update_slam_map(ax: Axes, logodds: ArrayLike, grid: GridSpec) -> AxesImage:
    """Redraw the map that :func:`plot_slam_map` drew into ``ax`` with another map (an animation's frame).

    The classification and the wall thickening of the first drawing are kept; the view is not changed.

    Returns
    -------
    AxesImage
        The updated image (for ``FuncAnimation``'s list of changed artists).
    """
    images = [im for im in ax.get_images() if im in _MAP_IMAGES]
    if not images:
        raise ValueError("these axes hold no map drawn by plot_slam_map")
    lo = np.asarray(logodds)
    if lo.shape != grid.shape:
        raise ValueError(f"logodds has shape {lo.shape}, but its grid is {grid.shape}")
    image = images[0]
    look = _MAP_IMAGES[image]
    values = _map_values(lo, look)
    image.set_data(values)
    image.set_extent(_map_extent(grid, values.shape, int(look.get("pool_cells", 1))))
    return image


def plot_error_over_time(
    stamps_s: ArrayLike,
    est: ArrayLike,
    true: ArrayLike,
    dead_reckoning: ArrayLike | None = None,
    axes: tuple[Axes, Axes] | None = None,
) -> Figure:
    """Position error (metres, top) and heading error (degrees, bottom) against time since the start.

    Parameters
    ----------
    stamps_s : (K,) array_like of float
    est, true : (K, 3) array_like of float
        Estimated and true poses at those stamps.
    dead_reckoning : (K, 3) array_like of float, optional
        Drawn beside the estimate, red dashed.
    axes : (Axes, Axes), optional
        Where to draw the position and the heading error; a new two-row figure when omitted.
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    e = np.asarray(est, dtype=np.float64)
    g = np.asarray(true, dtype=np.float64)
    if e.shape != g.shape or t.shape != (len(e),):
        raise ValueError(f"stamps (K,), est and true (K, 3) must agree, got {t.shape}, {e.shape}, {g.shape}")
    if axes is None:
        fig = Figure(figsize=(8.0, 4.5), layout="constrained")
        ax_pos, ax_yaw = fig.subplots(2, 1, sharex=True)
    else:
        ax_pos, ax_yaw = axes
        f = ax_pos.get_figure()
        assert isinstance(f, Figure)
        fig = f
    t0 = t - t[0]
    paths = [(e, TRACK_COLOUR, "estimate", "-")]
    if dead_reckoning is not None:
        paths.append((np.asarray(dead_reckoning, dtype=np.float64), DEAD_RECKONING_COLOUR, "dead reckoning", "--"))
    for p, colour, label, style in paths:
        ax_pos.plot(t0, np.hypot(p[:, 0] - g[:, 0], p[:, 1] - g[:, 1]), style, color=colour, lw=1.0, label=label)
        ax_yaw.plot(t0, np.degrees(np.abs(wrap_angle(p[:, 2] - g[:, 2]))), style, color=colour, lw=0.6, label=label)
    ax_pos.set_ylabel("position error (m)")
    ax_yaw.set_ylabel("heading error (deg)")
    ax_yaw.set_xlabel("time (s)")
    ax_pos.legend(loc="upper left", fontsize="small")
    return fig


def plot_neff(result: Any, ax: Axes | None = None) -> Figure:
    """Effective sample size after each update, as a fraction of the particles, with resampling marked.

    ``result`` is a :class:`pfslam.slam.SlamResult` (uses ``update_scans``, ``neff``, ``resampled`` and
    ``config.particles``; the ``config.resample.threshold`` fraction is drawn as a line).
    """
    scans = np.asarray(result.update_scans)
    neff = np.asarray(result.neff, dtype=np.float64)
    resampled = np.asarray(result.resampled, dtype=bool)
    n = float(result.config.particles)
    fig, ax = _axes(ax, figsize=(8.0, 3.0))
    ax.plot(scans, neff / n, color="tab:blue", lw=0.8, label="$N_{eff}$ / N")
    if resampled.any():
        ax.plot(scans[resampled], neff[resampled] / n, "v", color="tab:orange", ms=3, label="resampled")
    ax.axhline(float(result.config.resample.threshold), color="0.3", ls=":", lw=1, label="threshold")
    ax.set_xlabel("scan")
    ax.set_ylabel("$N_{eff}$ / N")
    ax.set_ylim(0.0, 1.05)
    ax.legend(loc="upper right", fontsize="small")
    return fig


def plot_overview(
    truth: Any,
    dead_reckoning: ArrayLike | None = None,
    segments_m: ArrayLike | None = None,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """A simulated data set at a glance: the true occupancy grid, the true path and dead reckoning.

    Parameters
    ----------
    truth : pfslam.sim.truth.Truth
        In the ROS convention (:func:`plot_slam_map`): occupied cells seen by the lidar black, those
        it never saw gray, the rest white; the true path cyan.
    dead_reckoning : (K, 2+) array_like of float, optional
        The integrated odometry (map frame), red dashed.
    segments_m : (S, 4) array_like of float, optional
        Wall segments ``[x0, y0, x1, y1]`` in the map frame, drawn as thin black lines.
    ax : Axes, optional
    title : str, optional

    Returns
    -------
    Figure
    """
    grid: GridSpec = truth.grid
    fig, ax = _axes(ax, figsize=(9.0, 7.0))
    # the true map in the ROS convention: walls the lidar saw black, walls it never saw gray, the rest white
    occupied = np.asarray(truth.occupied, dtype=bool)
    lo = np.where(occupied, 0.0, -np.inf)
    lo[occupied & np.asarray(truth.observed, dtype=bool)] = np.inf
    plot_slam_map(lo, grid, ax=ax, crop_margin_m=None)
    if segments_m is not None:
        s = np.asarray(segments_m, dtype=np.float64).reshape(-1, 4)
        xs = np.stack([s[:, 0], s[:, 2], np.full(len(s), np.nan)], axis=1).ravel()
        ys = np.stack([s[:, 1], s[:, 3], np.full(len(s), np.nan)], axis=1).ravel()
        ax.plot(xs, ys, "-", color="black", lw=0.5)
    p = np.asarray(truth.pose, dtype=np.float64)
    ax.plot(p[:, 0], p[:, 1], "-", color=TRUTH_COLOUR, lw=1.0, label="true path")
    if dead_reckoning is not None:
        d = np.asarray(dead_reckoning, dtype=np.float64)
        ax.plot(d[:, 0], d[:, 1], "--", color=DEAD_RECKONING_COLOUR, lw=1.0, label="dead reckoning")
        ax.plot(d[-1, 0], d[-1, 1], "x", color=DEAD_RECKONING_COLOUR)
    ax.plot(p[0, 0], p[0, 1], "o", color="black", ms=4, label="start")
    ax.plot(p[-1, 0], p[-1, 1], "x", color=TRUTH_COLOUR)
    ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel("x (m), map frame")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title is not None:
        ax.set_title(title)
    return fig


# --- chapters 1-3: joints, scans in a frame, particle clouds, drift ------------------------------


def plot_head_angles(
    ts_s: ArrayLike,
    head_angles_rad: ArrayLike,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """Neck yaw and head pitch, in degrees, against time since the first sample.

    Parameters
    ----------
    ts_s : (N,) array_like of float
        Time stamps, seconds (increasing: repair the recording first).
    head_angles_rad : (2, N) array_like of float
        Row 0 neck yaw, row 1 head pitch (positive looks down), radians, as in ``train_jointK.mat``.
    ax : Axes, optional
    title : str, optional

    Returns
    -------
    Figure
    """
    t = np.asarray(ts_s, dtype=np.float64)
    a = np.asarray(head_angles_rad, dtype=np.float64)
    if a.shape != (2, t.size):
        raise ValueError(f"head_angles_rad must have shape (2, {t.size}) to match ts_s, got {a.shape}")
    fig, ax = _axes(ax, figsize=(8.0, 2.6))
    ax.plot(t - t[0], np.degrees(a[1]), color="tab:blue", lw=0.8, label="head pitch")
    ax.plot(t - t[0], np.degrees(a[0]), color="tab:orange", lw=0.8, label="neck yaw")
    ax.axhline(0.0, color="0.8", lw=0.5, zorder=0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("angle (deg)")
    ax.legend(loc="upper right", fontsize="small")
    if title is not None:
        ax.set_title(title)
    return fig


def plot_scan_points(
    points_m: ArrayLike,
    ax: Axes | None = None,
    values: ArrayLike | None = None,
    value_label: str | None = None,
    dropped: ArrayLike | None = None,
    origin_m: ArrayLike | None = None,
    frame: str = "body",
    title: str | None = None,
    cmap: str = "viridis",
    vmin: float | None = None,
    vmax: float | None = None,
) -> Figure:
    """Scan end points seen from above, ``(x, y)`` in one frame, optionally coloured by a value.

    Parameters
    ----------
    points_m : (B, 2+) array_like of float
        End points ``[x_m, y_m, ...]`` in the frame named by ``frame``.
    ax : Axes, optional
    values : (B,) array_like of float, optional
        Colour of each point (e.g. height above the ground, metres), with a colour bar.
    value_label : str, optional
        Label of the colour bar.
    dropped : (B,) array_like of bool, optional
        Points to draw as red crosses instead (e.g. floor hits that the ground removal drops).
    origin_m : (2+,) array_like of float, optional
        Where the sensor (or the body) is, drawn as a black triangle.
    frame : str
        Name of the frame, for the axis labels.
    title : str, optional
    cmap : str
    vmin, vmax : float, optional
        Colour limits.

    Returns
    -------
    Figure
    """
    p = np.asarray(points_m, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] < 2:
        raise ValueError(f"points_m must have shape (B, 2) or (B, 3), got {p.shape}")
    drop = np.zeros(len(p), dtype=bool) if dropped is None else np.asarray(dropped, dtype=bool)
    if drop.shape != (len(p),):
        raise ValueError(f"dropped must have shape ({len(p)},), got {drop.shape}")
    fig, ax = _axes(ax, figsize=(6.0, 5.0))
    keep = ~drop
    if values is None:
        ax.plot(p[keep, 0], p[keep, 1], ".", color="tab:blue", ms=2, label="end points")
    else:
        v = np.asarray(values, dtype=np.float64)
        if v.shape != (len(p),):
            raise ValueError(f"values must have shape ({len(p)},), got {v.shape}")
        sc = ax.scatter(p[keep, 0], p[keep, 1], c=v[keep], s=3, cmap=cmap, vmin=vmin, vmax=vmax, lw=0)
        fig.colorbar(sc, ax=ax, shrink=0.8, label=value_label)
    if drop.any():
        ax.plot(p[drop, 0], p[drop, 1], "x", color="tab:red", ms=3, mew=0.8, label=f"dropped ({int(drop.sum())})")
    if origin_m is not None:
        o = np.asarray(origin_m, dtype=np.float64)
        ax.plot(o[0], o[1], "^", color="black", ms=6, label="origin")
    ax.set_xlabel(f"x (m), {frame} frame")
    ax.set_ylabel(f"y (m), {frame} frame")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize="small")
    if title is not None:
        ax.set_title(title)
    return fig


def plot_particles(
    poses: ArrayLike,
    ax: Axes | None = None,
    colour: str = "tab:blue",
    label: str | None = None,
    arrow_m: float = 0.15,
    max_arrows: int = 300,
) -> Figure:
    """A particle cloud: positions as dots, headings as short arrows (at most ``max_arrows`` of them).

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]``.
    ax : Axes, optional
    colour : str
    label : str, optional
        Legend label of the dots.
    arrow_m : float
        Arrow length, metres.
    max_arrows : int
        Draw the heading of only the first ``max_arrows`` particles (the cloud stays readable).

    Returns
    -------
    Figure
    """
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {p.shape}")
    fig, ax = _axes(ax, figsize=(6.0, 5.0))
    ax.plot(p[:, 0], p[:, 1], ".", color=colour, ms=2, alpha=0.6, label=label)
    a = p[:max_arrows]
    ax.quiver(a[:, 0], a[:, 1], arrow_m * np.cos(a[:, 2]), arrow_m * np.sin(a[:, 2]), color=colour,
              angles="xy", scale_units="xy", scale=1.0, width=0.003, alpha=0.5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    return fig


def plot_pose_errors(
    stamps_s: ArrayLike,
    est: ArrayLike,
    true: ArrayLike,
    ax: Axes | None = None,
    label: str = "dead reckoning",
    colour: str = DEAD_RECKONING_COLOUR,
) -> Figure:
    """Position error (metres, left axis) and heading error (degrees, right axis) of one path over time.

    Parameters
    ----------
    stamps_s : (K,) array_like of float
    est, true : (K, 3) array_like of float
        The path (e.g. dead reckoning) and the true poses at those stamps, same frame.
    ax : Axes, optional
    label : str
        Name of the path, in the legend.
    colour : str

    Returns
    -------
    Figure
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    e = np.asarray(est, dtype=np.float64)
    g = np.asarray(true, dtype=np.float64)
    if e.shape != g.shape or e.ndim != 2 or e.shape[1] != 3 or t.shape != (len(e),):
        raise ValueError(f"stamps (K,), est and true (K, 3) must agree, got {t.shape}, {e.shape}, {g.shape}")
    fig, ax = _axes(ax, figsize=(8.0, 3.2))
    t0 = t - t[0]
    ax.plot(t0, np.hypot(e[:, 0] - g[:, 0], e[:, 1] - g[:, 1]), color=colour, label=f"position error, {label}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position error (m)")
    ax2 = ax.twinx()
    ax2.plot(t0, np.degrees(wrap_angle(e[:, 2] - g[:, 2])), color="0.4", lw=0.8, alpha=0.8,
             label=f"heading error, {label}")
    ax2.set_ylabel("heading error (deg)")
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [str(line.get_label()) for line in lines], loc="upper left", fontsize="small")
    return fig


# --- chapters 4 and 6: weights and correlations, the log-odds map ---------------------------------


def plot_weighted_particles(
    poses: ArrayLike,
    weights: ArrayLike,
    ax: Axes | None = None,
    true_pose: ArrayLike | None = None,
    title: str | None = None,
    cmap: str = "viridis",
    size: float = 60.0,
) -> Figure:
    """Particles coloured by weight (log scale), the heaviest drawn on top and largest.

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]``, map frame.
    weights : (N,) array_like of float
        Normalised weights (non-negative). Colours show ``log10`` of the weight, floored at 1e-12.
    ax : Axes, optional
        E.g. an axes that already shows the map (:func:`plot_slam_map`).
    true_pose : (3,) array_like of float, optional
        Drawn as a red star.
    title : str, optional
    cmap : str
    size : float
        Marker area (points²) of a particle holding all the weight; others scale with ``sqrt(w / max w)``.

    Returns
    -------
    Figure
    """
    p = np.asarray(poses, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {p.shape}")
    if w.shape != (len(p),) or not np.all(w >= 0) or not np.all(np.isfinite(w)):
        raise ValueError(f"weights must be ({len(p)},) finite and non-negative, got shape {w.shape}")
    fig, ax = _axes(ax, figsize=(6.0, 5.0))
    order = np.argsort(w)
    logw = np.log10(np.maximum(w[order], 1e-12))
    area = 4.0 + size * np.sqrt(w[order] / max(float(w.max()), 1e-300))
    sc = ax.scatter(p[order, 0], p[order, 1], c=logw, s=area, cmap=cmap, vmin=-12.0, vmax=0.0,
                    edgecolors="white", linewidths=0.3, zorder=3)
    fig.colorbar(sc, ax=ax, shrink=0.8, label="log10 weight")
    if true_pose is not None:
        t = np.asarray(true_pose, dtype=np.float64)
        ax.plot(t[0], t[1], "*", color="tab:red", ms=12, mec="white", zorder=4, label="true pose")
        ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    if title is not None:
        ax.set_title(title)
    return fig


def plot_correlation_surface(
    surface: ArrayLike,
    half_width_m: float,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """A correlation surface over ``(dx, dy)`` offsets around a pose, with its maximum marked.

    Parameters
    ----------
    surface : (n, n) array_like of float
        ``surface[i, j]`` is the correlation at ``dy = -h + i·step``, ``dx = -h + j·step``
        (row from y, column from x, as the grid convention), ``n = 2·(h / step) + 1``.
    half_width_m : float
        ``h``: the largest offset, metres.
    ax : Axes, optional
    title : str, optional

    Returns
    -------
    Figure
    """
    s = np.asarray(surface, dtype=np.float64)
    if s.ndim != 2 or s.shape[0] != s.shape[1] or s.shape[0] % 2 != 1:
        raise ValueError(f"surface must be square with an odd side, got {s.shape}")
    n = s.shape[0]
    step = 2.0 * half_width_m / (n - 1) if n > 1 else 1.0
    ext = (-half_width_m - step / 2, half_width_m + step / 2, -half_width_m - step / 2, half_width_m + step / 2)
    fig, ax = _axes(ax, figsize=(5.0, 4.2))
    im = ax.imshow(s, origin="lower", extent=ext, cmap="magma", interpolation="nearest")
    fig.colorbar(im, ax=ax, shrink=0.85, label="correlation (end points on occupied cells)")
    i, j = np.unravel_index(int(np.argmax(s)), s.shape)
    ax.plot(-half_width_m + j * step, -half_width_m + i * step, "c+", ms=12, mew=2, label=f"max {s.max():.0f}")
    ax.plot(0.0, 0.0, "wx", ms=8, mew=1.5, label=f"zero offset {s[n // 2, n // 2]:.0f}")
    ax.legend(loc="upper right", fontsize="small")
    ax.set_xlabel("dx (m)")
    ax.set_ylabel("dy (m)")
    if title is not None:
        ax.set_title(title)
    return fig


def plot_neff_vs_temperature(
    temperatures: ArrayLike,
    neff: ArrayLike,
    particles: int,
    ax: Axes | None = None,
    threshold: float | None = 0.25,
) -> Figure:
    """``N_eff / N`` after one update against the softmax temperature (log x axis).

    Parameters
    ----------
    temperatures : (M,) array_like of float
        Positive temperatures.
    neff : (M,) array_like of float
        ``N_eff`` after the update at each temperature.
    particles : int
        ``N``.
    ax : Axes, optional
    threshold : float or None
        Resampling threshold as a fraction of ``N``, drawn as a dotted line (the study: 0.25).

    Returns
    -------
    Figure
    """
    t = np.asarray(temperatures, dtype=np.float64)
    ne = np.asarray(neff, dtype=np.float64)
    if t.shape != ne.shape or t.ndim != 1 or not np.all(t > 0):
        raise ValueError(f"temperatures and neff must be matching 1-D arrays, temperatures > 0; got {t.shape}, {ne.shape}")
    fig, ax = _axes(ax, figsize=(6.0, 3.2))
    ax.semilogx(t, ne / particles, "o-", color="tab:blue", ms=3, label="$N_{eff}$ / N after one update")
    ax.axvline(1.0, color="tab:red", lw=1, ls="--", label="T = 1 (the study)")
    if threshold is not None:
        ax.axhline(threshold, color="0.3", ls=":", lw=1, label="resampling threshold")
    ax.set_xlabel("temperature T")
    ax.set_ylabel("$N_{eff}$ / N")
    ax.set_ylim(0.0, 1.05)
    ax.legend(loc="upper left", fontsize="small")
    return fig


def plot_cell_values(
    values: ArrayLike,
    ax: Axes | None = None,
    polygon_cells: ArrayLike | None = None,
    title: str | None = None,
    vmax: float | None = None,
) -> Figure:
    """A small grid with each cell's value written in it, row 0 at the bottom (the grid convention).

    Meant for toy grids (up to ~15 × 15) that show what one map update does.

    Parameters
    ----------
    values : (R, C) array_like of float
        E.g. log-odds; shown as a map in the ROS convention (negative/free light, positive/occupied dark).
    ax : Axes, optional
    polygon_cells : (M, 2) array_like of int, optional
        Polygon vertices as ``[row, col]``, drawn as a closed outline through the cell centres.
    title : str, optional
    vmax : float, optional
        Colour limit ``±vmax``; default the largest ``|value|`` (or 1).

    Returns
    -------
    Figure
    """
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"values must be 2-D, got shape {v.shape}")
    lim = float(vmax) if vmax is not None else max(float(np.abs(v).max()), 1.0)
    fig, ax = _axes(ax, figsize=(0.5 * v.shape[1] + 1.5, 0.5 * v.shape[0] + 1.0))
    # the ROS convention, as every map: negative (free) light, positive (occupied) dark
    ax.imshow(v, origin="lower", cmap="gray_r", vmin=-lim, vmax=lim, interpolation="nearest")
    for (r, c), x in np.ndenumerate(v):
        ax.text(c, r, f"{x:g}", ha="center", va="center", fontsize=8, color="white" if x > 0.3 * lim else "black")
    if polygon_cells is not None:
        pc = np.asarray(polygon_cells, dtype=np.float64).reshape(-1, 2)
        closed = np.concatenate([pc, pc[:1]])
        ax.plot(closed[:, 1], closed[:, 0], "-o", color="tab:orange", lw=1.2, ms=3)  # x = col, y = row
    ax.set_xticks(range(v.shape[1]))
    ax.set_yticks(range(v.shape[0]))
    ax.set_xlabel("col (x)")
    ax.set_ylabel("row (y)")
    if title is not None:
        ax.set_title(title)
    return fig


def plot_map_vs_truth(
    logodds: ArrayLike,
    grid: GridSpec,
    truth_occupied: ArrayLike,
    truth_grid: GridSpec,
    truth_observed: ArrayLike | None = None,
    occupied_threshold: float = 0.0,
    tolerance_cells: int = 1,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """The map (:func:`plot_slam_map`, occupied above ``occupied_threshold``) with the true walls it missed in red.

    The red cells are the recall side of ``map_scores``.

    A true occupied cell (only the ``truth_observed`` ones, when given) is *missed* when no estimated
    occupied cell (log-odds above ``occupied_threshold``) lies within ``tolerance_cells`` of its centre,
    as in :func:`pfslam.eval.metrics.map_scores`.

    Parameters
    ----------
    logodds : (R, C) array_like of float
        Estimated map on ``grid``.
    grid : GridSpec
    truth_occupied : (R', C') array_like of bool
        True occupied cells on ``truth_grid`` (same resolution).
    truth_grid : GridSpec
    truth_observed : (R', C') array_like of bool, optional
    occupied_threshold : float
    tolerance_cells : int
    ax : Axes, optional
    title : str, optional

    Returns
    -------
    Figure
    """
    from scipy import ndimage

    lo = np.asarray(logodds, dtype=np.float64)
    if lo.shape != grid.shape:
        raise ValueError(f"logodds has shape {lo.shape}, but its grid is {grid.shape}")
    occ = np.asarray(truth_occupied, dtype=bool)
    if occ.shape != truth_grid.shape:
        raise ValueError(f"truth_occupied has shape {occ.shape}, but its grid is {truth_grid.shape}")
    want = occ if truth_observed is None else occ & np.asarray(truth_observed, dtype=bool)
    k = 2 * tolerance_cells + 1
    est = lo > occupied_threshold
    near = est if tolerance_cells == 0 else ndimage.binary_dilation(est, structure=np.ones((k, k), dtype=bool))
    xy = truth_grid.cell_to_world(np.argwhere(want))
    cells = grid.world_to_cell(xy)
    inside = grid.contains(cells)
    found = np.zeros(len(xy), dtype=bool)
    found[inside] = near[cells[inside, 0], cells[inside, 1]]
    fig = plot_slam_map(lo, grid, ax=ax, title=title, occupied_above=occupied_threshold,
                        free_below=min(0.0, occupied_threshold))
    ax = fig.axes[0] if ax is None else ax
    ax.plot(xy[~found, 0], xy[~found, 1], "s", color="tab:red", ms=1.5, mew=0,
            label=f"missed true cells ({int((~found).sum())} of {len(xy)})")
    ax.legend(loc="upper right", fontsize="small")
    return fig


def html_table(header: Any, rows: Any) -> str:
    """A small HTML table for a notebook output (``IPython.display.HTML``), cells escaped.

    The book renders notebook outputs as HTML, so a table of numbers shows the same in Jupyter and
    in the built pages (a Markdown output would need the MyST renderer for tables).

    Parameters
    ----------
    header : sequence of str
        Column titles.
    rows : sequence of sequences
        One sequence per row, as many cells as ``header``; each cell is shown with ``str``.

    Examples
    --------
    >>> html_table(["a", "b"], [[1, "<x>"]])
    '<table><thead><tr><th>a</th><th>b</th></tr></thead><tbody><tr><td>1</td><td>&lt;x&gt;</td></tr></tbody></table>'
    """
    from html import escape

    head = list(header)
    body = [list(r) for r in rows]
    for i, r in enumerate(body):
        if len(r) != len(head):
            raise ValueError(f"row {i} has {len(r)} cells, the header has {len(head)}")
    th = "".join(f"<th>{escape(str(h))}</th>" for h in head)
    tr = "".join("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in r) + "</tr>" for r in body)
    return f"<table><thead><tr>{th}</tr></thead><tbody>{tr}</tbody></table>"


# --- chapters 8 (the real benchmark) and 9 (ablations) ---------------------------------------------


def relation_scan_indices(stamps_s: ArrayLike, relations: Any, stamp_tol_s: float = 1e-4) -> np.ndarray:
    """``(M, 2)`` scan indices of the two stamps of every relation, ``-1`` where a stamp is not a scan.

    Matches stamps as :func:`pfslam.eval.metrics.relation_errors` does (nearest stamp within ``stamp_tol_s``),
    so that the rows with both indices ``>= 0`` are, in order, the relations it scores.

    >>> from pfslam.eval.metrics import Relations
    >>> rel = Relations(np.array([0.0, 1.0]), np.array([2.0, 5.0]), np.zeros((2, 3)))
    >>> relation_scan_indices([0.0, 1.0, 2.0], rel).tolist()
    [[0, 2], [1, -1]]
    """
    from .eval.metrics import _match_stamps

    st = np.asarray(stamps_s, dtype=np.float64)
    i1, _ = _match_stamps(st, np.asarray(relations.t1_s, dtype=np.float64), stamp_tol_s)
    i2, _ = _match_stamps(st, np.asarray(relations.t2_s, dtype=np.float64), stamp_tol_s)
    return np.stack([i1, i2], axis=1)


def plot_relation_errors_vs_span(
    relations: Any,
    errors_m: dict[str, ArrayLike],
    used: ArrayLike,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """Translational error of each scored relation against its time span ``t2 − t1`` (log-log).

    Parameters
    ----------
    relations : pfslam.eval.metrics.Relations
    errors_m : dict of str to (U,) array_like of float
        Per-relation translational errors (``RelationErrors.trans_m``) of each method, metres.
    used : (M,) array_like of bool
        Which relations were scored (``U`` of them), e.g. ``(relation_scan_indices(...) >= 0).all(1)``.
    ax : Axes, optional
    title : str, optional
    """
    ok = np.asarray(used, dtype=bool)
    if ok.shape != (len(relations),):
        raise ValueError(f"used must have shape ({len(relations)},), got {ok.shape}")
    span = (np.asarray(relations.t2_s) - np.asarray(relations.t1_s))[ok]
    fig, ax = _axes(ax, figsize=(7.0, 3.8))
    for (name, err), marker in zip(errors_m.items(), "o.s^v"):
        e = np.asarray(err, dtype=np.float64)
        if e.shape != span.shape:
            raise ValueError(f"errors_m[{name!r}] has shape {e.shape}, expected {span.shape} (one per used relation)")
        ax.plot(np.maximum(np.abs(span), 1e-2), np.maximum(e, 1e-4), marker, ms=2.5, alpha=0.6, label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("relation span $t_2 - t_1$ (s)")
    ax.set_ylabel("translational error (m)")
    ax.legend(loc="upper left", fontsize="small", markerscale=2)
    if title is not None:
        ax.set_title(title)
    return fig


def plot_relation(
    poses: ArrayLike,
    i1: int,
    i2: int,
    delta: ArrayLike,
    ax: Axes | None = None,
    title: str | None = None,
) -> Figure:
    """One benchmark relation on an estimated trajectory: the two poses, and where the second should be.

    The estimated poses ``p1 = poses[i1]`` and ``p2 = poses[i2]`` are drawn as arrows (green), the
    relation's true motion as ``p1 ⊕ δ`` (cyan): the distance between the two heads is the relation's
    translational error, the angle between them its rotational error.

    Parameters
    ----------
    poses : (K, 3) array_like of float
        Estimated trajectory ``[x_m, y_m, yaw_rad]``, drawn in light gray.
    i1, i2 : int
        Scan indices of the relation's two stamps.
    delta : (3,) array_like of float
        The relation's motion from pose ``t1`` to pose ``t2``, in the frame of pose ``t1``.
    """
    from .geometry import se2_compose

    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (K, 3), got {p.shape}")
    if not (0 <= i1 < len(p) and 0 <= i2 < len(p)):
        raise ValueError(f"scan indices {i1}, {i2} out of range for {len(p)} poses")
    p1, p2 = p[i1], p[i2]
    want = se2_compose(p1, np.asarray(delta, dtype=np.float64))
    fig, ax = _axes(ax, figsize=(5.0, 5.0))
    ax.plot(p[:, 0], p[:, 1], "-", color="0.8", lw=0.8, label="estimate")
    lo, hi = min(i1, i2), max(i1, i2)
    ax.plot(p[lo:hi + 1, 0], p[lo:hi + 1, 1], "-", color=TRACK_COLOUR, lw=1.2, alpha=0.5)
    span = max(float(np.ptp(p[:, 0])), float(np.ptp(p[:, 1])), 1.0)
    length = 0.04 * span
    for q, colour, label in ((p1, TRACK_COLOUR, "pose at $t_1$"), (p2, TRACK_COLOUR, "pose at $t_2$"),
                             (want, TRUTH_COLOUR, r"$p_1 \oplus \delta$ (relation)")):
        ax.annotate("", xy=(q[0] + length * np.cos(q[2]), q[1] + length * np.sin(q[2])), xytext=(q[0], q[1]),
                    arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5})
        ax.plot([q[0]], [q[1]], "o", color=colour, ms=4, label=label)
    ax.plot([p2[0], want[0]], [p2[1], want[1]], "-", color="tab:red", lw=1.5, label="error")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper right", fontsize="x-small")
    if title is not None:
        ax.set_title(title, fontsize="medium")
    return fig


def plot_ablation_bars(
    names: Any,
    switched_on: ArrayLike,
    switched_off: ArrayLike,
    base_value: float,
    target_value: float,
    metric: str,
    base_label: str = "study",
    target_label: str = "best",
    ax: Axes | None = None,
) -> Figure:
    """Change of a metric (lower is better) when each improvement is switched on or off alone.

    Each row is one ablation: the left bar is ``metric(base + improvement) − metric(base)`` (negative:
    the improvement helps on its own), the right bar ``metric(target − improvement) − metric(target)``
    (positive: the best configuration needs it).

    Parameters
    ----------
    names : sequence of str
        One per ablation.
    switched_on, switched_off : (A,) array_like of float
        The metric of the base with each improvement switched on alone, and of the target with it
        switched off alone; NaN for a combination that could not be run (drawn as no bar).
    base_value, target_value : float
        The metric of the base and the target configuration.
    metric : str
        Axis label, e.g. ``"ATE RMSE (m)"``.
    """
    labels = list(names)
    on = np.asarray(switched_on, dtype=np.float64)
    off = np.asarray(switched_off, dtype=np.float64)
    if on.shape != (len(labels),) or off.shape != (len(labels),):
        raise ValueError(f"switched_on and switched_off need one value per name ({len(labels)}), got {on.shape}, {off.shape}")
    fig, ax = _axes(ax, figsize=(7.0, 0.45 * len(labels) + 1.4))
    y = np.arange(len(labels))
    h = 0.38
    ax.barh(y - h / 2, np.nan_to_num(on - base_value), h, color="tab:blue",
            label=f"on alone: {base_label} + it − {base_label}")
    ax.barh(y + h / 2, np.nan_to_num(off - target_value), h, color="tab:orange",
            label=f"off alone: {target_label} − it − {target_label}")
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.set_yticks(y, labels)
    ax.invert_yaxis()
    ax.set_xlabel(f"change of {metric} (lower is better)")
    ax.set_title(f"{base_label}: {base_value:.3g}, {target_label}: {target_value:.3g}", fontsize="medium")
    ax.legend(loc="best", fontsize="x-small")
    return fig


def plot_ablation_intervals(
    names: Any,
    switched_on: ArrayLike,
    switched_off: ArrayLike,
    metric: str,
    lower_is_better: bool = True,
    ax: Axes | None = None,
) -> Figure:
    """Each improvement's paired effect over seeds with its 95 % interval, switched on alone and off alone.

    Parameters
    ----------
    names : sequence of str
        One per ablation (``A`` of them).
    switched_on, switched_off : (A, 3) array_like of float
        ``(mean difference, interval low, interval high)`` of ``metric(study + it) − metric(study)`` and of
        ``metric(best − it) − metric(best)``; a row of NaN where the variant did not run (drawn as nothing).
        An interval that excludes zero is drawn filled, one that holds zero hollow.
    metric : str
        Axis label, e.g. ``"ATE RMSE (m)"``.
    lower_is_better : bool
        Which way the axis label says is better.
    """
    labels = list(names)
    on = np.asarray(switched_on, dtype=np.float64).reshape(-1, 3) if len(labels) else np.zeros((0, 3))
    off = np.asarray(switched_off, dtype=np.float64).reshape(-1, 3) if len(labels) else np.zeros((0, 3))
    if on.shape != (len(labels), 3) or off.shape != (len(labels), 3):
        raise ValueError(f"switched_on and switched_off need one (mean, low, high) per name ({len(labels)}), "
                         f"got {on.shape}, {off.shape}")
    fig, ax = _axes(ax, figsize=(7.0, 0.5 * len(labels) + 1.4))
    y = np.arange(len(labels), dtype=np.float64)
    for rows, dy, colour, label in ((on, -0.17, "tab:blue", "on alone: study + it − study"),
                                    (off, 0.17, "tab:orange", "off alone: best − it − best")):
        ok = np.isfinite(rows).all(axis=1)
        decided = ok & ((rows[:, 1] > 0) | (rows[:, 2] < 0))
        err = np.abs(rows[ok][:, 1:] - rows[ok][:, :1]).T
        ax.errorbar(rows[ok, 0], y[ok] + dy, xerr=err, fmt="none", ecolor=colour, capsize=3, lw=1.2)
        ax.plot(rows[decided, 0], y[decided] + dy, "o", color=colour, label=label)
        ax.plot(rows[ok & ~decided, 0], y[ok & ~decided] + dy, "o", mfc="white", color=colour)
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.set_yticks(y, labels)
    ax.invert_yaxis()
    ax.set_xlabel(f"change of {metric} ({'lower' if lower_is_better else 'higher'} is better); filled: interval excludes 0")
    ax.legend(loc="best", fontsize="x-small")
    ax.grid(axis="x", alpha=0.3)
    return fig
