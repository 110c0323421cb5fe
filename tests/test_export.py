import math

import numpy as np
import pytest

from pfslam.export import (
    PGM_FREE,
    PGM_OCCUPIED,
    PGM_UNKNOWN,
    logodds_to_pixels,
    read_map_pgm_yaml,
    read_pgm,
    read_tum,
    write_map_pgm_yaml,
    write_pgm,
    write_tum,
)
from pfslam.grid import GridSpec


def test_tum_round_trip_is_exact_and_keeps_benchmark_stamps(tmp_path):
    stamps = np.array([976052905.167303, 976052911.885496, 976052913.712702])
    poses = np.array([[0.0, 0.0, 0.0], [1.25, -3.5, 3.0], [-2.0, 0.1, -3.1]])
    path = write_tum(tmp_path / "t.tum", stamps, poses)
    t, p = read_tum(path)
    assert t.tolist() == stamps.tolist()  # bit-exact: the benchmark matches stamps to 1 µs
    assert np.allclose(p, poses, atol=1e-12)


def test_tum_line_layout(tmp_path):
    path = write_tum(tmp_path / "t.tum", [1.5], [[2.0, 3.0, math.pi / 2]])
    lines = [l for l in path.read_text().splitlines() if not l.startswith("#")]
    v = [float(x) for x in lines[0].split()]
    assert len(v) == 8
    assert v[:6] == [1.5, 2.0, 3.0, 0.0, 0.0, 0.0]
    assert v[6] == pytest.approx(math.sin(math.pi / 4)) and v[7] == pytest.approx(math.cos(math.pi / 4))


def test_read_tum_yaw_of_a_general_quaternion_and_errors(tmp_path):
    # a pure yaw of 0.5 rad given with the opposite sign convention (q and -q are the same rotation)
    p = tmp_path / "a.tum"
    p.write_text(f"# header\n\n0 1 2 9 0 0 {-math.sin(0.25)} {-math.cos(0.25)}\n")
    t, poses = read_tum(p)
    assert t.tolist() == [0.0] and poses.tolist()[0][:2] == [1.0, 2.0]
    assert poses[0, 2] == pytest.approx(0.5)
    bad = tmp_path / "bad.tum"
    bad.write_text("0 1 2 3 0 0 0 1\n0 1 2\n")
    with pytest.raises(ValueError, match="bad.tum:2"):
        read_tum(bad)
    with pytest.raises(ValueError, match="write_tum needs"):
        write_tum(tmp_path / "x.tum", [0.0, 1.0], [[0.0, 0.0, 0.0]])


def test_pixels_follow_map_saver_thresholds():
    l_occ = math.log(0.65 / 0.35)
    l_free = math.log(0.196 / 0.804)
    lo = np.array([[l_occ + 1e-9, l_occ - 1e-9, 0.0, l_free + 1e-9, l_free - 1e-9, -1e6, 1e6]])
    assert logodds_to_pixels(lo).tolist() == [[0, 205, 205, 205, 254, 254, 0]]
    # what map_server would read back from those pixels: (255 - px) / 255 against the same thresholds
    p = (255 - np.array([PGM_OCCUPIED, PGM_UNKNOWN, PGM_FREE])) / 255
    assert p[0] > 0.65 and 0.196 < p[1] < 0.65 and p[2] < 0.196
    with pytest.raises(ValueError, match="free_thresh"):
        logodds_to_pixels(lo, occupied_thresh=0.2, free_thresh=0.5)


def test_map_pgm_yaml_round_trip_flips_rows(tmp_path):
    grid = GridSpec(0.05, -1.0, 2.5, 3, 4)
    lo = np.zeros((3, 4))
    lo[0, 0] = 5.0  # lowest y, lowest x: the bottom-left pixel
    lo[2, 3] = -5.0  # highest y, highest x: the top-right pixel
    pgm, yml = write_map_pgm_yaml(tmp_path / "map", lo, grid)
    assert pgm.name == "map.pgm" and yml.name == "map.yaml"
    raw = read_pgm(pgm)
    assert raw.shape == (3, 4)
    assert raw[2, 0] == PGM_OCCUPIED and raw[0, 3] == PGM_FREE  # PGM row 0 is the top
    assert pgm.read_bytes().startswith(b"P5\n")
    pixels, g, meta = read_map_pgm_yaml(yml)
    assert g == grid
    assert pixels.tolist() == logodds_to_pixels(lo).tolist()
    assert meta["image"] == "map.pgm" and meta["negate"] == 0
    assert meta["occupied_thresh"] == 0.65 and meta["free_thresh"] == 0.196
    text = yml.read_text()
    assert "origin: [-1.0, 2.5, 0.0]" in text and "resolution: 0.05" in text


def test_read_map_accepts_a_map_saver_file_with_comments(tmp_path):
    img = np.array([[0, 254], [205, 0]], dtype=np.uint8)
    (tmp_path / "m.pgm").write_bytes(b"P5\n# CREATOR: map_saver.cpp 0.050 m/pix\n2 2\n255\n" + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.050000\norigin: [-10.000000, -5.000000, 0.000000]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n"
    )
    pixels, g, _ = read_map_pgm_yaml(tmp_path / "m.yaml")
    assert pixels.tolist() == [[205, 0], [0, 254]]
    assert g == GridSpec(0.05, -10.0, -5.0, 2, 2)


def test_map_errors(tmp_path):
    with pytest.raises(ValueError, match="shape"):
        write_map_pgm_yaml(tmp_path / "m", np.zeros((2, 2)), GridSpec(1.0, 0.0, 0.0, 3, 2))
    (tmp_path / "n.yaml").write_text("image: n.pgm\nresolution: 0.05\n")
    with pytest.raises(ValueError, match="missing key 'origin'"):
        read_map_pgm_yaml(tmp_path / "n.yaml")
    write_pgm(tmp_path / "t.pgm", np.zeros((4, 4), np.uint8))
    data = (tmp_path / "t.pgm").read_bytes()
    (tmp_path / "t.pgm").write_bytes(data[:-3])
    with pytest.raises(ValueError, match="truncated"):
        read_pgm(tmp_path / "t.pgm")
    (tmp_path / "p2.pgm").write_bytes(b"P2\n1 1\n255\n0\n")
    with pytest.raises(ValueError, match="P5"):
        read_pgm(tmp_path / "p2.pgm")
