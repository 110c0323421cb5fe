"""Chapters 8 (the real benchmark) and 9 (ablations): plot helpers, the ablation list, the published table."""

import dataclasses

import numpy as np
import pytest
from matplotlib.figure import Figure

from pfslam.eval.ablation import Ablation, ablations, short, switched_off, switched_on
from pfslam.eval.benchmark import FREIBURG_LOGS
from pfslam.eval.metrics import Relations, relation_errors
from pfslam.plotting import plot_ablation_bars, plot_ablation_intervals, plot_relation, plot_relation_errors_vs_span, relation_scan_indices
from pfslam.eval.published import ODOMETRY_CHECK, PUBLISHED, published_rows
from pfslam.slam import PROFILES, SlamConfig


def test_ablations_are_the_differing_settings_grouped_by_section():
    a = SlamConfig()
    b = a.with_({"motion.model": "se2", "motion.noise.std": 0.01, "motion.noise.per_motion": (0.1, 0.1, 0.1),
                 "resample.method": "systematic", "resample.threshold": 0.5}, seed=7)
    groups = ablations(a, b)
    assert [(g.name, g.fields) for g in groups] == [
        ("motion", ("motion.model",)), ("motion.noise", ("motion.noise.std", "motion.noise.per_motion")),
        ("resample", ("resample.method", "resample.threshold")),
    ]  # seed is never ablated; the resampling's method and threshold are one section
    noise = groups[1]
    assert noise.base == {"motion.noise.std": 0.03, "motion.noise.per_motion": None}
    on = switched_on(a, noise)
    assert (on.motion.noise.std, on.motion.noise.per_motion, on.motion.model) == (0.01, (0.1, 0.1, 0.1), "additive")
    off = switched_off(b, noise)
    assert (off.motion.noise.std, off.motion.noise.per_motion, off.motion.model, off.seed) == (0.03, None, "se2", 7)
    assert ablations(a, a) == []
    assert noise.describe() == "std: 0.03 → 0.01; per_motion: None → (0.1, 0.1, 0.1)"


def test_ablations_of_the_profiles_rebuild_best_from_study():
    study, best = PROFILES["study"], PROFILES["best"]
    cfg = study
    for g in ablations(study, best):
        cfg = switched_on(cfg, g)
    assert dataclasses.replace(cfg, seed=best.seed) == best


def test_ablations_refuse_mixed_types_and_invalid_combinations():
    with pytest.raises(TypeError):
        ablations(SlamConfig(), object())
    bad = Ablation("particles", {"particles": 10}, {"particles": 0})
    with pytest.raises(ValueError, match="particles"):
        switched_on(SlamConfig(), bad)


def test_short_rounds_floats_only():
    assert short(1 / 3) == "0.3333"
    assert short((1, 0.5)) == "(1, 0.5)"
    assert short(2000) == "2000"


def _relations():
    # three relations: two between scans, one to a stamp that is not a scan
    return Relations(np.array([0.0, 1.0, 0.0]), np.array([2.0, 2.0, 9.0]),
                     np.array([[2.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]))


def test_relation_scan_indices_match_what_relation_errors_scores():
    stamps = np.array([0.0, 1.0, 2.0])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.5, 0.0, 0.0]])
    rel = _relations()
    pairs = relation_scan_indices(stamps, rel)
    assert pairs.tolist() == [[0, 2], [1, 2], [0, -1]]
    used = (pairs >= 0).all(axis=1)
    err = relation_errors(stamps, poses, rel)
    assert err.used == int(used.sum()) == 2
    assert np.allclose(err.trans_m, [0.5, 0.5])
    fig = plot_relation_errors_vs_span(rel, {"est": err.trans_m}, used)
    line = fig.axes[0].get_lines()[0]
    assert np.allclose(line.get_xdata(), [2.0, 1.0]) and np.allclose(line.get_ydata(), [0.5, 0.5])
    with pytest.raises(ValueError, match="one per used relation"):
        plot_relation_errors_vs_span(rel, {"est": [0.1]}, used)
    with pytest.raises(ValueError, match="used"):
        plot_relation_errors_vs_span(rel, {"est": err.trans_m}, used[:2])


def test_plot_relation_draws_where_the_second_pose_should_be():
    poses = np.array([[0.0, 0.0, np.pi / 2], [0.0, 1.0, np.pi / 2], [0.1, 2.0, np.pi / 2]])
    fig = plot_relation(poses, 0, 2, [2.0, 0.0, 0.0], title="r")
    assert isinstance(fig, Figure)
    err = fig.axes[0].get_lines()[-1]  # the error segment from p2 to p1 ⊕ δ = (0, 2)
    assert np.allclose(err.get_xdata(), [0.1, 0.0]) and np.allclose(err.get_ydata(), [2.0, 2.0])
    with pytest.raises(ValueError, match="out of range"):
        plot_relation(poses, 0, 3, [1.0, 0.0, 0.0])


def test_ablation_bars_show_changes_from_each_base():
    fig = plot_ablation_bars(["a", "b"], [0.5, np.nan], [1.5, 2.0], base_value=1.0, target_value=1.0, metric="m")
    bars = fig.axes[0].patches
    assert [round(b.get_width(), 6) for b in bars] == [-0.5, 0.0, 0.5, 1.0]  # NaN: no bar
    with pytest.raises(ValueError, match="one value per name"):
        plot_ablation_bars(["a"], [1.0, 2.0], [1.0], 1.0, 1.0, "m")


def test_ablation_intervals_fill_only_the_decided_effects():
    nan = float("nan")
    fig = plot_ablation_intervals(["a", "b", "c"], [[-0.5, -0.7, -0.3], [0.1, -0.1, 0.3], [nan, nan, nan]],
                                  [[0.2, 0.1, 0.4], [nan, nan, nan], [-0.1, -0.2, 0.05]], "m")
    ax = fig.axes[0]
    filled = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_markerfacecolor() != "white"]
    hollow = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_markerfacecolor() == "white"]
    assert sorted(round(x, 6) for ln in filled for x in ln.get_xdata()) == [-0.5, 0.2]  # intervals without 0
    assert sorted(round(x, 6) for ln in hollow for x in ln.get_xdata()) == [-0.1, 0.1]
    with pytest.raises(ValueError, match="one \\(mean, low, high\\) per name"):
        plot_ablation_intervals(["a"], [[1.0, 0.0, 2.0], [1.0, 0.0, 2.0]], [[1.0, 0.0, 2.0]], "m")


def test_published_table_covers_every_scored_log():
    assert set(PUBLISHED) == set(FREIBURG_LOGS) == set(ODOMETRY_CHECK)
    assert ODOMETRY_CHECK["mit-csail"].trans_mean_m == 1.68
    assert dict(published_rows("intel"))["Cartographer"].trans_mean_m == 0.0229
    with pytest.raises(KeyError, match="known"):
        published_rows("mit-killian")
