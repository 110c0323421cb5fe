"""A THOR-like walk along a world's route: walk straight, turn in place, stop, with gait sway.

The walk is a list of phases (:func:`plan_walk`), each a straight walk with a trapezoidal speed profile,
a turn in place with a trapezoidal yaw-rate profile, or a stop. :func:`walk_poses` evaluates the plan at
the scan time stamps and adds the gait: a lateral sway and a yaw sway once per stride (two steps) and a
small forward surge once per step, all scaled by how hard the robot is stepping (full while walking, less while
turning, none while standing). THOR steps at about 2 Hz, so the sway runs at about 1 Hz. The path follows the route's straight legs, so it keeps the route's
clearance from the walls up to the sway amplitude.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..geometry import wrap_angle

F64 = NDArray[np.float64]

_WALK, _TURN, _STOP = 0, 1, 2


@dataclass(frozen=True)
class WalkConfig:
    """Gait of the simulated walk (a world file's ``walk`` entry overrides these by name)."""

    speed_min_mps: float = 0.25
    speed_max_mps: float = 0.45
    accel_mps2: float = 0.25
    turn_rate_min_rad_s: float = 0.3
    turn_rate_max_rad_s: float = 0.5
    turn_accel_rad_s2: float = 0.6
    stop_probability: float = 0.25
    stop_min_s: float = 1.0
    stop_max_s: float = 5.0
    start_stand_s: float = 2.0
    step_frequency_hz: float = 2.0
    sway_lateral_m: float = 0.025
    sway_yaw_rad: float = 0.02
    surge_m: float = 0.01
    turn_gait: float = 0.6

    @classmethod
    def from_dict(cls, d: dict, where: str = "walk") -> WalkConfig:
        """Defaults overridden by ``d``; an unknown key is an error naming it."""
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"{where}: unknown walk parameter(s) {sorted(unknown)}; known: {sorted(known)}")
        return cls(**{k: float(v) for k, v in d.items()})


@dataclass(frozen=True, eq=False)
class WalkPlan:
    """Phases of a walk, as arrays of length P (world frame).

    ``kind`` is 0 walk, 1 turn, 2 stop; phase ``i`` runs over ``[t0_s[i], t0_s[i] + dur_s[i])`` from pose
    ``start[i]`` (``(P, 3)``), covering ``amount[i]`` metres (walk) or radians (turn, signed) with peak rate
    ``rate[i]`` and acceleration ``accel[i]``.
    """

    kind: NDArray[np.int64]
    t0_s: F64
    dur_s: F64
    start: F64
    amount: F64
    rate: F64
    accel: F64

    @property
    def duration_s(self) -> float:
        return float(self.t0_s[-1] + self.dur_s[-1])


def _trapezoid_time(distance: float, vmax: float, acc: float) -> float:
    """Time to cover ``distance`` from rest to rest with peak rate ``vmax`` and acceleration ``acc``."""
    if distance <= 0:
        return 0.0
    if distance <= vmax * vmax / acc:
        return 2.0 * np.sqrt(distance / acc)
    return distance / vmax + vmax / acc


def trapezoid_progress(tau: ArrayLike, distance: ArrayLike, vmax: ArrayLike, acc: ArrayLike) -> tuple[F64, F64]:
    """Distance covered and rate at time ``tau`` into a rest-to-rest trapezoidal move.

    Parameters
    ----------
    tau, distance, vmax, acc : array_like of float, broadcast together
        Time into the move (s), total distance (> 0), peak rate, acceleration.

    Returns
    -------
    s, v : ndarray of float64
        Distance covered (clipped to ``[0, distance]``) and the current rate.

    Examples
    --------
    >>> s, v = trapezoid_progress([0.0, 1.0, 100.0], 4.0, 1.0, 1.0)
    >>> s.tolist(), v.tolist()
    ([0.0, 0.5, 4.0], [0.0, 1.0, 0.0])
    """
    t = np.asarray(tau, dtype=np.float64)
    d = np.asarray(distance, dtype=np.float64)
    a = np.asarray(acc, dtype=np.float64)
    vp = np.minimum(np.asarray(vmax, dtype=np.float64), np.sqrt(np.maximum(d, 0.0) * a))  # reached peak
    ta = vp / a  # time to accelerate
    total = np.where(vp > 0, d / np.maximum(vp, 1e-300) + ta, 0.0)
    t = np.clip(t, 0.0, total)
    acc_part = 0.5 * a * np.minimum(t, ta) ** 2
    cruise = vp * np.clip(t - ta, 0.0, np.maximum(total - 2 * ta, 0.0))
    td = np.clip(t - (total - ta), 0.0, ta)  # time into deceleration
    dec = vp * td - 0.5 * a * td**2
    s = np.minimum(acc_part + cruise + dec, d)
    v = np.where(t < ta, a * t, np.where(t > total - ta, np.maximum(vp - a * td, 0.0), vp))
    return s, v


def plan_walk(route_m: ArrayLike, mode: str, duration_s: float, config: WalkConfig, rng: np.random.Generator,
              start_yaw_rad: float | None = None) -> WalkPlan:
    """Phases that follow the route (looping or back and forth) for at least ``duration_s``.

    Parameters
    ----------
    route_m : (W, 2) array_like of float
        Waypoints, world frame; the walk starts at the first one.
    mode : {"loop", "back_and_forth"}
    duration_s : float
    config : WalkConfig
    rng : numpy.random.Generator
        Draws the speed and turn rate of each leg and the stops.
    start_yaw_rad : float, optional
        Initial heading; default faces the second waypoint.
    """
    wp = np.asarray(route_m, dtype=np.float64)
    if mode == "loop":
        cycle = np.concatenate([wp[1:], wp[:1]])
    elif mode == "back_and_forth":
        cycle = np.concatenate([wp[1:], wp[-2::-1]])
    else:
        raise ValueError(f"route mode must be 'loop' or 'back_and_forth', got {mode!r}")
    if not np.any(np.hypot(*np.diff(np.concatenate([wp[:1], cycle]), axis=0).T) > 1e-6):
        raise ValueError("the route has no length: all its waypoints coincide")
    c = config
    pos = wp[0].copy()
    d0 = wp[1] - wp[0]
    yaw = float(np.arctan2(d0[1], d0[0])) if start_yaw_rad is None else float(start_yaw_rad)
    rows: list[tuple[int, float, float, float, float, float, float, float, float]] = []
    t = 0.0

    def add(kind: int, dur: float, amount: float, rate: float, acc: float) -> None:
        nonlocal t
        rows.append((kind, t, dur, pos[0], pos[1], yaw, amount, rate, acc))
        t += dur

    add(_STOP, c.start_stand_s, 0.0, 0.0, 1.0)
    i = 0
    while t < duration_s:
        target = cycle[i % len(cycle)]
        i += 1
        delta = target - pos
        length = float(np.hypot(delta[0], delta[1]))
        if length < 1e-6:
            continue
        heading = float(np.arctan2(delta[1], delta[0]))
        turn = float(wrap_angle(heading - yaw))
        if abs(abs(turn) - np.pi) < 1e-3:  # turning around: either way
            turn = np.pi if rng.random() < 0.5 else -np.pi
        if abs(turn) > 1e-3:
            rate = float(rng.uniform(c.turn_rate_min_rad_s, c.turn_rate_max_rad_s))
            add(_TURN, _trapezoid_time(abs(turn), rate, c.turn_accel_rad_s2), turn, rate, c.turn_accel_rad_s2)
            yaw = yaw + turn
        speed = float(rng.uniform(c.speed_min_mps, c.speed_max_mps))
        add(_WALK, _trapezoid_time(length, speed, c.accel_mps2), length, speed, c.accel_mps2)
        pos = target.copy()
        if rng.random() < c.stop_probability:
            add(_STOP, float(rng.uniform(c.stop_min_s, c.stop_max_s)), 0.0, 0.0, 1.0)
    add(_STOP, 1e9, 0.0, 0.0, 1.0)  # stand still after the plan (never reached in practice)
    a = np.array(rows, dtype=np.float64)
    return WalkPlan(a[:, 0].astype(np.int64), a[:, 1], a[:, 2], a[:, 3:6].copy(), a[:, 6], a[:, 7], a[:, 8])


def plan_poses(plan: WalkPlan, t_s: ArrayLike) -> tuple[F64, F64]:
    """Poses of the plan without gait, and how hard the robot steps, at times ``t_s``.

    Parameters
    ----------
    plan : WalkPlan
    t_s : (K,) array_like of float
        Seconds since the start of the walk (non-decreasing not required).

    Returns
    -------
    pose : (K, 3) ndarray of float64
        ``[x_m, y_m, yaw_rad]`` in the world frame; yaw continuous (not wrapped).
    gait : (K,) ndarray of float64
        Stepping activity in ``[0, 1]``: speed over peak speed while walking, ``turn_gait`` × rate over peak
        rate while turning, 0 while standing.
    """
    t = np.asarray(t_s, dtype=np.float64)
    i = np.clip(np.searchsorted(plan.t0_s, t, side="right") - 1, 0, len(plan.kind) - 1)
    tau = t - plan.t0_s[i]
    kind = plan.kind[i]
    start = plan.start[i]
    amount = plan.amount[i]
    s, v = trapezoid_progress(tau, np.maximum(np.abs(amount), 1e-12), np.maximum(plan.rate[i], 1e-12), plan.accel[i])
    walking = kind == _WALK
    turning = kind == _TURN
    pose = start.copy()
    c, sn = np.cos(start[:, 2]), np.sin(start[:, 2])
    pose[:, 0] += np.where(walking, s * c, 0.0)
    pose[:, 1] += np.where(walking, s * sn, 0.0)
    pose[:, 2] += np.where(turning, np.sign(amount) * s, 0.0)
    peak = np.maximum(plan.rate[i], 1e-12)
    gait = np.where(walking | turning, v / peak, 0.0)
    return pose, np.clip(gait, 0.0, 1.0)


def walk_poses(plan: WalkPlan, t_s: ArrayLike, config: WalkConfig, phase_rad: float = 0.0) -> F64:
    """True body poses of the walk with gait sway at times ``t_s``.

    Parameters
    ----------
    plan : WalkPlan
    t_s : (K,) array_like of float
        Seconds since the start of the walk, increasing.
    config : WalkConfig
    phase_rad : float
        Phase of the gait at ``t = 0``.

    Returns
    -------
    (K, 3) ndarray of float64
        ``[x_m, y_m, yaw_rad]``, world frame, yaw wrapped to ``[-pi, pi)``.
    """
    t = np.asarray(t_s, dtype=np.float64)
    pose, gait = plan_poses(plan, t)
    i = np.clip(np.searchsorted(plan.t0_s, t, side="right") - 1, 0, len(plan.kind) - 1)
    gait = gait * np.where(plan.kind[i] == _TURN, config.turn_gait, 1.0)
    # the gait phase advances with the stepping activity (no steps: the phase holds)
    dt = np.diff(t, prepend=t[:1])
    phase = phase_rad + 2.0 * np.pi * config.step_frequency_hz * np.cumsum(np.minimum(gait * 2.0, 1.0) * dt)
    lateral = config.sway_lateral_m * gait * np.sin(phase / 2.0)  # one sway per stride (two steps)
    surge = config.surge_m * gait * np.sin(phase)
    yaw_sway = config.sway_yaw_rad * gait * np.sin(phase / 2.0 + np.pi / 2.0)
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    out = pose.copy()
    out[:, 0] += c * surge - s * lateral
    out[:, 1] += s * surge + c * lateral
    out[:, 2] = wrap_angle(pose[:, 2] + yaw_sway)
    return out
