import json

import numpy as np

from pfslam.eval.bench import kernel_inputs
from pfslam.sim.room import ray_cast_segments, synthetic_log
from pfslam.cli import main as cli_main
from pfslam.likelihood import map_correlation, map_correlation_reference


def test_ray_cast_exact_cases():
    seg = np.array([[2.0, -1.0, 2.0, 1.0], [-1.0, 3.0, 1.0, 3.0]])
    r = ray_cast_segments(np.zeros(2), np.array([0.0, np.pi / 2, np.pi, np.pi / 4]), seg, 30.0)
    assert r[0] == 2.0 and r[1] == 3.0 and np.isinf(r[2])
    assert np.isinf(ray_cast_segments(np.zeros(2), np.array([0.0]), seg, 1.5)[0])  # beyond range_max


def test_synthetic_log_is_deterministic_and_drifts():
    a, true_a = synthetic_log(scans=50, seed=3)
    b, true_b = synthetic_log(scans=50, seed=3)
    assert np.array_equal(a.ranges_m, b.ranges_m) and np.array_equal(a.odom_pose, b.odom_pose)
    assert np.allclose(true_a[0], [0.0, 0.0, 0.0], atol=1e-12)
    assert not np.allclose(a.odom_pose, true_a, atol=1e-3)
    assert a.ranges_m.shape == (50, 1081) and np.all(a.ranges_m <= a.range_max_m)


def test_kernel_inputs_are_realistic():
    pts, poses, occ, spec = kernel_inputs(particles=200)
    corr = map_correlation(pts, poses, occ, spec)
    assert np.array_equal(corr, map_correlation_reference(pts, poses, occ, spec))
    assert corr.max() > 0.5 * len(pts)  # particles near the true pose see the walls


def test_bench_command_writes_json(tmp_path, capsys):
    rc = cli_main(["bench", "--out", str(tmp_path), "--repeats", "1", "--scans", "30", "--particles", "64"])
    assert rc == 0
    r = json.loads((tmp_path / "bench.json").read_text())
    assert r["kernel"]["identical"] is True
    assert r["kernel"]["fast_evals_per_s"] > 0 and r["kernel"]["speedup"] > 0
    assert r["end_to_end"]["scans"] == 30 and r["end_to_end"]["scans_per_s"] > 0
    assert "M evals/s" in capsys.readouterr().out
