"""Benchmark scoring: the README's odometry numbers as the metric check, and a short SLAM run scored."""

from __future__ import annotations

from pathlib import Path

import pytest

from pfslam.eval.benchmark import load_log, odometry_baseline, score_log


def test_load_log_refuses_unknown_suffix(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"unknown log type '\.txt'"):
        load_log(tmp_path / "x.txt")


@pytest.mark.realdata
@pytest.mark.parametrize(
    ("name", "log_file", "mean_m", "std_m", "used"),
    [
        pytest.param("intel", "intel.orig.bag", 7.38, 14.35, 2984, marks=pytest.mark.slow),
        ("fr079", "fr079.orig.bag", 6.50, 13.66, 1685),
        ("mit-csail", "mit-csail.orig.bag", 1.68, 5.29, 1172),
        ("mit-csail", "mit-csail.clf", 1.68, 5.29, 1172),
    ],
)
def test_odometry_alone_matches_the_readme(freiburg_dir: Path, name: str, log_file: str, mean_m: float, std_m: float, used: int) -> None:
    row = odometry_baseline(freiburg_dir / log_file, freiburg_dir / f"{name}.relations")
    assert row["log"] == name
    assert round(row["relations_trans_mean_m"], 2) == mean_m
    # the README's numbers are of the base's poses; scored as the laser's (the relations' frame, 0.04 m
    # ahead on FR079) its std is 13.670 against 13.664
    assert row["relations_trans_std_m"] == pytest.approx(std_m, abs=0.01)
    assert row["relations_used"] == used and row["relations_missing"] == 0


@pytest.mark.realdata
def test_odometry_alone_does_not_depend_on_the_angle_convention(freiburg_dir: Path) -> None:
    a = odometry_baseline(freiburg_dir / "mit-csail.orig.bag", freiburg_dir / "mit-csail.relations", "degree")
    b = odometry_baseline(freiburg_dir / "mit-csail.orig.bag", freiburg_dir / "mit-csail.relations")
    assert a["relations_trans_mean_m"] == b["relations_trans_mean_m"]


@pytest.mark.realdata
@pytest.mark.slow
def test_score_a_short_run(freiburg_dir: Path) -> None:
    slam = pytest.importorskip("pfslam.slam")
    cfg = slam.SlamConfig(particles=10)
    row = score_log(freiburg_dir / "mit-csail.orig.bag", freiburg_dir / "mit-csail.relations", cfg, max_scans=120)
    assert row["scans"] == 120 and row["wall_s"] > 0
    assert row["realtime_factor"] == pytest.approx(row["data_s"] / row["wall_s"])
    assert row["relations_used"] + row["relations_missing"] == 1172
    assert 0 < row["relations_used"] < 1172  # only relations within the first 120 scans are scored


@pytest.mark.realdata
def test_a_run_on_fr079_scores_the_laser_not_the_base(freiburg_dir: Path, tmp_path: Path) -> None:
    # FR079's laser sits 0.04 m ahead of the base; the relations are the laser's motions
    import json

    from pfslam.cli import main
    from pfslam.eval.evaluate import evaluate_files
    from pfslam.eval.metrics import read_relations, relation_errors
    from pfslam.export import read_tum

    out = tmp_path / "fr079"
    argv = ["run", "--log", str(freiburg_dir / "fr079.orig.bag"), "--relations", str(freiburg_dir / "fr079.relations"),
            "--max-scans", "400", "--profile", "benchmark", "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["relations_laser_mount"] == pytest.approx([0.04, 0.0, 0.0])
    stamps, base = read_tum(out / "trajectory.tum")  # the file holds the base's poses
    rel = read_relations(freiburg_dir / "fr079.relations")
    laser = relation_errors(stamps, base, rel, mount=[0.04, 0.0, 0.0]).summary()
    assert laser["relations_used"] == m["relations_used"] > 50
    assert m["relations_trans_mean_m"] == pytest.approx(laser["relations_trans_mean_m"], rel=1e-6)
    assert relation_errors(stamps, base, rel).summary()["relations_trans_mean_m"] != pytest.approx(m["relations_trans_mean_m"])
    again = evaluate_files(freiburg_dir / "fr079.relations", out / "trajectory.tum", mount=(0.04, 0.0, 0.0))
    assert again["relations_trans_mean_m"] == pytest.approx(m["relations_trans_mean_m"], rel=1e-6)
