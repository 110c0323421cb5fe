"""Joint recordings: time-stamp repair (synthetic and the real files), the lookup, the .mat round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.io

from pfslam.logs.joints import JointRecording, joints_at, repair_joint_stamps, time_line
from pfslam.logs.thor import ThorFormatError, read_joint_mat, write_joint_mat

H = 1.0 / 120.0


def _clean(n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    ts = 100.0 + H * np.arange(n)
    return ts, np.stack([np.sin(ts), 0.5 * np.cos(ts)])


def _glitchy() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Raw (ts, angles) with every defect class, and the clean recording the repair must give back."""
    ts, ang = _clean()
    rows = [[ts[i], ang[0, i], ang[1, i]] for i in range(ts.size)]
    n = ts.size
    tail = [list(rows[i]) for i in range(n - 600, n - 575)]  # replayed 5 s back, never returns
    keep = np.ones(n, bool)
    keep[2500:2530] = False  # a genuine 0.258 s gap
    out: list[list[float]] = []
    for i in range(n):
        if i == 1000:
            out.append(list(rows[400]))  # exact copy from 5 s earlier: a duplicate
        if i == 1500:
            out += [[ts[1500] - 10.003, 7.0, 7.0], [ts[1500] - 10.003 + H, 7.0, 7.0]]  # 2 new stamps, 10 s back
        if i == 2000:
            out.append([ts[2000] + 5.0021, 8.0, 8.0])  # forward spike that comes back
        if keep[i]:
            out.append(list(rows[i]))
        if i == 2200:
            out.append(list(rows[2200]))  # adjacent exact repeat
        if i == 2300:
            out.append([ts[2300], 9.0, 9.0])  # repeated stamp, different angles
    out += tail
    raw = np.array(out)
    return raw[:, 0], raw[:, 1:].T.copy(), ts[keep], ang[:, keep]


def test_time_line_small() -> None:
    assert time_line([]).tolist() == []
    assert time_line([3.0]).tolist() == [0]
    assert time_line([0.0, 1.0, 2.0]).tolist() == [0, 1, 2]
    assert time_line([0.0, 1.0, 1.0, 1.0, 2.0]).tolist() == [0, 1, 4]  # earliest of equal stamps
    assert time_line([0.0, 1.0, 2.0, 3.0, -2.0, -1.0, 4.0]).tolist() == [0, 1, 2, 3, 6]
    assert time_line([0.0, 1.0, 2.0, 3.0, 1.5, 2.5]).tolist() == [0, 1, 2, 3]  # replayed tail dropped
    assert time_line([0.0, 1.0, 9.0, 2.0, 3.0]).tolist() == [0, 1, 3, 4]


def test_repair_synthetic_counts_exact() -> None:
    raw_ts, raw_ang, want_ts, want_ang = _glitchy()
    ts, ang, rep = repair_joint_stamps(raw_ts, raw_ang)
    np.testing.assert_array_equal(ts, want_ts)
    np.testing.assert_array_equal(ang, want_ang)
    assert np.all(np.diff(ts) > 0)
    assert rep.n_in == raw_ts.size == 3000 - 30 + 1 + 2 + 1 + 1 + 1 + 25
    assert rep.n_out == 2970 and rep.dropped == 31 and rep.repaired
    assert rep.duplicates_dropped == 1 + 1 + 1 + 25
    assert rep.duplicates_conflicting == 1
    assert rep.glitches_dropped == 3
    assert [length for _, length, _ in rep.runs] == [1, 2, 1, 1, 1, 25]
    jumps = [j for _, _, j in rep.runs]
    np.testing.assert_allclose(jumps[:3], [-599 * H, -10.003 + H, 5.0021 + H], atol=1e-9)
    assert jumps[3] == 0.0 and jumps[4] == 0.0  # repeats of the previous stamp
    assert jumps[5] == pytest.approx(-599 * H, abs=1e-9)
    assert raw_ts[rep.runs[0][0]] == raw_ts[400]
    assert len(rep.gaps) == 1
    t_gap, dt_gap = rep.gaps[0]
    assert t_gap == want_ts[2499] and dt_gap == pytest.approx(31 * H, abs=1e-9)
    assert rep.median_step_s == pytest.approx(H, abs=1e-12)
    assert "dropped 28 duplicated stamps (1 with different angles) and 3 other" in rep.summary()


def test_repair_clean_changes_nothing() -> None:
    ts0, ang0 = _clean(100)
    ts, ang, rep = repair_joint_stamps(ts0[None, :], ang0)  # 1 × N accepted
    np.testing.assert_array_equal(ts, ts0)
    np.testing.assert_array_equal(ang, ang0)
    assert (rep.n_in, rep.n_out, rep.runs, rep.gaps, rep.repaired) == (100, 100, (), (), False)
    assert rep.summary() == "kept 100 of 100 samples"


def test_repair_refuses_a_broken_recording() -> None:
    ts = np.concatenate([np.arange(100.0), np.arange(10.0) + 0.5])  # 10 % of samples back in time
    with pytest.raises(ValueError, match=r"rec\.mat: 10 of 110 samples .* refusing to repair"):
        repair_joint_stamps(ts, np.zeros((2, 110)), what="rec.mat")
    _, _, rep = repair_joint_stamps(ts, np.zeros((2, 110)), max_drop_fraction=0.1)
    assert rep.duplicates_dropped == 0 and rep.glitches_dropped == 10


def test_repair_input_errors() -> None:
    with pytest.raises(ValueError, match=r"head_angles must have shape \(2, 3\)"):
        repair_joint_stamps([0.0, 1.0, 2.0], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="ts is not finite at sample 1"):
        repair_joint_stamps([0.0, np.nan, 2.0], np.zeros((2, 3)))
    with pytest.raises(ValueError, match="head_angles is not finite at sample 2"):
        repair_joint_stamps([0.0, 1.0, 2.0], np.array([[0.0, 0.0, np.inf], [0.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="N >= 1"):
        repair_joint_stamps([], np.zeros((2, 0)))


# --- lookup ----------------------------------------------------------------------------------------

TS = np.array([0.0, 1.0, 2.0, 4.0])
ANG = np.array([[0.0, 1.0, 3.0, -1.0], [10.0, 10.0, 0.0, 4.0]])


def test_joints_at_interpolate_exact() -> None:
    got = joints_at(TS, ANG, [0.0, 0.5, 1.0, 1.25, 3.0, 4.0])
    np.testing.assert_array_equal(got, [[0.0, 10.0], [0.5, 10.0], [1.0, 10.0], [1.5, 7.5], [1.0, 2.0], [-1.0, 4.0]])
    assert got.shape == (6, 2) and got.dtype == np.float64


def test_joints_at_nearest_exact() -> None:
    got = joints_at(TS, ANG, [0.49, 0.5, 0.51, 2.9, 3.0, 3.1, 4.0], method="nearest")
    np.testing.assert_array_equal(got[:, 0], [0.0, 0.0, 1.0, 3.0, 3.0, -1.0, -1.0])  # midway → earlier
    np.testing.assert_array_equal(got[:, 1], [10.0, 10.0, 10.0, 0.0, 0.0, 4.0, 4.0])


@pytest.mark.parametrize("method", ["interpolate", "nearest"])
def test_joints_at_ends(method: str) -> None:
    got = joints_at(TS, ANG, [-0.1, 4.05], method=method)  # within the default 0.1 s: clamped
    np.testing.assert_array_equal(got, [[0.0, 10.0], [-1.0, 4.0]])
    with pytest.raises(ValueError, match=r"query 1 at 4\.2 s is outside the joint recording \[0\.0, 4\.0\]"):
        joints_at(TS, ANG, [1.0, 4.2, -3.0], method=method)
    with pytest.raises(ValueError, match="outside"):
        joints_at(TS, ANG, [-0.1], method=method, tolerance_s=0.05)
    one = joints_at([2.0], [[5.0], [6.0]], [1.95, 2.0, 2.1], method=method)
    np.testing.assert_array_equal(one, [[5.0, 6.0]] * 3)


def test_joints_at_errors() -> None:
    with pytest.raises(ValueError, match="method must be"):
        joints_at(TS, ANG, [1.0], method="cubic")
    with pytest.raises(ValueError, match="increase strictly; sample 2"):
        joints_at([0.0, 1.0, 1.0], np.zeros((2, 3)), [0.5])
    with pytest.raises(ValueError, match="query time 0 is not finite"):
        joints_at(TS, ANG, [np.nan])


def test_recording_at_and_properties() -> None:
    rec = JointRecording(TS, ANG)
    assert len(rec) == 4
    np.testing.assert_array_equal(rec.neck_yaw_rad, ANG[0])
    np.testing.assert_array_equal(rec.head_pitch_rad, ANG[1])
    np.testing.assert_array_equal(rec.at([1.5]), [[2.0, 5.0]])


# --- .mat files ------------------------------------------------------------------------------------


def test_joint_mat_layout_and_round_trip(tmp_path: Path) -> None:
    ts, ang = _clean(50)
    write_joint_mat(tmp_path / "j.mat", ts, ang)
    mat = scipy.io.loadmat(tmp_path / "j.mat")
    assert sorted(k for k in mat if not k.startswith("__")) == ["head_angles", "ts"]
    assert mat["ts"].shape == (1, 50) and mat["ts"].dtype == np.float64
    assert mat["head_angles"].shape == (2, 50) and mat["head_angles"].dtype == np.float64
    rec, rep = read_joint_mat(tmp_path / "j.mat")  # clean: no warning (warnings are errors here)
    np.testing.assert_array_equal(rec.ts_s, ts)
    np.testing.assert_array_equal(rec.head_angles_rad, ang)
    assert not rep.repaired


def test_read_joint_mat_repairs_with_one_warning(tmp_path: Path) -> None:
    raw_ts, raw_ang, want_ts, _ = _glitchy()
    write_joint_mat(tmp_path / "g.mat", raw_ts, raw_ang)
    with pytest.warns(UserWarning, match=r"g\.mat: repaired joint time stamps: kept 2970 of 3001") as rec_w:
        rec, rep = read_joint_mat(tmp_path / "g.mat")
    assert len(rec_w) == 1
    np.testing.assert_array_equal(rec.ts_s, want_ts)
    assert rep.duplicates_dropped == 28
    rec2, rep2 = read_joint_mat(tmp_path / "g.mat", warn=False)  # same result, silent on request
    np.testing.assert_array_equal(rec2.ts_s, want_ts)
    with pytest.raises(ThorFormatError, match=r"g\.mat: 'ts' must increase strictly; sample 1000 .* repair=True"):
        read_joint_mat(tmp_path / "g.mat", repair=False)


def test_read_joint_mat_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="none.mat"):
        read_joint_mat(tmp_path / "none.mat")
    full = write_joint_mat(tmp_path / "j.mat", *_clean(500)).read_bytes()
    (tmp_path / "cut.mat").write_bytes(full[: len(full) // 2])
    with pytest.raises(ThorFormatError, match=r"cut\.mat: not a readable MATLAB"):
        read_joint_mat(tmp_path / "cut.mat")
    cases = {
        "a": ({"ts": np.zeros((1, 3))}, r"no variable 'head_angles' \(the file holds \['ts'\]\)"),
        "b": ({"head_angles": np.zeros((2, 3))}, r"no variable 'ts'"),
        "c": ({"ts": np.zeros((2, 3)), "head_angles": np.zeros((2, 3))}, r"'ts' has shape \(2, 3\)"),
        "d": ({"ts": np.arange(3.0)[None], "head_angles": np.zeros((3, 3))}, r"'head_angles' has shape \(3, 3\)"),
        "e": ({"ts": np.array([[0.0, np.nan, 2.0]]), "head_angles": np.zeros((2, 3))},
              r"'ts' is not finite at sample 1"),
        "f": ({"ts": np.arange(3.0)[None], "head_angles": np.array([[0, 0, 0], [0, np.nan, 0.0]])},
              r"'head_angles' is not finite at sample 1"),
        "g": ({"ts": np.array([["a"]]), "head_angles": np.zeros((2, 1))}, r"'ts' is not a numeric array"),
        "h": ({"ts": np.zeros((1, 1)), "head_angles": np.zeros((2, 1)) * 1j}, r"'head_angles' is not a numeric"),
    }
    for name, (content, message) in cases.items():
        scipy.io.savemat(tmp_path / f"{name}.mat", content)
        with pytest.raises(ThorFormatError, match=rf"{name}\.mat: " + message):
            read_joint_mat(tmp_path / f"{name}.mat")


# --- the real files --------------------------------------------------------------------------------

# file: n_in, n_out, duplicates_dropped, run lengths, rounded stamp jumps of the runs, number of gaps
REAL = {
    0: (38318, 38318, 0, [], set(), 1),
    1: (101563, 101563, 0, [], set(), 0),
    2: (38081, 37994, 87, [1] * 13 + [74], {-20, -15, -10, -5}, 0),
    3: (35701, 35301, 400, [1, 2, 5, 1, 2, 2, 1, 386], {-5}, 1),
    4: (83888, 83342, 546, [65, 1, 1, 3, 1, 1, 1, 40, 1, 1, 2, 2, 427], {-10, -6, -5}, 2),
}


@pytest.mark.realdata
@pytest.mark.parametrize("k", sorted(REAL))
def test_real_joint_files(thor_joint_dir: Path, k: int) -> None:
    path = thor_joint_dir / f"train_joint{k}.mat"
    n_in, n_out, n_dup, runs, jumps, n_gaps = REAL[k]
    mat = scipy.io.loadmat(path)
    assert sorted(x for x in mat if not x.startswith("__")) == ["head_angles", "ts"]
    assert mat["ts"].shape == (1, n_in) and mat["head_angles"].shape == (2, n_in)
    if n_dup:
        # the README's duplicated-stamp counts (87 / 400 / 546) are exactly the samples off the time line
        assert n_in - np.unique(mat["ts"]).size == n_dup
        with pytest.warns(UserWarning, match=f"dropped {n_dup} duplicated stamps") as w:
            rec, rep = read_joint_mat(path)
        assert len(w) == 1
    else:
        rec, rep = read_joint_mat(path)
    assert (rep.n_in, rep.n_out, rep.duplicates_dropped) == (n_in, n_out, n_dup)
    assert rep.duplicates_conflicting == 0 and rep.glitches_dropped == 0  # every dropped sample is an exact copy
    assert [length for _, length, _ in rep.runs] == runs
    assert {round(j) for _, _, j in rep.runs} == jumps
    assert len(rep.gaps) == n_gaps
    assert np.all(np.diff(rec.ts_s) > 0)
    assert rep.median_step_s == pytest.approx(1 / 119.0, rel=0.01)
    if k == 0:
        assert rep.gaps[0][1] == pytest.approx(0.1076, abs=1e-4)  # the README's one 0.11 s gap
