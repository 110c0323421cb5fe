"""The report's summary tables, built from the runs' ``metrics.json`` and ``measurements.json``.

:func:`pfslam.report.driver.write_report_pages` calls these for the chapters whose runs deserve a table of
their own: every full-filter run (chapter 7) with the study's 1200 vs 2000 particle comparison, and
every benchmark run (chapter 8) beside the published systems. Each function takes
``{(dataset, variant): metrics}`` (measurements merged in) and returns Markdown lines; a number that a
run did not record shows as ``—``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..eval.published import PUBLISHED

Runs = Mapping[tuple[str, str], Mapping[str, float]]
"""``{(dataset, variant): {metric: value}}``."""

BENCHMARK_METHODS = ("odometry", "study", "best", "benchmark")
"""The rows of the benchmark table, in this order (chapter 8 scores these)."""


def _num(v: float | None, digits: int = 3) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def _pm(mean: float | None, std: float | None, digits: int = 3) -> str:
    return "—" if mean is None or std is None else f"{mean:.{digits}f} ± {std:.{digits}f}"


def full_filter_tables(runs: Runs, variants: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Every full-filter run, then ATE and map F1 at each particle count side by side.

    Parameters
    ----------
    runs : {(dataset, variant): metrics}
        Chapter 7's runs (``ate_rmse_m``, ``ate_rmse_aligned_m``, ``map_f1``, ``dr_ate_rmse_m``,
        ``wall_s``, ``realtime_factor``).
    variants : {variant: parameters}
        The chapter's ``report_variants`` (each with ``profile`` and ``particles``).

    Examples
    --------
    >>> runs = {("data_0", "best-n1200"): {"ate_rmse_m": 0.02, "map_f1": 0.97},
    ...         ("data_0", "best-n2000"): {"ate_rmse_m": 0.03, "map_f1": 0.968}}
    >>> v = {"best-n1200": {"profile": "best", "particles": 1200}, "best-n2000": {"profile": "best", "particles": 2000}}
    >>> print("\\n".join(full_filter_tables(runs, v)[-4:-1]))
    | data set | best: ATE (m) 1200 → 2000 | best: map F1 1200 → 2000 |
    |---|---|---|
    | data_0 | 0.020 → 0.030 | 0.970 → 0.968 |
    """
    lines = ["### Every run", "",
             "| data set | profile | particles | ATE (m) | ATE, SE(2)-aligned (m) | map F1 | dead reckoning ATE (m) "
             "| wall (s) | × real time |", "|---" * 9 + "|"]
    for (ds, variant), m in runs.items():
        p = variants.get(variant, {})
        lines.append(f"| [{ds}](data/{ds}.md) | {p.get('profile', '—')} | {p.get('particles', '—')} "
                     f"| {_num(m.get('ate_rmse_m'))} | {_num(m.get('ate_rmse_aligned_m'))} | {_num(m.get('map_f1'))} "
                     f"| {_num(m.get('dr_ate_rmse_m'), 2)} | {_num(m.get('wall_s'), 1)} | {_num(m.get('realtime_factor'), 1)} |")
    profiles = list(dict.fromkeys(str(p.get("profile")) for p in variants.values()))
    counts = sorted({int(p["particles"]) for p in variants.values() if p.get("particles") is not None})
    if len(counts) < 2:
        return lines + [""]
    by = {(ds, str(variants[v].get("profile")), variants[v].get("particles")): m for (ds, v), m in runs.items() if v in variants}
    arrow = " → ".join(str(n) for n in counts)
    lines += ["", f"### {arrow} particles, the study's comparison", "",
              "| data set | " + " | ".join(f"{p}: ATE (m) {arrow} | {p}: map F1 {arrow}" for p in profiles) + " |",
              "|---" * (1 + 2 * len(profiles)) + "|"]
    for ds in dict.fromkeys(ds for ds, _ in runs):
        cells = []
        for profile in profiles:
            for key in ("ate_rmse_m", "map_f1"):
                cells.append(" → ".join(_num(by.get((ds, profile, n), {}).get(key)) for n in counts))
        lines.append(f"| {ds} | " + " | ".join(cells) + " |")
    return lines + [""]


def benchmark_table(runs: Runs) -> list[str]:
    """Relation errors of every method on every log, then the published systems on the same logs.

    Parameters
    ----------
    runs : {(log, variant): metrics}
        Chapter 8's runs (``<method>_relations_trans_mean_m`` … ``_used``, ``<method>_wall_s``,
        ``<method>_realtime_factor``, and ``odometry_trans_mean_m`` / ``_std_m`` / ``odometry_relations_used``
        for odometry over the whole log).
    """
    lines = ["| log | method | translational error (m) | rotational error (deg) | relations | wall (s) | × real time |",
             "|---" * 7 + "|"]
    logs = list(dict.fromkeys(ds for ds, _ in runs))
    for (log, variant), m in runs.items():
        label = log + (f" ({variant})" if variant else "")
        for method in BENCHMARK_METHODS:
            if method == "odometry":
                trans = _pm(m.get("odometry_trans_mean_m"), m.get("odometry_trans_std_m"))
                rot, used, wall, rt = "—", m.get("odometry_relations_used"), None, None
            else:
                pre = f"{method}_relations_"
                if pre + "trans_mean_m" not in m:
                    continue
                trans = _pm(m.get(pre + "trans_mean_m"), m.get(pre + "trans_std_m"))
                rot = _pm(m.get(pre + "rot_mean_deg"), m.get(pre + "rot_std_deg"), 2)
                used, wall, rt = m.get(pre + "used"), m.get(f"{method}_wall_s"), m.get(f"{method}_realtime_factor")
            lines.append(f"| [{label}](data/{log}.md) | pfslam: {method} | {trans} | {rot} "
                         f"| {'—' if used is None else int(used)} | {_num(wall, 1)} | {_num(rt, 1)} |")
    for log in logs:
        for system, p in PUBLISHED.get(log, {}).items():
            lines.append(f"| {log} | published: {system} | {_pm(p.trans_mean_m, p.trans_std_m)} "
                         f"| {_pm(p.rot_mean_deg, p.rot_std_deg, 2)} | all | — | — |")
    return lines + [""]
