"""Beam geometry that varies per scan (interlaced lasers): the log keeps each scan's angles, the filter uses them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pfslam.logs import open_log
from pfslam.logs.log import ScanLog
from pfslam.robot import PlanarLaser
from pfslam.scans import scan_points_at
from pfslam.slam import PROFILES, run

from bagcopy import interlaced, write_bag


def _square_room_log(k: int = 6) -> ScanLog:
    """A robot standing in a 4 m square room, 90 beams; odd scans a quarter beam on with one beam fewer."""
    b = 90
    a = np.linspace(-np.pi / 2, np.pi / 2, b)
    inc = a[1] - a[0]
    angles = np.tile(a, (k, 1))
    angles[1::2, :-1] = a[:-1] + inc / 4
    angles[1::2, -1] = np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        ranges = np.minimum(2.0 / np.abs(np.cos(angles)), 2.0 / np.abs(np.sin(angles))).astype(np.float32)
    return ScanLog(stamps_s=np.arange(k) * 0.1, ranges_m=ranges, angles_rad=angles, odom_pose=np.zeros((k, 3)),
                   range_min_m=0.1, range_max_m=30.0, robot=PlanarLaser(), name="room")  # fmt: skip


def test_scan_points_use_each_scans_angles() -> None:
    log = _square_room_log()
    for k in (0, 1):
        hits = scan_points_at(log, k).hits_xy_m
        assert len(hits) == (90 if k == 0 else 89)
        a = log.beam_angles(k)
        assert np.allclose(np.arctan2(hits[:, 1], hits[:, 0]), a[np.isfinite(a)])
        on_wall = np.isclose(np.abs(hits[:, 0]), 2.0, atol=1e-4) | np.isclose(np.abs(hits[:, 1]), 2.0, atol=1e-4)
        assert on_wall.all()  # the per-scan angle puts every end point on the wall


def test_slice_keeps_per_scan_angles() -> None:
    log = _square_room_log()
    part = log.slice(1, 3)
    assert part.per_scan_angles and np.array_equal(part.angles_rad, log.angles_rad[1:3], equal_nan=True)


def test_filter_runs_on_per_scan_angles() -> None:
    log = _square_room_log()
    result = run(log, PROFILES["benchmark"].with_(particles=5))
    assert result.skipped_updates == 0 and np.abs(result.pose[:, :2]).max() < 0.05


def test_per_scan_angles_that_are_all_equal_give_the_same_run() -> None:
    from dataclasses import replace

    log = _square_room_log()
    one = replace(log, angles_rad=log.angles_rad[0], ranges_m=log.ranges_m[::2].repeat(2, axis=0)[: len(log)])
    tiled = replace(one, angles_rad=np.tile(one.angles_rad, (len(one), 1)))
    cfg = PROFILES["study"].with_(particles=20, seed=3)
    assert np.array_equal(run(one, cfg).pose, run(tiled, cfg).pose)


def test_interlaced_bag_round_trip(tmp_path: Path) -> None:
    log = _square_room_log()
    back = open_log(write_bag(log, tmp_path / "room.bag"))
    assert back.per_scan_angles and back.info["geometries"]["count"] == 2
    assert np.allclose(back.angles_rad, log.angles_rad, equal_nan=True, atol=1e-6)
    assert np.array_equal(back.ranges_m, log.ranges_m, equal_nan=True)
    assert back.info["repairs"]["ranges_nan"] == 0  # the shorter scans' padding is not a defect


# The whole log with the default profile for planar logs (rbpf), seed 1: 0.0287 m (original) and 0.0291 m
# (interlaced); seed 0: 0.0287 and 0.0284. (The one-particle benchmark profile is sensitive to any change
# of the scans on the whole log: 0.0462 m original, 0.489 m with the odd scans shifted, so it was tested on
# 500 scans only.) The per-scan path itself gives the original's poses bit for bit when the angles are equal.
@pytest.mark.realdata
@pytest.mark.slow
def test_interlaced_intel_maps_as_well_as_the_original(freiburg_dir: Path, tmp_path: Path) -> None:
    from pfslam.eval.metrics import read_relations, relation_errors
    from pfslam.runner import PLANAR_PROFILE

    log = open_log(freiburg_dir / "intel.orig.bag")
    copy = open_log(write_bag(interlaced(log), tmp_path / "intel-interlaced.bag"))
    assert copy.per_scan_angles and [g["beams"] for g in copy.info["geometries"]["kinds"]] == [180, 179]
    relations = read_relations(freiburg_dir / "intel.relations")
    errors = []
    for lg in (log, copy):
        s = relation_errors(lg.stamps_s, run(lg, PROFILES[PLANAR_PROFILE].with_(seed=1)).pose, relations).summary()
        assert s["relations_used"] == 2984
        errors.append(s["relations_trans_mean_m"])
    assert errors[1] <= 1.1 * errors[0], errors


@pytest.mark.parametrize("storage", ["db3", "mcap"])
def test_ros2_round_trip(tmp_path: Path, storage: str) -> None:
    log = _square_room_log()
    folder = write_bag(log, tmp_path / f"room-{storage}", storage=storage)
    back = open_log(folder)
    assert back.info["format"] == "rosbag2" and back.per_scan_angles
    assert np.allclose(back.angles_rad, log.angles_rad, equal_nan=True, atol=1e-6)
    assert np.array_equal(back.ranges_m, log.ranges_m, equal_nan=True)
    assert np.allclose(back.odom_pose, log.odom_pose)


@pytest.mark.parametrize("storage", ["db3", "mcap"])
def test_cut_ros2_bag_is_one_clear_error(tmp_path: Path, storage: str) -> None:
    from pfslam.errors import InputError

    folder = write_bag(_square_room_log(), tmp_path / f"room-{storage}", storage=storage)
    data_file = next(p for p in folder.iterdir() if p.suffix in (".db3", ".mcap"))
    cut = tmp_path / f"cut.{storage}"
    cut.write_bytes(data_file.read_bytes()[: data_file.stat().st_size // 2])
    with pytest.raises(InputError, match=rf"cut\.{storage}: cannot read the ROS 2 bag \(truncated or corrupt\?\)"):
        open_log(cut)
