"""Ablations: what each difference between two configurations (the study's and the best) is worth.

The differences are read from the two frozen configurations themselves, never listed by hand, so an
ablation table stays right while the profiles change: :func:`ablations` compares every setting of
``base`` and ``target`` (:meth:`pfslam.config.SlamConfig.leaves`) and groups the settings that differ
by the section that holds them (``motion.noise.std`` and ``motion.noise.per_motion`` form the group
``motion.noise``; ``motion.model`` is the group ``motion``; ``resample.method`` is ``resample``). Each
group is then switched *on* alone (``base`` with the group's values from ``target``) and *off* alone
(``target`` with the group's values from ``base``) by :func:`switched_on` and :func:`switched_off`.

:func:`score_simulated` and :func:`score_relations` run :func:`pfslam.slam.run` and score it (ATE and
map F1 against ground truth; the benchmark's relation error), without drawing any figure.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..logs.log import ScanLog
    from .metrics import Relations
    from ..sim.truth import Truth
    from ..slam import SlamConfig, SlamResult

#: Settings that are not part of a method (the seed only picks the random numbers).
NOT_ABLATED = ("seed",)


@dataclass(frozen=True)
class Ablation:
    """One group of settings in which two configurations differ.

    Attributes
    ----------
    name : str
        The group's name: the dotted path of the section that holds its settings.
    base, target : dict
        ``{dotted path: value}`` of the group in the base (study) and target (best) configuration.
    """

    name: str
    base: dict[str, Any]
    target: dict[str, Any]

    @property
    def fields(self) -> tuple[str, ...]:
        """The settings of the group (dotted paths), in the configuration's order."""
        return tuple(self.base)

    def describe(self) -> str:
        """``"setting: base → target"`` for each setting (its path within the group), joined by ``"; "``.

        >>> Ablation("motion", {"motion.model": "additive"}, {"motion.model": "se2"}).describe()
        'model: additive → se2'
        """
        return "; ".join(f"{k.removeprefix(self.name + '.')}: {short(self.base[k])} → {short(self.target[k])}" for k in self.fields)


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


def ablations(base: SlamConfig, target: SlamConfig, exclude: Iterable[str] = NOT_ABLATED) -> list[Ablation]:
    """The groups of settings in which two configurations differ, one group per section.

    Parameters
    ----------
    base, target : SlamConfig
        E.g. ``PROFILES["study"]`` and ``PROFILES["best"]``.
    exclude : iterable of str
        Settings (dotted paths) never ablated (default: the seed).

    Returns
    -------
    list of Ablation
        In the order of the first setting of each group in the configuration.

    Examples
    --------
    >>> from pfslam.config import SlamConfig
    >>> a = SlamConfig()
    >>> b = a.with_({"motion.model": "se2", "motion.noise.std": 0.01, "motion.noise.per_motion": 0.1,
    ...              "weighting.temperature": 5.0}, seed=3)
    >>> [(g.name, g.fields) for g in ablations(a, b)]
    [('motion', ('motion.model',)), ('motion.noise', ('motion.noise.std', 'motion.noise.per_motion')), ('weighting', ('weighting.temperature',))]
    """
    if type(base) is not type(target) or not hasattr(base, "leaves"):
        raise TypeError(f"ablations needs two SlamConfig, got {type(base)} and {type(target)}")
    skip = set(exclude)
    theirs = dict(target.leaves())
    groups: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {}
    for path, a in base.leaves():
        b = theirs[path]
        if path in skip or a == b:
            continue
        ga, gb = groups.setdefault(path.rpartition(".")[0] or path, ({}, {}))
        ga[path], gb[path] = a, b
    return [Ablation(name, ga, gb) for name, (ga, gb) in groups.items()]


def switched_on(base: SlamConfig, ablation: Ablation) -> SlamConfig:
    """``base`` with the group's values of the target: the improvement switched on alone.

    Raises ``ValueError`` (from the configuration's own checks) when that combination is invalid.
    """
    return base.with_(ablation.target)


def switched_off(target: SlamConfig, ablation: Ablation) -> SlamConfig:
    """``target`` with the group's values of the base: the improvement switched off alone."""
    return target.with_(ablation.base)


def _timed_run(log: ScanLog, config: SlamConfig) -> tuple[SlamResult, float, float]:
    from ..slam import run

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
    from ..runner import truth_for_scans

    result, wall, cpu = _timed_run(log, config)
    true_pose = truth_for_scans(truth, result.stamps_s)
    scores = map_scores(result.logodds, result.grid, truth.occupied, truth.grid, truth_observed=truth.observed,
                        occupied_threshold=float(config.map.occupied_threshold))
    return {"ate_rmse_m": ate_rmse(result.pose, true_pose), "map_f1": float(scores["f1"]),
            "wall_s": wall, "cpu_s": cpu, "result": result}


def score_relations(log: ScanLog, relations: Relations, config: SlamConfig) -> dict[str, Any]:
    """Run on a real log and score with the benchmark relations.

    Returns
    -------
    dict
        The :meth:`~pfslam.eval.metrics.RelationErrors.summary` keys (``relations_trans_mean_m`` ...), plus
        ``wall_s``, ``cpu_s`` and ``result``.
    """
    from .metrics import relation_errors

    result, wall, cpu = _timed_run(log, config)
    out: dict[str, Any] = dict(relation_errors(result.stamps_s, result.pose, relations, mount=log.laser_mount()).summary())
    out.update(wall_s=wall, cpu_s=cpu, result=result)
    return out


# --- verdicts from a sweep over seeds (issue 12) ---------------------------------------------------

#: A verdict needs at least this many seeds paired between a variant and its reference.
MIN_SEEDS = 5


def variant_names(ablation: Ablation) -> tuple[str, str]:
    """The sweep's names of a group switched on alone in the study and off alone in the best:
    ``("study + GROUP", "best - GROUP")`` (the names of ``sweeps/ablations.toml``).

    >>> variant_names(Ablation("map", {"map.sticky": None}, {"map.sticky": 2.0}))
    ('study + map', 'best - map')
    """
    return f"study + {ablation.name}", f"best - {ablation.name}"


@dataclass(frozen=True)
class AblationEffect:
    """One group switched on alone (against ``study``) or off alone (against ``best``), on one data set,
    for one metric, paired by seed.

    Attributes
    ----------
    group : str
    direction : {"on", "off"}
    dataset, metric : str
    pairs : int
        Seeds run by both the variant and its reference.
    mean_diff, ci_low, ci_high : float
        Mean of ``metric(variant, seed) − metric(reference, seed)`` and its paired-bootstrap 95 % interval.
    lower_is_better : bool
    """

    group: str
    direction: str
    dataset: str
    metric: str
    pairs: int
    mean_diff: float
    ci_low: float
    ci_high: float
    lower_is_better: bool

    @property
    def decided(self) -> bool:
        """Whether the effect can carry a verdict: enough seeds and an interval that excludes zero."""
        return self.pairs >= MIN_SEEDS and (self.ci_low > 0 or self.ci_high < 0)

    @property
    def improves(self) -> bool:
        """Whether the variant scores better than its reference on average (lower or higher, by metric)."""
        return self.mean_diff < 0 if self.lower_is_better else self.mean_diff > 0

    @property
    def verdict(self) -> str:
        """``helps`` / ``hurts`` (switched on alone), ``needed`` / ``hurts`` (switched off alone: the best
        is worse / better without it), or why there is none.

        >>> AblationEffect("map", "off", "data_0", "ate_rmse_m", 5, -0.2, -0.3, -0.1, True).verdict
        'hurts'
        >>> AblationEffect("map", "on", "data_0", "ate_rmse_m", 5, -0.2, -0.3, 0.1, True).verdict
        'no verdict'
        """
        if self.pairs < MIN_SEEDS:
            return f"too few seeds ({self.pairs})"
        if not self.decided:
            return "no verdict"
        if self.direction == "on":
            return "helps" if self.improves else "hurts"
        return "hurts" if self.improves else "needed"


def ablation_effects(table: Any, groups: Iterable[Ablation], metrics: Iterable[str] = ("ate_rmse_m", "map_f1"),
                     n_boot: int = 10_000, seed: int = 0) -> list[AblationEffect]:
    """Every group's effect switched on alone and off alone, per data set and metric, from a sweep's table.

    Parameters
    ----------
    table : pyarrow.Table
        :func:`pfslam.eval.sweep.read_results` of a sweep with the configurations ``study``, ``best`` and
        :func:`variant_names` of every group (``sweeps/ablations.toml``).
    groups : iterable of Ablation
        E.g. ``ablations(PROFILES["study"], PROFILES["best"])``.
    metrics : iterable of str
        Columns of the table (:data:`pfslam.eval.sweep_summary.KNOWN_METRICS` says which way is better).
    n_boot, seed : int
        The paired bootstrap's resamples and rng seed (:func:`pfslam.eval.sweep_summary.effects`).

    Returns
    -------
    list of AblationEffect
        Per group, per direction, per data set, per metric; a variant absent from the table is left out.
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    from .sweep_summary import KNOWN_METRICS, effects

    ms = list(metrics)
    out: list[AblationEffect] = []
    for g in groups:
        for direction, name, reference in (("on", variant_names(g)[0], "study"), ("off", variant_names(g)[1], "best")):
            pair = table.filter(pc.is_in(table["config_name"], value_set=pa.array([name, reference], pa.string())))
            ok = {c for c, st in zip(pair.column("config_name").to_pylist(), pair.column("status").to_pylist()) if st == "ok"}
            if name not in ok or reference not in ok:
                continue
            for e in effects(pair, reference, ms, n_boot, seed):
                out.append(AblationEffect(g.name, direction, e.dataset, e.metric, e.pairs, e.mean_diff, e.ci_low,
                                          e.ci_high, KNOWN_METRICS.get(e.metric, (e.metric, True))[1]))
    return out


# --- the benchmark's ablation table (issue 4) -----------------------------------------------------

#: Options tried for the Freiburg logs that the ``"benchmark"`` profile does not use, each with the
#: values it was measured with (switched on alone from the profile by :func:`benchmark_variants`).
BENCHMARK_TRIED: dict[str, dict[str, Any]] = {
    "motion prior (σ 5 cm, 0.02 rad)": {"proposal.matcher.prior_xy_m": 0.05, "proposal.matcher.prior_yaw_rad": 0.02},
    "loop closure": {"pose_graph.enabled": True, "proposal.matcher.field.min_hit_ratio": None},
    "denser updates (0.1 m, 0.05 rad)": {"gating.travel_m": 0.1, "gating.turn_rad": 0.05},
}


def benchmark_variants(target: SlamConfig, base: SlamConfig, tried: dict[str, dict[str, Any]] | None = None) -> dict[str, SlamConfig]:
    """The configurations of the benchmark's ablation table, by name.

    ``"profile"`` (``target``), ``"base"``, each group in which ``target`` differs from ``base`` switched
    off alone (``"without <group>"``), and each option of ``tried`` (default :data:`BENCHMARK_TRIED`)
    switched on alone (``"with <name>"``; combinations the configuration refuses are left out).

    >>> from pfslam.profiles import PROFILES
    >>> a = PROFILES["scanmatch"]
    >>> list(benchmark_variants(a.with_({"time_offset.offset_s": "auto"}), a, {"prior": {"proposal.matcher.prior_xy_m": 0.1}}))
    ['profile', 'base', 'without time_offset', 'with prior']
    """
    out: dict[str, Any] = {"profile": target, "base": base}
    for g in ablations(base, target):
        out[f"without {g.name}"] = switched_off(target, g)
    for name, change in (BENCHMARK_TRIED if tried is None else tried).items():
        try:
            out[f"with {name}"] = target.with_(change)
        except ValueError:
            continue
    return out


def benchmark_table(
    variants: dict[str, SlamConfig], logs: Iterable[str], data_dir: str | None = None, progress: bool = False
) -> list[dict[str, Any]]:
    """Score every configuration on every Freiburg log (relation errors, wall time, real-time factor).

    Returns
    -------
    list of dict
        One row per (variant, log): ``variant``, ``log``, the relation summary keys, ``wall_s``,
        ``realtime_factor``, ``odom_time_offset_s`` and, with loop closure, ``loop_edges``.
    """
    from .benchmark import _freiburg_paths, load_log
    from .metrics import read_relations

    rows: list[dict[str, Any]] = []
    for log_name in logs:
        log_path, rel_path = _freiburg_paths(log_name, data_dir)
        log = load_log(log_path)
        rel = read_relations(rel_path)
        for name, cfg in variants.items():
            r = score_relations(log, rel, cfg)
            res = r.pop("result")
            row = {"variant": name, "log": log_name, **r, "realtime_factor": log.duration_s / r["wall_s"],
                   "odom_time_offset_s": res.odom_time_offset_s}
            if res.graph is not None:
                row["loop_edges"] = int(len(res.graph.loop_edges))
            rows.append(row)
            if progress:
                import sys

                print(format_row(row), file=sys.stderr, flush=True)
    return rows


def format_row(row: dict[str, Any]) -> str:
    """One Markdown table row: variant, log, translation and rotation mean ± std, relations, speed.

    >>> format_row({"variant": "profile", "log": "intel", "relations_trans_mean_m": 0.04123, "relations_trans_std_m": 0.05,
    ...             "relations_rot_mean_deg": 0.8512, "relations_rot_std_deg": 1.2, "relations_used": 2984, "wall_s": 40.0,
    ...             "realtime_factor": 67.3})
    '| profile | intel | 0.0412 ± 0.0500 | 0.85 ± 1.20 | 2984 | 40.0 | 67× |'
    """
    return (f"| {row['variant']} | {row['log']} | {row['relations_trans_mean_m']:.4f} ± {row['relations_trans_std_m']:.4f} | "
            f"{row['relations_rot_mean_deg']:.2f} ± {row['relations_rot_std_deg']:.2f} | {row['relations_used']} | "
            f"{row['wall_s']:.1f} | {row['realtime_factor']:.0f}× |")


TABLE_HEADER = ("| configuration | log | translation (m) | rotation (°) | relations | wall (s) | real time |\n"
                "|---|---|---|---|---|---|---|")


def main(argv: list[str] | None = None) -> int:
    """``python -m pfslam.eval.ablation``: the benchmark's ablation table (Markdown) on the Freiburg logs."""
    import argparse

    from .benchmark import FREIBURG_LOGS
    from ..slam import PROFILES

    p = argparse.ArgumentParser(prog="python -m pfslam.eval.ablation", description=main.__doc__)
    p.add_argument("--logs", nargs="+", default=list(FREIBURG_LOGS), choices=list(FREIBURG_LOGS))
    p.add_argument("--profile", default="benchmark", help="the configuration ablated (a PROFILES name)")
    p.add_argument("--base", default="scanmatch", help="what its improvements are switched off to (a PROFILES name)")
    p.add_argument("--only", nargs="*", default=None, help="variant names to run (default: all)")
    p.add_argument("--data-dir", default=None)
    args = p.parse_args(argv)
    variants = benchmark_variants(PROFILES[args.profile], PROFILES[args.base])
    if args.only:
        variants = {k: v for k, v in variants.items() if k in args.only}
    print(TABLE_HEADER, flush=True)
    for row in benchmark_table(variants, args.logs, args.data_dir, progress=True):  # rows on stderr as they come
        print(format_row(row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
