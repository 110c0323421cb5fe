import json
import math

import numpy as np
import pytest

import argparse

from pfslam.eval.evaluate import add_arguments, evaluate_files, json_safe, main
from pfslam.export import write_tum


def cli_main(argv):
    # the sub-command's own parser, as pfslam.cli builds it (without importing the other commands)
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    return main(parser.parse_args(argv[1:]))


def _files(tmp_path):
    stamps = np.array([976052905.167303, 976052906.5, 976052907.25])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, np.pi / 2]])
    traj = write_tum(tmp_path / "t.tum", stamps, poses)
    rel = tmp_path / "r.relations"
    rel.write_text(
        "976052905.167303 976052906.500000 1.1 0 0 0 0 0\n"  # 0.1 m off
        f"976052906.500000 976052907.250000 0 0 0 0 0 {math.pi / 2 + math.radians(4.0)}\n"  # 4° off
        "976052906.500000 976052999.000000 0 0 0 0 0 0\n"  # stamp not in the trajectory
    )
    return rel, traj


def test_evaluate_files_scores_a_tum_trajectory(tmp_path):
    rel, traj = _files(tmp_path)
    s = evaluate_files(rel, traj)
    assert s["relations_used"] == 2 and s["relations_missing"] == 1
    assert s["relations_trans_mean_m"] == pytest.approx(0.05)
    assert s["relations_trans_std_m"] == pytest.approx(0.05)
    assert s["relations_rot_mean_deg"] == pytest.approx(2.0)
    assert s["relations_rot_sq_mean_deg2"] == pytest.approx(8.0)


def test_evaluate_command_prints_and_writes_json(tmp_path, capsys):
    rel, traj = _files(tmp_path)
    out = tmp_path / "s.json"
    assert cli_main(["evaluate", "--relations", str(rel), "--trajectory", str(traj), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "relations used     2 (missing: 1)" in text
    assert "0.0500 ± 0.0500 m" in text
    data = json.loads(out.read_text())
    assert data["relations_used"] == 2 and data["relations_trans_mean_m"] == pytest.approx(0.05)


def test_evaluate_command_scores_the_laser_with_mount(tmp_path, capsys):
    # the base turns 90° on the spot; its laser, 0.04 m ahead, moves by 0.04 * sqrt(2) to (-0.04, 0.04)
    stamps = np.array([10.0, 11.0])
    traj = write_tum(tmp_path / "t.tum", stamps, np.array([[0.0, 0.0, 0.0], [0.0, 0.0, np.pi / 2]]))
    rel = tmp_path / "r.relations"
    rel.write_text(f"10.0 11.0 -0.04 0.04 0 0 0 {math.pi / 2}\n")
    assert evaluate_files(rel, traj)["relations_trans_mean_m"] == pytest.approx(0.04 * math.sqrt(2))
    assert evaluate_files(rel, traj, mount=(0.04, 0.0, 0.0))["relations_trans_mean_m"] == pytest.approx(0.0, abs=1e-12)
    assert cli_main(["evaluate", "--relations", str(rel), "--trajectory", str(traj), "--mount", "0.04", "0", "0"]) == 0
    assert "0.0000 ± 0.0000 m" in capsys.readouterr().out


def test_evaluate_command_fails_when_nothing_matches(tmp_path, capsys):
    rel = tmp_path / "r.relations"
    rel.write_text("1 2 0 0 0 0 0 0\n")
    traj = write_tum(tmp_path / "t.tum", [5.0, 6.0], np.zeros((2, 3)))
    out = tmp_path / "s.json"
    assert cli_main(["evaluate", "--relations", str(rel), "--trajectory", str(traj), "--json", str(out)]) == 1
    assert "no relation" in capsys.readouterr().err
    assert json.loads(out.read_text())["relations_trans_mean_m"] is None


def test_json_safe_replaces_non_finite_recursively():
    assert json_safe({"a": float("nan"), "b": {"c": float("inf"), "d": 1.5}, "e": 2}) == {
        "a": None,
        "b": {"c": None, "d": 1.5},
        "e": 2,
    }


@pytest.mark.realdata
def test_odometry_of_mit_csail_through_a_tum_file_scores_as_published(freiburg_dir, tmp_path):
    from pfslam.logs.rosbag import read_bag

    log = read_bag(freiburg_dir / "mit-csail.orig.bag")
    traj = write_tum(tmp_path / "odom.tum", log.stamps_s, log.odom_pose)
    s = evaluate_files(freiburg_dir / "mit-csail.relations", traj)
    assert s["relations_used"] == 1172 and s["relations_missing"] == 0
    assert (round(s["relations_trans_mean_m"], 2), round(s["relations_trans_std_m"], 2)) == (1.68, 5.29)
