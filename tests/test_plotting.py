from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from pfslam.grid import GridSpec
from pfslam.plotting import (
    DEAD_RECKONING_COLOUR,
    TRACK_COLOUR,
    logodds_image,
    plot_error_over_time,
    plot_neff,
    plot_slam_map,
)


def _rgb(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3]


def test_map_shows_free_black_occupied_white_the_right_way_up():
    grid = GridSpec(1.0, 0.0, 0.0, 2, 2)
    lo = np.array([[-20.0, -20.0], [20.0, 20.0]])  # bottom row (y in [0, 1)) free, top row occupied
    fig = plot_slam_map(lo, grid)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    img = ax.get_images()[0]
    assert img.get_extent() == [0.0, 2.0, 0.0, 2.0]
    # transform data points to pixels and read the rendered colour
    rgb = _rgb(fig)
    h = rgb.shape[0]
    (xb, yb), (xt, yt) = ax.transData.transform([[1.0, 0.5], [1.0, 1.5]])
    assert rgb[int(h - yb), int(xb)].max() < 10  # free → black
    assert rgb[int(h - yt), int(xt)].min() > 245  # occupied → white


def test_map_overlays_paths_with_a_legend():
    grid = GridSpec(0.5, -2.0, -2.0, 8, 8)
    track = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.0]])
    fig = plot_slam_map(np.zeros(grid.shape), grid, track=track, dead_reckoning=track * 1.1, truth=track * 0.9)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["ground truth", "dead reckoning", "estimate"]
    est_line = [l for l in ax.get_lines() if l.get_label() == "estimate"][0]
    assert est_line.get_color() == TRACK_COLOUR
    assert np.allclose(est_line.get_xydata(), track[:, :2])
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    # an unknown map: the view is cropped to the paths plus 1 m
    assert ax.get_xlim() == (-1.0, 2.0) and ax.get_ylim() == pytest.approx((-1.0, 1.55))
    whole = plot_slam_map(np.zeros(grid.shape), grid, track=track, crop_margin_m=None).axes[0]
    assert whole.get_xlim() == (-2.0, 2.0)


def test_map_view_crops_to_mapped_cells():
    grid = GridSpec(1.0, -10.0, -10.0, 20, 20)
    lo = np.zeros(grid.shape)
    lo[10, 10] = 3.0  # the cell [0, 1) × [0, 1)
    ax = plot_slam_map(lo, grid, crop_margin_m=0.5).axes[0]
    assert ax.get_xlim() == (0.0, 1.0) and ax.get_ylim() == (0.0, 1.0)


def test_map_into_given_axes_and_shape_check():
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_slam_map(np.zeros((2, 3)), GridSpec(1.0, 0, 0, 2, 3), ax=ax) is fig
    with pytest.raises(ValueError, match="shape"):
        plot_slam_map(np.zeros((3, 3)), GridSpec(1.0, 0, 0, 2, 3))


def test_logodds_image_is_a_clipped_sigmoid():
    v = logodds_image([[-1e9, 0.0, np.log(3.0), 1e9]])
    assert v[0, 1] == 0.5 and v[0, 2] == pytest.approx(0.75)
    assert 0.0 < v[0, 0] < 1e-4 and 1 - 1e-4 < v[0, 3] < 1.0


def test_error_over_time_draws_position_and_heading_errors():
    t = np.array([10.0, 11.0, 12.0])
    true = np.zeros((3, 3))
    est = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.1], [0.0, 1.0, -0.2]])
    fig = plot_error_over_time(t, est, true, dead_reckoning=est * 2)
    ax_pos, ax_yaw = fig.axes
    pos, dr = ax_pos.get_lines()
    assert np.allclose(pos.get_xdata(), [0.0, 1.0, 2.0])
    assert np.allclose(pos.get_ydata(), [0.0, 5.0, 1.0])
    assert dr.get_color() == DEAD_RECKONING_COLOUR and np.allclose(dr.get_ydata(), [0.0, 10.0, 2.0])
    assert np.allclose(ax_yaw.get_lines()[0].get_ydata(), np.degrees([0.0, 0.1, 0.2]))
    assert np.allclose(ax_yaw.get_lines()[1].get_ydata(), np.degrees([0.0, 0.2, 0.4]))
    with pytest.raises(ValueError, match="must agree"):
        plot_error_over_time(t[:2], est, true)


def test_neff_marks_resampling():
    result = SimpleNamespace(
        update_scans=np.array([2, 4, 6]),
        neff=np.array([100.0, 20.0, 80.0]),
        resampled=np.array([False, True, False]),
        config=SimpleNamespace(particles=100, resample=SimpleNamespace(threshold=0.25)),
    )
    fig = plot_neff(result)
    ax = fig.axes[0]
    lines = {str(l.get_label()): l for l in ax.get_lines()}
    assert np.allclose(lines["$N_{eff}$ / N"].get_ydata(), [1.0, 0.2, 0.8])
    assert lines["resampled"].get_xdata().tolist() == [4]
    assert lines["threshold"].get_ydata()[0] == 0.25
