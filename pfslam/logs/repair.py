"""Repairs that real recordings need, as pure functions over arrays, each returning what it counted.

Every reader calls them, so a ``.bag``, a ROS 2 bag and a ``.clf`` of the same recording are repaired
alike. Each function returns the repaired arrays and a ``dict`` of counts (zero when nothing was
wrong); :func:`note` adds the counts to a log's ``info["repairs"]`` and, for each non-zero count, one
sentence to ``info["warnings"]``, which the command line prints once.

* :func:`repair_odometry` — odometry out of stamp order (sorted), repeated stamps (the later messages
  dropped), jumps (a step faster than ``max_speed_m_s`` over more than ``jump_m``: the poses after it
  are moved rigidly so that the step becomes zero motion);
* :func:`repair_scan_stamps` — scans whose stamp does not exceed every earlier one (dropped) and stamp
  gaps (counted: the filter predicts across them);
* :func:`repair_ranges` — NaN, ±inf, negative and zero ranges, a missing, zero or infinite
  ``range_max`` (inferred from the readings), "no return" written as the maximum range (counted);
* :func:`check_ranges_units`, :func:`check_beam_angles` — errors for ranges that look like
  millimetres, angles that look like degrees and a zero angle step.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..geometry import se2_compose, se2_inverse

F64 = NDArray[np.float64]

#: Odometry steps faster than this (m/s) and longer than :data:`ODOM_JUMP_M` are jumps. Intel's
#: odometry has 7 steps of 0.5-0.9 m within a few ms; they are left alone (2 m), since removing them
#: moves the data's published odometry check (7.38 m) to 7.43 m.
ODOM_MAX_SPEED_M_S = 5.0
ODOM_JUMP_M = 2.0
#: A scan period longer than this many times the median period (and over 1 s) is a stamp gap.
GAP_FACTOR = 10.0
#: Median range (m) above which the ranges are taken for millimetres.
MILLIMETRE_MEDIAN_M = 200.0

#: One sentence per repair count (``{n}`` is the count, ``{s}`` a plural "s", ``{what}`` the file and topic).
MESSAGES: dict[str, str] = {
    "odom_reordered": "{what}: {n} odometry message{s} out of stamp order, sorted",
    "odom_repeated_stamps": "{what}: {n} odometry message{s} with the stamp of an earlier one, dropped",
    "odom_jumps": "{what}: {n} odometry jump{s} removed (the poses after each moved to continue without it)",
    "odom_clamped_scans": "{what}: {n} scan{s} outside the odometry's time span, given its first/last pose",
    "scans_stamp_back": "{what}: {n} scan{s} whose stamp does not follow the one before, dropped",
    "scan_stamp_gaps": "{what}: {n} gap{s} in the scan stamps (the longest {longest_gap_s:.3g} s)",
    "ranges_nan": "{what}: {n} NaN range{s}, invalid",
    "ranges_inf": "{what}: {n} infinite range{s} (+inf read as no return, -inf as invalid)",
    "ranges_negative": "{what}: {n} negative range{s}, invalid",
    "ranges_zero": "{what}: {n} zero range{s}, invalid",
    "range_max_inferred": "{what}: range_max {stored} is unusable; {inferred:.6g} m inferred from the readings",
    "scans_cut": "{what}: the file is cut; read up to {stopped_at}",
}


def note(info: dict[str, Any], counts: dict[str, Any], what: str) -> None:
    """Add ``counts`` to ``info["repairs"]`` and a warning for each non-zero count (once each).

    Keys of ``counts`` not in :data:`MESSAGES` (details such as ``longest_gap_s``) are kept beside them
    in ``info["repairs"]`` and fill in the sentences.

    >>> info = {}
    >>> note(info, {"ranges_nan": 3, "ranges_zero": 0}, "x.bag /scan")
    >>> info["repairs"], info["warnings"]
    ({'ranges_nan': 3, 'ranges_zero': 0}, ['x.bag /scan: 3 NaN ranges, invalid'])
    """
    repairs = info.setdefault("repairs", {})
    warnings = info.setdefault("warnings", [])
    repairs.update(counts)
    for key, n in counts.items():
        if key in MESSAGES and n:
            details = {k: v for k, v in counts.items() if k not in ("n", "s", "what")}
            text = MESSAGES[key].format(n=n, s="" if n == 1 else "s", what=what, **details)
            if text not in warnings:
                warnings.append(text)


def repair_odometry(
    stamps_s: ArrayLike,
    poses: ArrayLike,
    max_speed_m_s: float = ODOM_MAX_SPEED_M_S,
    jump_m: float = ODOM_JUMP_M,
) -> tuple[F64, F64, dict[str, int]]:
    """Odometry sorted by stamp, without repeated stamps and without jumps.

    Parameters
    ----------
    stamps_s : (M,) array_like of float
        Odometry stamps, seconds, in the order recorded.
    poses : (M, 3) array_like of float
        ``[x_m, y_m, yaw_rad]`` in the odometry frame.
    max_speed_m_s, jump_m : float
        A step between two messages longer than ``jump_m`` and faster than ``max_speed_m_s`` is a jump.

    Returns
    -------
    stamps_s : (M',) ndarray of float64
        Strictly increasing.
    poses : (M', 3) ndarray of float64
        The poses after a jump are moved rigidly (rotation and translation, in the odometry frame) so
        that the jump becomes a step of zero motion; their relative motion is unchanged.
    counts : dict
        ``odom_reordered`` (messages not at their sorted place), ``odom_repeated_stamps`` (dropped:
        the first message of each stamp is kept), ``odom_jumps``.

    Examples
    --------
    >>> t, p, c = repair_odometry([0.0, 2.0, 1.0, 1.0, 3.0],
    ...                           [[0, 0, 0], [2, 0, 0], [1, 0, 0], [1, 0, 0], [103, 0, 0]])
    >>> t.tolist(), p[:, 0].tolist(), c
    ([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 2.0, 2.0], {'odom_reordered': 3, 'odom_repeated_stamps': 1, 'odom_jumps': 1})
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    p = np.asarray(poses, dtype=np.float64)
    order = np.argsort(t, kind="stable")
    reordered = int(np.sum(order != np.arange(len(order))))
    t, p = t[order], p[order]
    keep = np.ones(len(t), dtype=bool)
    keep[1:] = np.diff(t) > 0
    repeated = int(np.sum(~keep))
    t, p = t[keep], p[keep].copy()
    jumps = 0
    if len(t) > 1:
        step = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
        bad = np.flatnonzero((step > jump_m) & (step > max_speed_m_s * np.diff(t)))
        for i in bad + 1:  # move the poses from i on so that p[i] lands on p[i - 1]
            correction = se2_compose(p[i - 1], se2_inverse(p[i]))
            yaw = p[i:, 2] + (p[i - 1, 2] - p[i, 2])
            p[i:] = se2_compose(correction, p[i:])
            p[i:, 2] = yaw  # keep the yaw continuous (compose wraps it)
            jumps += 1
    return t, p, {"odom_reordered": reordered, "odom_repeated_stamps": repeated, "odom_jumps": jumps}


def repair_scan_stamps(stamps_s: ArrayLike) -> tuple[NDArray[np.bool_], dict[str, Any]]:
    """Which scans to keep so that the stamps increase strictly, and the stamp gaps.

    Parameters
    ----------
    stamps_s : (K,) array_like of float

    Returns
    -------
    keep : (K,) ndarray of bool
        ``False`` for a scan whose stamp is not after every earlier kept stamp (a stamp that goes back
        or repeats).
    counts : dict
        ``scans_stamp_back`` (dropped), ``scan_stamp_gaps`` (periods over 1 s and over
        :data:`GAP_FACTOR` times the median period), ``longest_gap_s``.

    Examples
    --------
    >>> keep, c = repair_scan_stamps([0.0, 0.1, 0.05, 0.2, 0.2, 9.0])
    >>> keep.tolist(), c["scans_stamp_back"], c["scan_stamp_gaps"]
    ([True, True, False, True, False, True], 2, 1)
    """
    t = np.asarray(stamps_s, dtype=np.float64)
    keep = np.ones(len(t), dtype=bool)
    if len(t) > 1:
        prior_max = np.maximum.accumulate(t)
        keep[1:] = t[1:] > prior_max[:-1]
    kept = t[keep]
    gaps, longest = 0, 0.0
    if len(kept) > 2:
        dt = np.diff(kept)
        limit = max(1.0, GAP_FACTOR * float(np.median(dt)))
        gaps = int(np.sum(dt > limit))
        longest = float(dt.max())
    return keep, {"scans_stamp_back": int(np.sum(~keep)), "scan_stamp_gaps": gaps, "longest_gap_s": longest}


def infer_range_max(ranges_m: ArrayLike) -> float:
    """A ``range_max`` from the readings, for a log that stores none (or zero, or infinity).

    If the largest finite reading repeats (at least 0.1 % of the positive readings, and 10 times), it
    is the sensor's "no return" code and becomes ``range_max`` (readings at or above it are no return);
    otherwise every reading is kept as a hit: the next float above the largest.

    >>> round(infer_range_max(np.r_[np.full(50, 81.91), np.linspace(0.5, 30.0, 1000)]), 4)
    81.91
    >>> infer_range_max([1.0, 2.0, 4.0]) > 4.0
    True
    """
    r = np.asarray(ranges_m, dtype=np.float64).ravel()
    r = r[np.isfinite(r) & (r > 0)]
    if len(r) == 0:
        return math.inf
    top = float(r.max())
    at_top = int(np.sum(r >= np.float32(top)))
    if at_top >= 10 and at_top >= 1e-3 * len(r):
        return top
    return float(np.nextafter(np.float32(top), np.float32(np.inf)))


def repair_ranges(
    ranges_m: ArrayLike, range_min_m: float, range_max_m: float
) -> tuple[NDArray[np.float32], float, dict[str, Any]]:
    """Ranges with every invalid reading made ``NaN`` and "no return" made ``>= range_max``.

    Parameters
    ----------
    ranges_m : (K, B) array_like of float
        Ranges in metres as stored (NaN padding of shorter scans is counted as NaN).
    range_min_m, range_max_m : float
        The limits the log stores; ``range_max_m`` may be 0, NaN, infinite or not above
        ``range_min_m`` (then it is inferred, :func:`infer_range_max`).

    Returns
    -------
    ranges_m : (K, B) ndarray of float32
        ``+inf`` → ``range_max`` (no return, REP 117); ``-inf``, negative and zero → ``NaN``.
    range_max_m : float
    counts : dict
        ``ranges_nan``, ``ranges_inf``, ``ranges_negative``, ``ranges_zero``, ``range_max_inferred``
        (0 or 1, with ``stored`` and ``inferred`` when 1), ``ranges_no_return`` (readings at or above
        ``range_max``: "no return" written as the maximum range; counted, not a defect).

    Examples
    --------
    >>> r, rmax, c = repair_ranges([[1.0, np.nan, np.inf, -1.0, 0.0, 80.0]], 0.1, 80.0)
    >>> r.tolist()[0][:1], rmax, c["ranges_nan"], c["ranges_inf"], c["ranges_negative"], c["ranges_zero"]
    ([1.0], 80.0, 1, 1, 1, 1)
    >>> c["ranges_no_return"]
    2
    """
    r = np.array(ranges_m, dtype=np.float32)
    nan = np.isnan(r)
    pos_inf, neg_inf = np.isposinf(r), np.isneginf(r)
    finite = ~(nan | pos_inf | neg_inf)
    negative = finite & (r < 0)
    zero = finite & (r == 0)
    counts: dict[str, Any] = {
        "ranges_nan": int(nan.sum()),
        "ranges_inf": int(pos_inf.sum() + neg_inf.sum()),
        "ranges_negative": int(negative.sum()),
        "ranges_zero": int(zero.sum()),
        "range_max_inferred": 0,
    }
    r[neg_inf | negative | zero] = np.nan
    rmax = float(range_max_m)
    if not (math.isfinite(rmax) and rmax > max(range_min_m, 0.0)):
        inferred = infer_range_max(r)
        if not math.isfinite(inferred):
            inferred = max(float(range_min_m), 0.0) + 1.0  # no reading at all: any limit will do
        counts.update(range_max_inferred=1, stored=repr(float(range_max_m)), inferred=inferred)
        rmax = inferred
    r[pos_inf] = np.float32(rmax)
    counts["ranges_no_return"] = int(np.sum(r >= np.float32(rmax)))
    return r, rmax, counts


def check_ranges_units(ranges_m: NDArray[np.floating], what: str) -> None:
    """Raise :class:`InputError` when the ranges look like millimetres (median over 200 m).

    >>> check_ranges_units(np.full((2, 3), 2500.0), "x.clf")
    Traceback (most recent call last):
    ...
    pfslam.errors.InputError: x.clf: the ranges look like millimetres (median 2500); pfslam reads metres
    """
    r = np.asarray(ranges_m, dtype=np.float64)
    r = r[np.isfinite(r) & (r > 0)]
    if len(r) == 0:
        raise InputError(f"{what}: no range is a positive number (all NaN, infinite, negative or zero); nothing to map")
    med = float(np.median(r))
    if med > MILLIMETRE_MEDIAN_M:
        raise InputError(f"{what}: the ranges look like millimetres (median {med:.0f}); pfslam reads metres")


def check_beam_angles(angle_min_rad: float, angle_increment_rad: float, n_beams: int, what: str) -> None:
    """Raise :class:`InputError` for a zero or non-finite angle step, or a scan wider than a turn.

    A scan of ``n_beams`` beams spanning more than 2π at ``angle_increment_rad`` was written in
    degrees.

    >>> check_beam_angles(-90.0, 1.0, 181, "x.bag /scan")
    Traceback (most recent call last):
    ...
    pfslam.errors.InputError: x.bag /scan: the beam angles span 180 rad (angle_min -90, angle_increment 1): they look like degrees; pfslam reads radians
    """
    if not (math.isfinite(angle_min_rad) and math.isfinite(angle_increment_rad)):
        raise InputError(f"{what}: angle_min {angle_min_rad!r} or angle_increment {angle_increment_rad!r} is not finite")
    if n_beams > 1 and angle_increment_rad == 0:
        raise InputError(f"{what}: angle_increment is 0: every beam has the same angle")
    span = abs(angle_increment_rad) * (n_beams - 1)
    if span > 2 * math.pi + 1e-6 or abs(angle_min_rad) > 2 * math.pi + 1e-6:
        raise InputError(
            f"{what}: the beam angles span {span:.3g} rad (angle_min {angle_min_rad:.6g}, angle_increment "
            f"{angle_increment_rad:.6g}): they look like degrees; pfslam reads radians"
        )


def stack_beams(
    scan_ranges: Sequence[ArrayLike], angle_min_rad: ArrayLike, angle_increment_rad: ArrayLike
) -> tuple[NDArray[np.float32], F64, dict[str, Any]]:
    """Scans of possibly different geometry as one ``(K, B)`` array, with one or per-scan beam angles.

    Parameters
    ----------
    scan_ranges : list of (B_k,) array_like of float
        The ranges of each scan, metres.
    angle_min_rad, angle_increment_rad : (K,) array_like of float
        Each scan's first beam angle and angle step, radians.

    Returns
    -------
    ranges_m : (K, B) ndarray of float32
        ``B = max B_k``; a shorter scan is padded with ``NaN``.
    angles_rad : (B,) or (K, B) ndarray of float64
        ``(B,)`` when every scan has the same geometry, else one row per scan, ``NaN``-padded.
    geometries : dict
        ``count`` (distinct ``(angle_min, angle_increment, beams)``), ``kinds`` (each with its number of
        ``scans``, in order of first appearance), ``padding`` (padded cells).

    Examples
    --------
    >>> r, a, g = stack_beams([[1.0, 2.0, 3.0], [4.0, 5.0]], [0.0, 0.25], [0.5, 0.5])
    >>> a.tolist(), g["count"], g["padding"], bool(np.isnan(r[1, 2]))
    ([[0.0, 0.5, 1.0], [0.25, 0.75, nan]], 2, 1, True)
    """
    a0 = np.asarray(angle_min_rad, dtype=np.float64)
    inc = np.asarray(angle_increment_rad, dtype=np.float64)
    widths = np.array([len(np.asarray(r)) for r in scan_ranges])
    keys = np.column_stack([a0, inc, widths])
    uniq, first, counts = np.unique(keys, axis=0, return_index=True, return_counts=True)
    order = np.argsort(first)
    b = int(widths.max())
    info: dict[str, Any] = {
        "count": int(len(uniq)),
        "kinds": [{"angle_min_rad": float(u[0]), "angle_increment_rad": float(u[1]), "beams": int(u[2]), "scans": int(c)}
                  for u, c in zip(uniq[order], counts[order])],
        "padding": int(np.sum(b - widths)),
    }  # fmt: skip
    steps = np.arange(b, dtype=np.float64)
    if len(uniq) == 1:
        return np.array(np.stack([np.asarray(r) for r in scan_ranges]), dtype=np.float32), a0[0] + inc[0] * steps, info
    ranges = np.full((len(scan_ranges), b), np.nan, dtype=np.float32)
    angles = np.full((len(scan_ranges), b), np.nan, dtype=np.float64)
    for i, r in enumerate(scan_ranges):
        n = int(widths[i])
        ranges[i, :n] = r
        angles[i, :n] = a0[i] + inc[i] * steps[:n]
    return ranges, angles, info


def note_odometry_span(info: dict[str, Any], stamps_s: F64, odom_stamps_s: F64, what: str) -> None:
    """Record ``info["odom_coverage"]`` and warn when the odometry covers under 90 % of the scans' span.

    Outside the odometry's span the pose is held (clamped), so the path is wrong there.
    """
    span = float(stamps_s[-1] - stamps_s[0])
    if span <= 0:
        return
    covered = max(0.0, float(min(stamps_s[-1], odom_stamps_s[-1]) - max(stamps_s[0], odom_stamps_s[0]))) / span
    info["odom_coverage"] = covered
    if covered < 0.9:
        info.setdefault("warnings", []).append(
            f"{what}: the odometry covers only {100 * covered:.0f} % of the scans' time span; outside it the pose is held"
        )
