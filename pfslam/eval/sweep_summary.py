"""The summary of a sweep (``pfslam sweep summary RESULTS``): per cell, and against a baseline.

A *cell* is a configuration on a data set; its runs differ by seed. Per cell and metric
:func:`cells` gives the number of runs, the mean, the median and a percentile-bootstrap 95 % interval of
the mean (resampling the runs). :func:`effects` compares each configuration with a baseline on each
data set, paired by seed: the mean of ``metric(config, seed) − metric(baseline, seed)`` with a
paired-bootstrap 95 % interval (resampling the seeds that both have). Every bootstrap draws from
``numpy.random.default_rng(seed)`` with an explicit seed, so a summary is reproducible.

:func:`markdown`, :func:`html` and :func:`figure` write them down; only runs whose status is ``ok``
count, and the number that failed is reported beside.
"""

from __future__ import annotations

import argparse
import html as html_lib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    import pyarrow as pa
    from matplotlib.figure import Figure

#: Metrics a summary looks for, in this order, with a short label and whether lower is better.
KNOWN_METRICS: dict[str, tuple[str, bool]] = {
    "ate_rmse_m": ("ATE RMSE (m)", True),
    "map_f1": ("map F1", False),
    "relations_trans_mean_m": ("relation error, translation (m)", True),
    "relations_rot_mean_deg": ("relation error, rotation (°)", True),
}


def bootstrap_mean_ci(values: Sequence[float] | NDArray[np.float64], rng: np.random.Generator, n_boot: int = 10_000,
                      level: float = 0.95) -> tuple[float, float]:
    """Percentile-bootstrap interval of the mean of ``values``.

    Parameters
    ----------
    values : (n,) array of float
        One value per run (NaN are an error: a summary drops failed runs before).
    rng : numpy.random.Generator
    n_boot : int
        Resamples, each of ``n`` values drawn with replacement.
    level : float
        Coverage (0.95: the 2.5 % and 97.5 % quantiles of the resampled means).

    Returns
    -------
    (low, high) : tuple of float
        ``(x, x)`` for a single value; ``(nan, nan)`` for none.

    Examples
    --------
    >>> lo, hi = bootstrap_mean_ci([1.0, 2.0, 3.0, 4.0], np.random.default_rng(0))
    >>> 1.0 <= lo < 2.5 < hi <= 4.0
    True
    >>> bootstrap_mean_ci([5.0], np.random.default_rng(0))
    (5.0, 5.0)
    """
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return float("nan"), float("nan")
    if not np.all(np.isfinite(x)):
        raise ValueError("bootstrap_mean_ci needs finite values")
    if x.size == 1:
        return float(x[0]), float(x[0])
    idx = rng.integers(0, x.size, size=(n_boot, x.size))
    means = x[idx].mean(axis=1)
    a = (1.0 - level) / 2
    lo, hi = np.quantile(means, [a, 1.0 - a])
    return float(lo), float(hi)


@dataclass(frozen=True)
class Cell:
    """One configuration on one data set, for one metric."""

    config_name: str
    dataset: str
    metric: str
    n: int
    mean: float
    median: float
    ci_low: float
    ci_high: float
    failed: int


@dataclass(frozen=True)
class Effect:
    """A configuration against the baseline on one data set, for one metric, paired by seed."""

    config_name: str
    baseline: str
    dataset: str
    metric: str
    pairs: int
    mean_diff: float
    ci_low: float
    ci_high: float


def _rows(table: pa.Table) -> list[dict[str, Any]]:
    return table.to_pylist()


def metrics_in(table: pa.Table) -> list[str]:
    """The known metrics that have at least one value in ``table``, in :data:`KNOWN_METRICS` order."""
    names = set(table.column_names)
    return [m for m in KNOWN_METRICS if m in names and table.column(m).null_count < table.num_rows]


def _order(rows: list[dict[str, Any]], key: str) -> list[str]:
    return list(dict.fromkeys(r[key] for r in rows))


def cells(table: pa.Table, metrics: Sequence[str] | None = None, n_boot: int = 10_000, seed: int = 0) -> list[Cell]:
    """Mean, median and bootstrap 95 % interval per configuration × data set × metric.

    Configurations and data sets keep the order of their first row (the table is sorted by run id, so
    the order is that of the spec only when the caller sorts; the summary sorts by name).
    """
    rng = np.random.default_rng(seed)
    rows = _rows(table)
    metrics = list(metrics) if metrics is not None else metrics_in(table)
    out: list[Cell] = []
    for cfg in sorted(_order(rows, "config_name")):
        for ds in sorted(_order(rows, "dataset")):
            mine = [r for r in rows if r["config_name"] == cfg and r["dataset"] == ds]
            if not mine:
                continue
            ok = [r for r in mine if r["status"] == "ok"]
            for m in metrics:
                x = np.array([r[m] for r in ok if r.get(m) is not None], dtype=np.float64)
                if x.size == 0 and not [r for r in mine if r["status"] != "ok"]:
                    continue  # a metric this data set does not have
                lo, hi = bootstrap_mean_ci(x, rng, n_boot)
                out.append(Cell(cfg, ds, m, int(x.size), float(x.mean()) if x.size else float("nan"),
                                float(np.median(x)) if x.size else float("nan"), lo, hi, len(mine) - len(ok)))
    return out


def effects(table: pa.Table, baseline: str, metrics: Sequence[str] | None = None, n_boot: int = 10_000,
            seed: int = 0) -> list[Effect]:
    """Each configuration minus ``baseline`` per data set and metric, paired by seed, with a
    paired-bootstrap 95 % interval of the mean difference (seeds resampled together)."""
    rng = np.random.default_rng(seed)
    rows = [r for r in _rows(table) if r["status"] == "ok"]
    if baseline not in {r["config_name"] for r in rows}:
        raise KeyError(f"baseline {baseline!r} has no finished run; configurations: {sorted({r['config_name'] for r in rows})}")
    metrics = list(metrics) if metrics is not None else metrics_in(table)
    out: list[Effect] = []
    for ds in sorted(_order(rows, "dataset")):
        base = {r["seed"]: r for r in rows if r["config_name"] == baseline and r["dataset"] == ds}
        for cfg in sorted(_order(rows, "config_name")):
            if cfg == baseline:
                continue
            mine = {r["seed"]: r for r in rows if r["config_name"] == cfg and r["dataset"] == ds}
            for m in metrics:
                seeds = sorted(s for s in mine if s in base and mine[s].get(m) is not None and base[s].get(m) is not None)
                if not seeds:
                    continue
                d = np.array([mine[s][m] - base[s][m] for s in seeds], dtype=np.float64)
                lo, hi = bootstrap_mean_ci(d, rng, n_boot)
                out.append(Effect(cfg, baseline, ds, m, len(seeds), float(d.mean()), lo, hi))
    return out


def seed_table(table: pa.Table, baseline: str, datasets: Sequence[str], metric: str = "relations_trans_mean_m",
               order: Sequence[str] | None = None) -> tuple[list[str], list[list[str]]]:
    """Per configuration (rows) and data set (column pairs): the median of ``metric`` over the seeds, each
    seed's value in brackets, and the ratio of that median to the baseline's over the same seeds.

    A ratio above 2 is marked ``**…**`` (the issue's rule for a sensitivity table: no setting may more than
    double an error); a cell without finished runs reads "not run".

    Parameters
    ----------
    table : pyarrow.Table
        Sweep results (:func:`pfslam.eval.sweep.read_results`).
    baseline : str
        The configuration the ratios are taken against.
    datasets : sequence of str
    metric : str
    order : sequence of str, optional
        Row order (e.g. the spec's configurations); default: first appearance.

    Returns
    -------
    head : list of str
    body : list of list of str
    """
    rows = [r for r in _rows(table) if r["status"] == "ok" and r.get(metric) is not None]
    value = {(r["config_name"], r["dataset"], int(r["seed"])): float(r[metric]) for r in rows}
    names = list(order) if order is not None else _order(rows, "config_name")
    unit = KNOWN_METRICS.get(metric, (metric, True))[0]
    head = ["configuration"] + [h for d in datasets for h in (f"{d}: {unit}", "×")]
    body = []
    for name in names:
        row = [name]
        for d in datasets:
            seeds = sorted(s for (n, dd, s) in value if n == name and dd == d and (baseline, d, s) in value)
            if not seeds:
                row += ["not run", ""]
                continue
            e = float(np.median([value[(name, d, s)] for s in seeds]))
            ratio = e / float(np.median([value[(baseline, d, s)] for s in seeds]))
            each = " (" + " / ".join(f"{value[(name, d, s)]:.3f}" for s in seeds) + ")" if len(seeds) > 1 else ""
            row += [f"{e:.4f}{each}", f"**{ratio:.2f}**" if ratio > 2 else f"{ratio:.2f}"]
        body.append(row)
    return head, body


def _fmt(x: float) -> str:
    return "–" if not np.isfinite(x) else f"{x:.4g}"


def _cell_rows(cs: Sequence[Cell]) -> tuple[list[str], list[list[str]]]:
    head = ["configuration", "data set", "metric", "runs", "mean", "median", "95 % interval", "failed"]
    body = [[c.config_name, c.dataset, KNOWN_METRICS.get(c.metric, (c.metric, True))[0], str(c.n), _fmt(c.mean),
             _fmt(c.median), f"[{_fmt(c.ci_low)}, {_fmt(c.ci_high)}]", str(c.failed)] for c in cs]
    return head, body


def _effect_rows(es: Sequence[Effect]) -> tuple[list[str], list[list[str]]]:
    head = ["configuration", "data set", "metric", "paired seeds", "mean difference", "95 % interval"]
    body = [[e.config_name, e.dataset, KNOWN_METRICS.get(e.metric, (e.metric, True))[0], str(e.pairs),
             f"{e.mean_diff:+.4g}", f"[{e.ci_low:+.4g}, {e.ci_high:+.4g}]"] for e in es]
    return head, body


def markdown_table(head: list[str], body: list[list[str]]) -> str:
    """A Markdown table of a header and rows of strings (``|`` in a cell escaped)."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    return "\n".join(lines)


def markdown(cs: Sequence[Cell], es: Sequence[Effect] | None = None, baseline: str | None = None,
             n_boot: int = 10_000, seed: int = 0) -> str:
    """The summary as Markdown: the cells, then (with a baseline) the effects."""
    out = [f"Per configuration and data set over seeds: mean, median and a percentile-bootstrap 95 % interval "
           f"of the mean ({n_boot} resamples, rng seed {seed}).", "", markdown_table(*_cell_rows(cs))]
    if es:
        out += ["", f"Against `{baseline}`, paired by seed: mean difference (configuration − baseline) and a "
                    f"paired-bootstrap 95 % interval.", "", markdown_table(*_effect_rows(es))]
    return "\n".join(out) + "\n"


def _html_table(head: list[str], body: list[list[str]]) -> str:
    h = "".join(f"<th>{html_lib.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html_lib.escape(c)}</td>" for c in row) + "</tr>" for row in body)
    return f"<table>\n<thead><tr>{h}</tr></thead>\n<tbody>{b}</tbody>\n</table>"


def html(cs: Sequence[Cell], es: Sequence[Effect] | None = None, baseline: str | None = None, title: str = "sweep") -> str:
    """The summary as a small standalone HTML page."""
    parts = [f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{html_lib.escape(title)}</title></head><body>",
             f"<h1>{html_lib.escape(title)}</h1>", _html_table(*_cell_rows(cs))]
    if es:
        parts += [f"<h2>against {html_lib.escape(str(baseline))}</h2>", _html_table(*_effect_rows(es))]
    return "\n".join(parts + ["</body></html>"]) + "\n"


def figure(table: pa.Table, cs: Sequence[Cell], metrics: Sequence[str] | None = None) -> Figure:
    """One panel per metric: per data set, each configuration's runs (dots), mean and 95 % interval."""
    from matplotlib.figure import Figure

    metrics = list(metrics) if metrics is not None else list(dict.fromkeys(c.metric for c in cs))
    rows = [r for r in _rows(table) if r["status"] == "ok"]
    configs = sorted({c.config_name for c in cs if c.n > 0})
    datasets = sorted({c.dataset for c in cs if c.n > 0})
    fig = Figure(figsize=(max(4.0, 1.2 * len(datasets) * max(1, len(configs)) ** 0.5 + 2), 3.2 * len(metrics)), layout="constrained")
    axes = fig.subplots(len(metrics), 1, squeeze=False)[:, 0]
    width = 0.8 / max(1, len(configs))
    for ax, m in zip(axes, metrics):
        for j, cfg in enumerate(configs):
            xs, means, los, his = [], [], [], []
            for i, ds in enumerate(datasets):
                c = next((c for c in cs if c.config_name == cfg and c.dataset == ds and c.metric == m), None)
                if c is None or c.n == 0:
                    continue
                x = i - 0.4 + width * (j + 0.5)
                vals = [r[m] for r in rows if r["config_name"] == cfg and r["dataset"] == ds and r.get(m) is not None]
                ax.plot([x] * len(vals), vals, ".", color=f"C{j}", alpha=0.4, ms=4)
                xs.append(x)
                means.append(c.mean)
                los.append(c.mean - c.ci_low)
                his.append(c.ci_high - c.mean)
            ax.errorbar(xs, means, yerr=[los, his], fmt="o", color=f"C{j}", capsize=3, label=cfg)
        label, lower = KNOWN_METRICS.get(m, (m, True))
        ax.set_ylabel(label + (" ↓" if lower else " ↑"))
        ax.set_xticks(range(len(datasets)), datasets)
        ax.set_xlim(-0.5, len(datasets) - 0.5)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize="small", loc="best")
    axes[0].set_title("per run (dots); mean and bootstrap 95 % interval")
    return fig


@dataclass(frozen=True)
class Summary:
    """Everything :func:`summarize` computes."""

    cells: list[Cell]
    effects: list[Effect]
    baseline: str | None
    metrics: list[str]
    markdown: str


def summarize(results: str | os.PathLike[str] | pa.Table, baseline: str | None = None, metrics: Sequence[str] | None = None,
              n_boot: int = 10_000, seed: int = 0) -> Summary:
    """Cells and (with a baseline) effects of a results folder or table, and their Markdown."""
    from .sweep import read_results

    table = results if not isinstance(results, (str, os.PathLike)) else read_results(results)
    ms = list(metrics) if metrics is not None else metrics_in(table)
    cs = cells(table, ms, n_boot, seed)
    es = effects(table, baseline, ms, n_boot, seed) if baseline is not None else []
    return Summary(cs, es, baseline, ms, markdown(cs, es, baseline, n_boot, seed))


def _spec_baseline(results: Path) -> str | None:
    spec = results / "spec.toml"
    if not spec.is_file():
        return None
    from .sweep import load_spec

    return load_spec(spec).baseline


def main_summary(args: argparse.Namespace) -> int:
    """``pfslam sweep summary RESULTS``: print the Markdown, write ``summary.md``, ``summary.html``, ``summary.png``."""
    from .sweep import read_results

    results = Path(args.results_arg)
    table = read_results(results)
    if table.num_rows == 0:
        raise SystemExit(f"{results}: no finished runs")
    baseline = args.baseline if args.baseline is not None else (_spec_baseline(results) if results.is_dir() else None)
    s = summarize(table, baseline, args.metrics, args.bootstrap, args.seed)
    out = Path(args.summary_out) if args.summary_out is not None else (results if results.is_dir() else results.parent)
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.md").write_text(s.markdown)
    (out / "summary.html").write_text(html(s.cells, s.effects, baseline, title=f"sweep {results.name}"))
    figure(table, s.cells, s.metrics).savefig(out / "summary.png", dpi=110)
    print(s.markdown)
    print(f"-> {out / 'summary.md'}, summary.html, summary.png")
    return 0

