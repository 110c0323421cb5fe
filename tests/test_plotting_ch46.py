"""Smoke tests of the plot functions of chapters 4 (update) and 6 (mapping)."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from pfslam.grid import GridSpec
from pfslam.plotting import (
    plot_cell_values,
    plot_correlation_surface,
    plot_map_vs_truth,
    plot_neff_vs_temperature,
    plot_weighted_particles,
)


def test_weighted_particles_draws_the_heaviest_last():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    fig = plot_weighted_particles(poses, [0.2, 0.7, 0.1], true_pose=[1.0, 0.0, 0.0], title="t")
    assert isinstance(fig, Figure)
    sc = fig.axes[0].collections[0]
    assert sc.get_offsets().tolist()[-1] == [1.0, 0.0]  # heaviest on top
    assert np.allclose(np.asarray(sc.get_array()), np.log10([0.1, 0.2, 0.7]))
    with pytest.raises(ValueError, match="weights"):
        plot_weighted_particles(poses, [0.5, 0.5])
    with pytest.raises(ValueError, match="weights"):
        plot_weighted_particles(poses, [0.5, np.nan, 0.5])


def test_correlation_surface_marks_the_maximum_at_its_offset():
    s = np.zeros((5, 5))
    s[3, 1] = 7.0  # dy = +0.05, dx = -0.05 for a half width of 0.1 m
    fig = plot_correlation_surface(s, 0.1)
    ax = fig.axes[0]
    best = ax.get_lines()[0]
    assert np.allclose([best.get_xdata()[0], best.get_ydata()[0]], [-0.05, 0.05])
    assert ax.get_images()[0].get_extent() == pytest.approx([-0.125, 0.125, -0.125, 0.125])
    with pytest.raises(ValueError, match="odd"):
        plot_correlation_surface(np.zeros((4, 4)), 0.1)


def test_neff_vs_temperature_plots_fractions():
    fig = plot_neff_vs_temperature([1.0, 10.0], [1.0, 50.0], 100)
    line = fig.axes[0].get_lines()[0]
    assert np.allclose(line.get_ydata(), [0.01, 0.5])
    with pytest.raises(ValueError):
        plot_neff_vs_temperature([0.0, 1.0], [1.0, 2.0], 10)


def test_cell_values_write_every_cell_and_draw_the_polygon_as_x_col_y_row():
    v = np.arange(6.0).reshape(2, 3) - 2
    fig = plot_cell_values(v, polygon_cells=[[0, 0], [1, 2]])
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.texts] == ["-2", "-1", "0", "1", "2", "3"]
    assert ax.texts[5].get_position() == (2, 1)  # cell (row 1, col 2) is at x = 2, y = 1
    outline = ax.get_lines()[0]
    assert outline.get_xdata().tolist() == [0, 2, 0] and outline.get_ydata().tolist() == [0, 1, 0]


def test_map_vs_truth_counts_missed_cells_with_the_tolerance():
    g = GridSpec(1.0, 0.0, 0.0, 5, 5)
    wall = np.zeros((5, 5), bool)
    wall[2, :] = True
    est = np.full((5, 5), -1.0)
    est[2, :2] = 1.0  # the estimate has the left two cells of the wall
    labels = lambda fig: [t.get_text() for t in fig.axes[0].get_legend().get_texts()]  # noqa: E731
    assert "missed true cells (3 of 5)" in labels(plot_map_vs_truth(est, g, wall, g, tolerance_cells=0))
    assert "missed true cells (2 of 5)" in labels(plot_map_vs_truth(est, g, wall, g, tolerance_cells=1))
    seen = np.zeros((5, 5), bool)
    seen[2, :3] = True
    assert "missed true cells (0 of 3)" in labels(plot_map_vs_truth(est, g, wall, g, seen, tolerance_cells=1))
