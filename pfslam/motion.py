"""Prediction: move every particle by the odometry, plus noise.

Two models:

* :func:`predict_additive` — the study's model (``motion="additive"``): ``mu_i + delta_mu + noise·N(0, 1)``
  with ``delta_mu`` the odometry increment in the *odometry* frame (:meth:`ScanLog.odom_delta`). It
  ignores each particle's own heading: a particle whose heading differs from the odometry's moves in
  the odometry's direction, not its own.
* :func:`predict_se2` — the SE(2)-correct model (``motion="se2"``): the increment in the previous body
  frame (:meth:`ScanLog.odom_increment_body`), perturbed by body-frame noise, composed with each
  particle's pose, ``mu_i ⊕ (u + e_i)``.

Yaw is wrapped to ``[-pi, pi)``.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .geometry import se2_relative, wrap_angle

if TYPE_CHECKING:
    from .config import MotionConfig

F64 = NDArray[np.float64]


def noise_vector(noise_std: ArrayLike) -> F64:
    """``(3,)`` per-axis standard deviations ``[x_m, y_m, yaw_rad]`` from a scalar or a 3-vector.

    >>> noise_vector(0.03).tolist()
    [0.03, 0.03, 0.03]
    """
    s = np.asarray(noise_std, dtype=np.float64)
    if s.ndim == 0:
        s = np.full(3, float(s))
    if s.shape != (3,):
        raise ValueError(f"noise must be a scalar or a 3-vector [x_m, y_m, yaw_rad], got shape {s.shape}")
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ValueError(f"noise must be finite and non-negative, got {s.tolist()}")
    return s


def _checked_poses(poses: ArrayLike) -> F64:
    p = np.asarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"poses must have shape (N, 3), got {p.shape}")
    return p


@numba.njit(cache=True)
def _compose_particles(p, e, out):  # pragma: no cover - compiled
    # se2_compose(p, e) row by row, the same operations in the same order (no FMA: numba contracts
    # nothing without fastmath), so the same float64 numbers: cos, sin and % are those of NumPy here
    # (checked bit for bit by test_compose_particles_is_se2_compose_bit_for_bit). One pass instead of
    # NumPy's dozen temporaries; most of what the prediction still costs is drawing the noise.
    two_pi = 2.0 * np.pi
    for i in range(p.shape[0]):
        c = math.cos(p[i, 2])
        s = math.sin(p[i, 2])
        k = i if e.shape[0] > 1 else 0
        out[i, 0] = p[i, 0] + c * e[k, 0] - s * e[k, 1]
        out[i, 1] = p[i, 1] + s * e[k, 0] + c * e[k, 1]
        out[i, 2] = (p[i, 2] + e[k, 2] + np.pi) % two_pi - np.pi


def compose_particles(poses: F64, increments_body: ArrayLike) -> F64:
    """Each particle composed with a body-frame increment, ``poses ⊕ increments`` (yaw wrapped).

    The same numbers as :func:`pfslam.geometry.se2_compose`, bit for bit, in one compiled pass.

    Parameters
    ----------
    poses : (N, 3) ndarray of float64
        Particles ``[x_m, y_m, yaw_rad]``, map frame.
    increments_body : (3,) or (N, 3) array_like of float
        One increment for all, or one per particle, ``[dx_m, dy_m, dyaw_rad]`` in the body frame.

    Returns
    -------
    (N, 3) ndarray of float64
        A new array.

    Examples
    --------
    >>> compose_particles(np.array([[1.0, 0.0, np.pi / 2]]), [1.0, 0.0, 0.0]).round(6).tolist()
    [[1.0, 1.0, 1.570796]]
    """
    p = np.ascontiguousarray(_checked_poses(poses))
    e = np.ascontiguousarray(np.asarray(increments_body, dtype=np.float64).reshape(-1, 3))
    if len(e) not in (1, len(p)):
        raise ValueError(f"increments must have shape (3,) or ({len(p)}, 3), got {np.shape(increments_body)}")
    out = np.empty_like(p)
    _compose_particles(p, e, out)
    return out


def predict_additive(
    poses: ArrayLike,
    delta: ArrayLike,
    noise_std: ArrayLike,
    rng: np.random.Generator,
) -> F64:
    """The study's prediction: every particle plus the odometry increment plus Gaussian noise.

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]`` in the map frame.
    delta : (3,) array_like of float
        Odometry increment ``[dx_m, dy_m, dyaw_rad]`` in the odometry frame (the study's ``Δμ``).
    noise_std : float or (3,) array_like of float
        Standard deviation of the added noise per axis (the study's "Noise" scalar, 3e-2).
    rng : numpy.random.Generator

    Returns
    -------
    (N, 3) ndarray of float64
        New particles (a new array), yaw wrapped.

    Examples
    --------
    >>> predict_additive([[0.0, 0.0, np.pi / 2]], [1.0, 0.0, 0.0], 0.0, np.random.default_rng(0)).round(6).tolist()
    [[1.0, 0.0, 1.570796]]
    """
    p = _checked_poses(poses)
    d = np.asarray(delta, dtype=np.float64)
    if d.shape != (3,):
        raise ValueError(f"delta must have shape (3,), got {d.shape}")
    s = noise_vector(noise_std)
    out = p + d + rng.standard_normal(p.shape) * s
    out[:, 2] = wrap_angle(out[:, 2])
    return out


def predict_se2(
    poses: ArrayLike,
    increment_body: ArrayLike,
    noise_std: ArrayLike,
    rng: np.random.Generator,
    noise_per_motion: ArrayLike | None = None,
) -> F64:
    """SE(2) prediction: each particle composed with the noisy body-frame odometry increment.

    ``mu_i ⊕ (u + e_i)``, ``e_i ~ N(0, diag(sigma²))`` in the body frame, with
    ``sigma = noise_std + noise_per_motion · [|d|, |d|, |dyaw|]`` where ``|d|`` is the translation
    of the increment in metres.

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]`` in the map frame.
    increment_body : (3,) array_like of float
        Motion ``[dx_m, dy_m, dyaw_rad]`` since the previous scan, in the previous body frame.
    noise_std : float or (3,) array_like of float
        Constant part of the noise standard deviation ``[x_m, y_m, yaw_rad]`` (body frame).
    rng : numpy.random.Generator
    noise_per_motion : float or (3,) array_like of float, optional
        Noise that grows with the motion: metres per metre, metres per metre, radians per radian.

    Returns
    -------
    (N, 3) ndarray of float64
        New particles (a new array), yaw wrapped.

    Examples
    --------
    A particle facing +y moves along +y, whatever the odometry frame:

    >>> predict_se2([[0.0, 0.0, np.pi / 2]], [1.0, 0.0, 0.0], 0.0, np.random.default_rng(0)).round(6).tolist()
    [[0.0, 1.0, 1.570796]]
    """
    p = _checked_poses(poses)
    u = np.asarray(increment_body, dtype=np.float64)
    if u.shape != (3,):
        raise ValueError(f"increment_body must have shape (3,), got {u.shape}")
    s = noise_vector(noise_std)
    if noise_per_motion is not None:
        dist = float(np.hypot(u[0], u[1]))
        s = s + noise_vector(noise_per_motion) * np.array([dist, dist, abs(u[2])])
    e = u + rng.standard_normal(p.shape) * s
    return compose_particles(p, e)


MOTION_MODELS = ("additive", "se2")
"""The prediction models by name, as :class:`pfslam.config.MotionConfig` names them (``model``)."""


class MotionModel:
    """The prediction step of :class:`pfslam.slam.ParticleSlam`, built from a :class:`~pfslam.config.MotionConfig`.

    * :meth:`increment` — the odometry increment between two odometry poses, in the model's frame
      (the odometry frame for ``"additive"``, the previous body frame for ``"se2"``);
    * :meth:`predict` — move and diffuse the particles by one increment (``noise_at="scan"``);
    * :meth:`move` and :meth:`diffuse` — move them by the odometry alone at every scan, and add the
      noise of the motion accumulated since the last update once it is due (``noise_at="update"``).
    """

    def __init__(self, config: MotionConfig) -> None:
        self.config = config
        self.std = noise_vector(config.noise.std)
        self.per_motion = None if config.noise.per_motion is None else noise_vector(config.noise.per_motion)

    def increment(self, odom_from: ArrayLike, odom_to: ArrayLike) -> F64:
        """``(3,)`` the motion from one odometry pose to the next, in the model's frame.

        ``"additive"``: ``odom_to - odom_from`` with the heading change wrapped (the study's ``Δμ``);
        ``"se2"``: ``odom_from⁻¹ ⊕ odom_to`` (:meth:`pfslam.logs.log.ScanLog.odom_increment_body`).
        """
        a = np.asarray(odom_from, dtype=np.float64)
        b = np.asarray(odom_to, dtype=np.float64)
        if self.config.model == "additive":
            d = b - a
            d[2] = wrap_angle(d[2])
            return d
        return se2_relative(a, b)

    def predict(self, poses: F64, increment: F64, rng: np.random.Generator) -> F64:
        """The particles ``(N, 3)`` moved by ``increment`` (:meth:`increment`) with the step's noise."""
        if self.config.model == "additive":
            return predict_additive(poses, increment, self.std, rng)
        return predict_se2(poses, increment, self.std, rng, self.per_motion)

    @staticmethod
    def move(poses: F64, increment_body: F64) -> F64:
        """The particles ``(N, 3)`` moved by a body-frame increment, without noise."""
        return compose_particles(poses, increment_body)

    def diffuse(self, poses: F64, moved_body: F64, rng: np.random.Generator) -> F64:
        """The particles ``(N, 3)`` with the noise of ``moved_body`` (the body-frame motion since the
        last update): ``std + per_motion · [d, d, |dyaw|]`` in the body frame."""
        sig = self.std
        if self.per_motion is not None:
            dist = math.hypot(moved_body[0], moved_body[1])
            sig = self.std + self.per_motion * np.array([dist, dist, abs(moved_body[2])])
        return predict_se2(poses, np.zeros(3), sig, rng)


def predict_sequence(
    poses: ArrayLike,
    increments: ArrayLike,
    noise_std: ArrayLike,
    rng: np.random.Generator,
    motion: str = "additive",
    noise_per_motion: ArrayLike | None = None,
    keep_every: int | None = None,
) -> tuple[F64, F64]:
    """Predict over a sequence of odometry increments with no update in between (dead-reckoned particles).

    The same draws, in the same order, as calling :func:`predict_additive` (``motion="additive"``) or
    :func:`predict_se2` (``motion="se2"``) once per increment with the same ``rng``.

    Parameters
    ----------
    poses : (N, 3) array_like of float
        Particles ``[x_m, y_m, yaw_rad]`` at the start, map frame.
    increments : (S, 3) array_like of float
        One increment per step: in the odometry frame for ``"additive"`` (``log.odom_delta()[1:]``),
        in the previous body frame for ``"se2"`` (``log.odom_increment_body()[1:]``).
    noise_std : float or (3,) array_like of float
        Standard deviation of the noise per step ``[x_m, y_m, yaw_rad]``.
    rng : numpy.random.Generator
    motion : {"additive", "se2"}
    noise_per_motion : float or (3,) array_like of float, optional
        ``"se2"`` only, as in :func:`predict_se2`.
    keep_every : int, optional
        Keep the particles after every ``keep_every``-th step (``None``: keep only the start).

    Returns
    -------
    poses : (N, 3) ndarray of float64
        The particles after the last step.
    kept : (1 + S // keep_every, N, 3) ndarray of float64
        The start, then the particles after steps ``keep_every, 2·keep_every, …`` (``(1, N, 3)`` when
        ``keep_every`` is ``None``).

    Examples
    --------
    Without noise, a particle facing +y walks along +y under the SE(2) model:

    >>> end, kept = predict_sequence([[0.0, 0.0, np.pi / 2]], [[1.0, 0.0, 0.0]] * 3, 0.0,
    ...                              np.random.default_rng(0), motion="se2", keep_every=1)
    >>> end.round(6).tolist(), kept.shape
    ([[0.0, 3.0, 1.570796]], (4, 1, 3))
    """
    if motion not in MOTION_MODELS:
        raise ValueError(f"motion must be one of {MOTION_MODELS}, got {motion!r}")
    if motion == "additive" and noise_per_motion is not None:
        raise ValueError("noise_per_motion is for motion='se2' only")
    if keep_every is not None and keep_every < 1:
        raise ValueError(f"keep_every must be at least 1 or None, got {keep_every}")
    p = _checked_poses(poses)
    steps = np.asarray(increments, dtype=np.float64)
    if steps.ndim != 2 or steps.shape[1] != 3:
        raise ValueError(f"increments must have shape (S, 3), got {steps.shape}")
    kept = [p]
    for i, u in enumerate(steps, start=1):
        if motion == "additive":
            p = predict_additive(p, u, noise_std, rng)
        else:
            p = predict_se2(p, u, noise_std, rng, noise_per_motion)
        if keep_every is not None and i % keep_every == 0:
            kept.append(p)
    return p, np.stack(kept)
