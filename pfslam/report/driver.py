"""The book and the report: execute the chapter notebooks with papermill, gather their figures, build.

The book's sources are clean notebooks in ``notebooks/`` (no outputs). Nothing executes at book-build
time: this module executes every chapter first, then Jupyter Book renders the executed copies with
execution off. The flow::

    notebooks/<chapter>.ipynb                      clean source with a ``parameters`` cell
      --papermill (default data set)-->  build/executed/<chapter>.ipynb       + <chapter>/figures, metrics.json
      --copy-->                          book/_generated/<chapter>.ipynb      (what _toc.yml points at)
      --papermill (each report data set)--> build/executed/report/<dataset>/<chapter>.ipynb + figures
      --gather-->                        book/_generated/report/...           one page per data set + summary
    jupyter-book build book -W -n --keep-going  ->  book/_build/html

Inside a chapter, two helpers record what the report and the reproduction test compare::

    from pfslam.report import save_figure, record_metric
    save_figure(fig, "cumulative_weights")      # PNG at a fixed DPI, into $PFSLAM_REPORT_DIR/figures/
    record_metric("neff_skewed", n_eff)         # into $PFSLAM_REPORT_DIR/metrics.json

Both do nothing when ``$PFSLAM_REPORT_DIR`` is unset (a person exploring the notebook in Jupyter).

A chapter says where it belongs in notebook metadata (``metadata.pfslam``, all optional)::

    {"report_datasets": ["data_0", "data_1"],   # executed once per data set for the report pages
     "report_variants": {"n1200": {"particles": 1200},    # optional: once per data set and variant,
                         "n2000": {"particles": 2000}},   # with these parameters besides `dataset`
     "report_reads": {"filter_run": "07_full_filter--best-n2000"},  # optional: the parameter gets the
                                                # folder of that report run on the same data set, which
                                                # is executed first (its saved result is read, not redone)
     "requires_data": "freiburg"}               # a folder under $PFSLAM_DATA_DIR; without it the
                                                # chapter is replaced by a page saying how to get it

Command line (``make book``, ``make report``, ``make references`` call it)::

    python -m pfslam.report book         # execute chapters on their defaults, build the book
    python -m pfslam.report report       # ... and every report data set
    python -m pfslam.report references   # re-execute and overwrite tests/references/ on purpose

The report's pages (:mod:`.pages`, :mod:`.summary`) are written from the runs' metrics: a paragraph per
data set, the figures :mod:`.captions` places there, and a summary whose every number carries its
source (``index.md.sources.json``, checked by :func:`pfslam.report.numbers.check_page`). ``book`` keeps
them when every report execution is fresh (:func:`report_is_fresh`), so ``make test`` after
``make report`` leaves the report in place. Each execution's wall and kernel CPU seconds are logged and
kept in ``build/executed/timings.json``.

An execution is reused when it was made from exactly the current sources (a SHA-256 of the notebook,
the package, the data folders and the parameters, in ``SOURCE_SHA256`` beside it); ``--force``
executes everything again.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .outputs import _NAME, REPORT_DIR_ENV, load_metrics


FIGURE_RMS_TOL = 2.0
"""Default tolerance of the figure comparison: RMS of the pixel difference, on a 0–255 scale."""

METRIC_RTOL = 1e-6
METRIC_ATOL = 1e-9
"""Default metric tolerance, ``|new - ref| <= atol + rtol * |ref|``; a reference may state its own."""

INLINE_BACKEND = "module://matplotlib_inline.backend_inline"


REPO = Path(__file__).resolve().parent.parent
"""The repository (for the command line; functions take explicit paths)."""


# ----------------------------------------------------------------------------------------------------
# Comparing with references


def compare_figure(expected: str | os.PathLike[str], actual: str | os.PathLike[str], tol: float = FIGURE_RMS_TOL) -> str | None:
    """Compare two PNGs; ``None`` when the RMS difference is within ``tol``, else a message.

    The message names both files and the diff image written beside ``actual``
    (``<actual>-failed-diff.png``), or says that the sizes differ.
    """
    from matplotlib.testing.compare import compare_images
    from matplotlib.testing.exceptions import ImageComparisonFailure

    try:
        result = compare_images(str(expected), str(actual), tol, in_decorator=True)
    except ImageComparisonFailure as err:  # raised for a size mismatch
        return f"{actual} differs from {expected}: {err}"
    if result is None:
        return None
    return f"{actual} differs from {expected}: RMS {result['rms']:.3f} > {tol} (diff image: {result['diff']})"


@dataclass(frozen=True)
class MetricReference:
    """A reference value with its tolerance: ``|new - value| <= atol + rtol * |value|``."""

    value: float
    rtol: float = METRIC_RTOL
    atol: float = METRIC_ATOL

    def check(self, name: str, new: float) -> str | None:
        """``None`` when ``new`` is within tolerance, else a message naming the metric."""
        bound = self.atol + self.rtol * abs(self.value)
        if abs(new - self.value) <= bound:
            return None
        return f"metric {name!r}: {new!r} differs from reference {self.value!r} by {abs(new - self.value):.3g} > {bound:.3g}"


def load_metric_references(path: str | os.PathLike[str]) -> dict[str, MetricReference]:
    """Read ``{name: {"value": v, "rtol": r, "atol": a}}`` (tolerances optional)."""
    p = Path(path)
    if not p.exists():
        return {}
    doc = json.loads(p.read_text())
    out = {}
    for name, entry in doc.items():
        if not isinstance(entry, dict) or "value" not in entry:
            raise ValueError(f"{p}: entry {name!r} must be an object with a 'value'")
        out[name] = MetricReference(float(entry["value"]), float(entry.get("rtol", METRIC_RTOL)), float(entry.get("atol", METRIC_ATOL)))
    return out


def compare_run(run_dir: str | os.PathLike[str], reference_dir: str | os.PathLike[str], tol: float = FIGURE_RMS_TOL) -> list[str]:
    """Every difference between one execution's figures/metrics and its references (empty: all match).

    ``run_dir`` holds ``figures/*.png`` and ``metrics.json`` as written by :func:`~pfslam.report.outputs.save_figure` and
    :func:`record_metric`; ``reference_dir`` holds the same names plus tolerances in ``metrics.json``.
    Missing and extra figures or metrics are differences too.
    """
    run, ref = Path(run_dir), Path(reference_dir)
    problems: list[str] = []
    new_figs = {p.stem: p for p in sorted((run / "figures").glob("*.png"))}
    ref_figs = {p.stem: p for p in sorted(ref.glob("*.png")) if not p.stem.endswith("-failed-diff")}
    for name in sorted(ref_figs.keys() - new_figs.keys()):
        problems.append(f"figure {name!r} is in {ref} but the notebook no longer saves it")
    for name in sorted(new_figs.keys() - ref_figs.keys()):
        problems.append(f"figure {name!r} has no reference in {ref} (run `make references`)")
    for name in sorted(new_figs.keys() & ref_figs.keys()):
        msg = compare_figure(ref_figs[name], new_figs[name], tol)
        if msg is not None:
            problems.append(msg)
    new_metrics = load_metrics(run)
    ref_metrics = load_metric_references(ref / "metrics.json")
    for name in sorted(ref_metrics.keys() - new_metrics.keys()):
        problems.append(f"metric {name!r} is in {ref / 'metrics.json'} but was not recorded")
    for name in sorted(new_metrics.keys() - ref_metrics.keys()):
        problems.append(f"metric {name!r} has no reference in {ref / 'metrics.json'} (run `make references`)")
    for name in sorted(new_metrics.keys() & ref_metrics.keys()):
        msg = ref_metrics[name].check(name, new_metrics[name])
        if msg is not None:
            problems.append(msg)
    return problems


def write_references(run_dir: str | os.PathLike[str], reference_dir: str | os.PathLike[str]) -> None:
    """Overwrite ``reference_dir`` with one execution's figures and metrics, keeping stated tolerances."""
    run, ref = Path(run_dir), Path(reference_dir)
    old = load_metric_references(ref / "metrics.json")
    if ref.exists():
        shutil.rmtree(ref)
    ref.mkdir(parents=True)
    for png in sorted((run / "figures").glob("*.png")):
        if not png.stem.endswith("-failed-diff"):  # a comparison's diff image, not a figure
            shutil.copy2(png, ref / png.name)
    metrics = load_metrics(run)
    if metrics:
        doc = {}
        for name, value in metrics.items():
            prev = old.get(name, MetricReference(value))
            doc[name] = {"value": value, "rtol": prev.rtol, "atol": prev.atol}
        (ref / "metrics.json").write_text(json.dumps(doc, indent=2) + "\n")


# ----------------------------------------------------------------------------------------------------
# Chapters and their execution


@dataclass(frozen=True)
class Chapter:
    """One book chapter: its clean source notebook and what its metadata says about the report."""

    name: str
    source: Path
    report_datasets: tuple[str, ...] = ()
    requires_data: str | None = None
    title: str = ""
    report_variants: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    report_reads: Mapping[str, str] = field(default_factory=dict)

    def report_runs(self) -> list[tuple[str, str, dict[str, Any]]]:
        """``(dataset, run name, parameters)`` of every report execution, in order.

        The run name is the chapter's name, plus ``--<variant>`` when the chapter has variants.
        """
        variants = self.report_variants or {"": {}}
        return [(ds, self.name + (f"--{v}" if v else ""), {"dataset": ds, **dict(params)})
                for ds in self.report_datasets for v, params in variants.items()]

    @classmethod
    def from_notebook(cls, source: str | os.PathLike[str]) -> Chapter:
        """Read ``metadata.pfslam`` and the first heading of a notebook (clear errors for bad fields)."""
        path = Path(source)
        nb = json.loads(path.read_text())
        meta = nb.get("metadata", {}).get("pfslam", {})
        if not isinstance(meta, dict):
            raise ValueError(f"{path}: metadata.pfslam must be an object")
        datasets = meta.get("report_datasets", [])
        if not isinstance(datasets, list) or not all(isinstance(d, str) and _NAME.match(d) for d in datasets):
            raise ValueError(f"{path}: metadata.pfslam.report_datasets must be a list of names, got {datasets!r}")
        requires = meta.get("requires_data")
        if requires is not None and not isinstance(requires, str):
            raise ValueError(f"{path}: metadata.pfslam.requires_data must be a folder name, got {requires!r}")
        variants = meta.get("report_variants", {})
        if not isinstance(variants, dict) or not all(
            isinstance(k, str) and _NAME.match(k) and isinstance(v, dict) and "dataset" not in v for k, v in variants.items()
        ):
            raise ValueError(f"{path}: metadata.pfslam.report_variants must map names to parameter objects "
                             f"(without 'dataset'), got {variants!r}")
        reads = meta.get("report_reads", {})
        if not isinstance(reads, dict) or not all(isinstance(k, str) and k.isidentifier() and isinstance(v, str) and _NAME.match(v)
                                                  for k, v in reads.items()):
            raise ValueError(f"{path}: metadata.pfslam.report_reads must map parameter names to run names "
                             f"(another chapter's report run on the same data set), got {reads!r}")
        title = path.stem
        for cell in nb.get("cells", []):
            if cell.get("cell_type") == "markdown":
                text = "".join(cell.get("source", []))
                m = re.search(r"^#\s+(.+)$", text, flags=re.M)
                if m:
                    title = m.group(1).strip()
                    break
        return cls(path.stem, path, tuple(datasets), requires, title, variants, reads)


def toc_chapters(book_dir: str | os.PathLike[str]) -> list[str]:
    """Names of the chapters that ``_toc.yml`` takes from ``_generated/<name>`` (one per notebook)."""
    import yaml

    toc_path = Path(book_dir) / "_toc.yml"
    toc = yaml.safe_load(toc_path.read_text())
    names: list[str] = []

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            f = node.get("file")
            if isinstance(f, str) and f.startswith("_generated/") and f.count("/") == 1:
                names.append(f.split("/", 1)[1])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(toc)
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{toc_path} lists {', '.join('_generated/' + n for n in dup)} more than once")
    return names


def execute(
    chapter: Chapter,
    out_notebook: str | os.PathLike[str],
    report_dir: str | os.PathLike[str],
    parameters: Mapping[str, Any] | None = None,
    timeout_s: float = 1200.0,
    env: Mapping[str, str] | None = None,
    skip_tags: Sequence[str] = (),
) -> Path:
    """Execute one chapter with papermill; figures and metrics go to ``report_dir``.

    The kernel runs in ``report_dir`` with ``$PFSLAM_REPORT_DIR=report_dir`` and matplotlib's inline
    backend (``make`` exports ``MPLBACKEND=Agg``, which would show no figure in a notebook; the inline
    backend renders with Agg too, so saved figures are the same). Widget state is stored in the executed notebook's metadata
    (``metadata.widgets``), so that the static HTML can render the explorers. ``env`` adds variables to
    the kernel's environment (the parallel report gives each kernel its share of the cores this way).
    Cells with a tag in ``skip_tags`` are left out (the report's runs leave out :data:`BOOK_ONLY_TAG`).
    """
    import nbformat
    import papermill

    from .papermill_engine import ENGINE_NAME

    out = Path(out_notebook)
    rep = Path(report_dir)
    if rep.exists():
        shutil.rmtree(rep)  # figures of an earlier run must not survive into this one
    rep.mkdir(parents=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    source = chapter.source
    if skip_tags:
        nb = nbformat.read(source, as_version=4)
        nb.cells = [c for c in nb.cells if not set(c.metadata.get("tags", [])) & set(skip_tags)]
        source = out.with_name(f"{out.stem}.input.ipynb")  # beside the output, not among the run's figures
        nbformat.write(nb, source)
    try:
        with _environ({**dict(env or {}), REPORT_DIR_ENV: str(rep.resolve()), "MPLBACKEND": INLINE_BACKEND}):
            papermill.execute_notebook(
                str(source),
                str(out),
                parameters=dict(parameters or {}),
                kernel_name="python3",
                cwd=str(rep),
                progress_bar=False,
                execution_timeout=timeout_s,
                store_widget_state=True,
                engine_name=ENGINE_NAME,  # papermill's engine without the Output-widget deadlock
                # the kernel's own log off (its 'running over TCP' warning at every start, and the
                # 'KeyboardInterrupt caught' that jupyter_client's shutdown interrupt makes it print);
                # a chapter's own warnings and errors still show in the notebook and fail the execution
                extra_arguments=["--IPKernelApp.log_level=CRITICAL"],
            )
    finally:
        if source != chapter.source:
            source.unlink(missing_ok=True)
    return out


@contextmanager
def _environ(values: Mapping[str, str]) -> Iterator[None]:
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@dataclass
class Layout:
    """Where everything lives, relative to the repository (explicit, never the current folder)."""

    repo: Path
    notebooks: Path = field(init=False)
    book: Path = field(init=False)
    generated: Path = field(init=False)
    executed: Path = field(init=False)
    html: Path = field(init=False)

    def __post_init__(self) -> None:
        self.notebooks = self.repo / "notebooks"
        self.book = self.repo / "book"
        self.generated = self.book / "_generated"
        self.executed = self.repo / "build" / "executed"
        self.html = self.book / "_build" / "html"

    def chapter(self, name: str) -> Chapter:
        source = self.notebooks / f"{name}.ipynb"
        if not source.exists():
            raise FileNotFoundError(f"{self.book / '_toc.yml'} lists _generated/{name}, but {source} does not exist")
        return Chapter.from_notebook(source)


def source_digest(layout: Layout, chapter: Chapter, parameters: Mapping[str, Any] | None = None) -> str:
    """SHA-256 of what an execution depends on: the notebook, the package sources, the committed sweeps,
    data dir, parameters (not :data:`EXPECTED_TIMINGS`, which orders the executions and changes none).

    Written as ``SOURCE_SHA256`` beside an execution's figures, so that the reproduction test can
    reuse a fresh ``make book`` execution instead of running the notebook a second time.
    """
    import hashlib

    h = hashlib.sha256()
    h.update(chapter.source.read_bytes())
    package = layout.repo / "pfslam"
    for f in sorted(package.rglob("*")):
        if f.is_file() and f.suffix in {".py", ".json"} and "__pycache__" not in f.parts and f.name != EXPECTED_TIMINGS.name:
            h.update(str(f.relative_to(package)).encode() + b"\0" + f.read_bytes())
    sweeps = layout.repo / "sweeps"  # committed sweep results that chapters read (chapters 9 and 11)
    for f in sorted(sweeps.rglob("*")) if sweeps.is_dir() else []:
        if f.is_file():
            h.update(str(f.relative_to(layout.repo)).encode() + b"\0" + f.read_bytes())
    from ..data import data_dir

    h.update(json.dumps([str(data_dir()), os.environ.get("PFSLAM_SIM_DIR"), dict(parameters or {})], sort_keys=True).encode())
    return h.hexdigest()


def fresh_execution(layout: Layout, chapter: Chapter) -> Path | None:
    """``build/executed/<chapter>`` when it was executed from exactly the current sources, else ``None``."""
    run = layout.executed / chapter.name
    stamp = run / "SOURCE_SHA256"
    if stamp.exists() and stamp.read_text().strip() == source_digest(layout, chapter):
        return run
    return None


def _missing_data(chapter: Chapter) -> Path | None:
    """The absent data folder a chapter needs, or ``None`` when it can run."""
    from ..data import data_dir

    if chapter.requires_data is None:
        return None
    root = data_dir()
    if root is not None and (root / chapter.requires_data).exists():
        return None
    return Path("$PFSLAM_DATA_DIR") / chapter.requires_data if root is None else root / chapter.requires_data


def _no_data_page(chapter: Chapter, missing: Path) -> str:
    return (
        f"# {chapter.title}\n\n"
        f"```{{admonition}} This chapter needs real data\n:class: warning\n"
        f"It was not built because `{missing}` was not found. Put the data there (see the README, section\n"
        f"*Data*) and rebuild with `make report DATA_DIR=/path/to/data`.\n```\n"
    )


# matplotlib's to_jshtml() player links Font Awesome 4 from a CDN for its button icons; the book's
# theme already ships Font Awesome (as a script that draws `<i class="fa fa-play">` icons offline)
_KNOWN_REMOTE = re.compile(r'<link[^>]*href="https://maxcdn\.bootstrapcdn\.com/font-awesome/[^"]*"[^>]*>\s*')
_REMOTE_RESOURCE = re.compile(r'<(?:script|link|img|iframe|source|video|audio|embed)\b[^>]*?(?:src|href)\s*=\s*["\']?(?:https?:)?//', re.I)


def make_offline(notebook: str | os.PathLike[str]) -> int:
    """Strip known CDN links from the HTML outputs of an executed notebook, in place.

    Returns the number of links removed. Raises ``ValueError`` naming the notebook and cell when an
    output still loads anything remote (the book must work from ``file://`` with no network).
    """
    import nbformat

    path = Path(notebook)
    nb = nbformat.read(path, as_version=4)
    removed = 0
    for i, cell in enumerate(nb.cells):
        for output in cell.get("outputs", []):
            data = output.get("data", {})
            html = data.get("text/html")
            if html is None:
                continue
            text = "".join(html) if isinstance(html, list) else html
            text, n = _KNOWN_REMOTE.subn("", text)
            removed += n
            m = _REMOTE_RESOURCE.search(text)
            if m:
                raise ValueError(f"{path}: cell {i} has an HTML output that loads a remote resource: {m.group(0)!r}...")
            data["text/html"] = text
    drop_unshown_widget_state(nb)
    nbformat.write(nb, path)
    return removed


WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"


def drop_unshown_widget_state(nb: Any) -> bool:
    """Remove the saved ipywidgets state when no cell the book shows displays a widget; whether it did.

    The explorers' live ``interact`` cells are tagged ``remove-cell`` (without a kernel their controls
    could not redraw anything; :mod:`pfslam.explorer` gives the book its precomputed explorers): their
    state would only make the page load the widget manager and the live figure for nothing.
    """
    if "widgets" not in nb.metadata:
        return False
    for cell in nb.cells:
        if "remove-cell" in cell.get("metadata", {}).get("tags", []) or "remove-output" in cell.get("metadata", {}).get("tags", []):
            continue
        if any(WIDGET_VIEW in output.get("data", {}) for output in cell.get("outputs", [])):
            return False
    del nb.metadata["widgets"]
    return True


def _execute_cached(layout: Layout, job: Job, force: bool, env: Mapping[str, str] | None = None) -> bool:
    """Execute ``job`` unless it is fresh (:func:`is_fresh`); whether it executed.

    The digest is written after a successful execution only.
    """
    if not force and is_fresh(layout, job):
        return False
    digest = job_digest(layout, job)
    execute(job.chapter, job.out, job.run_dir, parameters=job.parameters, env=env, skip_tags=job.skip_tags)
    (job.run_dir / "SOURCE_SHA256").write_text(digest + "\n")
    return True


@dataclass(frozen=True)
class Job:
    """One papermill execution: a chapter, its parameters, where its notebook and figures go."""

    chapter: Chapter
    out: Path
    run_dir: Path
    parameters: Mapping[str, Any] | None = None
    label: str = ""
    reads: tuple[Path, ...] = ()
    """Run folders of other executions this one reads: executed first, and part of its freshness."""
    skip_tags: tuple[str, ...] = ()
    """Cells with these tags are not executed (:data:`BOOK_ONLY_TAG` in the report's runs)."""


def job_digest(layout: Layout, job: Job) -> str:
    """:func:`source_digest` of a job, with the stamps of the executions it reads (a rerun of one of
    them makes this one stale too)."""
    import hashlib

    digest = source_digest(layout, job.chapter, job.parameters)
    if not job.reads and not job.skip_tags:
        return digest
    h = hashlib.sha256(digest.encode())
    if job.skip_tags:
        h.update(b"skip\0" + json.dumps(sorted(job.skip_tags)).encode())
    for d in job.reads:
        stamp = d / "SOURCE_SHA256"
        h.update(str(d).encode() + b"\0" + (stamp.read_bytes() if stamp.exists() else b"missing"))
    return h.hexdigest()


def is_fresh(layout: Layout, job: Job) -> bool:
    """Whether ``job`` was executed from exactly the current sources (and what it reads)."""
    stamp = job.run_dir / "SOURCE_SHA256"
    return job.out.exists() and stamp.exists() and stamp.read_text().strip() == job_digest(layout, job)


def book_jobs(layout: Layout, log: Any = print) -> list[Job]:
    """One :class:`Job` per toc chapter on its defaults; a chapter without its data gets a page instead."""
    layout.generated.mkdir(parents=True, exist_ok=True)
    jobs = []
    for name in toc_chapters(layout.book):
        chapter = layout.chapter(name)
        for stale in layout.generated.glob(f"{name}.*"):
            stale.unlink()
        missing = _missing_data(chapter)
        if missing is not None:
            log(f"[report] {name}: needs {missing}; writing a page that says how to get it")
            (layout.generated / f"{name}.md").write_text(_no_data_page(chapter, missing))
            continue
        jobs.append(Job(chapter, layout.executed / f"{name}.ipynb", layout.executed / name, None, name))
    return jobs


def default_parameters(chapter: Chapter) -> dict[str, Any]:
    """The values of the chapter's ``parameters`` cell (those that are Python literals)."""
    import ast

    import papermill

    out = {}
    for name, p in papermill.inspect_notebook(str(chapter.source)).items():
        try:
            out[name] = ast.literal_eval(p["default"])
        except (ValueError, SyntaxError):
            pass
    return out


def _same_as_book(chapter: Chapter, parameters: Mapping[str, Any], defaults: Mapping[str, Any]) -> bool:
    return all(k in defaults and defaults[k] == v and type(defaults[k]) is type(v) for k, v in parameters.items())


def _resolved_report_runs(layout: Layout) -> list[tuple[Chapter, str, str, dict[str, Any], bool, tuple[Path, ...]]]:
    """``(chapter, dataset, run name, parameters, same as the book's execution, folders it reads)`` of every
    report run.

    A chapter's ``report_reads`` become parameters: the folder of the named run on the same data set.
    """
    runs = []
    for name in toc_chapters(layout.book):
        chapter = layout.chapter(name)
        if _missing_data(chapter) is not None:
            continue
        defaults = default_parameters(chapter)
        for dataset, run_name, parameters in chapter.report_runs():
            runs.append((chapter, dataset, run_name, parameters, defaults))
    folders: dict[tuple[str, str], Path] = {}
    for chapter, dataset, run_name, parameters, defaults in runs:
        same = _same_as_book(chapter, parameters, defaults) and not chapter.report_reads
        folders[dataset, run_name] = layout.executed / (chapter.name if same else f"report/{dataset}/{run_name}")
    out = []
    for chapter, dataset, run_name, parameters, defaults in runs:
        reads = []
        for param, other in chapter.report_reads.items():
            if (dataset, other) not in folders:
                raise ValueError(f"{chapter.source}: report_reads names {other!r}, which is no report run on {dataset}")
            reads.append(folders[dataset, other])
            parameters = {**parameters, param: str(folders[dataset, other])}
        same = _same_as_book(chapter, parameters, defaults) and not reads
        out.append((chapter, dataset, run_name, parameters, same, tuple(reads)))
    return out


BOOK_ONLY_TAG = "book-only"
"""The tag of a cell that only the book's page of a chapter needs: an explorer, an animation, a figure that
:data:`pfslam.report.captions.CAPTIONS` keeps to the chapter. The report's runs skip it (a data-set page shows
none of its output); it may record no metric and save no figure of a data-set page (a test checks both)."""


def report_jobs(layout: Layout) -> list[Job]:
    """One :class:`Job` per chapter, report data set and variant (chapters whose data is present).

    A report run whose parameters are the chapter's defaults is the book's execution of the chapter:
    it gets no job of its own (:func:`report_runs` points at the book's execution instead).
    """
    jobs = []
    for chapter, dataset, run_name, parameters, same, reads in _resolved_report_runs(layout):
        if not same:
            root = layout.executed / "report" / dataset
            jobs.append(Job(chapter, root / f"{run_name}.ipynb", root / run_name, parameters, f"{run_name} on {dataset}", reads,
                            (BOOK_ONLY_TAG,)))
    return jobs


def report_is_fresh(layout: Layout) -> bool:
    """Whether every report execution exists and was made from exactly the current sources.

    ``make book`` (and so ``make test``) then writes the report pages from them instead of dropping them.
    """
    jobs = report_jobs(layout)
    return bool(jobs) and all(is_fresh(layout, j) for j in jobs)


def default_workers() -> int:
    """Executions at a time: one per core, at most 4 (each kernel also holds a few hundred MB)."""
    return max(1, min(4, os.cpu_count() or 1))


def _cpu_children_s() -> float:
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _run_job(layout: Layout, job: Job, force: bool, env: Mapping[str, str] | None) -> tuple[float, float] | None:
    """Execute one job unless fresh; ``(wall s, kernel CPU s)``, or ``None`` when it was up to date.

    The CPU time is that of the kernel (a child process of this one, counted once it has exited): on a
    loaded machine it says what the execution costs, where the wall time says how busy the machine was.
    """
    t0, c0 = time.perf_counter(), _cpu_children_s()
    if _execute_cached(layout, job, force, env):
        return time.perf_counter() - t0, _cpu_children_s() - c0
    return None


TIMINGS_FILE = "timings.json"
"""Beside the executions (``build/executed/``): wall and kernel CPU seconds of each one last executed."""


EXPECTED_TIMINGS = Path(__file__).with_name("expected_timings.json")
"""Wall seconds of every execution of a fresh-clone ``make report`` (2 cores), shipped with the package: the
order of a first run. Refresh it from ``build/executed/timings.json`` when the chapters change much."""


def expected_wall_s(layout: Layout, jobs: Sequence[Job]) -> list[float]:
    """How long each job is expected to take, seconds: its last wall time here (``build/executed/timings.json``),
    else the shipped :data:`EXPECTED_TIMINGS`, else the median of the jobs that have one.

    Only the order of the executions depends on it, never what they compute.
    """
    known: dict[str, float] = {}
    for path in (EXPECTED_TIMINGS, layout.executed / TIMINGS_FILE):  # this machine's last run wins
        if path.exists():
            try:
                doc = json.loads(path.read_text())
                known.update({k: float(v["wall_s"]) for k, v in doc.items() if math.isfinite(float(v["wall_s"]))})
            except (ValueError, KeyError, TypeError):
                pass  # a damaged file only costs the order
    got = [known.get(j.label) for j in jobs]
    have = [t for t in got if t is not None]
    fill = statistics.median(have) if have else 60.0
    return [fill if t is None else t for t in got]


def _priorities(costs: Sequence[float], needs: Mapping[int, set[int]]) -> list[float]:
    """Each job's cost plus the longest chain of jobs that wait on it (the critical path from it to the end)."""
    after: dict[int, list[int]] = {i: [] for i in range(len(costs))}
    for i, ns in needs.items():
        for n in ns:
            after[n].append(i)
    memo: dict[int, float] = {}

    def level(i: int, seen: frozenset[int] = frozenset()) -> float:
        if i not in memo:
            if i in seen:
                return 0.0  # a cycle: the scheduler names it
            memo[i] = costs[i] + max((level(j, seen | {i}) for j in after[i]), default=0.0)
        return memo[i]

    return [level(i) for i in range(len(costs))]


def run_jobs(layout: Layout, jobs: Sequence[Job], workers: int = 1, force: bool = False, log: Any = print,
             cpu: dict[str, float] | None = None) -> dict[str, float]:
    """Execute ``jobs``, ``workers`` at a time; the wall time of each one executed, by label.

    With several workers each execution runs in its own process (papermill changes the current folder
    and the environment, which threads would share), and each kernel gets ``cores // workers`` numba
    threads through ``$NUMBA_NUM_THREADS``: two one-thread kernels side by side keep both cores busy
    through the serial parts (imports, plotting, the per-scan Python of the loop), where one two-thread
    kernel leaves a core idle. Results do not depend on the thread count (the parallel loops are over
    independent particles). A job that reads another's folder (:attr:`Job.reads`) starts once that one
    has finished. Whenever a worker is free it takes, of the jobs ready, the one with the longest
    expected path to the end (its :func:`expected_wall_s` plus that of the jobs waiting on it):
    longest first, so that no long job starts last while the other cores have nothing left. Replayed
    with the wall times of a fresh-clone ``make report`` (41 executions, 2 cores, 2064 s in all), the
    order before this rule (report variants first, then the toc, readers when their run ended) ends
    at 1064 s (that run took 1067), this one at 1034, against a bound of 1032; with the times of the
    report once its runs left out their ``book-only`` cells, both end within 4 s of each other (1017 and
    1020): the rule is a guard against a long job starting last more than a gain. An error stops the run once
    the executions already started have finished, and names the notebook. ``cpu``, when given, receives
    each executed job's kernel CPU seconds by label.
    """
    by_dir = {jobs[i].run_dir: i for i in range(len(jobs))}
    needs = {i: {by_dir[d] for d in jobs[i].reads if d in by_dir} for i in range(len(jobs))}
    priority = _priorities(expected_wall_s(layout, jobs), needs)
    times: dict[str, float] = {}
    finished_ok: set[int] = set()

    def done(i: int, result: tuple[float, float] | None) -> None:
        job = jobs[i]
        finished_ok.add(i)
        if result is None:
            log(f"[report] {job.label}: up to date (executed from the same sources)")
        else:
            times[job.label] = result[0]
            if cpu is not None:
                cpu[job.label] = result[1]
            log(f"[report] executed {job.label} in {result[0]:.1f} s (kernel CPU {result[1]:.1f} s)")

    def next_ready(waiting: list[int]) -> int | None:
        now = [i for i in waiting if needs[i] <= finished_ok]
        return max(now, key=lambda i: (priority[i], -i)) if now else None  # ties: the listed order

    waiting = list(range(len(jobs)))
    if workers <= 1 or len(jobs) <= 1:
        while waiting:
            i = next_ready(waiting)
            if i is None:
                raise _cycle(jobs, waiting)
            waiting.remove(i)
            done(i, _run_job(layout, jobs[i], force, None))
        return times
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

    env = {"NUMBA_NUM_THREADS": str(max(1, (os.cpu_count() or 1) // workers))}
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures: dict[Future[tuple[float, float] | None], int] = {}
        pending: set[Future[tuple[float, float] | None]] = set()

        def submit() -> None:
            # only as many as there are workers: the choice of the next one waits until a worker is free
            while len(pending) < workers:
                i = next_ready(waiting)
                if i is None:
                    return
                waiting.remove(i)
                f = pool.submit(_run_job, layout, jobs[i], force, env)
                futures[f] = i
                pending.add(f)

        submit()
        while pending:
            finished, still = wait(pending, return_when=FIRST_COMPLETED)  # log each one as it ends
            pending.clear()
            pending.update(still)
            for f in finished:
                if f.exception() is None:
                    done(futures[f], f.result())
            failed = [f for f in finished if f.exception() is not None]
            if failed:
                for f in pending:
                    f.cancel()
                wait(pending)
                job = jobs[futures[failed[0]]]
                raise RuntimeError(f"executing {job.chapter.source} ({job.label}) into {job.out} failed") from failed[0].exception()
            submit()
    if waiting:  # nothing left to run, and these still wait on each other
        raise _cycle(jobs, waiting)
    return times


def _cycle(jobs: Sequence[Job], waiting: Sequence[int]) -> ValueError:
    return ValueError("report jobs read each other in a cycle: " + ", ".join(jobs[i].label for i in waiting))


def _write_timings(layout: Layout, times: Mapping[str, float], cpu: Mapping[str, float]) -> None:
    """Merge this run's ``{label: {"wall_s", "cpu_s"}}`` into ``build/executed/timings.json``."""
    path = layout.executed / TIMINGS_FILE
    doc = json.loads(path.read_text()) if path.exists() else {}
    for label, wall in times.items():
        doc[label] = {"wall_s": round(wall, 2), "cpu_s": round(cpu.get(label, float("nan")), 2)}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(dict(sorted(doc.items())), indent=1) + "\n")


def finish_book_chapters(layout: Layout, jobs: Sequence[Job]) -> None:
    """Strip CDN links from the executed book chapters and copy them to ``_generated`` for the build."""
    for job in jobs:
        make_offline(job.out)
        shutil.copy2(job.out, layout.generated / f"{job.chapter.name}.ipynb")


def execute_book_chapters(layout: Layout, log: Any = print, force: bool = False, workers: int = 1) -> dict[str, float]:
    """Execute every toc chapter on its defaults into ``build/executed`` and copy it to ``_generated``.

    A chapter executed earlier from exactly the current sources is reused unless ``force``.
    Returns the execution time of each chapter executed, seconds.
    """
    jobs = book_jobs(layout, log)
    times = run_jobs(layout, jobs, workers, force, log)
    finish_book_chapters(layout, jobs)
    return times


def report_runs(layout: Layout) -> dict[str, dict[str, Path]]:
    """``{dataset: {run name: report dir}}`` of every report execution (see :func:`report_jobs`).

    A run with the chapter's default parameters is the book's execution, ``build/executed/<chapter>``.
    """
    runs: dict[str, dict[str, Path]] = {}
    for chapter, dataset, run_name, _, same, _ in _resolved_report_runs(layout):
        runs.setdefault(dataset, {})[run_name] = layout.executed / (chapter.name if same else f"report/{dataset}/{run_name}")
    return runs


def execute_report(layout: Layout, log: Any = print, force: bool = False, workers: int = 1) -> dict[str, dict[str, Path]]:
    """Execute each chapter once per report data set (and variant); ``{dataset: {run name: report dir}}``.

    Runs executed earlier from exactly the current sources and parameters are reused unless ``force``.
    """
    run_jobs(layout, report_jobs(layout), workers, force, log)
    return report_runs(layout)


def report_pages_runs(layout: Layout, runs: Mapping[str, Mapping[str, Path]]) -> tuple[list[Any], dict[str, str]]:
    """:class:`~pfslam.report.pages.Run` s of ``{dataset: {run name: report dir}}``, and the chapters' titles in book order.

    Each run's parameters are its chapter's defaults with the run's variant over them.
    """
    from .pages import Run

    chapters = {name: layout.chapter(name) for name in toc_chapters(layout.book)}
    defaults = {name: default_parameters(c) for name, c in chapters.items()}
    out = []
    for name, chapter in chapters.items():  # book order, then the data sets' and variants' own
        for ds, by_run in runs.items():
            for run_name, d in by_run.items():
                if _chapter_of(run_name) != name:
                    continue
                variant = run_name.partition("--")[2]
                params = {**defaults[name], **dict(chapter.report_variants.get(variant, {})), "dataset": ds}
                out.append(Run.load(name, chapter.title, ds, variant, params, d))
    return out, {name: c.title for name, c in chapters.items()}


def write_report_pages(layout: Layout, runs: Mapping[str, Mapping[str, Path]] | None) -> None:
    """Write ``_generated/report/index.md`` (summary) and one page per data set under ``data/``.

    Each page is written with its ``.sources.json`` (:func:`pfslam.report.numbers.render_page`), so that
    every number in its tables can be checked against the run it came from. ``runs=None`` (``make book``
    without fresh report runs) writes a summary that says the report was not run.
    """
    from .numbers import render_page
    from .pages import dataset_page
    from .summary import summary_page

    report = layout.generated / "report"
    if report.exists():
        shutil.rmtree(report)
    (report / "data").mkdir(parents=True)
    if runs is None:
        (report / "data" / "not-run.md").write_text("# Data sets\n\nNot run in this build: use `make report`.\n")
        (report / "index.md").write_text(
            "# Report\n\nThis build ran every chapter on its default data set only. `make report` executes the\n"
            "chapters once per data set and fills this part of the book with one page per data set.\n")
        return
    all_runs, titles = report_pages_runs(layout, runs)
    chapters = [layout.chapter(name) for name in titles]
    missing = [(c.title, str(_missing_data(c))) for c in chapters if c.requires_data is not None and _missing_data(c) is not None]
    render_page(report / "index.md", summary_page(all_runs, titles, missing))
    if not runs:
        (report / "data" / "not-run.md").write_text("# Data sets\n\nNo chapter declares report data sets yet.\n")
    for ds in runs:
        blocks, copies = dataset_page(ds, all_runs, titles, ds)
        if copies:
            (report / "data" / ds).mkdir(exist_ok=True)
        for png, name in copies:
            shutil.copy2(png, report / "data" / ds / name)
        render_page(report / "data" / f"{ds}.md", blocks)


def _chapter_of(run_name: str) -> str:
    return run_name.partition("--")[0]


def build_html(layout: Layout) -> None:
    """Jupyter Book 1 build of ``book/`` with warnings as errors; nothing is executed here."""
    vendor = layout.book / "_vendor"
    if not (vendor / "html-manager" / "embed.js").exists() or not (vendor / "mathjax" / "tex-mml-chtml.js").exists():
        raise FileNotFoundError(f"{vendor} is not filled: run `make vendor` (npm ci + scripts/vendor_book.py)")
    if layout.html.exists():
        shutil.rmtree(layout.html)  # Sphinx never deletes pages that left the toc: no stale page survives
    jb = Path(sys.executable).parent / "jupyter-book"
    cmd = [str(jb), "build", str(layout.book), "--builder", "html", "-W", "-n", "--keep-going", "--all"]
    subprocess.run(cmd, check=True)


# ----------------------------------------------------------------------------------------------------
# Command line


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m pfslam.report {book,report,references}``."""
    parser = argparse.ArgumentParser(prog="python -m pfslam.report", description=__doc__.split("\n")[0])
    parser.add_argument("what", choices=["book", "report", "references", "execute"],
                        help="book: chapters on defaults + build; report: also every data set; "
                             "references: overwrite tests/references; execute: chapters only, no build")
    parser.add_argument("--repo", type=Path, default=REPO, help="repository root (default: this checkout)")
    parser.add_argument("--force", action="store_true",
                        help="execute even what was executed from the same sources before (references always do)")
    parser.add_argument("--jobs", type=int, default=default_workers(),
                        help=f"executions at a time, each in its own kernel (default here: {default_workers()})")
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    layout = Layout(args.repo.resolve())
    t0 = time.perf_counter()
    force = args.force or args.what == "references"
    log = functools.partial(print, flush=True)  # progress shows in a log file as it happens
    jobs = book_jobs(layout, log)
    report = report_jobs(layout) if args.what == "report" else []
    log(f"[report] {len(jobs) + len(report)} executions, {args.jobs} at a time")
    # one pool for the book's chapters and the report's executions, so that both cores stay busy
    cpu: dict[str, float] = {}
    times = run_jobs(layout, jobs + report, args.jobs, force, log, cpu)
    finish_book_chapters(layout, jobs)
    _write_timings(layout, times, cpu)
    if args.what == "references":
        for job in jobs:
            if job.label in times:
                write_references(job.run_dir, layout.repo / "tests" / "references" / job.chapter.name)
                print(f"[report] wrote tests/references/{job.chapter.name}")
        return 0
    # `make book` (and `make test`, which builds the book) keeps the report's pages when its runs are fresh
    with_report = args.what == "report" or report_is_fresh(layout)
    if args.what != "report":
        log(f"[report] report pages: {'kept (the report runs are fresh)' if with_report else 'not run (make report)'}")
    write_report_pages(layout, report_runs(layout) if with_report else None)
    t1 = time.perf_counter()
    if args.what != "execute":
        build_html(layout)
    t2 = time.perf_counter()
    print(f"[report] executed in {t1 - t0:.1f} s ({len(times)} notebooks, {args.jobs} at a time, "
          f"kernel CPU {sum(cpu.values()):.1f} s), "
          f"built HTML in {t2 - t1:.1f} s: {layout.html / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
