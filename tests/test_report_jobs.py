"""pfslam.report.driver runs its executions in parallel: each job in its own process and kernel."""

from __future__ import annotations

import json
import os
from pathlib import Path

import nbformat
import pytest

from pfslam.report import driver as report, outputs

REPO = Path(__file__).resolve().parent.parent


def _chapter(tmp_path: Path, name: str, code: str) -> report.Chapter:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell(f"# {name}"),
                nbformat.v4.new_code_cell("dataset = 'data_0'", metadata={"tags": ["parameters"]}),
                nbformat.v4.new_code_cell(code)]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    source = tmp_path / "notebooks" / f"{name}.ipynb"
    source.parent.mkdir(exist_ok=True)
    nbformat.write(nb, source)
    return report.Chapter.from_notebook(source)


RECORD = ("import os\nfrom pfslam.report import record_metric\n"
          "record_metric('numba_threads', int(os.environ['NUMBA_NUM_THREADS']))\n"
          "record_metric('pid', os.getpid())\nrecord_metric('is_b', dataset == 'b')")


@pytest.mark.slow
def test_jobs_run_side_by_side_each_kernel_with_its_share_of_the_cores(tmp_path: Path) -> None:
    chapter = _chapter(tmp_path, "rec", RECORD)
    jobs = [report.Job(chapter, tmp_path / f"{d}.ipynb", tmp_path / d, {"dataset": d}, d) for d in "ab"]
    logged: list[str] = []
    times = report.run_jobs(report.Layout(REPO), jobs, workers=2, log=logged.append)
    assert sorted(times) == ["a", "b"]
    metrics = {d: outputs.load_metrics(tmp_path / d) for d in "ab"}
    cores = os.cpu_count() or 1
    assert {m["numba_threads"] for m in metrics.values()} == {max(1, cores // 2)}
    assert metrics["a"]["pid"] != metrics["b"]["pid"]
    assert (metrics["a"]["is_b"], metrics["b"]["is_b"]) == (0.0, 1.0)  # each got its own parameters
    # the second call finds both fresh
    assert report.run_jobs(report.Layout(REPO), jobs, workers=2, log=logged.append) == {}
    assert sum("up to date" in line for line in logged) == 2


@pytest.mark.slow
def test_a_failing_job_fails_the_run_and_names_its_notebook(tmp_path: Path) -> None:
    good = _chapter(tmp_path, "good", "x = 1")
    bad = _chapter(tmp_path, "bad", "raise ValueError('broken on purpose')")
    jobs = [report.Job(good, tmp_path / "good.ipynb", tmp_path / "good", {"dataset": "a"}, "good"),
            report.Job(bad, tmp_path / "bad.ipynb", tmp_path / "bad", {"dataset": "a"}, "bad")]
    with pytest.raises(RuntimeError, match=r"bad\.ipynb") as err:
        report.run_jobs(report.Layout(REPO), jobs, workers=2, log=lambda _: None)
    assert "broken on purpose" in str(err.value.__cause__)
    assert not (tmp_path / "bad" / "SOURCE_SHA256").exists()  # a failed execution is never taken as fresh
    assert json.loads((tmp_path / "bad.ipynb").read_text())["cells"]  # papermill wrote what it ran, for a person to read


@pytest.mark.slow
def test_a_job_that_reads_another_starts_after_it_even_side_by_side(tmp_path: Path) -> None:
    writer = _chapter(tmp_path, "writer", "import time\ntime.sleep(2)\nfrom pfslam.report import record_metric\n"
                                          "record_metric('answer', 42)")
    reader = _chapter(tmp_path, "reader", "import json, pathlib\nfrom pfslam.report import record_metric\n"
                                          "record_metric('read', json.loads((pathlib.Path(dataset) / 'metrics.json').read_text())['answer'])")
    w = report.Job(writer, tmp_path / "w.ipynb", tmp_path / "w", {"dataset": "a"}, "writer")
    r = report.Job(reader, tmp_path / "r.ipynb", tmp_path / "r", {"dataset": str(tmp_path / "w")}, "reader", (tmp_path / "w",))
    cpu: dict[str, float] = {}
    times = report.run_jobs(report.Layout(REPO), [r, w], workers=2, log=lambda _: None, cpu=cpu)
    assert sorted(times) == sorted(cpu) == ["reader", "writer"]
    assert outputs.load_metrics(tmp_path / "r")["read"] == 42.0
    assert all(c > 0 for c in cpu.values())  # the kernels' CPU time is counted


def test_the_next_job_is_the_one_with_the_longest_expected_path_to_the_end(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    shipped = tmp_path / "expected.json"
    shipped.write_text(json.dumps({"short": {"wall_s": 10}, "long": {"wall_s": 100}, "reader": {"wall_s": 95},
                                   "middle": {"wall_s": 50}}))
    monkeypatch.setattr(report, "EXPECTED_TIMINGS", shipped)
    layout = report.Layout(tmp_path)  # no build/executed/timings.json here: the shipped times decide
    chapter = report.Chapter.from_notebook(_chapter(tmp_path, "any", "x = 1").source)

    def job(label: str, reads: tuple[Path, ...] = ()) -> report.Job:
        return report.Job(chapter, tmp_path / f"{label}.ipynb", tmp_path / label, {"dataset": label}, label, reads)

    jobs = [job("short"), job("middle"), job("long"), job("reader", (tmp_path / "short",)), job("unknown")]
    assert report.expected_wall_s(layout, jobs) == [10, 50, 100, 95, 72.5]  # unknown: the median of the known
    # short (10 s) is on the way to reader (95 s): 105 s to the end from it, more than long's 100
    order: list[str] = []
    monkeypatch.setattr(report, "_run_job", lambda layout, job, force, env: order.append(job.label) or (1.0, 1.0))
    report.run_jobs(layout, jobs, workers=1, log=lambda _: None)
    assert order == ["short", "long", "reader", "unknown", "middle"]
    # this machine's last run, when there is one, wins over the shipped times
    (layout.executed).mkdir(parents=True)
    (layout.executed / report.TIMINGS_FILE).write_text(json.dumps({"middle": {"wall_s": 500, "cpu_s": 1}}))
    order.clear()
    report.run_jobs(layout, jobs, workers=1, log=lambda _: None)
    assert order[0] == "middle"


def test_the_shipped_expected_times_name_every_report_execution() -> None:
    layout = report.Layout(REPO)
    labels = {j.label for j in report.book_jobs(layout, log=lambda *_: None) + report.report_jobs(layout)}
    shipped = json.loads(report.EXPECTED_TIMINGS.read_text())
    assert labels <= set(shipped), f"refresh {report.EXPECTED_TIMINGS} from build/executed/timings.json: {sorted(labels - set(shipped))}"


@pytest.mark.slow
def test_a_report_run_leaves_out_the_book_only_cells(tmp_path: Path) -> None:
    chapter = _chapter(tmp_path, "tagged", "from pfslam.report import record_metric\nrecord_metric('kept', 1)")
    nb = nbformat.read(chapter.source, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell("raise ValueError('the book only')", metadata={"tags": [report.BOOK_ONLY_TAG]}))
    nbformat.write(nb, chapter.source)
    report.execute(chapter, tmp_path / "r.ipynb", tmp_path / "r", {"dataset": "x"}, skip_tags=(report.BOOK_ONLY_TAG,))
    assert outputs.load_metrics(tmp_path / "r")["kept"] == 1.0
    assert sorted(p.name for p in tmp_path.glob("*.ipynb")) == ["r.ipynb"]  # the filtered input is gone
    with pytest.raises(Exception, match="the book only"):
        report.execute(chapter, tmp_path / "b.ipynb", tmp_path / "b", {"dataset": "x"})


def test_only_the_report_runs_skip_the_book_only_cells() -> None:
    layout = report.Layout(REPO)
    assert all(j.skip_tags == (report.BOOK_ONLY_TAG,) for j in report.report_jobs(layout))
    assert all(j.skip_tags == () for j in report.book_jobs(layout, log=lambda *_: None))
