"""Scores against ground truth: trajectory errors, map quality, and the benchmark's relation metric.

Every function is pure and works on arrays:

* :func:`ate_rmse` — absolute trajectory error (position RMSE, metres), raw or after the SE(2)
  least-squares alignment :func:`align_se2`;
* :func:`rpe` — relative pose error over fixed travelled-distance windows;
* :func:`final_pose_error` — how far the last pose is off;
* :func:`map_scores` — precision, recall and F1 of occupied cells with a one-cell tolerance;
* :func:`dead_reckoning` — the odometry-only baseline, scored with the same functions;
* :func:`read_relations` and :func:`relation_errors` — the relation metric of Kümmerle et al. (2009),
  *On measuring the accuracy of SLAM algorithms*, Autonomous Robots 27(4).

Poses are ``(K, 3)`` float64 ``[x_m, y_m, yaw_rad]`` in one frame (for the simulated data sets the map
frame of :mod:`pfslam.sim.truth`, where estimate, dead reckoning and truth all start at ``[0, 0, 0]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from ..errors import InputError
from ..geometry import se2_compose, se2_relative, wrap_angle
from ..grid import GridSpec

if TYPE_CHECKING:
    from ..logs.log import ScanLog

F64 = NDArray[np.float64]


def _poses(a: ArrayLike, name: str) -> F64:
    p = np.asarray(a, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape (K, 3), got {p.shape}")
    return p


def _pair(est: ArrayLike, true: ArrayLike) -> tuple[F64, F64]:
    e, t = _poses(est, "est"), _poses(true, "true")
    if e.shape != t.shape:
        raise ValueError(f"est and true must have the same shape, got {e.shape} and {t.shape}")
    if len(e) == 0:
        raise ValueError("est and true are empty")
    return e, t


# --- absolute trajectory error ------------------------------------------------------------------


def align_se2(est_xy: ArrayLike, true_xy: ArrayLike) -> F64:
    """The rigid planar motion (no scale) that best maps estimated positions onto true ones.

    Least squares in closed form (Horn / Umeyama in 2-D): with centred point sets ``e`` and ``t``,
    ``yaw = atan2(Σ e×t, Σ e·t)`` and the shift takes the rotated centroid of ``e`` onto that of ``t``.

    Parameters
    ----------
    est_xy, true_xy : (K, 2) array_like of float
        Corresponding positions, metres (extra columns, e.g. yaw, are ignored).

    Returns
    -------
    (3,) ndarray of float64
        ``A = [x_m, y_m, yaw_rad]`` such that ``se2_compose(A, est)`` is closest to ``true``.

    Examples
    --------
    >>> est = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    >>> true = np.array([[2.0, 0.0], [2.0, 1.0], [1.0, 1.0]])  # est turned by 90°, moved by (2, 0)
    >>> align_se2(est, true).round(6).tolist()
    [2.0, 0.0, 1.570796]
    """
    e = np.asarray(est_xy, dtype=np.float64)[:, :2]
    t = np.asarray(true_xy, dtype=np.float64)[:, :2]
    if e.shape != t.shape or len(e) == 0:
        raise ValueError(f"align_se2 needs two equal, non-empty (K, 2) sets, got {e.shape} and {t.shape}")
    ce, ct = e.mean(axis=0), t.mean(axis=0)
    e0, t0 = e - ce, t - ct
    yaw = math.atan2(float(np.sum(e0[:, 0] * t0[:, 1] - e0[:, 1] * t0[:, 0])), float(np.sum(e0 * t0)))
    c, s = math.cos(yaw), math.sin(yaw)
    shift = ct - np.array([c * ce[0] - s * ce[1], s * ce[0] + c * ce[1]])
    return np.array([shift[0], shift[1], yaw])


def apply_se2(alignment: ArrayLike, poses: ArrayLike) -> F64:
    """Poses ``(K, 3)`` moved by an alignment ``(3,)`` from :func:`align_se2` (``A ⊕ pose``)."""
    return se2_compose(np.asarray(alignment, dtype=np.float64)[None, :], _poses(poses, "poses"))


def ate_rmse(est: ArrayLike, true: ArrayLike, align: bool = False) -> float:
    """Absolute trajectory error: RMSE of positions, metres.

    Parameters
    ----------
    est, true : (K, 3) array_like of float
        Estimated and true poses at the same instants, same frame.
    align : bool
        First move ``est`` by the least-squares rigid motion :func:`align_se2` (forgives a wrong
        start heading, which the raw score does not).

    Examples
    --------
    >>> true = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    >>> ate_rmse(true + [0.0, 0.5, 0.0], true)
    0.5
    >>> ate_rmse(true + [0.0, 0.5, 0.0], true, align=True)
    0.0
    """
    e, t = _pair(est, true)
    if align:
        e = apply_se2(align_se2(e, t), e)
    d2 = np.sum((e[:, :2] - t[:, :2]) ** 2, axis=1)
    return float(np.sqrt(np.mean(d2)))


def position_errors(est: ArrayLike, true: ArrayLike) -> F64:
    """``(K,)`` position error at each instant, metres (for error-over-time figures)."""
    e, t = _pair(est, true)
    return np.asarray(np.hypot(e[:, 0] - t[:, 0], e[:, 1] - t[:, 1]))


def final_pose_error(est: ArrayLike, true: ArrayLike) -> tuple[float, float]:
    """Error of the last pose: ``(position error in metres, |heading error| in degrees)``.

    >>> final_pose_error([[0.0, 0.0, 0.0], [3.0, 4.0, 0.1]], [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])[0]
    5.0
    """
    e, t = _pair(est, true)
    d = e[-1] - t[-1]
    return float(math.hypot(d[0], d[1])), float(abs(math.degrees(float(wrap_angle(d[2])))))


# --- relative pose error ------------------------------------------------------------------------


def rpe(
    est: ArrayLike,
    true: ArrayLike,
    distances_m: tuple[float, ...] = (1.0, 5.0, 10.0),
) -> dict[float, dict[str, float]]:
    """Relative pose error over fixed travelled-distance windows.

    For each start scan ``i`` the window ends at the first scan ``j`` where the distance travelled
    along the **true** path since ``i`` reaches ``d``. The error of the window is
    ``ε = (true_i⁻¹ ⊕ true_j)⁻¹ ⊕ (est_i⁻¹ ⊕ est_j)``; translational error ``|t(ε)|`` (m),
    rotational ``|yaw(ε)|`` (deg). Windows that would run past the end are not counted.

    Parameters
    ----------
    est, true : (K, 3) array_like of float
    distances_m : tuple of float
        Window lengths, metres (positive).

    Returns
    -------
    dict
        ``{d: {"pairs", "trans_mean_m", "trans_rmse_m", "rot_mean_deg", "rot_rmse_deg"}}``; when a path is
        shorter than ``d`` there are no pairs and the four errors are NaN.

    Examples
    --------
    >>> true = np.array([[float(i), 0.0, 0.0] for i in range(4)])
    >>> est = true * [1.1, 1.0, 1.0]  # 10 % scale error
    >>> r = rpe(est, true, distances_m=(1.0, 2.0))
    >>> r[1.0]["pairs"], round(r[1.0]["trans_mean_m"], 6), r[2.0]["pairs"], round(r[2.0]["trans_rmse_m"], 6)
    (3, 0.1, 2, 0.2)
    """
    e, t = _pair(est, true)
    step = np.hypot(np.diff(t[:, 0]), np.diff(t[:, 1]))
    travelled = np.concatenate([[0.0], np.cumsum(step)])
    out: dict[float, dict[str, float]] = {}
    for d in distances_m:
        if not d > 0:
            raise ValueError(f"distances_m must be positive, got {d}")
        # Small slack so that a window of exactly d metres (up to rounding) counts as reaching d.
        j = np.searchsorted(travelled, travelled + d - 1e-9 * max(1.0, d), side="left")
        i = np.nonzero(j < len(t))[0]
        j = j[i]
        if len(i) == 0:
            nan = float("nan")
            out[float(d)] = {"pairs": 0, "trans_mean_m": nan, "trans_rmse_m": nan, "rot_mean_deg": nan, "rot_rmse_deg": nan}
            continue
        eps = se2_relative(se2_relative(t[i], t[j]), se2_relative(e[i], e[j]))
        tr = np.hypot(eps[:, 0], eps[:, 1])
        rot = np.degrees(np.abs(eps[:, 2]))
        out[float(d)] = {
            "pairs": int(len(i)),
            "trans_mean_m": float(tr.mean()),
            "trans_rmse_m": float(np.sqrt(np.mean(tr**2))),
            "rot_mean_deg": float(rot.mean()),
            "rot_rmse_deg": float(np.sqrt(np.mean(rot**2))),
        }
    return out


# --- maps ---------------------------------------------------------------------------------------


def _lookup(mask: NDArray[np.bool_], grid: GridSpec, xy_m: F64) -> NDArray[np.bool_]:
    """``mask`` at world points ``(M, 2)``; points outside the grid read ``False``."""
    cells = grid.world_to_cell(xy_m)
    inside = grid.contains(cells)
    out = np.zeros(len(xy_m), dtype=bool)
    out[inside] = mask[cells[inside, 0], cells[inside, 1]]
    return out


def map_scores(
    logodds: ArrayLike,
    grid: GridSpec,
    truth_occupied: ArrayLike,
    truth_grid: GridSpec,
    truth_observed: ArrayLike | None = None,
    tolerance_cells: int = 1,
    occupied_threshold: float = 0.0,
) -> dict[str, float]:
    """Precision, recall and F1 of occupied cells against a true occupancy grid, with a tolerance.

    A cell is estimated occupied when ``logodds > occupied_threshold``. **Precision**: the fraction of
    estimated occupied cells within ``tolerance_cells`` (Chebyshev distance, i.e. the 3 × 3
    neighbourhood for 1) of a true occupied cell. **Recall**: the fraction of true occupied cells — only
    those in ``truth_observed`` when given, i.e. walls that were actually seen — within the tolerance
    of an estimated occupied cell. The grids may differ in extent and origin; cells are matched by the
    world position of their centres, so the resolutions must agree.

    Parameters
    ----------
    logodds : (R, C) array_like of float
        Estimated log-odds map on ``grid``.
    grid : GridSpec
    truth_occupied : (R', C') array_like of bool
        True occupied cells on ``truth_grid``.
    truth_grid : GridSpec
    truth_observed : (R', C') array_like of bool, optional
        True cells that the sensor saw; restricts recall to them.
    tolerance_cells : int
        Non-negative; 0 asks for exact cells.
    occupied_threshold : float
        Log-odds above which an estimated cell counts as occupied.

    Returns
    -------
    dict
        ``precision``, ``recall``, ``f1`` (0 when nothing is estimated occupied), and the counts
        ``estimated_cells``, ``true_cells``.

    Raises
    ------
    ValueError
        Shapes that disagree with their grids, different resolutions, or no true occupied cell to recall.

    Examples
    --------
    >>> g = GridSpec(1.0, 0.0, 0.0, 3, 3)
    >>> wall = np.zeros((3, 3), bool); wall[1, :] = True
    >>> est = np.where(np.eye(3, dtype=bool)[::-1] | wall, 1.0, -1.0)  # the wall plus two stray corners
    >>> {k: round(v, 3) for k, v in map_scores(est, g, wall, g, tolerance_cells=0).items()}
    {'precision': 0.6, 'recall': 1.0, 'f1': 0.75, 'estimated_cells': 5, 'true_cells': 3}
    """
    lo = np.asarray(logodds)
    occ_true = np.asarray(truth_occupied, dtype=bool)
    if lo.shape != grid.shape:
        raise ValueError(f"logodds has shape {lo.shape}, but its grid is {grid.shape}")
    if occ_true.shape != truth_grid.shape:
        raise ValueError(f"truth_occupied has shape {occ_true.shape}, but its grid is {truth_grid.shape}")
    if not math.isclose(grid.resolution_m, truth_grid.resolution_m, rel_tol=1e-9):
        raise ValueError(
            f"map_scores needs grids of one resolution, got {grid.resolution_m} m (estimate) "
            f"and {truth_grid.resolution_m} m (truth)"
        )
    if tolerance_cells < 0:
        raise ValueError(f"tolerance_cells must be >= 0, got {tolerance_cells}")
    to_recall = occ_true
    if truth_observed is not None:
        seen = np.asarray(truth_observed, dtype=bool)
        if seen.shape != truth_grid.shape:
            raise ValueError(f"truth_observed has shape {seen.shape}, but its grid is {truth_grid.shape}")
        to_recall = occ_true & seen
    occ_est = lo > occupied_threshold
    n_true = int(to_recall.sum())
    if n_true == 0:
        raise ValueError("the true map has no occupied cell to recall")

    k = 2 * tolerance_cells + 1
    structure = np.ones((k, k), dtype=bool)

    def near(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
        return mask if tolerance_cells == 0 else ndimage.binary_dilation(mask, structure=structure)

    est_cells = np.argwhere(occ_est)
    n_est = len(est_cells)
    if n_est:
        hit = _lookup(near(occ_true), truth_grid, grid.cell_to_world(est_cells))
        precision = float(hit.mean())
    else:
        precision = 0.0
    true_cells = np.argwhere(to_recall)
    recall = float(_lookup(near(occ_est), grid, truth_grid.cell_to_world(true_cells)).mean())
    f1 = 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)
    return {"precision": precision, "recall": recall, "f1": f1, "estimated_cells": n_est, "true_cells": n_true}


# --- the baseline -------------------------------------------------------------------------------


def dead_reckoning(log: ScanLog) -> F64:
    """The odometry path expressed in its start frame, so that it starts at ``[0, 0, 0]``.

    ``(K, 3)`` poses ``odom_pose[0]⁻¹ ⊕ odom_pose[k]`` (yaw wrapped): the baseline that the filter must
    beat, in the same frame as its estimate.
    """
    return dead_reckoning_from_odometry(log.odom_pose)


def dead_reckoning_from_odometry(odom_pose: ArrayLike) -> F64:
    """:func:`dead_reckoning` for a bare ``(K, 3)`` odometry array.

    >>> dead_reckoning_from_odometry([[1.0, 1.0, np.pi / 2], [1.0, 2.0, np.pi / 2]]).round(6).tolist()
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
    """
    p = _poses(odom_pose, "odom_pose")
    out = se2_relative(p[:1], p)
    out[0] = 0.0  # exactly, not -0.0 from rounding
    return out


# --- the benchmark's relations ------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Relations:
    """Benchmark relations: the true motion ``delta`` from the pose at ``t1_s`` to the pose at ``t2_s``.

    Attributes
    ----------
    t1_s, t2_s : (M,) ndarray of float64
        Scan time stamps, seconds.
    delta : (M, 3) ndarray of float64
        ``[x_m, y_m, yaw_rad]`` of the pose at ``t2_s`` in the frame of the pose at ``t1_s``.
    source : str
        Where they were read from (for messages).
    """

    t1_s: F64
    t2_s: F64
    delta: F64
    source: str = "relations"

    def __len__(self) -> int:
        return len(self.t1_s)


def read_relations(path: str | Path) -> Relations:
    """Read a relations file: lines ``t1 t2 x y z roll pitch yaw`` (metres, radians).

    Blank lines and lines starting with ``#`` are skipped; ``z``, ``roll`` and ``pitch`` are ignored
    (the benchmark is planar). A missing file or a malformed line raises
    :class:`~pfslam.errors.InputError` (a ``ValueError``) naming the file and line.
    """
    path = Path(path)
    rows: list[list[float]] = []
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read a relations file: {e}") from None
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = s.split()
        if len(parts) != 8:
            raise InputError(f"{path}:{n}: expected 8 numbers 't1 t2 x y z roll pitch yaw', got {len(parts)}: {s!r}")
        try:
            v = [float(x) for x in parts]
        except ValueError:
            raise InputError(f"{path}:{n}: not a number in {s!r}") from None
        if not all(math.isfinite(x) for x in v):
            raise InputError(f"{path}:{n}: non-finite value in {s!r}")
        rows.append(v)
    if not rows:
        raise InputError(f"{path}: no relations in the file")
    a = np.array(rows)
    return Relations(t1_s=a[:, 0], t2_s=a[:, 1], delta=a[:, [2, 3, 7]], source=str(path))


@dataclass(frozen=True, eq=False)
class RelationErrors:
    """Per-relation errors of an estimate, and the relations that could not be scored.

    Attributes
    ----------
    trans_m : (U,) ndarray of float64
        Translational error ``|t(ε)|`` of each used relation, metres.
    rot_deg : (U,) ndarray of float64
        Rotational error ``|yaw(ε)|``, degrees.
    used : int
        Relations whose two stamps were both found among the scan stamps.
    missing : int
        Relations with at least one stamp not found (not scored).
    missing_stamps_s : (n,) ndarray of float64
        The stamps that were not found (sorted, unique).
    ambiguous : int
        Used relations where a second scan stamp lay within the tolerance (the nearest was taken).
    """

    trans_m: F64
    rot_deg: F64
    used: int
    missing: int
    missing_stamps_s: F64 = field(default_factory=lambda: np.zeros(0))
    ambiguous: int = 0

    def summary(self, prefix: str = "relations_") -> dict[str, float | int]:
        """Mean ± std of |error| (the benchmark's "absolute" errors), mean of squares, counts.

        Keys (after ``prefix``): ``trans_mean_m``, ``trans_std_m``, ``rot_mean_deg``, ``rot_std_deg``,
        ``trans_sq_mean_m2``, ``trans_sq_std_m2``, ``rot_sq_mean_deg2``, ``rot_sq_std_deg2``, ``used``,
        ``missing``, ``ambiguous``. Standard deviations are population ones (``ddof=0``); NaN when nothing was used.
        """
        def stats(x: F64) -> tuple[float, float]:
            if len(x) == 0:
                return float("nan"), float("nan")
            return float(np.mean(x)), float(np.std(x))

        tm, ts = stats(self.trans_m)
        rm, rs = stats(self.rot_deg)
        tqm, tqs = stats(self.trans_m**2)
        rqm, rqs = stats(self.rot_deg**2)
        return {
            prefix + "trans_mean_m": tm,
            prefix + "trans_std_m": ts,
            prefix + "rot_mean_deg": rm,
            prefix + "rot_std_deg": rs,
            prefix + "trans_sq_mean_m2": tqm,
            prefix + "trans_sq_std_m2": tqs,
            prefix + "rot_sq_mean_deg2": rqm,
            prefix + "rot_sq_std_deg2": rqs,
            prefix + "used": self.used,
            prefix + "missing": self.missing,
            prefix + "ambiguous": self.ambiguous,
        }


def _match_stamps(stamps_s: F64, query_s: F64, tol_s: float) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Index of the nearest scan stamp within ``tol_s`` of each query stamp (or -1), and whether
    another scan stamp was within ``tol_s`` too."""
    i = np.searchsorted(stamps_s, query_s)
    # The nearest stamp is i - 1 or i; i + 1 can only be a second one within the tolerance.
    cand = np.clip(i[:, None] + np.array([-1, 0, 1]), 0, len(stamps_s) - 1)
    dist = np.abs(stamps_s[cand] - query_s[:, None])
    dist[:, 1][cand[:, 1] == cand[:, 0]] = np.inf  # a clipped duplicate is not a second stamp
    dist[:, 2][cand[:, 2] == cand[:, 1]] = np.inf
    k = np.argmin(dist, axis=1)
    best = cand[np.arange(len(cand)), k]
    ok = dist[np.arange(len(cand)), k] <= tol_s
    both = np.sum(dist <= tol_s, axis=1) >= 2
    return np.where(ok, best, -1).astype(np.int64), both


def relation_errors(
    stamps_s: ArrayLike,
    poses: ArrayLike,
    relations: Relations,
    stamp_tol_s: float = 1e-4,
    mount: ArrayLike | None = None,
) -> RelationErrors:
    """Score estimated poses with the benchmark relations (Kümmerle et al. 2009).

    For each relation ``(t1, t2, δ)`` the estimated poses at exactly those scan stamps (within
    ``stamp_tol_s``) give the estimated motion ``δ_est = p1⁻¹ ⊕ p2``; the error is
    ``ε = δ⁻¹ ⊕ δ_est``, translational ``|t(ε)| = |t(δ_est) − t(δ)|`` (m) and rotational
    ``|wrap(yaw_est − yaw)|`` (deg). Relations whose stamps are not found are counted in ``missing``,
    never silently dropped.

    **The relations are motions of the laser**, not of the robot's base: they were found by matching
    the laser's scans by hand, between the laser poses of the CARMEN logs. Where the laser sits off the
    base (FR079: 0.04 m ahead), a turn on the spot moves the laser by ``2 · 0.04 · sin(Δθ / 2)`` and
    the base not at all, so base poses scored against them carry an error that grows with the turn:
    ``mount`` composes every pose with the laser's mount first, ``p ⊕ mount``. Measured on FR079 (one
    particle of the ``rbpf`` profile, seed 0), the mean error of the base poses composed with
    ``[x, 0, 0]``: 0.0556 m at x = 0, 0.0450 at 0.02, 0.0372 at 0.04 (the bag's mount), 0.0354 at 0.05,
    0.0365 at 0.07; its relations that turn by more than 1.5 rad scored 0.113 m as base poses, those
    that turn under 0.1 rad 0.028. Intel's and MIT CSAIL's bags give no mount, and they are scored
    with none; the same sweep puts their minimum at x = −0.03 m (Intel: 0.0258 against 0.0293 at 0)
    and −0.015 m (MIT CSAIL: 0.0324 against 0.0331), and FR079's at 0.055 rather than the mount's
    0.04: a residual of 1.5–3 cm that no log states, left alone (a value fitted on the scored logs
    would be tuning).

    Parameters
    ----------
    stamps_s : (K,) array_like of float
        Stamps of the estimated poses, seconds, strictly increasing.
    poses : (K, 3) array_like of float
        Estimated poses, any fixed frame (relations are frame-free): the laser's, or the base's with
        ``mount``.
    relations : Relations
    stamp_tol_s : float
        Largest stamp difference that counts as "the same scan". The default 0.1 ms is needed: the
        MIT CSAIL relations are written with 10 µs resolution (``1134864646.32420`` for the scan at
        ``1134864646.324203``), so 1052 of their 1172 relations match no scan within 1 µs. The
        nearest scan stamp is taken; relations where a second scan stamp also lies within the
        tolerance are counted in ``ambiguous`` (Intel has scans 6 µs apart).
    mount : (3,) array_like of float, optional
        The laser's pose in the frame of ``poses``, ``[x_m, y_m, yaw_rad]``
        (:meth:`pfslam.logs.ScanLog.laser_mount`); ``None``: ``poses`` are the laser's already.

    Returns
    -------
    RelationErrors

    Examples
    --------
    >>> rel = Relations(np.array([0.0]), np.array([1.0]), np.array([[1.0, 0.0, 0.0]]))
    >>> err = relation_errors([0.0, 1.0], [[0.0, 0.0, 0.0], [1.0, 0.2, np.radians(3.0)]], rel)
    >>> round(float(err.trans_m[0]), 6), round(float(err.rot_deg[0]), 6), err.used, err.missing
    (0.2, 3.0, 1, 0)

    A base that turns half a circle on the spot, its laser 0.04 m ahead: the laser moved 0.08 m.

    >>> rel = Relations(np.array([0.0]), np.array([1.0]), np.array([[-0.08, 0.0, np.pi]]))
    >>> base = [[0.0, 0.0, 0.0], [0.0, 0.0, np.pi]]
    >>> round(float(relation_errors([0.0, 1.0], base, rel).trans_m[0]), 6)
    0.08
    >>> round(float(relation_errors([0.0, 1.0], base, rel, mount=[0.04, 0.0, 0.0]).trans_m[0]), 6)
    0.0
    """
    st = np.asarray(stamps_s, dtype=np.float64)
    p = _poses(poses, "poses")
    if mount is not None:
        m = np.asarray(mount, dtype=np.float64)
        if m.shape != (3,) or not np.all(np.isfinite(m)):
            raise ValueError(f"mount must be a finite [x_m, y_m, yaw_rad], got {m!r}")
        p = se2_compose(p, m)
    if st.shape != (len(p),):
        raise ValueError(f"stamps_s has shape {st.shape}, expected ({len(p)},) to match poses")
    if len(st) > 1 and not np.all(np.diff(st) > 0):
        raise ValueError("stamps_s must increase strictly")
    if len(st) == 0:
        raise ValueError("no estimated poses")
    i1, amb1 = _match_stamps(st, relations.t1_s, stamp_tol_s)
    i2, amb2 = _match_stamps(st, relations.t2_s, stamp_tol_s)
    ok = (i1 >= 0) & (i2 >= 0)
    missing_stamps = np.unique(np.concatenate([relations.t1_s[i1 < 0], relations.t2_s[i2 < 0]]))
    est = se2_relative(p[i1[ok]], p[i2[ok]])
    eps = se2_relative(relations.delta[ok], est)
    return RelationErrors(
        trans_m=np.hypot(eps[:, 0], eps[:, 1]),
        rot_deg=np.degrees(np.abs(wrap_angle(eps[:, 2]))),
        used=int(ok.sum()),
        missing=int((~ok).sum()),
        missing_stamps_s=missing_stamps,
        ambiguous=int(np.sum(ok & (amb1 | amb2))),
    )
