"""The report's summary page: a table or two per chapter, every number read from the run it names.

:func:`summary_page` returns the blocks that :func:`pfslam.report.numbers.render_page` writes as
``_generated/report/index.md`` (with its ``.sources.json``, which :func:`pfslam.report.numbers.check_page`
and the tests read back). Chapter 7's full-filter runs and chapter 8's benchmark runs have tables of
their own (:data:`SUMMARY_TABLES`); any other chapter's metrics go in one column per run. Each row or
column names its run by data set and, where the chapter has them, profile, particles and scans, all
read from the run's own metrics; no table has more than 10 columns.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from .numbers import Block, Cell, Source, Table, numbers_in, text
from .pages import BENCHMARK_METHODS, Run, _profile, metric_tables



def _link(r: Run) -> Cell:
    return text(f"[{r.dataset}](data/{r.dataset}.md)")


def full_filter_tables(runs: Sequence[Run]) -> list[Block]:
    """Chapter 7's runs: accuracy, time, and the same profile at two particle counts side by side."""
    if not runs:
        return []
    acc = Table(["data set", "profile", "particles", "scans", "ATE (m)", "ATE, aligned (m)", "map F1",
                 "map F1, true poses", "dead reckoning ATE (m)"])
    time = Table(["data set", "profile", "particles", "scans", "wall (s)", "× real time"])
    for r in runs:
        who = [_link(r), text(_profile(r)), r.cell("particles"), r.cell("scans")]
        acc.add(who + [r.cell(k) for k in ("ate_rmse_m", "ate_rmse_aligned_m", "map_f1", "truth_map_f1", "dr_ate_rmse_m")])
        time.add(who + [r.cell("wall_s"), r.cell("realtime_factor")])
    blocks: list[Block] = ["### Accuracy against the ground truth", "", acc, "### Time", "",
                           "Machine-dependent: measured, never compared with references.", "", time]
    pairs = Table(["data set", "profile", "particles", "ATE (m)", "map F1", "particles", "ATE (m)", "map F1"])
    groups: dict[tuple[str, str], list[Run]] = {}
    for r in runs:
        groups.setdefault((r.dataset, _profile(r)), []).append(r)
    for (_, _), rs in groups.items():
        rs = sorted((r for r in rs if r.get("particles") is not None), key=lambda r: r.get("particles") or 0)
        if len(rs) >= 2:
            lo, hi = rs[0], rs[-1]
            pairs.add([_link(lo), text(_profile(lo)), lo.cell("particles"), lo.cell("ate_rmse_m"), lo.cell("map_f1"),
                       hi.cell("particles"), hi.cell("ate_rmse_m"), hi.cell("map_f1")])
    if pairs.rows:
        blocks += ["### Fewer and more particles, the study's comparison", "", pairs]
    return blocks


def benchmark_tables(runs: Sequence[Run]) -> list[Block]:
    """Chapter 8's runs: relation errors of odometry and each profile, then the published systems."""
    from ..eval.published import PUBLISHED

    if not runs:
        return []
    t = Table(["log", "method", "particles", "scans", "translational error (m)", "rotational error (deg)",
               "relations", "wall (s)", "× real time"])
    dash = text("—")
    for r in runs:
        t.add([_link(r), text("odometry"), dash, r.cell("scans"), r.pm("odometry_trans_mean_m", "odometry_trans_std_m"),
               dash, r.cell("odometry_relations_used"), dash, dash])
        for m in BENCHMARK_METHODS:
            pre = f"{m}_relations_"
            if r.get(pre + "trans_mean_m") is None:
                continue
            t.add([_link(r), text(f"pfslam: {m}"), r.cell(f"{m}_particles"), r.cell("scans"),
                   r.pm(pre + "trans_mean_m", pre + "trans_std_m"), r.pm(pre + "rot_mean_deg", pre + "rot_std_deg"),
                   r.cell(pre + "used"), r.cell(f"{m}_wall_s"), r.cell(f"{m}_realtime_factor")])
    for log in dict.fromkeys(r.dataset for r in runs):
        for system, p in PUBLISHED.get(log, {}).items():
            def pub(field: str) -> Source:
                return Source(field, published=(log, system, field))

            name_sources = tuple(Source("name", published=(log, system, "name")) for _ in numbers_in(system))
            rot = (Cell(f"{p.rot_mean_deg:.2f} ± {p.rot_std_deg:.2f}", (pub("rot_mean_deg"), pub("rot_std_deg")))
                   if p.rot_mean_deg is not None and p.rot_std_deg is not None else dash)
            t.add([text(log), Cell(f"published: {system}", name_sources), dash, dash,
                   Cell(f"{p.trans_mean_m:.3f} ± {p.trans_std_m:.3f}", (pub("trans_mean_m"), pub("trans_std_m"))),
                   rot, text("all"), dash, dash])
    return [t]


def generic_tables(runs: Sequence[Run]) -> list[Block]:
    """A chapter without a table of its own: its metrics, one column per run."""
    def label(r: Run) -> str:
        return r.dataset + (f" ({r.variant})" if r.variant else "")

    return list(metric_tables(runs, label))


SUMMARY_TABLES = {"07_full_filter": full_filter_tables, "08_benchmark": benchmark_tables}
"""Chapters whose runs get tables of their own on the summary page."""


def summary_page(runs: Sequence[Run], titles: Mapping[str, str], missing: Sequence[tuple[str, str]] = ()) -> list[Block]:
    """The summary page: for each chapter with report runs, tables whose every number names its run.

    ``missing``: ``(chapter title, data folder)`` of chapters skipped for want of data.
    """
    blocks: list[Block] = [
        "# Report", "",
        "`make report` executes the chapters once per data set (and per variant where a chapter has them); these "
        "tables gather what they recorded. Each row or column names its run — the data set, and where the chapter "
        "has them the profile, the particle count and the scans, all read from the run's own metrics — and each "
        "data set has a page of its own with a paragraph on what went right and wrong, the figures that matter and "
        "every metric. A test checks every number here against the run it names.", ""]
    for chapter, title in titles.items():
        rs = [r for r in runs if r.chapter == chapter]
        if not rs:
            continue
        tables = SUMMARY_TABLES.get(chapter, generic_tables)(rs)
        if tables:
            blocks += [f"## {title}", ""] + tables
    for title, folder in missing:
        blocks += [f"```{{admonition}} {title}: real data not found", ":class: warning",
                   f"Put the data at `{folder}` and run `make report DATA_DIR=/path/to/data`.", "```", ""]
    return blocks
