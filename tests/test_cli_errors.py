"""Errors for people: one line on stderr and exit status 2 for bad input, checked before any work."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pfslam.cli import main
from pfslam.export import write_tum
from pfslam.logs.log import ScanLog
from pfslam.outdir import check_out, result_folder
from pfslam.robot import PlanarLaser
from pfslam.errors import InputError

from bagcopy import write_bag


def _room(k: int = 30) -> ScanLog:
    a = np.linspace(-np.pi / 2, np.pi / 2, 61)
    with np.errstate(divide="ignore"):
        r = np.minimum(3.0 / np.abs(np.cos(a)), 3.0 / np.abs(np.sin(a))).astype(np.float32)
    odom = np.zeros((k, 3))
    odom[:, 0] = np.linspace(0.0, 0.5, k)
    return ScanLog(stamps_s=1000.0 + 0.1 * np.arange(k), ranges_m=np.tile(r, (k, 1)), angles_rad=a, odom_pose=odom,
                   range_min_m=0.1, range_max_m=30.0, robot=PlanarLaser(), name="room")  # fmt: skip


@pytest.fixture
def room_bag(tmp_path: Path) -> Path:
    return write_bag(_room(), tmp_path / "room.bag")


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    status = main(argv)
    return status, capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--particles", "0"], "--particles: SlamConfig.particles must be an integer of at least 1"),
        (["--downsample", "0"], "--downsample: GatingConfig.every_scans must be an integer of at least 1"),
        (["--noise", "nan"], "--noise: NoiseConfig: noise must be finite"),
        (["--seed", "-1"], "--seed must be a non-negative integer"),
        (["--particles", "1000000000000"], "--particles 1000000000000 needs about"),
        (["--profile", "rbpf", "--particles", "100000"], "--particles 100000 needs about 195 GiB"),  # a map each
        (["--profile", "nope"], "unknown --profile 'nope'"),
        (["--max-scans", "1"], "--max-scans must be at least 2"),
    ],
)
def test_bad_options_are_one_line_before_any_work(room_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                  extra: list[str], message: str) -> None:  # fmt: skip
    out = tmp_path / "out"
    status, err = _run(["run", "--log", str(room_bag), "--out", str(out), "--no-progress", *extra], capsys)
    assert status == 2 and err == f"pfslam: error: {err[15:]}" and err.count("\n") == 1 and message in err, err
    assert not out.exists()


def test_out_onto_a_file_or_a_foreign_folder_is_refused(room_bag: Path, tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    afile = tmp_path / "notes.txt"
    afile.write_text("mine")
    status, err = _run(["run", "--log", str(room_bag), "--out", str(afile), "--no-progress"], capsys)
    assert status == 2 and "is a file, not a folder" in err and afile.read_text() == "mine"
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "a.jpg").write_text("x")
    status, err = _run(["run", "--log", str(room_bag), "--out", str(foreign), "--no-progress"], capsys)
    assert status == 2 and "no earlier result" in err and (foreign / "a.jpg").exists()


def test_a_second_run_replaces_the_first_whole(room_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    argv = ["run", "--log", str(room_bag), "--out", str(out), "--no-progress", "--particles", "3"]
    status, err = _run([*argv, "--snapshots", "2"], capsys)
    assert status == 0 and "pfslam: profile rbpf (the default for planar logs" in err
    first = sorted(p.name for p in out.iterdir())
    assert any(name.startswith("map_scan") for name in first)
    status, _ = _run(argv, capsys)
    second = sorted(p.name for p in out.iterdir())
    assert status == 0 and not any(name.startswith("map_scan") for name in second)  # nothing of the first run left
    assert json.loads((out / "metrics.json").read_text())["profile"] == "rbpf"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".out")] == []  # no temporary folder left


def test_a_failed_write_leaves_the_earlier_result(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with result_folder(out) as tmp:
        (tmp / "metrics.json").write_text("{}")
    with pytest.raises(RuntimeError), result_folder(out) as tmp:
        (tmp / "metrics.json").write_text('{"half": ')
        raise RuntimeError("disk full")
    assert (out / "metrics.json").read_text() == "{}" and len(list(tmp_path.iterdir())) == 1
    with pytest.raises(InputError, match="cannot write"):
        check_out(tmp_path / "out" / "metrics.json" / "inside")  # under a file: no folder can be made


def test_missing_and_unknown_inputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for argv, message in [
        (["run", "--log", str(tmp_path / "x.bag"), "--out", str(tmp_path / "o")], "x.bag: no such file"),
        (["run", "--log", str(tmp_path / "x.txt"), "--out", str(tmp_path / "o")], "unknown log type '.txt'"),
        (["info", str(tmp_path / "x.mcap")], "x.mcap: no such file"),
        (["run", "--lidar", str(tmp_path / "l.mat"), "--out", str(tmp_path / "o")], "--lidar needs --joint"),
        (["run", "--dataset", "data_9", "--out", str(tmp_path / "o")], "data set names are data_0 ... data_4"),
        (["evaluate", "--relations", str(tmp_path / "r"), "--trajectory", str(tmp_path / "t.tum")], "no such file"),
        (["data", "check", str(tmp_path / "nowhere")], "no such folder"),
    ]:
        status, err = _run(argv, capsys)
        assert status == 2 and err.startswith("pfslam: error: ") and err.count("\n") == 1 and message in err, (argv, err)


def _relations(tmp_path: Path) -> Path:
    rel = tmp_path / "r.relations"
    rel.write_text("".join(f"{t} {t + 1} 0.1 0 0 0 0 0\n" for t in range(10)))
    return rel


def test_evaluate_checks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rel = _relations(tmp_path)
    poses = np.column_stack([0.1 * np.arange(11), np.zeros(11), np.zeros(11)])
    off = write_tum(tmp_path / "off.tum", np.arange(11) + 0.001, poses)  # every stamp 1 ms off
    status, err = _run(["evaluate", "--relations", str(rel), "--trajectory", str(off)], capsys)
    assert status == 1 and "the median distance to the nearest stamp is 0.001 s" in err
    half = write_tum(tmp_path / "half.tum", np.r_[np.arange(4), np.arange(4, 11) + 0.5], poses)
    out = tmp_path / "s.json"
    status, err = _run(["evaluate", "--relations", str(rel), "--trajectory", str(half), "--json", str(out)], capsys)
    assert status == 0 and "pfslam: warning:" in err and "only 3 of 10 relations match" in err
    assert json.loads(out.read_text())["warnings"]
    status, err = _run(["evaluate", "--relations", str(rel), "--trajectory", str(half), "--stamp-tol", "-1"], capsys)
    assert status == 2 and "--stamp-tol must be a non-negative number" in err
    q = tmp_path / "q.tum"
    q.write_text("0 0 0 0 0 0 0 2\n1 0.1 0 0 0 0 0 0\n")
    status, err = _run(["evaluate", "--relations", str(rel), "--trajectory", str(q)], capsys)
    assert status == 2 and "q.tum:2: the quaternion is zero" in err
    q.write_text("".join(f"{t} {0.1 * t} 0 0 0 0 {math.sin(0.1)} {2 * math.cos(0.1)}\n" for t in range(11)))
    status, err = _run(["evaluate", "--relations", str(rel), "--trajectory", str(q)], capsys)
    assert status == 0 and "11 quaternions are not unit length; normalised" in err


def test_info_describes_a_log(room_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "info.json"
    assert main(["info", str(room_bag), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "room (rosbag1): 30 scans over 2.9 s, 10 Hz" in text and "beams              61" in text
    assert "pfslam run --log uses the profile 'rbpf'" in text and "defects            none found" in text
    d = json.loads(out.read_text())
    assert d["scans"] == 30 and d["geometries"][0]["beams"] == 61 and d["odom_messages"] == 30


def test_thor_head_angles_in_degrees_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from pfslam.logs.thor import THOR_N_BEAMS, write_joint_mat, write_lidar_mat

    t = 1000.0 + 0.025 * np.arange(20)
    lidar = write_lidar_mat(tmp_path / "train_lidar7.mat", t, np.full((20, THOR_N_BEAMS), 3.0), np.zeros((20, 3)))
    ts = np.linspace(999.0, 1001.0, 240)
    angles_deg = np.degrees(np.vstack([np.zeros(240), np.full(240, 0.4)]))  # head pitch 0.4 rad written as 22.9°
    joint = write_joint_mat(tmp_path / "train_joint7.mat", ts, angles_deg)
    status, err = _run(["run", "--lidar", str(lidar), "--joint", str(joint), "--out", str(tmp_path / "o")], capsys)
    assert status == 2 and err.count("\n") == 1 and "'head_angles' reach 22.92: they look like degrees" in err, err
