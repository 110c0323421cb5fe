"""The book's configuration and its built HTML, without a browser (see test_browser.py for that).

Configuration checks always run. Checks of the built HTML need ``make book`` (``make test`` runs it
first): skipped with the reason when it is absent, failed under CI.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import nbformat
import pytest
import yaml

from pfslam.report import captions, driver as report, numbers, outputs

REPO = Path(__file__).resolve().parent.parent
BOOK = REPO / "book"
HTML = BOOK / "_build" / "html"
REMOTE_RESOURCE = re.compile(r'<(script|link|img|iframe|source|video|audio|embed)\b[^>]*?\b(src|href)\s*=\s*["\']?((?:https?:)?//[^"\' >]+)', re.I)


def _config() -> dict:
    return yaml.safe_load((BOOK / "_config.yml").read_text())


def test_build_never_executes_and_loads_nothing_remote() -> None:
    cfg = _config()
    assert cfg["execute"]["execute_notebooks"] == "off"
    assert cfg["only_build_toc_files"] is True
    assert cfg["launch_buttons"]["thebe"] is False and not cfg["launch_buttons"]["binderhub_url"]
    sphinx = cfg["sphinx"]["config"]
    assert "sphinx_thebe" not in sphinx["extensions"]
    assert "://" not in sphinx["mathjax_path"]
    assert sphinx["nb_ipywidgets_js"] and all("://" not in url for url in sphinx["nb_ipywidgets_js"])
    static = [BOOK / d for d in sphinx["html_static_path"]]
    assert BOOK / "_vendor" in static
    assert not (BOOK / "_static").exists(), "vendored files go to book/_vendor (git-ignored), not _static"


def test_toc_points_only_at_generated_copies() -> None:
    """Chapters come from _generated/ (executed copies); every one has a clean source in notebooks/."""
    toc = (BOOK / "_toc.yml").read_text()
    files = re.findall(r"(?:file|glob):\s*(\S+)", toc)
    assert files and all(f.startswith("_generated/") for f in files), files
    for name in report.toc_chapters(BOOK):
        assert (REPO / "notebooks" / f"{name}.ipynb").exists()


def test_browser_scripts_are_pinned() -> None:
    """package.json pins exact versions and package-lock.json holds exactly those."""
    pkg = json.loads((BOOK / "package.json").read_text())
    lock = json.loads((BOOK / "package-lock.json").read_text())
    assert set(pkg["dependencies"]) == {"@jupyter-widgets/html-manager", "mathjax"}
    for name, version in pkg["dependencies"].items():
        assert re.fullmatch(r"\d+\.\d+\.\d+", version), f"{name} must be pinned exactly, got {version!r}"
        entry = lock["packages"][f"node_modules/{name}"]
        assert entry["version"] == version and entry["integrity"].startswith("sha512-")
    assert pkg["dependencies"]["mathjax"].startswith("3.")


def test_make_offline_strips_the_player_stylesheet_and_rejects_other_remote_loads(tmp_path: Path) -> None:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x")])
    player = '<link rel="stylesheet"\nhref="https://maxcdn.bootstrapcdn.com/font-awesome/4.4.0/css/font-awesome.min.css">\n<div class="animation"></div>'
    nb.cells[0].outputs = [nbformat.v4.new_output("display_data", data={"text/html": player})]
    path = tmp_path / "a.ipynb"
    nbformat.write(nb, path)
    assert report.make_offline(path) == 1
    html = nbformat.read(path, as_version=4).cells[0].outputs[0].data["text/html"]
    assert "maxcdn" not in html and 'class="animation"' in html
    nb.cells[0].outputs = [nbformat.v4.new_output("display_data", data={"text/html": '<script src="https://cdn.example/x.js"></script>'})]
    nbformat.write(nb, path)
    with pytest.raises(ValueError, match="cell 0 .*remote"):
        report.make_offline(path)


def test_widget_state_of_removed_cells_is_dropped(tmp_path: Path) -> None:
    """A live interact cell the book removes leaves no widget state (the page would load the manager for nothing)."""
    view = {"application/vnd.jupyter.widget-view+json": {"model_id": "m1", "version_major": 2, "version_minor": 0}}
    live = nbformat.v4.new_code_cell("interact(...)", metadata={"tags": ["remove-cell"]})
    live.outputs = [nbformat.v4.new_output("display_data", data=dict(view))]
    nb = nbformat.v4.new_notebook(cells=[live])
    nb.metadata["widgets"] = {"application/vnd.jupyter.widget-state+json": {"state": {}}}
    path = tmp_path / "a.ipynb"
    nbformat.write(nb, path)
    report.make_offline(path)
    assert "widgets" not in nbformat.read(path, as_version=4).metadata
    shown = nbformat.v4.new_code_cell("a widget the book shows")
    shown.outputs = [nbformat.v4.new_output("display_data", data=dict(view))]
    nb.cells.append(shown)
    assert report.drop_unshown_widget_state(nb) is False and "widgets" in nb.metadata


def test_report_pages_gather_figures_and_metrics(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """One page per data set with its figures and metrics; a summary table across data sets."""
    import matplotlib.pyplot as plt

    repo = tmp_path / "repo"
    (repo / "book").mkdir(parents=True)
    (repo / "notebooks").mkdir()
    (repo / "book" / "_toc.yml").write_text("format: jb-book\nroot: intro\nchapters:\n  - file: _generated/07_filter\n")
    monkeypatch.setitem(captions.CAPTIONS, "07_filter", {"final_map": captions.Caption("The final map.")})
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# The full filter")])
    nb.metadata["pfslam"] = {"report_datasets": ["data_0", "data_1"]}
    nbformat.write(nb, repo / "notebooks" / "07_filter.ipynb")
    layout = report.Layout(repo)
    runs = {}
    for k, ds in enumerate(["data_0", "data_1"]):
        run = tmp_path / ds
        fig, ax = plt.subplots()
        outputs.save_figure(fig, "final_map", run)
        plt.close(fig)
        outputs.record_metric("ate_rmse_m", 0.1 * (k + 1), run)
        runs[ds] = {"07_filter": run}
    report.write_report_pages(layout, runs)
    summary = (layout.generated / "report" / "index.md").read_text()
    assert "## The full filter" in summary
    assert numbers.check_page(layout.generated / "report" / "index.md") == []
    page = (layout.generated / "report" / "data" / "data_0.md").read_text()
    assert page.startswith("# data_0") and "```{figure} data_0/07_filter--final_map.png" in page
    assert (layout.generated / "report" / "data" / "data_0" / "07_filter--final_map.png").exists()
    assert "| ATE (m) | 0.100 |" in page


def test_a_chapter_without_its_data_becomes_a_page_that_says_how_to_get_it(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PFSLAM_DATA_DIR", str(tmp_path / "nowhere"))
    src = tmp_path / "08_benchmark.ipynb"
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# The real benchmark")])
    nb.metadata["pfslam"] = {"requires_data": "freiburg"}
    nbformat.write(nb, src)
    chapter = report.Chapter.from_notebook(src)
    missing = report._missing_data(chapter)
    assert missing == tmp_path / "nowhere" / "freiburg"
    page = report._no_data_page(chapter, missing)
    assert page.startswith("# The real benchmark") and "make report DATA_DIR=" in page


def test_bad_chapter_metadata_is_named(tmp_path: Path) -> None:
    nb = nbformat.v4.new_notebook()
    nb.metadata["pfslam"] = {"report_datasets": "data_0"}
    nbformat.write(nb, tmp_path / "x.ipynb")
    with pytest.raises(ValueError, match=r"x\.ipynb: metadata\.pfslam\.report_datasets"):
        report.Chapter.from_notebook(tmp_path / "x.ipynb")


# --- the built HTML ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def built() -> Path:
    if not (HTML / "index.html").exists():
        why = f"the book is not built ({HTML} missing; run `make book`)"
        if os.environ.get("CI", "").lower() in {"1", "true", "yes"}:
            pytest.fail(why + " — under CI `make test` builds it first")
        pytest.skip(why)
    return HTML


def test_built_pages_load_no_remote_resource(built: Path) -> None:
    offenders = []
    for page in sorted(built.rglob("*.html")):
        for m in REMOTE_RESOURCE.finditer(page.read_text()):
            offenders.append(f"{page.relative_to(built)}: <{m.group(1)} {m.group(2)}={m.group(3)}>")
    assert offenders == []


def test_vendored_scripts_are_in_the_build(built: Path) -> None:
    static = built / "_static"
    assert (static / "html-manager" / "embed.js").stat().st_size > 100_000
    assert list((static / "html-manager").glob("*.woff2")), "the widget icon fonts load relative to embed.js"
    assert (static / "mathjax" / "tex-mml-chtml.js").exists()
    assert list((static / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2").glob("*.woff"))
    assert (static / "mathjax2-shim.js").exists()


@pytest.mark.parametrize("name", report.toc_chapters(BOOK))
def test_chapter_page_embeds_its_widget_state(built: Path, name: str) -> None:
    page = built / "_generated" / f"{name}.html"
    assert page.exists(), f"{page} was not built"
    html = page.read_text()
    executed = nbformat.read(BOOK / "_generated" / f"{name}.ipynb", as_version=4)
    if "widgets" in executed.metadata:
        assert 'type="application/vnd.jupyter.widget-state+json"' in html
        assert re.search(r'<script src="[./]*_static/html-manager/embed\.js', html)
    assert "mathjax/tex-mml-chtml.js" in html
    # display-only cells are hidden: the tagged cells' source is not shown as plain code
    for cell in executed.cells:
        if "remove-input" in cell.metadata.get("tags", []):
            first = cell.source.strip().splitlines()[-1]
            assert f">{first}<" not in html


ANIMATION_FIRST_FRAME = re.compile(r'frames\[0\]\s*=\s*"data:image/png;base64,([A-Za-z0-9+/=]{40,})')


def _map_animation_chapters() -> list[str]:
    """The chapters with an animation cell that draws a map (``FuncAnimation`` and ``plot_slam_map``)."""
    out = []
    for path in sorted((REPO / "notebooks").glob("*.ipynb")):
        cells = nbformat.read(path, as_version=4).cells
        if any(c.cell_type == "code" and "FuncAnimation(" in c.source and "plot_slam_map(" in c.source for c in cells):
            out.append(path.stem)
    return out


def test_the_maps_of_the_animations_are_at_least_1000_px_wide(built: Path) -> None:
    """Issue 12, item 7: maps at least 1,000 px wide, in the players too (matplotlib's to_jshtml frames)."""
    import base64
    import struct

    chapters = _map_animation_chapters()
    assert len(chapters) >= 4, chapters  # chapters 4, 6, 8 and 9 play a map
    for name in chapters:
        page = built / "_generated" / f"{name}.html"
        firsts = ANIMATION_FIRST_FRAME.findall(page.read_text())
        assert firsts, f"{page.name}: no animation in the built page"
        widths = []
        for frame in firsts:
            head = base64.b64decode(frame[:64])
            assert head[:8] == b"\x89PNG\r\n\x1a\n", page.name
            widths.append(struct.unpack(">I", head[16:20])[0])
        assert max(widths) >= 1000, f"{page.name}: its map animation's frames are {max(widths)} px wide"


def test_report_runs_cover_every_data_set_and_variant(tmp_path: Path) -> None:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# Filter")])
    nb.metadata["pfslam"] = {"report_datasets": ["data_0", "data_4"],
                             "report_variants": {"n1200": {"particles": 1200}, "n2000": {"particles": 2000}}}
    nbformat.write(nb, tmp_path / "07_filter.ipynb")
    runs = report.Chapter.from_notebook(tmp_path / "07_filter.ipynb").report_runs()
    assert runs == [
        ("data_0", "07_filter--n1200", {"dataset": "data_0", "particles": 1200}),
        ("data_0", "07_filter--n2000", {"dataset": "data_0", "particles": 2000}),
        ("data_4", "07_filter--n1200", {"dataset": "data_4", "particles": 1200}),
        ("data_4", "07_filter--n2000", {"dataset": "data_4", "particles": 2000}),
    ]
    nb.metadata["pfslam"] = {"report_datasets": ["data_0"]}
    nbformat.write(nb, tmp_path / "07_filter.ipynb")
    assert report.Chapter.from_notebook(tmp_path / "07_filter.ipynb").report_runs() == [("data_0", "07_filter", {"dataset": "data_0"})]


def test_a_chapter_listed_twice_is_an_error_before_anything_executes(tmp_path: Path) -> None:
    (tmp_path / "_toc.yml").write_text("format: jb-book\nroot: intro\nchapters:\n  - file: _generated/a\n  - file: _generated/a\n")
    with pytest.raises(ValueError, match="_generated/a more than once"):
        report.toc_chapters(tmp_path)


def test_summary_tables_of_the_full_filter_and_the_benchmark(tmp_path: Path) -> None:
    """Chapter 7's runs give a table of every run and the 1200 vs 2000 comparison; chapter 8's a relation table."""
    repo = tmp_path / "repo"
    (repo / "book").mkdir(parents=True)
    (repo / "notebooks").mkdir()
    (repo / "book" / "_toc.yml").write_text(
        "format: jb-book\nroot: intro\nchapters:\n  - file: _generated/07_full_filter\n  - file: _generated/08_benchmark\n")
    variants = {f"{p}-n{n}": {"particles": n, "profile": p} for p in ("study", "best") for n in (1200, 2000)}
    for name, meta in [("07_full_filter", {"report_datasets": ["data_0"], "report_variants": variants}),
                       ("08_benchmark", {"report_datasets": ["intel"], "report_variants": {"whole": {"max_scans": None}}})]:
        nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(f"# Title of {name}")])
        nb.metadata["pfslam"] = meta
        nbformat.write(nb, repo / "notebooks" / f"{name}.ipynb")
    runs: dict[str, dict[str, Path]] = {"data_0": {}, "intel": {}}
    for k, v in enumerate(variants):
        run = tmp_path / v
        outputs.record_metric("ate_rmse_m", 0.1 * (k + 1), run)
        outputs.record_metric("map_f1", 0.5 + 0.1 * k, run)
        outputs.record_metric("wall_s", 10.0 + k, run, reproducible=False)
        outputs.record_metric("particles", variants[v]["particles"], run)
        outputs.record_metric("scans", 12886, run)
        runs["data_0"][f"07_full_filter--{v}"] = run
    bench = tmp_path / "intel-whole"
    for key, value in [("benchmark_relations_trans_mean_m", 0.0412), ("benchmark_relations_trans_std_m", 0.0511),
                       ("benchmark_relations_rot_mean_deg", 0.85), ("benchmark_relations_rot_std_deg", 1.24),
                       ("benchmark_relations_used", 2984), ("odometry_trans_mean_m", 7.378), ("odometry_trans_std_m", 14.345),
                       ("odometry_relations_used", 2984)]:
        outputs.record_metric(key, value, bench)
    outputs.record_metric("benchmark_realtime_factor", 34.0, bench, reproducible=False)
    runs["intel"]["08_benchmark--whole"] = bench
    report.write_report_pages(report.Layout(repo), runs)
    index = repo / "book" / "_generated" / "report" / "index.md"
    summary = index.read_text()
    assert "| [data_0](data/data_0.md) | best | 2,000 | 12,886 | 0.400 | — | 0.800 | — | — |" in summary
    assert "| [data_0](data/data_0.md) | best | 2,000 | 12,886 | 13.0 | — |" in summary  # the time table
    assert "| [data_0](data/data_0.md) | study | 1,200 | 0.100 | 0.500 | 2,000 | 0.200 | 0.600 |" in summary
    assert "| [intel](data/intel.md) | pfslam: benchmark | — | — | 0.041 ± 0.051 | 0.85 ± 1.24 | 2,984 | — | 34.0 |" in summary
    assert "| [intel](data/intel.md) | odometry | — | — | 7.378 ± 14.345 | — | 2,984 | — | — |" in summary
    assert "| intel | published: Cartographer | — | — | 0.023 ± 0.024 | 0.45 ± 1.33 | all | — | — |" in summary
    assert numbers.check_page(index) == []


def test_a_report_run_on_the_defaults_reuses_the_book_execution(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    (repo / "book").mkdir(parents=True)
    (repo / "notebooks").mkdir()
    (repo / "book" / "_toc.yml").write_text("format: jb-book\nroot: intro\nchapters:\n  - file: _generated/01_x\n")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# X"),
                                         nbformat.v4.new_code_cell('dataset = "data_0"  # the data set\nseed = 0',
                                                                   metadata={"tags": ["parameters"]})])
    nb.metadata["pfslam"] = {"report_datasets": ["data_0", "data_1"]}
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, repo / "notebooks" / "01_x.ipynb")
    layout = report.Layout(repo)
    assert report.default_parameters(layout.chapter("01_x")) == {"dataset": "data_0", "seed": 0}
    assert [j.label for j in report.report_jobs(layout)] == ["01_x on data_1"]
    runs = report.report_runs(layout)
    assert runs == {"data_0": {"01_x": layout.executed / "01_x"}, "data_1": {"01_x": layout.executed / "report" / "data_1" / "01_x"}}
    # a value equal in Python but of another type is another run (papermill would inject it as written)
    assert not report._same_as_book(layout.chapter("01_x"), {"seed": 0.0}, {"seed": 0})
