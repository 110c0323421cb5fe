"""Numbers on report pages: how a metric is printed, and where every printed number came from.

A report table is made of :class:`Cell` s; a cell that shows numbers carries one :class:`Source` per
number (the run's ``metrics.json`` or ``measurements.json`` and the key, or a published result).
:func:`render_page` writes the Markdown and, beside it, ``<page>.sources.json``: for every table,
row and cell, the sources of its numbers. :func:`check_page` reads both back and checks every
number on the page against the file it names — a number with no source, or one that differs from
its source beyond the digits shown, is a problem.

Formatting (:func:`format_value`): counts as integers with thousands separators (``12,886``, never
``1.289e+04``); metres to the millimetre, seconds to a tenth, degrees to a hundredth, dB to a tenth;
scores (F1, precision, recall, coverage) to three decimals. Units go in the header
(:func:`metric_label`), not in the cells.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

UNITS = {"_m": "m", "_s": "s", "_deg": "deg", "_rad": "rad", "_db": "dB", "_pct": "%"}
"""Metric-name suffix -> the unit printed in the header."""

DECIMALS = {"m": 3, "s": 1, "deg": 2, "rad": 3, "dB": 1, "%": 1}
"""Decimals shown per unit."""

SCORE_WORDS = ("f1", "precision", "recall", "coverage")
"""Metrics in [0, 1] that print with three decimals."""

COUNT_WORDS = ("scans", "particles", "used", "updates", "resampled", "frames", "relations", "dropped", "count")
"""A metric whose name ends in one of these is a count: printed as an integer."""

LABELS = {
    "ate_rmse_m": "ATE (m)",
    "ate_rmse_aligned_m": "ATE, aligned (m)",
    "final_pose_error_m": "final pose error (m)",
    "dr_ate_rmse_m": "dead reckoning ATE (m)",
    "dead_reckoning_ate_m": "dead reckoning ATE (m)",
    "map_f1": "map F1",
    "truth_map_f1": "map F1, true poses",
    "wall_s": "wall (s)",
    "realtime_factor": "× real time",
    "duration_s": "duration (s)",
    "psnr_true_db": "PSNR, true poses (dB)",
    "psnr_filter_db": "PSNR, filter (dB)",
    "delta_e_true": "ΔE, true poses",
    "delta_e_filter": "ΔE, filter",
    "coverage_filter": "floor coverage, filter",
}
"""Header labels of the common metrics (the others: the name in words, unit in brackets)."""

NUMBER = re.compile(r"(?<![\w.])[-−]?\d[\d,]*(?:\.\d+)?(?:e[-+]?\d+)?(?![\w])")
"""A number as printed on a page (``12,886``, ``0.033``, ``−1.5``); digits inside names (``data_0``) are not numbers."""


def unit_of(key: str) -> str | None:
    """The unit of a metric from its name's suffix (``ate_rmse_m`` -> ``m``), or ``None``."""
    for suffix, unit in UNITS.items():
        if key.endswith(suffix):
            return unit
    return None


def is_count(key: str) -> bool:
    """Whether a metric is a count (printed as an integer): its name ends in a count word."""
    last = key.rsplit("_", 1)[-1]
    return unit_of(key) is None and last in COUNT_WORDS


def metric_label(key: str) -> str:
    """The header of a metric: its label with the unit in brackets.

    >>> metric_label("ate_rmse_m"), metric_label("sim_ate_best_m"), metric_label("odometry_relations_used")
    ('ATE (m)', 'sim ate best (m)', 'odometry relations used')
    """
    if key in LABELS:
        return LABELS[key]
    unit = unit_of(key)
    words = key
    if unit is not None:
        words = key[: key.rfind("_")]
    parts: list[str] = []
    for w in words.split("_"):
        if parts and w.isdigit():
            parts[-1] += "_" + w  # a digit in a name stays in the name ("variant_2"), not a number on the page
        else:
            parts.append(w)
    words = " ".join(parts)
    return f"{words} ({unit})" if unit is not None else words


def format_value(key: str, value: float | None) -> str:
    """A metric as printed: by its kind (count, unit, score); ``—`` for a missing one.

    >>> format_value("scans", 12886.0), format_value("ate_rmse_m", 0.03332), format_value("wall_s", 86.74)
    ('12,886', '0.033', '86.7')
    >>> format_value("map_f1", 0.96753), format_value("realtime_factor", 3.21), format_value("x", 12886.0)
    ('0.968', '3.2', '12,886')
    >>> format_value("x", 0.000012), format_value("x", None), format_value("map_f1", 1.0), format_value("realtime_factor", 34.0)
    ('1.2e-05', '—', '1.000', '34.0')
    """
    if value is None or not math.isfinite(value):
        return "—"
    v = float(value)
    unit = unit_of(key)
    if is_count(key):
        return f"{round(v):,}"
    if unit is not None:
        return f"{v:,.{DECIMALS[unit]}f}"
    if key.rsplit("_", 1)[-1] in SCORE_WORDS or key.split("_", 1)[0] in SCORE_WORDS:
        return f"{v:.3f}"
    if key == "realtime_factor" or key.endswith("_realtime_factor"):
        return f"{v:,.1f}"
    if v.is_integer() and abs(v) < 1e15:
        return f"{round(v):,}"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    if v != 0 and abs(v) < 1e-3:
        return f"{v:.2g}"
    return f"{v:.4g}"


@dataclass(frozen=True)
class Source:
    """Where a printed number comes from: ``<run_dir>/<file>[key]``, or a published result."""

    key: str
    run_dir: str | None = None
    file: str = "metrics.json"
    published: tuple[str, str, str] | None = None  # (log, system, field) of pfslam.eval.published.PUBLISHED

    def to_json(self) -> dict[str, Any]:
        if self.published is not None:
            return {"published": list(self.published)}
        return {"file": str(Path(str(self.run_dir)) / self.file), "key": self.key}


@dataclass(frozen=True)
class Cell:
    """One table cell: its text and a source for each number in it, in order."""

    text: str
    sources: tuple[Source, ...] = ()


def text(s: str) -> Cell:
    """A cell without numbers (a name, a profile, a dash)."""
    return Cell(s)


@dataclass(frozen=True)
class Table:
    """A Markdown table: headers (no numbers in them) and rows of cells."""

    headers: Sequence[str]
    rows: list[list[Cell]] = field(default_factory=list)

    def __post_init__(self) -> None:
        if len(self.headers) > 10:
            raise ValueError(f"a report table has at most 10 columns, got {len(self.headers)}: {list(self.headers)}")

    def add(self, cells: Sequence[Cell]) -> None:
        if len(cells) != len(self.headers):
            raise ValueError(f"row of {len(cells)} cells in a table of {len(self.headers)} columns")
        self.rows.append(list(cells))

    def lines(self) -> list[str]:
        out = ["| " + " | ".join(self.headers) + " |", "|" + "---|" * len(self.headers)]
        out += ["| " + " | ".join(c.text for c in row) + " |" for row in self.rows]
        return out + [""]


Block = str | Table
"""A page is a list of Markdown lines and tables."""


def render_page(path: str | os.PathLike[str], blocks: Iterable[Block]) -> None:
    """Write ``path`` (Markdown) and ``<path>.sources.json`` (the sources of every table's numbers)."""
    lines: list[str] = []
    sources: list[list[list[list[dict[str, Any]]]]] = []
    for block in blocks:
        if isinstance(block, Table):
            lines += block.lines()
            sources.append([[[s.to_json() for s in c.sources] for c in row] for row in block.rows])
        else:
            lines.append(block)
    p = Path(path)
    p.write_text("\n".join(lines) + "\n")
    p.with_name(p.name + ".sources.json").write_text(json.dumps(sources, indent=1) + "\n")


def numbers_in(s: str) -> list[str]:
    """The numbers printed in ``s`` (:data:`NUMBER`; link targets left out).

    >>> numbers_in("[data_0](data/data_0.md): 12,886 scans, 0.033 ± 0.004 m")
    ['12,886', '0.033', '0.004']
    """
    return NUMBER.findall(re.sub(r"\]\([^)]*\)", "]", s))  # link targets are addresses, not numbers


def _value(token: str) -> float:
    return float(token.replace(",", "").replace("−", "-"))


def _matches(token: str, value: float) -> bool:
    """Whether ``token`` is ``value`` printed to the digits ``token`` shows."""
    t = token.replace(",", "").replace("−", "-")
    if "e" in t:
        return math.isclose(_value(token), value, rel_tol=0.051)
    decimals = len(t.split(".")[1]) if "." in t else 0
    return abs(_value(token) - value) <= 0.5 * 10.0 ** -decimals * (1 + 1e-9) + 1e-12


def _source_value(src: Mapping[str, Any]) -> float | None:
    if "published" in src:
        from ..eval.published import PUBLISHED

        log, system, name = src["published"]
        if name == "name":  # a number in the system's name, "GMapping (50 particles)"
            found = numbers_in(system) if system in PUBLISHED.get(log, {}) else []
            return _value(found[0]) if found else None
        v = getattr(PUBLISHED.get(log, {}).get(system), name, None)
        return None if v is None else float(v)
    path = Path(src["file"])
    if not path.exists():
        return None
    v = json.loads(path.read_text()).get(src["key"])
    return None if v is None else float(v)


def check_page(path: str | os.PathLike[str]) -> list[str]:
    """Every number on a page against its source; an empty list when all agree.

    Reads ``path`` and ``<path>.sources.json`` (:func:`render_page`). Outside tables a page may hold
    no number at all (headings aside); inside, every number needs a source and must equal the value
    in that source to the digits printed.
    """
    p = Path(path)
    lines = p.read_text().splitlines()
    sources = json.loads(p.with_name(p.name + ".sources.json").read_text())
    problems: list[str] = []
    table = -1
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("|") and i + 1 < len(lines) and re.fullmatch(r"\|(?:-+\|)+", lines[i + 1]):
            table += 1
            header_numbers = numbers_in(line)
            if header_numbers:
                problems.append(f"{p.name}: table {table} has numbers in its header: {header_numbers}")
            i += 2
            row = 0
            while i < len(lines) and lines[i].startswith("|"):
                cells = [c.strip() for c in lines[i].strip().strip("|").split(" | ")]
                for col, cell in enumerate(cells):
                    tokens = numbers_in(cell)
                    try:
                        srcs = sources[table][row][col]
                    except IndexError:
                        srcs = []
                    if len(tokens) != len(srcs):
                        problems.append(f"{p.name}: table {table}, row {row}, column {col}: {len(tokens)} numbers in "
                                        f"{cell!r} but {len(srcs)} sources")
                        continue
                    for token, src in zip(tokens, srcs):
                        value = _source_value(src)
                        if value is None:
                            problems.append(f"{p.name}: table {table}, row {row}, column {col}: {token} has a source "
                                            f"that holds no such number: {src}")
                        elif not _matches(token, value):
                            problems.append(f"{p.name}: table {table}, row {row}, column {col}: {token} but the "
                                            f"source {src} holds {value!r}")
                row += 1
                i += 1
            continue
        if not line.startswith("#") and not line.startswith("```{") and not line.startswith(":"):
            for token in numbers_in(line):
                problems.append(f"{p.name}: line {i + 1}: the number {token} is outside a table, with no source: {line!r}")
        i += 1
    if table + 1 != len(sources):
        problems.append(f"{p.name}: {table + 1} tables but sources for {len(sources)}")
    return problems
