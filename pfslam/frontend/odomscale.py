"""The odometry's distance scale, estimated online from the filter's own path.

A walking robot's odometry gets the distance wrong by a few per cent (THOR's simulated odometry:
``scale_error`` 3 %, drawn per data set; data_4's reads 2.5 % short). Where the scans fix the robot's
position, the matcher absorbs that error at every update. Along a corridor they cannot: the walls fix the
heading and the lateral position, nothing fixes the distance along it, so the filter moves exactly as far
as the odometry says. Over data_4's 36 m east corridor the estimate fell 0.3 m behind, and when the
corridor met the cross corridor that the robot had mapped before, its scan fitted the two maps best
rotated by 0.8°: the heading error stayed until the loop closed 270 s later (ATE 0.47 m).

:class:`OdometryScale` corrects the odometry by a factor ``s`` (translation only; the heading is seen by
every scan). After every ``every_updates`` updates it compares the filter's path with the raw odometry over
the last ``window_m`` metres of travel: each update's step along the odometry's direction of motion, summed,
over the odometry's distances, summed,

    s = Σ_k (Δp_k · û_k) / Σ_k |u_k|

(``Δp_k`` the path's step between updates ``k − 1`` and ``k`` in the body frame of ``k − 1``, ``u_k`` the raw
odometry between them). Where the scans fix the position, ``Δp_k`` is the true step; where they do not, it
is the corrected odometry ``s_k u_k``, which adds nothing new: the estimate is a fixed point at the true scale
and moves towards it as fast as the scans constrain the distance. Steps whose correction
``|Δp_k · û_k − s_k |u_k||`` exceeds ``max_correction_m`` are left out: those are re-localisations and loop
closures (the window's jumps), not the odometry's scale. ``s`` stays 1 until ``min_window_m`` (default
``window_m``) has been travelled, is estimated over all the travel so far until ``window_m`` has, and is
kept within ``bounds``.

The one-map filters (``best``, ``benchmark``) can use it too: their path is the estimate at every update.
No profile of theirs does. On ``best`` (2,000 particles, simulator seed 0, ``pfslam run --config`` with
``odometry_scale.enabled``, 2026-12-22) the scale came out right (data_0 0.9798, true 0.9801; data_4 1.0247,
true 1.0254) but the runs did not gain: data_0 0.033 → 0.233 m ATE (a 0.3 m jump at 125-135 s, in the
corridor, with the scale already right) and data_4 0.83 → 0.69 m, still lost.

On the planar logs with the ``rbpf`` profile it is unsafe (seed 0 only, a hint: ``pfslam run --log
FILE.orig.bag --relations FILE.relations --config`` with ``base = "rbpf"`` and ``odometry_scale.enabled``,
2026-12-22): FR079 0.0374 → 0.0369 m and MIT CSAIL 0.0320 → 0.0332 m, but on Intel the scale ran down to
0.88 and the run broke (0.0288 → 0.649 m). ``rbpf`` does not leave out the end points where the map knows
nothing (``skip_unknown``), so its path lags a little wherever a scan reaches past the map, and the
estimate then takes that lag for the odometry's scale and feeds it back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..checks import at_least_one, positive
from ..geometry import se2_relative

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class OdometryScaleConfig:
    """Settings of :class:`OdometryScale` (the module docstring).

    Attributes
    ----------
    enabled : bool
        Correct the odometry's distances by the estimated scale. The path is the RBPF's best particle's
        line of ancestors or, with one shared map, the estimate at every update.
    window_m : float
        Travel (odometry metres) over which the path and the odometry are compared.
    min_window_m : float or None
        The first estimate once this much has been travelled (over all of it); ``None``: ``window_m``.
        **Measured and rejected** for ``rbpf-thor`` (5 m, simulator seeds 0 / 1 / 2,
        ``sweeps/results/rbpf_thor/rejected/min_window5.md``): data_0, short, gains (0.054 / 0.065 / 0.046 →
        0.028 / 0.049 / 0.047 m ATE), but data_4 loses (0.063 / 0.174 / 0.077 → 0.217 / 0.196 / 0.061).
    max_correction_m : float
        Steps whose correction along the motion exceeds this are left out (re-localisations).
    every_updates : int
        Updates between estimates.
    bounds : (float, float)
        The scale is kept within them.
    """

    enabled: bool = False
    window_m: float = 20.0
    min_window_m: float | None = None
    max_correction_m: float = 0.1
    every_updates: int = 10
    bounds: tuple[float, float] = (0.8, 1.25)

    def __post_init__(self) -> None:
        positive(self, "window_m", "max_correction_m")
        if self.min_window_m is not None and not 0 < self.min_window_m <= self.window_m:
            raise ValueError(f"OdometryScaleConfig.min_window_m must be in (0, window_m], got {self.min_window_m!r}")
        at_least_one(self, "every_updates")
        lo, hi = (float(b) for b in self.bounds)
        if not 0 < lo <= 1 <= hi:
            raise ValueError(f"OdometryScaleConfig.bounds must satisfy 0 < low <= 1 <= high, got {self.bounds!r}")


class OdometryScale:
    """The odometry's distance scale of one run (see the module docstring).

    Parameters
    ----------
    cfg : OdometryScaleConfig

    Examples
    --------
    A path that moves 1.05 times as far as the odometry, 0.2 m per update:

    >>> est = OdometryScale(OdometryScaleConfig(window_m=5.0, every_updates=5))
    >>> path = [np.zeros(3)]
    >>> for k in range(60):
    ...     est.observe(np.array([0.2, 0.0, 0.0]))
    ...     path.append(path[-1] + [0.21, 0.0, 0.0])
    ...     _ = est.refit(np.array(path))
    >>> round(est.scale, 3), est.correct([0.2, 0.0, 0.1]).round(3).tolist()
    (1.05, [0.21, 0.0, 0.1])
    """

    def __init__(self, cfg: OdometryScaleConfig) -> None:
        self.cfg = cfg
        self.scale = 1.0
        self._raw: list[F64] = []  # raw odometry between consecutive updates, body frame
        self._used: list[float] = []  # the scale each of those steps was corrected with
        self.history: list[tuple[int, float]] = []  # (updates so far, scale) at every estimate

    def correct(self, increment_body: ArrayLike) -> F64:
        """The odometry increment ``[dx_m, dy_m, dyaw_rad]`` with its distance scaled (heading as it is)."""
        u = np.asarray(increment_body, dtype=np.float64).reshape(3)
        return np.array([u[0] * self.scale, u[1] * self.scale, u[2]])

    def observe(self, raw_body: ArrayLike) -> None:
        """Record an update: the raw odometry since the previous update (body frame of that update)."""
        self._raw.append(np.asarray(raw_body, dtype=np.float64).reshape(3).copy())
        self._used.append(self.scale)

    def due(self) -> bool:
        """Whether :meth:`refit` would estimate now (every ``every_updates`` updates)."""
        return len(self._raw) > 0 and len(self._raw) % self.cfg.every_updates == 0

    def refit(self, path: ArrayLike) -> bool:
        """Estimate the scale anew when due; True when it did.

        Parameters
        ----------
        path : (U + 1, 3) array_like of float
            The filter's pose at its first scan and at each of the ``U`` updates observed so far (map frame),
            along one line of ancestors (:meth:`pfslam.rbpf.Rbpf.best_path`).
        """
        if not self.due():
            return False
        p = np.asarray(path, dtype=np.float64).reshape(-1, 3)
        n = len(self._raw)
        if len(p) != n + 1:
            raise ValueError(f"OdometryScale.refit: a path of {len(p)} poses for {n} updates (needs {n + 1})")
        c = self.cfg
        along_sum = dist_sum = 0.0
        for k in range(n - 1, -1, -1):
            raw = self._raw[k]
            d = math.hypot(raw[0], raw[1])
            if d < 1e-9:
                continue
            step = se2_relative(p[k], p[k + 1])
            along = float(step[0] * raw[0] + step[1] * raw[1]) / d
            if abs(along - self._used[k] * d) > c.max_correction_m:
                continue
            along_sum += along
            dist_sum += d
            if dist_sum >= c.window_m:
                break
        if dist_sum < (c.window_m if c.min_window_m is None else c.min_window_m):
            return False
        lo, hi = c.bounds
        self.scale = min(float(hi), max(float(lo), along_sum / dist_sum))
        self.history.append((n, self.scale))
        return True

    def summary(self) -> dict[str, float | int | None]:
        """JSON-ready: the final scale, its range over the run and the number of estimates."""
        s = [v for _, v in self.history]
        return dict(scale=self.scale, min=min(s) if s else None, max=max(s) if s else None, estimates=len(s))
