"""Chapter notebooks: clean sources, and executions that reproduce the committed reference figures.

Each chapter saves named figures and metrics (``pfslam.outputs.save_figure`` / ``record_metric``).
The reproduction test executes every chapter with papermill (or reuses the execution of the
``make book`` that ``make test`` runs first, when it was made from exactly the current sources) and
compares each figure with ``tests/references/<chapter>/<name>.png`` (RMS tolerance
``pfslam.report.driver.FIGURE_RMS_TOL``, fixed DPI, Agg, matplotlib's bundled DejaVu fonts) and each metric
with ``tests/references/<chapter>/metrics.json`` (each entry states its tolerance). A difference
fails with the path of a diff image. ``make references`` regenerates the references on purpose.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import nbformat
import pytest

from pfslam.report import driver as report, outputs

REPO = Path(__file__).resolve().parent.parent
LAYOUT = report.Layout(REPO)
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
REFERENCES = REPO / "tests" / "references"
REPRODUCE = REPO / "build" / "reproduce"


def _code_cells(nb: nbformat.NotebookNode) -> list[nbformat.NotebookNode]:
    return [c for c in nb.cells if c.cell_type == "code"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_source_is_clean(path: Path) -> None:
    """No outputs, counts or widget state committed; one parameters cell; the chapter imports pfslam."""
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for i, cell in enumerate(_code_cells(nb)):
        assert cell.outputs == [], f"{path}: code cell {i} has outputs committed (clear them)"
        assert cell.execution_count is None, f"{path}: code cell {i} has an execution count"
    assert "widgets" not in nb.metadata, f"{path}: widget state committed in the metadata"
    assert "papermill" not in nb.metadata, f"{path}: is an executed copy (papermill metadata)"
    tagged = [c for c in _code_cells(nb) if "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1, f"{path}: needs exactly one code cell tagged 'parameters', found {len(tagged)}"
    assert "dataset" in tagged[0].source, f"{path}: the parameters cell must define `dataset` (the report sets it)"
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3", f"{path}: kernelspec must be python3"
    source = "\n".join(c.source for c in _code_cells(nb))
    assert "import pfslam" in source or "from pfslam" in source, f"{path}: a chapter imports pfslam"
    chapter = report.Chapter.from_notebook(path)  # metadata.pfslam is well formed
    assert chapter.title != path.stem, f"{path}: the first markdown cell needs a '# Title'"


def test_every_notebook_is_a_chapter() -> None:
    """notebooks/*.ipynb and the _generated/ entries of book/_toc.yml are the same set."""
    listed = report.toc_chapters(REPO / "book")
    assert sorted(listed) == [p.stem for p in NOTEBOOKS]
    assert len(set(listed)) == len(listed)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_chapter_reproduces_references(path: Path) -> None:
    """Executing the chapter regenerates its reference figures and metrics."""
    chapter = report.Chapter.from_notebook(path)
    if chapter.requires_data is not None and report._missing_data(chapter) is not None:
        from conftest import need_data

        need_data(chapter.requires_data)
    run = report.fresh_execution(LAYOUT, chapter)
    if run is None:
        # under build/ (not a temporary folder), so that the diff images survive for a person or CI to see
        run = REPRODUCE / chapter.name
        report.execute(chapter, REPRODUCE / f"{chapter.name}.ipynb", run)
    ref = REFERENCES / chapter.name
    assert ref.exists(), f"no references for {chapter.name} in {ref}: run `make references` and commit them"
    problems = report.compare_run(run, ref)
    assert problems == [], "\n".join(problems)


# --- the comparison itself: a changed figure or metric is caught --------------------------------------


def _figure(offset: float) -> matplotlib.figure.Figure:
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1, 2], [0, 1 + offset, 0])
    ax.set_title("reference")
    return fig


@pytest.fixture
def reference_and_run(tmp_path: Path) -> tuple[Path, Path]:
    ref_run, new_run = tmp_path / "ref_run", tmp_path / "new_run"
    for d in (ref_run, new_run):
        fig = _figure(0.0)
        outputs.save_figure(fig, "curve", d)
        plt.close(fig)
        outputs.record_metric("ate_rmse_m", 0.125, d)
    ref = tmp_path / "references" / "chapter"
    report.write_references(ref_run, ref)
    return ref, new_run


def test_identical_run_matches(reference_and_run: tuple[Path, Path]) -> None:
    ref, run = reference_and_run
    assert (ref / "curve.png").exists() and json.loads((ref / "metrics.json").read_text())["ate_rmse_m"]["value"] == 0.125
    assert report.compare_run(run, ref) == []


def test_changed_figure_is_caught_with_a_diff_image(reference_and_run: tuple[Path, Path]) -> None:
    ref, run = reference_and_run
    fig = _figure(0.5)  # the peak moves: a real change of the figure
    outputs.save_figure(fig, "curve", run)
    plt.close(fig)
    problems = report.compare_run(run, ref)
    assert len(problems) == 1 and "diff image:" in problems[0], problems
    diff = Path(problems[0].split("diff image: ")[1].rstrip(")"))
    assert diff.exists() and diff.suffix == ".png"
    report.write_references(run, ref)  # taking this run for the reference leaves the diff image behind
    assert sorted(p.name for p in ref.glob("*.png")) == ["curve.png"]


def test_resized_missing_and_extra_figures_are_caught(reference_and_run: tuple[Path, Path]) -> None:
    ref, run = reference_and_run
    fig, _ = plt.subplots(figsize=(4, 2))
    outputs.save_figure(fig, "curve", run)
    outputs.save_figure(fig, "extra", run)
    plt.close(fig)
    problems = report.compare_run(run, ref)
    assert any("curve" in p and "differs" in p for p in problems), problems
    assert any("'extra' has no reference" in p for p in problems), problems
    (run / "figures" / "curve.png").unlink()
    assert any("no longer saves it" in p for p in report.compare_run(run, ref))


def test_changed_metric_is_caught_within_its_stated_tolerance(reference_and_run: tuple[Path, Path]) -> None:
    ref, run = reference_and_run
    doc = json.loads((ref / "metrics.json").read_text())
    doc["ate_rmse_m"].update(rtol=0.0, atol=0.01)  # a stated tolerance, kept by write_references
    (ref / "metrics.json").write_text(json.dumps(doc))
    outputs.record_metric("ate_rmse_m", 0.130, run)
    assert report.compare_run(run, ref) == []
    outputs.record_metric("ate_rmse_m", 0.140, run)
    (problem,) = report.compare_run(run, ref)
    assert "ate_rmse_m" in problem and "0.14" in problem
    report.write_references(run, ref)
    assert json.loads((ref / "metrics.json").read_text())["ate_rmse_m"] == {"value": 0.14, "rtol": 0.0, "atol": 0.01}


def test_recording_is_off_without_an_output_folder(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(outputs.REPORT_DIR_ENV, raising=False)
    fig = _figure(0.0)
    assert outputs.save_figure(fig, "curve") is None
    plt.close(fig)
    assert outputs.record_metric("x", 1.0) is None
    with pytest.raises(ValueError, match="lower-case"):
        outputs.record_metric("Bad Name", 1.0)
    with pytest.raises(ValueError, match="finite"):
        outputs.record_metric("x", float("nan"))


def test_saved_figures_are_byte_identical(tmp_path: Path) -> None:
    """Fixed DPI and no Software metadata: the same figure gives the same PNG bytes."""
    paths = []
    for d in ("a", "b"):
        fig = _figure(0.0)
        paths.append(outputs.save_figure(fig, "curve", tmp_path / d))
        plt.close(fig)
    assert paths[0] is not None and paths[1] is not None
    assert paths[0].read_bytes() == paths[1].read_bytes()


# --- execution: parameters, widget state, figures ---------------------------------------------------


@pytest.mark.slow
def test_execute_injects_parameters_and_keeps_widget_state(tmp_path: Path) -> None:
    src = tmp_path / "tiny.ipynb"
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("# Tiny"),
        nbformat.v4.new_code_cell('dataset = "data_0"', metadata={"tags": ["parameters"]}),
        nbformat.v4.new_code_cell(
            "import ipywidgets, matplotlib.pyplot as plt\n"
            "from pfslam.report import save_figure, record_metric\n"
            "fig, ax = plt.subplots(); ax.plot([0, 1]); save_figure(fig, 'line')\n"
            "record_metric('k', int(dataset[-1]))\n"
            "ipywidgets.IntSlider(value=3)"
        ),
    ])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, src)
    out = report.execute(report.Chapter.from_notebook(src), tmp_path / "out.ipynb", tmp_path / "rep", {"dataset": "data_3"})
    executed = nbformat.read(out, as_version=4)
    state = executed.metadata["widgets"]["application/vnd.jupyter.widget-state+json"]["state"]
    assert any(m["model_name"] == "IntSliderModel" and m["state"]["value"] == 3 for m in state.values())
    assert outputs.load_metrics(tmp_path / "rep") == {"k": 3.0}
    assert (tmp_path / "rep" / "figures" / "line.png").exists()
    kinds = [o.get("data", {}).keys() for c in executed.cells if c.cell_type == "code" for o in c.outputs]
    assert any("image/png" in k for k in kinds), "the inline backend shows the figure in the notebook"


def test_measurements_are_recorded_but_never_compared(reference_and_run: tuple[Path, Path]) -> None:
    ref, run = reference_and_run
    outputs.record_metric("wall_s", 12.3, run, reproducible=False)
    assert outputs.load_metrics(run, "measurements.json") == {"wall_s": 12.3}
    assert "wall_s" not in outputs.load_metrics(run)
    assert report.compare_run(run, ref) == []


def test_an_execution_is_reused_only_for_the_same_sources(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    calls = []

    def fake_execute(chapter, out, run_dir, parameters=None, timeout_s=0.0, env=None, skip_tags=()):  # type: ignore[no-untyped-def]
        calls.append(dict(parameters or {}))
        Path(run_dir).mkdir(parents=True, exist_ok=True)
        Path(out).write_text("{}")
        return Path(out)

    monkeypatch.setattr(report, "execute", fake_execute)
    src = tmp_path / "notebooks" / "x.ipynb"
    src.parent.mkdir()
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# X")])
    nbformat.write(nb, src)
    layout, chapter = report.Layout(REPO), report.Chapter.from_notebook(src)
    out, run = tmp_path / "x.ipynb", tmp_path / "x"

    def job(dataset: str, reads: tuple[Path, ...] = ()) -> report.Job:
        return report.Job(chapter, out, run, {"dataset": dataset}, dataset, reads)

    assert report._execute_cached(layout, job("data_0"), force=False)
    assert not report._execute_cached(layout, job("data_0"), force=False)
    assert report._execute_cached(layout, job("data_1"), force=False)  # other parameters
    nb.cells.append(nbformat.v4.new_markdown_cell("changed"))
    nbformat.write(nb, src)
    assert report._execute_cached(layout, job("data_1"), force=False)  # other source
    assert report._execute_cached(layout, job("data_1"), force=True)
    # an execution that reads another's result is stale when that one was executed again
    other = tmp_path / "other"
    other.mkdir()
    (other / "SOURCE_SHA256").write_text("a\n")
    assert report._execute_cached(layout, job("data_1", (other,)), force=False)
    assert not report._execute_cached(layout, job("data_1", (other,)), force=False)
    (other / "SOURCE_SHA256").write_text("b\n")
    assert report._execute_cached(layout, job("data_1", (other,)), force=False)
    assert len(calls) == 6
