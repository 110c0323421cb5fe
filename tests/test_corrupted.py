"""Corrupted copies of the shared logs, made here: each defect is repaired with its count, or is one clear line.

The copies are MIT CSAIL's first 300 scans re-written with rosbags' writer (:mod:`bagcopy`) with one
defect each, and text edits of ``mit-csail.clf``; :func:`test_cli_on_every_corrupted_file` runs
``pfslam info`` (and ``pfslam run`` where the file is refused) on each and checks that stderr holds no
traceback.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pfslam.cli import main
from pfslam.errors import InputError
from pfslam.logs import open_log
from pfslam.logs.log import ScanLog

from bagcopy import write_bag

pytestmark = pytest.mark.realdata
N_SCANS = 300


@pytest.fixture(scope="module")
def base() -> ScanLog:
    from conftest import need_data

    return open_log(need_data("freiburg") / "mit-csail.orig.bag").slice(0, N_SCANS)


def _odom(log: ScanLog) -> tuple[np.ndarray, np.ndarray]:
    return log.stamps_s.copy(), log.odom_pose.copy()


def _ranges(log: ScanLog, edit) -> ScanLog:  # type: ignore[no-untyped-def]
    r = log.ranges_m.copy()
    edit(r)
    return replace(log, ranges_m=r)


# name -> (function(base, path) writing the corrupted copy, the repair count expected, or the error expected)
def _repeated_odom(b: ScanLog, p: Path) -> Path:
    t, q = _odom(b)
    return write_bag(b, p, odom=(np.insert(t, 51, t[50]), np.insert(q, 51, q[50] + [0.01, 0, 0], axis=0)))


def _reordered_odom(b: ScanLog, p: Path) -> Path:
    t, q = _odom(b)
    w = t.copy()
    w[[40, 41]] = w[[41, 40]]  # stored in the bag in the wrong order
    return write_bag(b, p, odom=(t, q), odom_write_s=w)


def _jump(b: ScanLog, p: Path) -> Path:
    t, q = _odom(b)
    q[150:, 0] += 25.0  # the odometry jumps 25 m between two messages 0.2 s apart
    return write_bag(b, p, odom=(t, q))


def _partial_odom(b: ScanLog, p: Path) -> Path:
    t, q = _odom(b)
    return write_bag(b, p, odom=(t[:100], q[:100]))  # odometry stops after scan 100


def _stamps_back(b: ScanLog, p: Path) -> Path:
    s = b.stamps_s.copy()
    s[120] = s[118]  # a repeated stamp
    s[200] = s[190]  # a stamp that goes back
    return write_bag(b, p, scan_stamps_s=s)


def _gap(b: ScanLog, p: Path) -> Path:
    s = b.stamps_s.copy()
    s[250:] += 30.0
    t, q = _odom(b)
    t[250:] += 30.0
    return write_bag(b, p, scan_stamps_s=s, odom=(t, q))


def _bad_ranges(b: ScanLog, p: Path) -> Path:
    def edit(r: np.ndarray) -> None:
        r[10, :5] = np.nan
        r[11, :4] = np.inf
        r[12, :3] = -1.0
        r[13, :2] = 0.0

    return write_bag(_ranges(b, edit), p)


def _range_max(value: float):  # type: ignore[no-untyped-def]
    return lambda b, p: write_bag(b, p, range_max_m=value)


def _truncated(b: ScanLog, p: Path) -> Path:
    whole = write_bag(b, p.with_name("whole-" + p.name))
    data = whole.read_bytes()
    p.write_bytes(data[: len(data) * 2 // 3])
    return p


def _millimetres(b: ScanLog, p: Path) -> Path:
    return write_bag(_ranges(b, lambda r: r.__imul__(1000.0)), p, range_max_m=80000.0)


def _all_zero(b: ScanLog, p: Path) -> Path:
    return write_bag(_ranges(b, lambda r: r.__imul__(0.0)), p)


def _all_negative(b: ScanLog, p: Path) -> Path:
    return write_bag(_ranges(b, lambda r: r.__imul__(-1.0)), p)


def _degrees(b: ScanLog, p: Path) -> Path:
    return write_bag(b, p, angle_scale=(180 / np.pi, 180 / np.pi))


def _zero_step(b: ScanLog, p: Path) -> Path:
    return write_bag(b, p, angle_scale=(1.0, 0.0))


REPAIRED = {
    "repeated-odom": (_repeated_odom, {"odom_repeated_stamps": 1}),
    "reordered-odom": (_reordered_odom, {"odom_reordered": 2}),
    "odom-jump": (_jump, {"odom_jumps": 1}),
    "partial-odom": (_partial_odom, {"odom_clamped_scans": 200}),
    "scan-stamps-back": (_stamps_back, {"scans_stamp_back": 2}),
    "scan-stamp-gap": (_gap, {"scan_stamp_gaps": 1}),
    "bad-ranges": (_bad_ranges, {"ranges_nan": 5, "ranges_inf": 4, "ranges_negative": 3, "ranges_zero": 2}),
    "range-max-zero": (_range_max(0.0), {"range_max_inferred": 1}),
    "range-max-nan": (_range_max(float("nan")), {"range_max_inferred": 1}),
    "range-max-inf": (_range_max(float("inf")), {"range_max_inferred": 1}),
    "truncated": (_truncated, {"scans_cut": 1}),
}
REFUSED = {
    "millimetres": (_millimetres, "look like millimetres"),
    "all-zero-ranges": (_all_zero, "no range is a positive number"),
    "all-negative-ranges": (_all_negative, "no range is a positive number"),
    "degrees": (_degrees, "look like degrees"),
    "zero-angle-step": (_zero_step, "angle_increment is 0"),
}


@pytest.mark.parametrize("name", list(REPAIRED))
def test_defect_is_repaired_with_its_count(name: str, base: ScanLog, tmp_path: Path) -> None:
    make, counts = REPAIRED[name]
    log = open_log(make(base, tmp_path / f"{name}.bag"))
    for key, n in counts.items():
        assert log.info["repairs"][key] == n, (key, log.info["repairs"])
    assert log.info["warnings"], "a repair is printed"
    assert len(set(log.info["warnings"])) == len(log.info["warnings"])  # each once


def test_repairs_give_back_the_original(base: ScanLog, tmp_path: Path) -> None:
    jump = open_log(_jump(base, tmp_path / "jump.bag"))
    step = np.diff(jump.odom_pose[:, :2], axis=0)
    assert np.abs(step - np.diff(base.odom_pose[:, :2], axis=0)).max() < 0.5  # only the jump's own step differs
    assert np.allclose(jump.odom_pose[:149], base.odom_pose[:149])
    rep = open_log(_repeated_odom(base, tmp_path / "rep.bag"))
    assert np.allclose(rep.odom_pose, base.odom_pose)  # the first of the two messages is kept
    back = open_log(_stamps_back(base, tmp_path / "back.bag"))
    assert len(back) == N_SCANS - 2 and np.all(np.diff(back.stamps_s) > 0)
    inf = open_log(_range_max(float("inf"))(base, tmp_path / "inf.bag"))
    assert inf.range_max_m == pytest.approx(81.91, abs=1e-4)  # the no-return code, not a wall at 81.9 m
    assert np.sum(inf.ranges_m >= inf.range_max_m) == np.sum(base.ranges_m >= base.range_max_m)
    partial = open_log(_partial_odom(base, tmp_path / "partial.bag"))
    assert any("covers only" in w for w in partial.info["warnings"])


@pytest.mark.parametrize("name", list(REFUSED))
def test_defect_is_one_clear_line(name: str, base: ScanLog, tmp_path: Path) -> None:
    make, message = REFUSED[name]
    path = make(base, tmp_path / f"{name}.bag")
    with pytest.raises(InputError, match=message) as e:
        open_log(path)
    assert "\n" not in str(e.value) and str(path) in str(e.value)


def test_odometry_from_tf_when_there_is_no_odom(base: ScanLog, tmp_path: Path) -> None:
    log = open_log(write_bag(base, tmp_path / "tf.bag", tf_odometry=True))
    assert log.info["odometry_source"] == "/tf odom -> base_link"
    assert np.allclose(log.odom_pose, base.odom_pose, atol=1e-9)


def test_two_laser_topics_need_scan_topic(base: ScanLog, tmp_path: Path) -> None:
    a = write_bag(base.slice(0, 20), tmp_path / "a.bag", scan_topic="/scan")
    two = tmp_path / "two" / "two.mcap"
    from rosbags.convert.converter import convert

    b = write_bag(base.slice(0, 20), tmp_path / "b.bag", scan_topic="/scan_rear")
    convert([a, b], two.parent, "mcap", 9, None, "file", None, None, ["/odom", "/tf_static"], [], [], [])
    with pytest.raises(InputError, match=r"topics \['/scan', '/scan_rear'\] are all sensor_msgs/LaserScan; choose one with --scan-topic"):
        open_log(two.parent, odom_topic="/odom")


def _clf_copies(src: Path, tmp_path: Path) -> dict[str, Path]:
    lines = src.read_text().splitlines()
    laser = [i for i, line in enumerate(lines) if line.startswith("FLASER")]
    head = lines[: laser[N_SCANS]]
    out = {}
    cut = tmp_path / "cut.clf"
    cut.write_text("\n".join(head) + "\n" + lines[laser[N_SCANS]][:200])  # the last line cut while writing
    out["clf-cut"] = cut
    garbage = tmp_path / "garbage.clf"
    garbage.write_text("\n".join(head[:50] + ["\x00\x00 not a message", "%% 12 34"] + head[50:]) + "\n")
    out["clf-garbage"] = garbage
    back = head.copy()
    back[laser[20]], back[laser[21]] = back[laser[21]], back[laser[20]]  # two scans out of order
    out["clf-stamps-back"] = tmp_path / "back.clf"
    out["clf-stamps-back"].write_text("\n".join(back) + "\n")
    mm = tmp_path / "mm.clf"
    mm.write_text("\n".join(_scale_flaser(line, 1000.0) for line in head) + "\n")
    out["clf-millimetres"] = mm
    bad = tmp_path / "badfield.clf"
    bad.write_text("\n".join(head[:30] + [head[laser[30]].replace(" ", " x", 1)] + head[31:]) + "\n")
    out["clf-bad-field"] = bad
    return out


def _scale_flaser(line: str, k: float) -> str:
    if not line.startswith("FLASER"):
        return line
    tok = line.split()
    n = int(tok[1])
    tok[2 : 2 + n] = [f"{float(v) * k:g}" for v in tok[2 : 2 + n]]
    return " ".join(tok)


def test_clf_text_edits(freiburg_dir: Path, tmp_path: Path) -> None:
    c = _clf_copies(freiburg_dir / "mit-csail.clf", tmp_path)
    cut = open_log(c["clf-cut"])
    assert len(cut) == N_SCANS and cut.info["truncated_last_line"] == 1
    assert any("the file is cut; read up to line" in w for w in cut.info["warnings"])
    garbage = open_log(c["clf-garbage"])
    assert garbage.info["unreadable_lines"] == 2 and any("not CARMEN messages" in w for w in garbage.info["warnings"])
    back = open_log(c["clf-stamps-back"])
    assert back.info["repairs"]["scans_stamp_back"] == 1 and len(back) == N_SCANS - 1
    with pytest.raises(InputError, match="look like millimetres"):
        open_log(c["clf-millimetres"])
    with pytest.raises(InputError, match=r"badfield\.clf:\d+: FLASER beam count \(field 1\) is not an integer"):
        open_log(c["clf-bad-field"])


@pytest.mark.slow
def test_cli_on_every_corrupted_file(base: ScanLog, freiburg_dir: Path, tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    files = {name: make(base, tmp_path / f"{name}.bag") for name, (make, _) in {**REPAIRED, **REFUSED}.items()}
    files.update(_clf_copies(freiburg_dir / "mit-csail.clf", tmp_path))
    refused = set(REFUSED) | {"clf-millimetres", "clf-bad-field"}
    for name, path in files.items():
        status = main(["info", str(path)])
        captured = capsys.readouterr()
        assert "Traceback" not in captured.err, name
        if name in refused:
            assert status == 2 and captured.err.count("\n") == 1 and captured.err.startswith("pfslam: error: "), name
            status = main(["run", "--log", str(path), "--out", str(tmp_path / f"out-{name}"), "--no-progress"])
            captured = capsys.readouterr()
            assert status == 2 and "Traceback" not in captured.err and captured.err.startswith("pfslam: error: "), name
            assert not (tmp_path / f"out-{name}").exists()  # refused before any work
        else:
            assert status == 0 and "defects and the repairs a run applies" in captured.out, name


@pytest.mark.slow
def test_cli_error_in_a_fresh_process(base: ScanLog, tmp_path: Path) -> None:
    path = _degrees(base, tmp_path / "degrees.bag")
    r = subprocess.run([sys.executable, "-m", "pfslam.cli", "info", str(path)], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("pfslam: error: ") and r.stderr.count("\n") == 1, r.stderr
    r = subprocess.run([sys.executable, "-m", "pfslam.cli", "--debug", "info", str(path)], capture_output=True, text=True)
    assert r.returncode == 1 and "Traceback" in r.stderr and "InputError" in r.stderr


def test_a_run_whose_updates_are_all_skipped_says_so(base: ScanLog, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    import json

    # every beam beyond range_max: no hit anywhere, so the filter can only follow the odometry
    path = write_bag(_ranges(base.slice(0, 40), lambda r: r.__setitem__(slice(None), 90.0)), tmp_path / "noret.bag")
    out = tmp_path / "out"
    argv = ["run", "--log", str(path), "--out", str(out), "--no-progress", "--profile", "study", "--particles", "5"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "pfslam: warning: noret: every update was skipped (20 scans had no valid hit)" in err
    assert any("every update was skipped" in w for w in json.loads((out / "metrics.json").read_text())["warnings"])
