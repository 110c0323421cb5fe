"""Resampling: take normalised weights, return the indices of the particles to keep.

As in filterpy, a resampler returns indices and the caller applies them (``poses = poses[idx]``,
which makes a fresh copy). Every resampler here draws ``N`` indices for ``N`` weights.

* :func:`stratified` — the study's Fig. 2 ("stratified, low variance"): one uniform draw per stratum,
  ``u_k ~ U(0, 1/N)``, ``beta_k = u_k + k/N``.
* :func:`systematic` — one draw ``u ~ U(0, 1/N)`` shared by all strata: each particle is kept
  ``floor(N w)`` or ``ceil(N w)`` times.
* :func:`multinomial` — ``N`` independent draws (the highest variance; a baseline).

The cumulative sum of the weights is clamped to exactly 1 at its end before ``searchsorted``, so
that round-off can never send an index past the last particle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from .config import ResampleConfig

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]

_SUM_TOL = 1e-6


def _checked_weights(weights: ArrayLike) -> F64:
    """The weights as a float64 ``(N,)`` array, after checking that they are a distribution."""
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 1 or len(w) == 0:
        raise ValueError(f"weights must be a non-empty 1-D array, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("weights contain NaN or infinite values")
    if np.any(w < 0):
        raise ValueError(f"weights must be non-negative (min {w.min()!r})")
    total = float(w.sum())
    if abs(total - 1.0) > _SUM_TOL:
        raise ValueError(f"weights must sum to 1 (sum is {total!r}); normalise them first")
    return w


def _cumulative(w: F64) -> F64:
    c = np.cumsum(w)
    c[-1] = 1.0  # clamp: round-off must not leave the last bin short of 1
    return c


def _search(cumulative: F64, positions: F64) -> I64:
    # first index i with cumulative[i] >= position: the study's "while beta > c: j += 1"
    idx = np.searchsorted(cumulative, positions, side="left")
    return np.minimum(idx, len(cumulative) - 1).astype(np.int64)


def _open_closed_uniform(rng: np.random.Generator, n: int) -> F64:
    # U(0, 1]: a position of exactly 0 could pick a leading particle of weight 0
    return 1.0 - rng.random(n)


def stratified(weights: ArrayLike, rng: np.random.Generator) -> I64:
    """Stratified resampling (the study's Fig. 2): one uniform draw in each of ``N`` strata.

    Parameters
    ----------
    weights : (N,) array_like of float
        Non-negative weights summing to 1 (within 1e-6).
    rng : numpy.random.Generator

    Returns
    -------
    (N,) ndarray of int64
        Indices of the particles to keep, non-decreasing.

    Examples
    --------
    >>> stratified([0.25, 0.25, 0.25, 0.25], np.random.default_rng(0)).tolist()
    [0, 1, 2, 3]
    >>> stratified([0.0, 1.0, 0.0], np.random.default_rng(0)).tolist()
    [1, 1, 1]
    """
    w = _checked_weights(weights)
    n = len(w)
    positions = (np.arange(n) + _open_closed_uniform(rng, n)) / n
    return _search(_cumulative(w), positions)


def systematic(weights: ArrayLike, rng: np.random.Generator) -> I64:
    """Systematic resampling: strata ``k/N`` shifted by one common draw ``u ~ U(0, 1/N)``.

    Each particle ``i`` is kept ``floor(N w_i)`` or ``ceil(N w_i)`` times.

    Parameters
    ----------
    weights : (N,) array_like of float
        Non-negative weights summing to 1 (within 1e-6).
    rng : numpy.random.Generator

    Returns
    -------
    (N,) ndarray of int64, non-decreasing

    Examples
    --------
    >>> systematic([0.5, 0.5], np.random.default_rng(0)).tolist()
    [0, 1]
    """
    w = _checked_weights(weights)
    n = len(w)
    positions = (np.arange(n) + _open_closed_uniform(rng, 1)) / n
    return _search(_cumulative(w), positions)


def multinomial(weights: ArrayLike, rng: np.random.Generator) -> I64:
    """Multinomial resampling: ``N`` independent draws from the weights.

    Parameters
    ----------
    weights : (N,) array_like of float
        Non-negative weights summing to 1 (within 1e-6).
    rng : numpy.random.Generator

    Returns
    -------
    (N,) ndarray of int64, sorted
    """
    w = _checked_weights(weights)
    n = len(w)
    positions = np.sort(_open_closed_uniform(rng, n))
    return _search(_cumulative(w), positions)


def effective_sample_size(weights: ArrayLike) -> float:
    """``N_eff = 1 / sum(w²)`` of normalised weights: ``N`` for equal weights, 1 for one dominant weight.

    Parameters
    ----------
    weights : (N,) array_like of float
        Non-negative weights summing to 1 (within 1e-6).

    Examples
    --------
    >>> effective_sample_size([0.25, 0.25, 0.25, 0.25])
    4.0
    >>> effective_sample_size([1.0, 0.0, 0.0])
    1.0
    """
    w = _checked_weights(weights)
    return float(1.0 / np.dot(w, w))


RESAMPLERS = {"stratified": stratified, "systematic": systematic, "multinomial": multinomial}
"""The resamplers by name, as :class:`pfslam.SlamConfig` names them."""


def copy_counts(
    resampler: Callable[[ArrayLike, np.random.Generator], I64],
    weights: ArrayLike,
    trials: int,
    rng: np.random.Generator,
) -> I64:
    """How many copies of each particle a resampler makes, over ``trials`` independent resamplings.

    Parameters
    ----------
    resampler : callable
        ``resampler(weights, rng) -> (N,) indices``, e.g. :func:`stratified` or a value of :data:`RESAMPLERS`.
    weights : (N,) array_like of float
        Non-negative weights summing to 1 (within 1e-6), the same in every trial.
    trials : int
        Number of resamplings (at least 1), drawn one after the other from ``rng``.
    rng : numpy.random.Generator

    Returns
    -------
    (trials, N) ndarray of int64
        Row ``t``: the copies of each particle in trial ``t``; every row sums to ``N``. Its column
        means estimate ``N·w`` (every resampler here is unbiased), its column variances the spread.

    Examples
    --------
    Systematic resampling keeps a particle ``floor(N w)`` or ``ceil(N w)`` times:

    >>> counts = copy_counts(systematic, [0.5, 0.3, 0.2], 1000, np.random.default_rng(0))
    >>> counts.shape, sorted(np.unique(counts[:, 1]).tolist())
    ((1000, 3), [0, 1])
    """
    w = _checked_weights(weights)
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    return np.stack([np.bincount(resampler(w, rng), minlength=len(w)) for _ in range(trials)]).astype(np.int64)


class Resampler:
    """Selective resampling, built from a :class:`~pfslam.config.ResampleConfig`.

    ``resample(poses, log_w, best, rng)`` resamples when ``N_eff < threshold · N`` and then gives every
    particle the weight ``1 / N``. After a resampling the weights are equal, so "the heaviest particle"
    would be whichever copy comes first: a copy of ``best`` (the heaviest before resampling) is moved to
    index 0, so that the study's estimate does not jump to an arbitrary particle.
    """

    def __init__(self, config: ResampleConfig) -> None:
        self.config = config
        self.draw = RESAMPLERS[config.method]

    def resample(self, poses: F64, log_w: F64, best: int, rng: np.random.Generator) -> tuple[F64, F64, float, bool]:
        """``(poses, log_w, N_eff before, resampled)``; the inputs when no resampling is due."""
        from .likelihood import weights_from_log

        n = len(log_w)
        w = weights_from_log(log_w)
        neff = float(1.0 / np.dot(w, w))
        if not neff < self.config.threshold * n:
            return poses, log_w, neff, False
        idx = self.draw(w, rng)
        hit = np.flatnonzero(idx == best)
        if len(hit):  # a copy of the heaviest particle first: the estimate stays put
            idx[hit[0]], idx[0] = idx[0], idx[hit[0]]
        return poses[idx], np.full(n, -math.log(n)), neff, True
