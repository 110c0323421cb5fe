"""The benchmark profile's options on the real Freiburg logs (skipped without the data, failing under CI)."""

from pathlib import Path

import pytest

from pfslam.eval.benchmark import load_log
from pfslam.slam import PROFILES, estimate_odometry_offset


@pytest.mark.slow
@pytest.mark.parametrize(("name", "offset_s"), [("fr079", -0.13), ("intel", 0.0)])
def test_the_odometry_time_offset_of_each_log(freiburg_dir: Path, name: str, offset_s: float) -> None:
    # the odometry written for a scan runs ~0.1 s ahead on FR079 (and MIT CSAIL: -0.10 s, measured, not
    # tested here for time), and is on time on Intel
    log = load_log(freiburg_dir / f"{name}.orig.bag")
    cfg = PROFILES["benchmark"]
    assert cfg.time_offset.offset_s == "auto" and cfg.time_offset.scans == 600
    assert estimate_odometry_offset(log, cfg) == pytest.approx(offset_s, abs=0.015)


@pytest.mark.slow
def test_mit_killian_maps_with_the_benchmark_profile(freiburg_dir: Path, tmp_path: Path) -> None:
    """The first 300 scans (the whole log maps in about 520 s: ``python -m pfslam.eval.benchmark --map mit-killian``)."""
    from pfslam.eval.benchmark import MAP_ONLY_LOGS, map_log

    log_file, options = MAP_ONLY_LOGS["mit-killian"]
    assert options == {"range_max_m": 51.0}  # its "no return" is written as ~51.1 m
    log = load_log(freiburg_dir / log_file, **options)
    assert len(log) == 17480 and log.range_max_m == 51.0
    row = map_log(freiburg_dir / log_file, PROFILES["benchmark"].with_({"time_offset.offset_s": None}), tmp_path,
                  max_scans=300, **options)
    assert row["scans"] == 300 and row["updates"] > 50 and row["path_m"] > 10
    assert (tmp_path / "map.png").stat().st_size > 10_000 and (tmp_path / "map.json").exists()
