"""The report's pages: paragraphs written from metrics, figures placed by the caption table, and every
number on the summary page traced to the run it names."""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest

from pfslam.report import captions, driver as report, numbers, outputs
from pfslam.report.pages import Run, benchmark_paragraph, dataset_page, thor_paragraph
from pfslam.report.summary import summary_page

REPO = Path(__file__).resolve().parent.parent
FF = "07_full_filter"


def _run(chapter: str, dataset: str, variant: str = "", run_dir: Path | None = None, **metrics: float) -> Run:
    profile = variant.split("-")[0] if variant else "best"
    return Run(chapter, chapter, dataset, variant, {"dataset": dataset, "profile": profile},
               run_dir or Path("/nowhere"), metrics)


def _ff(variant: str, ate: float, particles: int, **more: float) -> Run:
    return _run(FF, "data_0", variant, ate_rmse_m=ate, particles=particles, scans=12886, dr_ate_rmse_m=2.46, **more)


# --- paragraphs ---------------------------------------------------------------------------------------


def test_a_good_run_is_set_against_dead_reckoning_the_true_pose_map_and_the_other_runs() -> None:
    runs = [_run("01_problem", "data_0", scans=12886, duration_s=322.1, dead_reckoning_ate_m=2.46),
            _ff("best-n1200", 0.0333, 1200, map_f1=0.968, truth_map_f1=0.951),
            _ff("best-n2000", 0.0350, 2000),
            _ff("study-n1200", 1.20, 1200),
            _run("10_texture", "data_0", "best-n2000", psnr_filter_db=33.0, psnr_true_db=36.1)]
    text = thor_paragraph("data_0", runs)
    assert "12,886 scans over 5 minutes" in text
    assert "the `best` profile and 1,200 particles" in text
    assert "33.3 mm off the truth (ATE RMSE), 74 times less than dead reckoning's 2.46 m" in text
    assert "F1 0.968" in text and "no less than the 0.951 of the map drawn from the same scans at the true poses" in text
    tie = thor_paragraph("data_0", [_ff("best-n1200", 0.0333, 1200, map_f1=0.992, truth_map_f1=0.993)])
    assert "as good as the map drawn from the same scans at the true poses (0.993)" in tie
    assert "With 2,000 particles the ATE is 35.0 mm, about the same" in text
    assert "The `study` profile with 1,200 particles ends at 1.20 m: 36 times the error of `best`" in text
    assert "33.0 dB PSNR against 36.1 dB from the true poses: the pose error leaves seams" in text


def test_a_run_worse_than_dead_reckoning_says_it_went_wrong() -> None:
    text = thor_paragraph("data_4", [_run(FF, "data_4", "best-n1200", ate_rmse_m=7.5, dr_ate_rmse_m=6.9, particles=1200,
                                          map_f1=0.59, truth_map_f1=0.93)])
    assert "the filter went wrong" in text and "no better than dead reckoning's 6.90 m" in text
    assert "below the 0.930 of the map drawn from the same scans at the true poses" in text


def test_a_run_that_corrects_only_part_of_the_drift_says_so() -> None:
    text = thor_paragraph("data_4", [_run(FF, "data_4", "best-n1200", ate_rmse_m=0.83, dr_ate_rmse_m=6.91, particles=1200),
                                     _run(FF, "data_4", "best-n2000", ate_rmse_m=0.41, dr_ate_rmse_m=6.91, particles=2000)])
    assert "8 times less than dead reckoning's 6.91 m" in text
    assert "With 2,000 particles the ATE is 0.410 m, 51 % less" in text
    text = thor_paragraph("x", [_run(FF, "x", "best-n1200", ate_rmse_m=1.5, dr_ate_rmse_m=2.0, particles=1200)])
    assert "only 25 % less than dead reckoning's 2.00 m" in text


def test_missing_metrics_leave_their_sentences_out() -> None:
    text = thor_paragraph("data_2", [_run("01_problem", "data_2", scans=12790, dead_reckoning_ate_m=1.52)])
    assert "12,790 scans" in text and "1.52 m" in text and "No full-filter run" in text
    assert not re.search(r"None|nan|\?", text)
    assert thor_paragraph("data_2", []) == "No full-filter run was made on it."


def test_a_benchmark_paragraph_names_the_best_profile_odometry_and_the_published_systems() -> None:
    r = _run("08_benchmark", "intel", "whole", odometry_trans_mean_m=0.30, study_relations_trans_mean_m=0.5,
             best_relations_trans_mean_m=0.08, benchmark_relations_trans_mean_m=0.05, benchmark_relations_used=5000)
    text = benchmark_paragraph("intel", [r])
    assert "no ground truth" in text and "Odometry alone is off by 0.300 m per relation" in text
    assert "the `benchmark` profile at 0.050 m over 5,000 relations, 6 times less than odometry" in text
    assert "The `study` profile reaches 0.500 m, worse than odometry." in text
    assert "from 20.0 mm (Graph FLIRT) to 0.220 m (scan matching)" in text
    assert "better than scan matching, GMapping (50 particles), worse than the rest" in text


# --- numbers --------------------------------------------------------------------------------------------


def test_counts_print_as_integers_and_units_go_in_headers() -> None:
    assert numbers.format_value("scans", 12886.0) == "12,886"
    assert numbers.format_value("odometry_relations_used", 1.289e4) == "12,890"
    assert numbers.format_value("joint_dropped_data_4", 400.0) == "400"
    assert "e+" not in numbers.format_value("anything", 12886.0)
    assert numbers.metric_label("sim_ate_best_m") == "sim ate best (m)"
    assert numbers.metric_label("texture_wall_s") == "texture wall (s)"
    with pytest.raises(ValueError, match="at most 10 columns"):
        numbers.Table([str(i) for i in range(11)])


def _runs_on_disk(tmp_path: Path) -> list[Run]:
    runs = []
    for k, (ds, variant, n) in enumerate([("data_0", "best-n1200", 1200), ("data_0", "best-n2000", 2000),
                                          ("data_3", "best-n1200", 1200), ("data_3", "best-n2000", 2000)]):
        d = tmp_path / ds / variant
        for key, v in {"ate_rmse_m": 0.01 * (k + 1), "ate_rmse_aligned_m": 0.009, "map_f1": 0.9 + 0.01 * k,
                       "truth_map_f1": 0.95, "dr_ate_rmse_m": 2.46, "scans": 12886 - k, "particles": n}.items():
            outputs.record_metric(key, v, d)
        outputs.record_metric("wall_s", 80.0 + k, d, reproducible=False)
        runs.append(Run.load(FF, "The full filter", ds, variant, {"profile": "best", "dataset": ds}, d))
    wide = tmp_path / "data_0" / "long"
    for i in range(48):
        outputs.record_metric(f"sim_ate_variant_{i:02d}_m", 0.001 * i, wide)
    runs.append(Run.load("09_ablations", "Ablations", "data_0", "long", {"dataset": "data_0"}, wide))
    bench = tmp_path / "intel" / "whole"
    for key, v in {"scans": 13631, "odometry_trans_mean_m": 0.3, "odometry_trans_std_m": 0.2, "odometry_relations_used": 2000,
                   "best_relations_trans_mean_m": 0.05, "best_relations_trans_std_m": 0.04, "best_relations_rot_mean_deg": 1.1,
                   "best_relations_rot_std_deg": 0.9, "best_relations_used": 2000, "best_particles": 30}.items():
        outputs.record_metric(key, v, bench)
    runs.append(Run.load("08_benchmark", "The benchmark", "intel", "whole", {"dataset": "intel"}, bench))
    return runs


TITLES = {FF: "The full filter", "08_benchmark": "The benchmark", "09_ablations": "Ablations"}


def test_every_number_on_the_summary_page_is_its_runs_metric(tmp_path: Path) -> None:
    runs = _runs_on_disk(tmp_path)
    page = tmp_path / "index.md"
    numbers.render_page(page, summary_page(runs, TITLES))
    assert numbers.check_page(page) == []
    md = page.read_text()
    assert "12,886" in md and "e+" not in md
    # every table at most 10 columns: the 48 ablation metrics are rows, not columns
    for line in md.splitlines():
        if line.startswith("|"):
            assert line.count(" | ") + 1 <= 10, line
    assert "| sim ate variant_47 (m) | 0.047 |" in md
    assert "| intel | published: GMapping (50 particles) |" in md


def test_the_check_catches_a_number_that_is_not_its_runs(tmp_path: Path) -> None:
    runs = _runs_on_disk(tmp_path)
    page = tmp_path / "index.md"
    numbers.render_page(page, summary_page(runs, TITLES))
    outputs.record_metric("ate_rmse_m", 0.5, runs[0].run_dir)  # the run changed after the page was written
    problems = numbers.check_page(page)
    assert len(problems) == 2  # its ATE is in the accuracy table and in the particle-count table
    assert all("0.010" in p and "0.5" in p and "best-n1200" in p for p in problems)
    outputs.record_metric("ate_rmse_m", 0.01, runs[0].run_dir)
    page.write_text(page.read_text().replace("# Report\n", "# Report\n\nThe filter is 42 times better.\n"))
    (problem,) = numbers.check_page(page)
    assert "42" in problem and "outside a table" in problem
    page.write_text(page.read_text().replace("The filter is 42 times better.\n", "").replace("| 0.950 |", "| 0.950 1.5 |", 1))
    (problem,) = numbers.check_page(page)
    assert "2 numbers" in problem and "1 sources" in problem


# --- figures and captions -------------------------------------------------------------------------------


def test_every_figure_of_a_chapter_in_the_report_has_a_caption() -> None:
    for name in report.toc_chapters(REPO / "book"):
        chapter = report.Chapter.from_notebook(REPO / "notebooks" / f"{name}.ipynb")
        if not chapter.report_datasets:
            continue
        for png in sorted((REPO / "tests" / "references" / name).glob("*.png")):
            cap = captions.caption_for(name, png.stem)
            assert cap.text and cap.text[0].isupper() and cap.text.endswith("."), (name, png.stem)
    with pytest.raises(KeyError, match="no entry in pfslam.report.captions.CAPTIONS"):
        captions.caption_for(FF, "no_such_figure")


def _figure(run_dir: Path, name: str) -> None:
    (run_dir / "figures").mkdir(parents=True, exist_ok=True)
    (run_dir / "figures" / f"{name}.png").write_bytes(b"png")


def test_a_page_shows_its_own_figures_once_and_a_real_logs_figure_only_on_that_logs_page(tmp_path: Path) -> None:
    runs = []
    for variant in ("best-n1200", "best-n2000"):
        d = tmp_path / "data_0" / variant
        for f in ("final_map", "error_over_time", "maps_over_time"):
            _figure(d, f)
        runs.append(Run(FF, "The full filter", "data_0", variant, {"profile": "best"}, d, {"ate_rmse_m": 0.03}))
    abl = tmp_path / "data_0" / "long"
    _figure(abl, "ablation_ate")
    _figure(abl, "ablation_relations")
    runs.append(Run("09_ablations", "Ablations", "data_0", "long", {"real_log": "mit-csail"}, abl, {}))
    prob = tmp_path / "data_0" / "01"
    _figure(prob, "benchmark_scans")
    _figure(prob, "overview")
    runs.append(Run("01_problem", "The problem", "data_0", "", {}, prob, {}))
    titles = {"01_problem": "The problem", FF: "The full filter", "09_ablations": "Ablations"}
    blocks, copies = dataset_page("data_0", runs, titles, "data_0")
    names = [n for _, n in copies]
    assert names == ["01_problem--overview.png", "07_full_filter--best-n1200--final_map.png",
                     "07_full_filter--best-n1200--error_over_time.png", "09_ablations--long--ablation_ate.png"]
    md = "\n".join(b for b in blocks if isinstance(b, str))
    assert "final_map" not in md.replace("final_map.png", "")  # captions in words, not slugs
    assert "The filter's map at the end of the log" in md
    _, copies = dataset_page("mit-csail", runs, titles, "mit-csail")
    assert [n for _, n in copies] == ["data_0--09_ablations--long--ablation_relations.png"]


# --- the driver -------------------------------------------------------------------------------------------


def test_texture_report_runs_read_the_full_filter_runs_and_run_after_them(monkeypatch: pytest.MonkeyPatch) -> None:
    layout = report.Layout(REPO)
    jobs = report.report_jobs(layout)
    texture = [j for j in jobs if j.chapter.name == "10_texture"]
    assert texture
    by_dir = {j.run_dir: j for j in jobs}
    for j in texture:
        (read,) = j.reads
        assert by_dir[read].chapter.name == FF and by_dir[read].label.endswith(j.label.rsplit(" on ", 1)[1])
        assert j.parameters is not None and j.parameters["filter_run"] == str(read)
    order: list[str] = []
    monkeypatch.setattr(report, "_run_job", lambda layout, job, force, env: order.append(job.label) or (1.0, 1.0))
    sample = texture[:1] + [by_dir[texture[0].reads[0]]]  # the reader first in the list
    report.run_jobs(layout, sample, workers=1, log=lambda _: None)
    assert order == [sample[1].label, sample[0].label]


def test_the_book_keeps_the_report_pages_when_the_report_runs_are_fresh(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    (repo / "book").mkdir(parents=True)
    (repo / "notebooks").mkdir()
    (repo / "pfslam").mkdir()
    (repo / "book" / "_toc.yml").write_text("format: jb-book\nroot: intro\nchapters:\n  - file: _generated/07_filter\n")
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell("# The full filter"),
                                         nbformat.v4.new_code_cell("dataset = 'data_0'\nparticles = 10",
                                                                   metadata={"tags": ["parameters"]})])
    nb.metadata["pfslam"] = {"report_datasets": ["data_0"], "report_variants": {"n20": {"particles": 20}}}
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, repo / "notebooks" / "07_filter.ipynb")
    layout = report.Layout(repo)
    (job,) = report.report_jobs(layout)
    assert not report.report_is_fresh(layout)
    job.run_dir.mkdir(parents=True)
    job.out.write_text("{}")
    (job.run_dir / "SOURCE_SHA256").write_text(report.job_digest(layout, job) + "\n")
    assert report.report_is_fresh(layout)
    nb.cells.append(nbformat.v4.new_markdown_cell("changed"))
    nbformat.write(nb, repo / "notebooks" / "07_filter.ipynb")
    assert not report.report_is_fresh(layout)


# --- the built report, when `make report` has run -----------------------------------------------------------


def test_the_built_summary_page_matches_its_runs() -> None:
    page = REPO / "book" / "_generated" / "report" / "index.md"
    if not page.with_name("index.md.sources.json").exists() or (page.parent / "data" / "not-run.md").exists():
        pytest.skip("the report was not run here (`make report`)")
    assert numbers.check_page(page) == []


def test_book_only_cells_record_no_metric_and_save_no_figure_of_a_data_set_page() -> None:
    """The report's runs skip them (pfslam.report.driver.BOOK_ONLY_TAG): nothing a report page shows may come from one."""
    import fnmatch
    import re

    from pfslam.report.captions import CAPTIONS, CHAPTER

    checked = 0
    for chapter in CAPTIONS:
        nb = nbformat.read(REPO / "notebooks" / f"{chapter}.ipynb", as_version=4)
        for cell in nb.cells:
            if report.BOOK_ONLY_TAG not in cell.metadata.get("tags", []):
                continue
            checked += 1
            assert "record_metric" not in cell.source, f"{chapter}: a book-only cell records a metric:\n{cell.source[:200]}"
            for name in re.findall(r"save_figure\([^,]+,\s*f?[\"']([^\"']+)[\"']", cell.source):
                pattern = re.sub(r"\{[^}]*\}", "*", name)
                matches = [f for f in CAPTIONS[chapter] if fnmatch.fnmatchcase(f, pattern)]
                assert matches and all(CAPTIONS[chapter][f].page == CHAPTER for f in matches), (
                    f"{chapter}: book-only cell saves {name!r}, which a report page shows")
    assert checked >= 10
