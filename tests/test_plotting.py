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
    update_slam_map,
)


def _rgb(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3]


def test_map_shows_free_white_occupied_black_the_right_way_up():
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
    assert rgb[int(h - yb), int(xb)].min() > 245  # free → white
    assert rgb[int(h - yt), int(xt)].max() < 10  # occupied → black
    study = plot_slam_map(lo, grid, style="study")  # the study's display, for the one comparison
    rgb = _rgb(study)
    assert rgb[int(h - yb), int(xb)].max() < 10 and rgb[int(h - yt), int(xt)].min() > 245
    with pytest.raises(ValueError, match="style"):
        plot_slam_map(lo, grid, style="rviz")


def _saved_map(tmp_path, lo, grid, **kw):
    """Draw a map, save it with the report's save_figure, return the PNG as (H, W, 3) uint8 and the figure."""
    from PIL import Image

    from pfslam.report.outputs import save_figure

    fig = plot_slam_map(lo, grid, **kw)
    path = save_figure(fig, "map", tmp_path)
    return np.asarray(Image.open(path).convert("RGB")), fig


def _pixel(png, fig, xy_m):
    """The saved PNG's colour at a world point (the figure is saved at fig.dpi, without cropping)."""
    ax = fig.axes[0]
    fig.canvas.draw()  # constrained layout places the axes
    x_px, y_px = ax.transData.transform(xy_m)
    return png[int(round(png.shape[0] - y_px)), int(round(x_px))]


def test_the_saved_map_png_is_ros_convention_and_at_least_1000_px_wide(tmp_path):
    """A 30 m × 20 m map at 5 cm: free white, occupied black, unknown gray, >= 1000 px, walls several px."""
    grid = GridSpec(0.05, 0.0, 0.0, 400, 600)
    lo = np.zeros(grid.shape)
    lo[:, :300] = -5.0  # the left half seen free, the right half never seen
    wall_col = 150  # a one-cell wall at x in [7.5, 7.55)
    lo[:, wall_col] = 5.0
    png, fig = _saved_map(tmp_path, lo, grid, crop_margin_m=None)
    assert png.shape[1] >= 1000
    assert _pixel(png, fig, (3.0, 10.0)).min() >= 250  # free: white (map_saver's 254)
    assert abs(int(_pixel(png, fig, (22.0, 10.0))[0]) - 205) <= 2  # unknown: map_saver's gray 205
    assert _pixel(png, fig, (7.525, 10.0)).max() <= 5  # occupied: black
    # the one-cell wall is several pixels wide in the PNG (a row of pixels across it)
    ax = fig.axes[0]
    (x0, y), (x1, _) = ax.transData.transform([(6.0, 10.0), (9.0, 10.0)])
    row = png[int(round(png.shape[0] - y)), int(round(x0)) : int(round(x1)), 0]
    assert int((row <= 5).sum()) >= 3
    # the map itself is untouched by the thickening (display only)
    assert (lo[:, wall_col] == 5.0).all() and (lo[:, wall_col + 1] == -5.0).all()


def test_a_large_map_is_thickened_for_display_and_a_small_one_upscaled(tmp_path):
    big = GridSpec(0.05, 0.0, 0.0, 2000, 2000)  # 100 m: a cell is under a pixel at 1600 px
    lo = np.full(big.shape, -5.0)
    lo[:, 1000] = 5.0
    png, fig = _saved_map(tmp_path, lo, big, crop_margin_m=None)
    assert 1000 <= png.shape[1] <= 1700
    ax = fig.axes[0]
    (x0, y), (x1, _) = ax.transData.transform([(45.0, 50.0), (55.0, 50.0)])
    row = png[int(round(png.shape[0] - y)), int(round(x0)) : int(round(x1)), 0]
    assert int((row <= 5).sum()) >= 3, "a one-cell wall in a 100 m map is still visible"
    small = GridSpec(0.5, 0.0, 0.0, 4, 4)  # 2 m × 2 m: nearest-neighbour upscaling, no blur
    lo = np.full(small.shape, -5.0)
    lo[:, 2] = 5.0
    png, fig = _saved_map(tmp_path, lo, small, crop_margin_m=None)
    assert png.shape[1] >= 1000
    values = set(np.unique(png[..., 0]).tolist())
    assert {0, 254} <= values


def test_a_map_of_many_more_cells_than_pixels_is_pooled_before_drawing(tmp_path):
    """A 240 m map (MIT Killian's size) is pooled to about a cell per pixel before matplotlib sees it:
    the image handed to imshow is small, a one-cell wall still shows, and free and unknown keep their
    colours; the pooled image's extent covers the grid."""
    big = GridSpec(0.05, 0.0, 0.0, 4800, 4600)
    lo = np.zeros(big.shape, dtype=np.float32)
    lo[:, :2300] = -5.0  # the left half free, the right half unknown
    lo[2400, :2300] = 5.0  # a one-cell wall at y = 120 m across the free half
    fig = plot_slam_map(lo, big, crop_margin_m=None)
    (image,) = fig.axes[0].get_images()
    shown = np.asarray(image.get_array())
    assert shown.size * 8 < lo.size, "pooled: several cells a pixel"
    x0, x1, y0, y1 = image.get_extent()
    assert (x0, y0) == (0.0, 0.0) and x1 >= 230.0 and y1 >= 240.0
    png, fig = _saved_map(tmp_path, lo, big, crop_margin_m=None)
    assert _pixel(png, fig, (50.0, 60.0)).min() >= 250  # free: white
    assert abs(int(_pixel(png, fig, (180.0, 60.0))[0]) - 205) <= 2  # unknown: gray
    ax = fig.axes[0]
    (x, y0_px), (_, y1_px) = ax.transData.transform([(50.0, 115.0), (50.0, 125.0)])
    col = png[int(round(png.shape[0] - y1_px)) : int(round(png.shape[0] - y0_px)), int(round(x)), 0]
    assert int((col <= 5).sum()) >= 3, "the one-cell wall is at least 3 px thick"


def test_update_slam_map_redraws_an_animation_frame():
    grid = GridSpec(1.0, 0.0, 0.0, 2, 2)
    fig = plot_slam_map(np.zeros(grid.shape), grid)
    ax = fig.axes[0]
    image = update_slam_map(ax, np.array([[5.0, -5.0], [0.0, 0.0]]), grid)
    assert (np.asarray(image.get_array()) * 255).round().tolist() == [[0.0, 254.0], [205.0, 205.0]]
    with pytest.raises(ValueError, match="no map"):
        update_slam_map(Figure().add_subplot(), np.zeros((2, 2)), grid)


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
