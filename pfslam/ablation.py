"""Ablations: what each difference between two configurations (the study's and the best) is worth.

The differences are read from the two frozen configurations themselves, never listed by hand, so an
ablation table stays right while the profiles change: :func:`ablations` compares every field of
``base`` and ``target`` and groups fields that belong together by the word before their first
underscore (``noise`` and ``noise_per_motion`` form one group, ``resampler`` stands alone). Each group is
then switched *on* alone (``base`` with the group's values from ``target``) and *off* alone (``target``
with the group's values from ``base``) by :func:`switched_on` and :func:`switched_off`.

:func:`score_simulated` and :func:`score_relations` run :func:`pfslam.slam.run` and score it (ATE and
map F1 against ground truth; the benchmark's relation error), without drawing any figure.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .logs.log import ScanLog
    from .metrics import Relations
    from .sim.truth import Truth
    from .slam import SlamConfig, SlamResult

#: Fields that are not part of a method (the seed only picks the random numbers).
NOT_ABLATED = ("seed",)


@dataclass(frozen=True)
class Ablation:
    """One group of fields in which two configurations differ.

    Attributes
    ----------
    name : str
        The group's name (the common first word of its fields).
    base, target : dict
        ``{field: value}`` of the group in the base (study) and target (best) configuration.
    """

    name: str
    base: dict[str, Any]
    target: dict[str, Any]

    @property
    def fields(self) -> tuple[str, ...]:
        """The fields of the group, in the configuration's order."""
        return tuple(self.base)

    def describe(self) -> str:
        """``"field: base → target"`` for each field, joined by ``"; "``.

        >>> Ablation("motion", {"motion": "additive"}, {"motion": "se2"}).describe()
        'motion: additive → se2'
        """
        return "; ".join(f"{k}: {short(self.base[k])} → {short(self.target[k])}" for k in self.fields)


def short(value: Any) -> str:
    """A compact text form of a configuration value (floats with 4 significant digits).

    >>> short((0.01, 0.01, 0.005)), short(0.030000001), short(None), short("se2")
    ('(0.01, 0.01, 0.005)', '0.03', 'None', 'se2')
    """
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, tuple):
        return "(" + ", ".join(short(v) for v in value) + ")"
    return str(value)


def ablations(base: Any, target: Any, exclude: Iterable[str] = NOT_ABLATED) -> list[Ablation]:
    """The groups of fields in which two configurations of one dataclass type differ.

    Parameters
    ----------
    base, target : dataclass instances of the same type
        E.g. ``PROFILES["study"]`` and ``PROFILES["best"]``.
    exclude : iterable of str
        Fields never ablated (default: the seed).

    Returns
    -------
    list of Ablation
        In the order of the first field of each group in the dataclass.

    Examples
    --------
    >>> from pfslam.slam import SlamConfig
    >>> a = SlamConfig()
    >>> b = a.with_(motion="se2", noise=0.01, noise_per_motion=0.1, temperature=5.0, seed=3)
    >>> [(g.name, g.fields) for g in ablations(a, b)]
    [('motion', ('motion',)), ('noise', ('noise', 'noise_per_motion')), ('temperature', ('temperature',))]
    """
    if type(base) is not type(target) or not dataclasses.is_dataclass(base):
        raise TypeError(f"ablations needs two configurations of one dataclass type, got {type(base)} and {type(target)}")
    skip = set(exclude)
    groups: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {}
    for f in dataclasses.fields(base):
        if f.name in skip:
            continue
        a, b = getattr(base, f.name), getattr(target, f.name)
        if a == b:
            continue
        key = f.name.split("_", 1)[0]
        ga, gb = groups.setdefault(key, ({}, {}))
        ga[f.name], gb[f.name] = a, b
    return [Ablation(name, ga, gb) for name, (ga, gb) in groups.items()]


def switched_on(base: Any, ablation: Ablation) -> Any:
    """``base`` with the group's values of the target: the improvement switched on alone.

    Raises ``ValueError`` (from the configuration's own checks) when that combination is invalid.
    """
    return dataclasses.replace(base, **ablation.target)


def switched_off(target: Any, ablation: Ablation) -> Any:
    """``target`` with the group's values of the base: the improvement switched off alone."""
    return dataclasses.replace(target, **ablation.base)


def _timed_run(log: ScanLog, config: SlamConfig) -> tuple[SlamResult, float, float]:
    from .slam import run

    cpu0, wall0 = time.process_time(), time.perf_counter()
    result = run(log, config)
    return result, time.perf_counter() - wall0, time.process_time() - cpu0


def score_simulated(log: ScanLog, truth: Truth, config: SlamConfig) -> dict[str, Any]:
    """Run on a simulated log and score against its ground truth.

    Returns
    -------
    dict
        ``ate_rmse_m``, ``map_f1``, ``wall_s`` and ``cpu_s`` (this process, the run alone), and
        ``result`` (the :class:`~pfslam.slam.SlamResult`).
    """
    from .metrics import ate_rmse, map_scores
    from .runner import truth_for_scans

    result, wall, cpu = _timed_run(log, config)
    true_pose = truth_for_scans(truth, result.stamps_s)
    scores = map_scores(result.logodds, result.grid, truth.occupied, truth.grid, truth_observed=truth.observed,
                        occupied_threshold=float(config.occupied_threshold))
    return {"ate_rmse_m": ate_rmse(result.pose, true_pose), "map_f1": float(scores["f1"]),
            "wall_s": wall, "cpu_s": cpu, "result": result}


def score_relations(log: ScanLog, relations: Relations, config: SlamConfig) -> dict[str, Any]:
    """Run on a real log and score with the benchmark relations.

    Returns
    -------
    dict
        The :meth:`~pfslam.metrics.RelationErrors.summary` keys (``relations_trans_mean_m`` ...), plus
        ``wall_s``, ``cpu_s`` and ``result``.
    """
    from .metrics import relation_errors

    result, wall, cpu = _timed_run(log, config)
    out: dict[str, Any] = dict(relation_errors(result.stamps_s, result.pose, relations).summary())
    out.update(wall_s=wall, cpu_s=cpu, result=result)
    return out
