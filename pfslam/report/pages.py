"""The report's pages: a paragraph per data set written from its runs' metrics, the figures that
matter with their captions (:mod:`.captions`), and the summary page whose every number names its run.

:class:`Run` is one execution of a chapter for the report (chapter, data set, variant, parameters and
what it recorded). :func:`dataset_paragraph` says in words what went right and wrong on one data set,
against which baseline: the filter's ATE against dead reckoning's, its map against the map drawn with
the same scans at the true poses, one particle count against another, one profile against another,
and on a real log the benchmark's relation errors against odometry's and the published systems'.
Every number in it is a metric of a run it names. :func:`dataset_page` and :func:`summary_page`
return the blocks that :func:`pfslam.report.numbers.render_page` writes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .captions import CAPTIONS, caption_for, report_metric
from .numbers import Block, Cell, Source, Table, format_value, metric_label, text
from .outputs import load_metrics


@dataclass(frozen=True)
class Run:
    """One report execution of a chapter and what it recorded.

    ``parameters`` are the chapter's defaults with the run's own values over them; ``metrics`` and
    ``measurements`` are its ``metrics.json`` and ``measurements.json``.
    """

    chapter: str
    title: str
    dataset: str
    variant: str
    parameters: Mapping[str, Any]
    run_dir: Path
    metrics: Mapping[str, float] = field(default_factory=dict)
    measurements: Mapping[str, float] = field(default_factory=dict)

    @classmethod
    def load(cls, chapter: str, title: str, dataset: str, variant: str, parameters: Mapping[str, Any],
             run_dir: str | Path) -> Run:
        d = Path(run_dir)
        return cls(chapter, title, dataset, variant, dict(parameters), d, load_metrics(d), load_metrics(d, "measurements.json"))

    @property
    def name(self) -> str:
        return self.chapter + (f"--{self.variant}" if self.variant else "")

    @property
    def number(self) -> int | None:
        """The chapter's number (``07_full_filter`` -> 7), or ``None``."""
        head = self.chapter.split("_", 1)[0]
        return int(head) if head.isdigit() else None

    def get(self, key: str) -> float | None:
        v = self.metrics.get(key, self.measurements.get(key))
        return None if v is None or not math.isfinite(v) else float(v)

    def source(self, key: str) -> Source:
        file = "metrics.json" if key in self.metrics else "measurements.json"
        return Source(key, str(self.run_dir), file)

    def cell(self, key: str) -> Cell:
        """The metric as a table cell with its source (``—`` when not recorded)."""
        v = self.get(key)
        return Cell(format_value(key, v), (self.source(key),) if v is not None else ())

    def pm(self, mean: str, std: str) -> Cell:
        """``mean ± std`` of two metrics, each with its source."""
        if self.get(mean) is None or self.get(std) is None:
            return text("—")
        return Cell(f"{format_value(mean, self.get(mean))} ± {format_value(std, self.get(std))}",
                    (self.source(mean), self.source(std)))

    def describe(self) -> str:
        """The run in words: chapter, data set, profile, particles, scans (counts from its metrics)."""
        parts = [f"chapter {self.number}" if self.number is not None else self.chapter, self.dataset]
        profile = self.parameters.get("profile")
        if isinstance(profile, str) and (self.variant or "particles" in self.metrics):  # a run of a filter
            parts.append(f"profile `{profile}`")
        n = self.get("particles")
        if n is not None:
            parts.append(f"{format_value('particles', n)} particles")
        scans = self.get("scans")
        if scans is not None:
            parts.append(f"{format_value('scans', scans)} scans")
        elif self.variant:
            parts.append(f"variant {self.variant}")
        return ", ".join(parts)


# ----------------------------------------------------------------------------------------------------
# The paragraph


def _m(v: float) -> str:
    """A distance for a sentence: millimetres below 5 cm, else metres.

    >>> _m(0.00707), _m(0.0333), _m(0.22), _m(2.46)
    ('7.1 mm', '33.3 mm', '0.220 m', '2.46 m')
    """
    if v < 0.05:
        return f"{1000 * v:.1f} mm"
    return f"{v:.3f} m" if v < 1 else f"{v:.2f} m"


def _by_chapter(runs: Sequence[Run], chapter: str) -> list[Run]:
    return [r for r in runs if r.chapter == chapter]


def _filter_runs(runs: Sequence[Run]) -> list[Run]:
    return [r for r in _by_chapter(runs, "07_full_filter") if r.get("ate_rmse_m") is not None]


def _profile(r: Run) -> str:
    return str(r.parameters.get("profile", "?"))


def _particles(r: Run) -> str:
    n = r.get("particles")
    return "?" if n is None else format_value("particles", n)


def thor_paragraph(dataset: str, runs: Sequence[Run]) -> str:
    """What went right and wrong on a simulated data set (chapters 1, 7 and 10), in words.

    The first full-filter run (chapter 7's first report variant) is the lead; its ATE is set against
    dead reckoning's, its map F1 against the map from the true poses (``truth_map_f1``), and the other
    runs against it: the same profile at another particle count, then other profiles. Sentences whose
    metrics were not recorded are left out.
    """
    out: list[str] = []
    problem = next(iter(_by_chapter(runs, "01_problem")), None)
    ff = _filter_runs(runs)
    lead = ff[0] if ff else None
    scans = (problem.get("scans") if problem else None) or (lead.get("scans") if lead else None)
    duration = problem.get("duration_s") if problem else None
    if scans is not None:
        length = f" over {duration / 60:.0f} minutes" if duration is not None else ""
        out.append(f"`{dataset}` is a simulated THOR walk of {format_value('scans', scans)} scans{length}, with ground truth.")
    dr = (lead.get("dr_ate_rmse_m") if lead else None) or (problem.get("dead_reckoning_ate_m") if problem else None)
    if lead is None:
        if dr is not None:
            out.append(f"Dead reckoning alone is {_m(dr)} off the true path (ATE RMSE).")
        out.append("No full-filter run was made on it.")
        return " ".join(out)
    ate = lead.get("ate_rmse_m")
    assert ate is not None
    who = f"the `{_profile(lead)}` profile and {_particles(lead)} particles"
    if dr is None:
        out.append(f"With {who} the filter's trajectory is {_m(ate)} off the truth (ATE RMSE).")
    elif ate >= dr:
        out.append(f"With {who} the filter went wrong: its trajectory is {_m(ate)} off the truth (ATE RMSE), no better "
                   f"than dead reckoning's {_m(dr)}; the error over time below shows where it lost its way.")
    elif ate > 0.25 * dr:
        out.append(f"With {who} the filter's trajectory is {_m(ate)} off the truth (ATE RMSE), only "
                   f"{100 * (1 - ate / dr):.0f} % less than dead reckoning's {_m(dr)}: it corrected the drift for a "
                   "while and then lost it (see the error over time).")
    else:
        out.append(f"With {who} the filter's trajectory is {_m(ate)} off the truth (ATE RMSE), {dr / ate:.0f} times "
                   f"less than dead reckoning's {_m(dr)}.")
    f1, f1_true = lead.get("map_f1"), lead.get("truth_map_f1")
    if f1 is not None and f1_true is not None:
        if abs(f1 - f1_true) <= 0.005:
            out.append(f"Its map scores F1 {f1:.3f} against the true occupancy grid, as good as the map drawn from the "
                       f"same scans at the true poses ({f1_true:.3f}).")
        elif f1 > f1_true:
            out.append(f"Its map scores F1 {f1:.3f} against the true occupancy grid, no less than the {f1_true:.3f} of "
                       "the map drawn from the same scans at the true poses: F1 counts walls, not poses, and the "
                       "filter picks the poses under which each scan agrees with the map so far, so its walls stay "
                       "thin even where a scan itself is off (timing, head angles).")
        else:
            out.append(f"Its map scores F1 {f1:.3f} against the true occupancy grid, below the {f1_true:.3f} of the "
                       "map drawn from the same scans at the true poses: the difference is what the pose error costs "
                       "the map.")
    elif f1 is not None:
        out.append(f"Its map scores F1 {f1:.3f} against the true occupancy grid.")
    for r in ff[1:]:
        other = r.get("ate_rmse_m")
        assert other is not None
        if _profile(r) == _profile(lead):
            if abs(other - ate) <= max(0.1 * ate, 0.002):
                verdict = "about the same: more particles buy nothing here"
            elif other < ate:
                verdict = f"{100 * (1 - other / ate):.0f} % less"
            else:
                verdict = f"{100 * (other / ate - 1):.0f} % more"
            out.append(f"With {_particles(r)} particles the ATE is {_m(other)}, {verdict} (one seed each: chapter 11 "
                       "shows how much seeds alone move it).")
        else:
            ratio = other / ate
            cmp = (f"{ratio:.0f} times the error of `{_profile(lead)}`" if ratio >= 2 else
                   f"{100 * (ratio - 1):.0f} % more than `{_profile(lead)}`" if ratio > 1 else
                   f"{100 * (1 - ratio):.0f} % less than `{_profile(lead)}`")
            dr_cmp = "" if dr is None or other < dr else ", no better than dead reckoning"
            out.append(f"The `{_profile(r)}` profile with {_particles(r)} particles ends at {_m(other)}: {cmp}{dr_cmp}.")
    for r in _by_chapter(runs, "10_texture"):
        pf, pt = r.get("psnr_filter_db"), r.get("psnr_true_db")
        if pf is None or pt is None:
            continue
        gap = pt - pf
        how = ("as sharp as from the true poses" if gap < 1 else
               "the pose error paints rooms over each other" if gap > 6 else
               "the pose error leaves seams along the pattern's edges")
        out.append(f"The floor's texture map from the filter's poses scores {pf:.1f} dB PSNR against {pt:.1f} dB "
                   f"from the true poses: {how}.")
    return " ".join(out)


BENCHMARK_METHODS = ("study", "best", "benchmark")
"""pfslam's profiles that chapter 8 scores on a real log."""


def benchmark_paragraph(log: str, runs: Sequence[Run]) -> str:
    """What went right and wrong on a real Freiburg log (chapter 8), against odometry and the published systems."""
    from ..eval.published import PUBLISHED

    bench = _by_chapter(runs, "08_benchmark")
    if not bench:
        return f"`{log}` has no benchmark run."
    r = bench[0]
    out = [f"`{log}` is a real log of the Freiburg SLAM benchmark. It has no ground truth: the errors are those of "
           "the benchmark's hand-checked relations between poses (mean ± standard deviation)."]
    odo = r.get("odometry_trans_mean_m")
    scored: dict[str, float] = {}
    for m in BENCHMARK_METHODS:
        v = r.get(f"{m}_relations_trans_mean_m")
        if v is not None:
            scored[m] = v
    if odo is not None:
        out.append(f"Odometry alone is off by {_m(odo)} per relation.")
    if scored:
        best = min(scored, key=lambda m: scored[m])
        t = scored[best]
        used = r.get(f"{best}_relations_used")
        over = f" over {format_value('relations', used)} relations" if used is not None else ""
        vs = ""
        if odo is not None:
            vs = f", {odo / t:.0f} times less than odometry" if t < odo else ", no better than odometry"
        out.append(f"pfslam's best here is the `{best}` profile at {_m(t)}{over}{vs}.")
        for m, v in scored.items():
            if m != best:
                out.append(f"The `{m}` profile reaches {_m(v)}" + (", worse than odometry." if odo is not None and v >= odo else "."))
        published = PUBLISHED.get(log, {})
        if published:
            lo = min(published.items(), key=lambda kv: kv[1].trans_mean_m)
            hi = max(published.items(), key=lambda kv: kv[1].trans_mean_m)
            if t < lo[1].trans_mean_m:
                where = "below every published system listed"
            elif t > hi[1].trans_mean_m:
                where = "above every published system listed"
            else:
                beaten = [s for s, p in published.items() if p.trans_mean_m > t]
                where = "better than " + ", ".join(beaten) + ", worse than the rest"
            out.append(f"Published on the same log: from {_m(lo[1].trans_mean_m)} ({lo[0]}) to {_m(hi[1].trans_mean_m)} "
                       f"({hi[0]}); `{best}` is {where}.")
    return " ".join(out)


def dataset_paragraph(dataset: str, runs: Sequence[Run]) -> str:
    """The paragraph at the top of a data set's page: a real log's (chapter 8) or a simulated one's."""
    if _by_chapter(runs, "08_benchmark"):
        return benchmark_paragraph(dataset, runs)
    return thor_paragraph(dataset, runs)


# ----------------------------------------------------------------------------------------------------
# The data-set page


def _figures(runs_here: Sequence[Run], all_runs: Sequence[Run], dataset: str) -> list[tuple[Run, Path]]:
    """The figures the page of ``dataset`` shows: of each chapter's first run on it (its first variant),
    and of runs elsewhere whose captions place a figure here (a figure of another log)."""
    shown: list[tuple[Run, Path]] = []
    first: dict[str, Run] = {}
    for r in all_runs:
        if r.dataset == dataset:
            first.setdefault(r.chapter, r)
    for r in all_runs:
        order = list(CAPTIONS.get(r.chapter, {}))  # the caption table's order: the main figure first
        pngs = sorted((r.run_dir / "figures").glob("*.png"), key=lambda p: (order.index(p.stem) if p.stem in order else len(order), p.stem))
        for png in pngs:
            cap = caption_for(r.chapter, png.stem)
            target = cap.page_for(r.dataset, r.parameters)
            if target != dataset:
                continue
            if r.dataset == dataset and first.get(r.chapter) is not r:
                continue  # the other variants' numbers are in the tables; their figures would repeat
            if r.dataset != dataset and any(s.chapter == r.chapter and s.dataset != dataset for s, _ in shown):
                continue  # a figure of this log from another data set's run: once
            shown.append((r, png))
    return shown


def _metric_keys(runs: Sequence[Run]) -> list[str]:
    keys = sorted({k for r in runs for k in (*r.metrics, *r.measurements) if report_metric(r.chapter, k)})
    return keys


def metric_tables(runs: Sequence[Run], label: Any = None) -> list[Table]:
    """The metrics of runs of one chapter, one row per metric and one column per run (at most 9 a table)."""
    keys = _metric_keys(runs)
    if not keys:
        return []
    name = label or (lambda r: r.variant or r.dataset)
    tables = []
    for start in range(0, len(runs), 9):
        chunk = runs[start : start + 9]
        t = Table(["metric", *[name(r) for r in chunk]])
        for k in keys:
            t.add([text(metric_label(k)), *[r.cell(k) for r in chunk]])
        tables.append(t)
    return tables


def _parameters(r: Run) -> str:
    shown = {k: v for k, v in r.parameters.items() if k != "dataset"}
    return ", ".join(f"`{k} = {v!r}`" for k, v in shown.items()) or "its defaults"


def dataset_page(dataset: str, runs: Sequence[Run], titles: Mapping[str, str], figure_dir: str) -> tuple[list[Block], list[tuple[Path, str]]]:
    """The blocks of a data set's page and the figures to copy, ``(source PNG, name under figure_dir)``.

    ``runs`` are all report runs (a figure of this data set can come from another's run); ``titles``
    the chapters' titles by name, in book order.
    """
    here = [r for r in runs if r.dataset == dataset]
    blocks: list[Block] = [f"# {dataset}", "", dataset_paragraph(dataset, here), ""]
    copies: list[tuple[Path, str]] = []
    figures = _figures(here, runs, dataset)
    for chapter, title in titles.items():
        figs = [(r, p) for r, p in figures if r.chapter == chapter]
        if not figs:
            continue
        blocks += [f"## {title}", ""]
        for r, png in figs:
            name = f"{r.name}--{png.stem}.png" if r.dataset == dataset else f"{r.dataset}--{r.name}--{png.stem}.png"
            copies.append((png, name))
            cap = caption_for(r.chapter, png.stem).text
            blocks += [f"```{{figure}} {figure_dir}/{name}", f":alt: {cap}", ":width: 100%", "",
                       f"{cap} ({r.describe()})", "```", ""]
    blocks += ["## The numbers", "", "Every metric the chapters recorded on this data set, one column per run "
               "(the runs are listed at the end of the page).", ""]
    for chapter, title in titles.items():
        chapter_runs = [r for r in here if r.chapter == chapter]
        tables = metric_tables(chapter_runs)
        if tables:
            blocks += [f"### {title}", ""]
            blocks += tables
    blocks += ["## The runs", ""]
    for r in here:
        blocks.append(f"- **{r.name}**: chapter *{r.title}* ({r.describe()}), executed with {_parameters(r)}.")
    blocks.append("")
    return blocks, copies

