"""Head-joint recordings: repairing their time stamps, and the joint angles at a given time.

Pure functions over arrays. ``head_angles_rad`` is ``(2, N)`` as in the course's ``train_jointK.mat``
(row 0 neck yaw about the body z axis, row 1 head pitch about the head y axis, radians); lookups return
``(Q, 2)`` rows ``[neck_yaw_rad, head_pitch_rad]`` as in :attr:`pfslam.logs.log.ScanLog.joints_rad`.

What the real recordings need (measured on ``train_joint0.mat`` … ``train_joint4.mat``): in files 2, 3
and 4, short runs of 1–5 samples (and one run of 40 and one of 65) carry stamps 5, 10, 15 or 20 s too
early and come straight back, and each file ends with a run of 74 / 386 / 427 samples that goes back
5 s and never returns. Every one of these samples is an exact copy — stamp *and* both angles — of the
sample recorded 5·m s (595·m samples) earlier; that is why the course README counts them as
87 / 400 / 546 duplicated stamps. Files 0, 3 and 4 also have genuine forward gaps (0.11 s; 0.05 s;
0.55 s and 0.35 s).

The repair (:func:`repair_joint_stamps`) keeps the *time line*: the longest strictly increasing
subsequence of the stamps, preferring the earliest sample among equal stamps. A run that jumps and
comes back, however long, and a replayed tail both fall off it, while a forward gap that does not
come back stays (it is reported). Samples off the time line are **dropped**, not re-stamped: they
repeat earlier samples exactly, so dropping loses nothing, whereas re-stamping would invent times for
copied angles. Duplicated stamps keep the first sample on the time line (no averaging: on the real
files every repeat has the same angles as the kept sample; a repeat with different angles is counted
in ``duplicates_conflicting``). A repair that would drop more than ``max_drop_fraction`` of the samples
is refused with an error: that is not a glitch but a broken recording.
"""

from __future__ import annotations

import bisect
import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class JointRepairReport:
    """What :func:`repair_joint_stamps` did to a joint recording.

    Attributes
    ----------
    n_in, n_out : int
        Samples before and after the repair.
    duplicates_dropped : int
        Samples dropped because their stamp repeats the stamp of a kept sample (the first is kept).
    duplicates_conflicting : int
        Of those, how many had angles different from the kept sample's (information lost; 0 on the
        real files).
    glitches_dropped : int
        Other samples off the time line (a stamp that jumps and comes back to a value not seen).
    runs : tuple of (int, int, float)
        Each run of consecutive dropped samples: ``(first index in the input, length, jump_s)``, where
        ``jump_s`` is its first stamp minus the last kept stamp before it (``nan`` at the very start).
    gaps : tuple of (float, float)
        Forward steps of the repaired time line longer than ``gap_factor`` median steps:
        ``(stamp before the gap_s, step_s)``. Kept, not filled.
    median_step_s : float
        Median sampling step of the repaired recording.
    """

    n_in: int
    n_out: int
    duplicates_dropped: int = 0
    duplicates_conflicting: int = 0
    glitches_dropped: int = 0
    runs: tuple[tuple[int, int, float], ...] = ()
    gaps: tuple[tuple[float, float], ...] = ()
    median_step_s: float = float("nan")

    @property
    def dropped(self) -> int:
        """Samples removed in total."""
        return self.n_in - self.n_out

    @property
    def repaired(self) -> bool:
        """Whether anything was changed (gaps alone change nothing)."""
        return self.n_out != self.n_in

    def summary(self) -> str:
        """One line, as in the warning."""
        parts = [f"kept {self.n_out} of {self.n_in} samples"]
        if self.repaired:
            jumps = [j for _, _, j in self.runs if np.isfinite(j)]
            jump_txt = f", stamp jumps {min(jumps):+.2f} … {max(jumps):+.2f} s" if jumps else ""
            parts.append(
                f"dropped {self.duplicates_dropped} duplicated stamps "
                f"({self.duplicates_conflicting} with different angles) and {self.glitches_dropped} "
                f"other out-of-order stamps in {len(self.runs)} runs{jump_txt}"
            )
        if self.gaps:
            worst = max(dt for _, dt in self.gaps)
            parts.append(f"{len(self.gaps)} gaps kept (longest {worst:.3f} s)")
        return "; ".join(parts)


@dataclass(frozen=True, eq=False)
class JointRecording:
    """A head-joint recording with strictly increasing stamps (after repair).

    Attributes
    ----------
    ts_s : (N,) ndarray of float64
        Time stamps, seconds.
    head_angles_rad : (2, N) ndarray of float64
        Row 0 neck yaw, row 1 head pitch, radians (the file's layout).
    """

    ts_s: F64
    head_angles_rad: F64

    def __len__(self) -> int:
        return len(self.ts_s)

    @property
    def neck_yaw_rad(self) -> F64:
        """``(N,)`` neck yaw, radians."""
        return self.head_angles_rad[0]

    @property
    def head_pitch_rad(self) -> F64:
        """``(N,)`` head pitch, radians (positive looks down)."""
        return self.head_angles_rad[1]

    def at(self, query_s: ArrayLike, method: str = "interpolate", tolerance_s: float = 0.1) -> F64:
        """``(Q, 2)`` angles at the query times; see :func:`joints_at`."""
        return joints_at(self.ts_s, self.head_angles_rad, query_s, method=method, tolerance_s=tolerance_s)


def _check_recording(ts_s: ArrayLike, head_angles_rad: ArrayLike, what: str) -> tuple[F64, F64]:
    ts = np.asarray(ts_s, dtype=np.float64)
    if ts.ndim == 2 and ts.shape[0] == 1:
        ts = ts[0]
    ang = np.asarray(head_angles_rad, dtype=np.float64)
    if ts.ndim != 1 or ts.size == 0:
        raise ValueError(f"{what}: ts must be (N,) or 1 × N with N >= 1, got shape {np.shape(ts_s)}")
    if ang.shape != (2, ts.size):
        raise ValueError(f"{what}: head_angles must have shape (2, {ts.size}) to match ts, got {ang.shape}")
    for name, arr in (("ts", ts), ("head_angles", ang)):
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.flatnonzero(bad.reshape(-1, ts.size).any(axis=0))[0])
            raise ValueError(f"{what}: {name} is not finite at sample {i}")
    return ts, ang


def time_line(ts_s: ArrayLike) -> NDArray[np.intp]:
    """Indices of the longest strictly increasing subsequence of ``ts_s``, earliest samples on ties.

    Among several longest subsequences, the one with the lexicographically smallest indices: equal
    stamps keep the first, and a replayed stretch as long as what it replays loses to the original.

    Parameters
    ----------
    ts_s : (N,) array_like of float
        Time stamps.

    Returns
    -------
    (M,) ndarray of intp
        Increasing indices ``i`` with ``ts_s[i]`` strictly increasing, ``M`` as large as possible.

    Examples
    --------
    >>> time_line([0.0, 1.0, -5.0, 2.0, 2.0, 3.0]).tolist()
    [0, 1, 3, 5]
    >>> time_line([0.0, 9.0, 2.0, 3.0]).tolist()   # a forward spike is off the line
    [0, 2, 3]
    >>> time_line([0.0, 1.0, 2.0, 3.0, 1.5, 2.5]).tolist()   # a tie: the earlier samples win
    [0, 1, 2, 3]
    """
    ts = np.asarray(ts_s, dtype=np.float64)
    n = ts.size
    if n == 0:
        return np.zeros(0, dtype=np.intp)
    if n == 1 or np.all(np.diff(ts) > 0):
        return np.arange(n, dtype=np.intp)
    values = ts.tolist()
    # longest[i]: length of the longest strictly increasing run of stamps that starts at sample i
    # (patience sorting from the end on the negated stamps)
    longest = [0] * n
    tails: list[float] = []
    for i in range(n - 1, -1, -1):
        v = -values[i]
        pos = bisect.bisect_left(tails, v)
        if pos == len(tails):
            tails.append(v)
        else:
            tails[pos] = v
        longest[i] = pos + 1
    # walk forward taking the earliest sample that still allows a longest line: among lines of equal
    # length this keeps the earliest samples (the original over a later copy)
    need = len(tails)
    out = []
    last = -np.inf
    for i in range(n):
        if need == 0:
            break
        if longest[i] == need and values[i] > last:
            out.append(i)
            last = values[i]
            need -= 1
    return np.array(out, dtype=np.intp)


def repair_joint_stamps(
    ts_s: ArrayLike,
    head_angles_rad: ArrayLike,
    *,
    gap_factor: float = 5.0,
    max_drop_fraction: float = 0.05,
    what: str = "joint recording",
) -> tuple[F64, F64, JointRepairReport]:
    """Make joint time stamps strictly increasing by dropping samples off the time line.

    See the module notes for the rule and why dropping (not re-stamping) is right for these files.

    Parameters
    ----------
    ts_s : (N,) array_like of float
        Time stamps, seconds (``1 × N`` accepted).
    head_angles_rad : (2, N) array_like of float
        Row 0 neck yaw, row 1 head pitch, radians.
    gap_factor : float
        A forward step longer than ``gap_factor`` median steps is reported as a gap.
    max_drop_fraction : float
        Refuse (``ValueError``) a repair that would drop more than this fraction of the samples.
    what : str
        Name used in error messages (the file).

    Returns
    -------
    ts : (M,) ndarray of float64
        Strictly increasing stamps.
    angles : (2, M) ndarray of float64
        The kept samples' angles.
    report : JointRepairReport

    Examples
    --------
    >>> ts = [0.0, 0.01, 0.02, -4.98, 0.04, 0.05]
    >>> ang = np.zeros((2, 6))
    >>> t, a, rep = repair_joint_stamps(ts, ang, max_drop_fraction=0.5)
    >>> t.tolist(), rep.glitches_dropped, rep.duplicates_dropped, rep.runs
    ([0.0, 0.01, 0.02, 0.04, 0.05], 1, 0, ((3, 1, -5.0),))
    """
    ts, ang = _check_recording(ts_s, head_angles_rad, what)
    n = ts.size
    keep_idx = time_line(ts)
    keep = np.zeros(n, dtype=bool)
    keep[keep_idx] = True
    dropped = np.flatnonzero(~keep)
    if dropped.size > max_drop_fraction * n:
        raise ValueError(
            f"{what}: {dropped.size} of {n} samples ({dropped.size / n:.1%}) are off the increasing time "
            f"line (first at sample {int(dropped[0])}); more than max_drop_fraction = {max_drop_fraction} "
            "— not isolated glitches, refusing to repair"
        )
    kept_ts = ts[keep_idx]
    n_dup = n_conflict = 0
    if dropped.size:
        pos = np.searchsorted(kept_ts, ts[dropped])
        pos_c = np.minimum(pos, kept_ts.size - 1)
        is_dup = kept_ts[pos_c] == ts[dropped]
        n_dup = int(is_dup.sum())
        same = np.all(ang[:, dropped[is_dup]] == ang[:, keep_idx[pos_c[is_dup]]], axis=0)
        n_conflict = int((~same).sum())
    runs = []
    if dropped.size:
        starts = np.flatnonzero(np.diff(dropped, prepend=-2) != 1)
        ends = np.append(starts[1:], dropped.size)
        for s, e in zip(starts, ends):
            i0 = int(dropped[s])
            before = keep_idx[keep_idx < i0]
            jump = float(ts[i0] - ts[before[-1]]) if before.size else float("nan")
            runs.append((i0, int(e - s), jump))
    steps = np.diff(kept_ts)
    median_step = float(np.median(steps)) if steps.size else float("nan")
    gaps: tuple[tuple[float, float], ...] = ()
    if steps.size:
        g = np.flatnonzero(steps > gap_factor * median_step)
        gaps = tuple((float(kept_ts[i]), float(steps[i])) for i in g)
    report = JointRepairReport(
        n_in=n,
        n_out=int(keep_idx.size),
        duplicates_dropped=n_dup,
        duplicates_conflicting=n_conflict,
        glitches_dropped=int(dropped.size - n_dup),
        runs=tuple(runs),
        gaps=gaps,
        median_step_s=median_step,
    )
    return kept_ts, ang[:, keep_idx], report


def warn_repair(report: JointRepairReport, what: str) -> None:
    """Emit one ``UserWarning`` summarising ``report`` if anything was repaired."""
    if report.repaired:
        warnings.warn(f"{what}: repaired joint time stamps: {report.summary()}", UserWarning, stacklevel=3)


def joints_at(
    ts_s: ArrayLike,
    head_angles_rad: ArrayLike,
    query_s: ArrayLike,
    method: str = "interpolate",
    tolerance_s: float = 0.1,
) -> F64:
    """Joint angles at the query times.

    Parameters
    ----------
    ts_s : (N,) array_like of float
        Strictly increasing stamps, seconds (repair them first).
    head_angles_rad : (2, N) array_like of float
        Row 0 neck yaw, row 1 head pitch, radians.
    query_s : (Q,) array_like of float
        Times, seconds.
    method : {"interpolate", "nearest"}
        ``"interpolate"``: linear between the two samples around each query (the angles are bounded
        joint angles, well inside ±π, so they are interpolated as numbers, not on the circle).
        ``"nearest"``: the closest sample; a query exactly midway takes the earlier sample.
    tolerance_s : float
        Queries up to ``tolerance_s`` before the first or after the last stamp take the end sample
        (clamped); further out is an error.

    Returns
    -------
    (Q, 2) ndarray of float64
        ``[neck_yaw_rad, head_pitch_rad]`` per query.

    Raises
    ------
    ValueError
        Unsorted stamps, an unknown method, or a query further than ``tolerance_s`` outside the stamps.

    Examples
    --------
    >>> ang = np.array([[0.0, 1.0, 3.0], [0.0, -1.0, -1.0]])
    >>> joints_at([0.0, 1.0, 2.0], ang, [0.25, 1.5, 2.05]).tolist()
    [[0.25, -0.25], [2.0, -1.0], [3.0, -1.0]]
    >>> joints_at([0.0, 1.0, 2.0], ang, [0.25, 0.5, 0.75], method="nearest").tolist()
    [[0.0, 0.0], [0.0, 0.0], [1.0, -1.0]]
    """
    ts, ang = _check_recording(ts_s, head_angles_rad, "joints_at")
    q = np.asarray(query_s, dtype=np.float64)
    if q.ndim != 1:
        raise ValueError(f"joints_at: query_s must have shape (Q,), got {q.shape}")
    if ts.size > 1 and not np.all(np.diff(ts) > 0):
        i = int(np.flatnonzero(np.diff(ts) <= 0)[0]) + 1
        raise ValueError(f"joints_at: joint stamps must increase strictly; sample {i} does not (repair first)")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"joints_at: query time {int(np.flatnonzero(~np.isfinite(q))[0])} is not finite")
    outside = (q < ts[0] - tolerance_s) | (q > ts[-1] + tolerance_s)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        raise ValueError(
            f"joints_at: query {i} at {float(q[i])!r} s is outside the joint recording [{float(ts[0])!r}, {float(ts[-1])!r}] s "
            f"by more than tolerance_s = {tolerance_s} s ({int(outside.sum())} queries outside)"
        )
    qc = np.clip(q, ts[0], ts[-1])
    if method == "interpolate":
        return np.stack([np.interp(qc, ts, ang[0]), np.interp(qc, ts, ang[1])], axis=1)
    if method == "nearest":
        hi = np.clip(np.searchsorted(ts, qc, side="left"), 1, max(ts.size - 1, 1))
        lo = hi - 1
        if ts.size == 1:
            idx = np.zeros(q.size, dtype=np.intp)
        else:
            idx = np.where(qc - ts[lo] <= ts[hi] - qc, lo, hi)
        return ang[:, idx].T.copy()
    raise ValueError(f"joints_at: method must be 'interpolate' or 'nearest', got {method!r}")
