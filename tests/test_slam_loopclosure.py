"""Loop closure and the odometry time offset inside the SLAM loop (issue 4): defaults off, poses at every
scan from the graph's nodes, closures found on a log that comes back, a time offset recovered."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pfslam.sim.room import synthetic_log
from pfslam.geometry import se2_compose
from pfslam.eval.metrics import ate_rmse
from pfslam.slam import PROFILES, SlamConfig, run
from pfslam.frontend.timeoffset import shift_odometry


@pytest.fixture(scope="module")
def room():
    return synthetic_log(scans=240, seed=0, beams=361)


def _ate(pose, true):
    return float(np.sqrt(np.mean(np.sum((pose[:, :2] - true[:, :2]) ** 2, axis=1))))


LOOP = {"pose_graph.enabled": True, "pose_graph.submap_nodes": 6, "pose_graph.constraints.min_gap_nodes": 12,
        "pose_graph.constraints.every": 1}


def test_defaults_are_off():
    c = SlamConfig()
    m = c.proposal.matcher
    assert (c.pose_graph.enabled, m.prior_xy_m, m.prior_yaw_rad, c.time_offset.offset_s) == (False, None, None, None)
    for name in ("study", "best"):
        assert not PROFILES[name].pose_graph.enabled and PROFILES[name].time_offset.offset_s is None


@pytest.mark.slow
def test_poses_at_every_scan_follow_the_graph_nodes(room):
    log, true = room
    res = run(log, PROFILES["scanmatch"].with_(LOOP))
    g = res.graph
    assert g is not None and len(g.node_scans) == len(res.update_scans) + 1 and g.node_scans[0] == 0
    assert g.stats["attempts"] > 0 and g.stats["accepted"] > 0 and len(g.loop_edges) > 0
    assert np.allclose(res.pose[g.node_scans], g.node_poses, atol=1e-12)
    inc = log.odom_increment_body()
    node_of = np.searchsorted(g.node_scans, np.arange(len(log)), side="right") - 1
    for k in (5, 77, 150, 239):  # between updates: the node composed with the odometry since it
        j = g.node_scans[node_of[k]]
        p = g.node_poses[node_of[k]]
        for s in range(j + 1, k + 1):
            p = se2_compose(p, inc[s])
        assert np.allclose(res.pose[k], p, atol=1e-9)
    # this room is seen whole from everywhere: the matcher alone tracks it within 2 cm (SE(2)-aligned 7 mm);
    # submaps see parts of it, and their closures add a little noise (measured: aligned 12 mm)
    assert ate_rmse(res.pose, true, align=True) < 0.02
    assert res.logodds.shape == res.grid.shape and (res.logodds > 0).sum() > 100


@pytest.mark.slow
def test_no_accepted_closure_gives_the_plain_track(room):
    log, _ = room
    plain = run(log.slice(0, 150), PROFILES["scanmatch"])
    graph = run(log.slice(0, 150), PROFILES["scanmatch"].with_({**LOOP, "pose_graph.constraints.matcher.min_score": 1.0}))
    assert graph.graph is not None and graph.graph.stats["accepted"] == 0
    assert np.allclose(graph.pose, plain.pose, atol=1e-9)


def test_snapshots_are_built_from_the_nodes(room):
    log, _ = room
    res = run(log.slice(0, 120), PROFILES["scanmatch"].with_(LOOP), snapshot_scans=[0, 60, 119])
    assert [k for k, _, _ in res.snapshots] == [0, 60, 119]
    known = [int(np.count_nonzero(lo)) for _, lo, _ in res.snapshots]
    assert known[0] < known[1] < known[2]
    # the last snapshot is the map before the final optimisation: nearly the final map
    _, last_lo, last_grid = res.snapshots[-1]
    assert last_grid == res.grid
    assert np.mean((last_lo > 0) == (res.logodds > 0)) > 0.99


@pytest.mark.slow
def test_a_time_offset_in_the_odometry_is_found_and_undone(room):
    log, true = room
    late = dataclasses.replace(log, odom_pose=shift_odometry(log.stamps_s, log.odom_pose, 0.1))  # 0.1 s ahead
    res = run(late, PROFILES["benchmark"].with_({"time_offset": {"offset_s": "auto", "scans": 240}}))
    assert res.odom_time_offset_s == pytest.approx(-0.1, abs=0.031)
    fixed = run(late, PROFILES["benchmark"].with_({"time_offset.offset_s": -0.1}))
    assert fixed.odom_time_offset_s == -0.1 and "offset_s" in fixed.timings


@pytest.mark.parametrize(
    "change, word",
    [
        ({"pose_graph.enabled": True, "particles": 5}, "pose_graph.enabled"),
        ({"pose_graph.enabled": True, "proposal.matcher.field.source": "logodds"}, "pose_graph.enabled"),
        ({"pose_graph.optimization.kernel": "tukey"}, "kernel"),
        ({"pose_graph.constraints.matcher.min_score": 1.5}, "min_score"),
        ({"pose_graph.constraints.gate_sigmas": 0.0}, "gate_sigmas"),
        ({"proposal.matcher.prior_xy_m": 0.0}, "prior_xy_m"),
        ({"time_offset.offset_s": "later"}, "offset_s"),
        ({"time_offset.offset_s": float("nan")}, "offset_s"),
    ],
)
def test_clear_errors(change, word):
    base = PROFILES["scanmatch"] if change.get("pose_graph.enabled") else SlamConfig()
    with pytest.raises(ValueError, match=word):
        base.with_(change)
