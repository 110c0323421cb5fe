"""Smoke tests of the plot helpers of chapters 1-3 (joints, scans in a frame, particles, drift)."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from pfslam.plotting import plot_head_angles, plot_particles, plot_pose_errors, plot_scan_points


def test_head_angles_in_degrees_from_the_first_stamp():
    ts = np.array([10.0, 10.5, 11.0])
    ang = np.array([[0.0, 0.1, -0.1], [np.pi / 4, np.pi / 2, 0.0]])
    fig = plot_head_angles(ts, ang, title="x")
    assert isinstance(fig, Figure)
    pitch, yaw = fig.axes[0].get_lines()[:2]
    assert pitch.get_label() == "head pitch" and yaw.get_label() == "neck yaw"
    assert np.allclose(pitch.get_xdata(), [0.0, 0.5, 1.0])
    assert np.allclose(pitch.get_ydata(), [45.0, 90.0, 0.0])
    with pytest.raises(ValueError, match=r"\(2, 3\)"):
        plot_head_angles(ts, ang[:, :2])


def test_scan_points_marks_dropped_points_and_colours_the_rest():
    pts = np.array([[1.0, 0.0, 0.3], [0.0, 2.0, -0.9], [3.0, 1.0, 0.0]])
    fig = plot_scan_points(pts, values=pts[:, 2] + 0.93, value_label="h", dropped=[False, True, False],
                           origin_m=[0.0, 0.0], frame="body")
    ax = fig.axes[0]
    assert np.allclose(ax.collections[0].get_offsets(), pts[[0, 2], :2])  # kept points, coloured
    crosses = [line for line in ax.get_lines() if line.get_label().startswith("dropped")][0]
    assert crosses.get_label() == "dropped (1)" and np.allclose(crosses.get_xydata(), [[0.0, 2.0]])
    assert ax.get_xlabel() == "x (m), body frame"
    assert len(fig.axes) == 2  # the colour bar
    plain = plot_scan_points(pts[:, :2]).axes[0]
    assert np.allclose(plain.get_lines()[0].get_xydata(), pts[:, :2])
    with pytest.raises(ValueError, match="dropped"):
        plot_scan_points(pts, dropped=[True])


def test_particles_dots_and_at_most_max_arrows_headings():
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, np.pi / 2], [2.0, 0.0, np.pi]])
    ax = plot_particles(poses, max_arrows=2, arrow_m=0.5, label="cloud").axes[0]
    assert np.allclose(ax.get_lines()[0].get_xydata(), poses[:, :2])
    q = ax.collections[0]
    assert q.N == 2 and np.allclose(q.U, [0.5, 0.0]) and np.allclose(q.V, [0.0, 0.5])
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        plot_particles(poses[:, :2])


def test_pose_errors_position_and_wrapped_heading():
    true = np.zeros((3, 3))
    est = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.1], [0.0, 1.0, 2 * np.pi - 0.1]])
    fig = plot_pose_errors([5.0, 6.0, 7.0], est, true)
    pos = fig.axes[0].get_lines()[0]
    assert np.allclose(pos.get_xdata(), [0.0, 1.0, 2.0]) and np.allclose(pos.get_ydata(), [0.0, 5.0, 1.0])
    heading = fig.axes[1].get_lines()[0]
    assert np.allclose(heading.get_ydata(), np.degrees([0.0, 0.1, -0.1]))
    with pytest.raises(ValueError, match="must agree"):
        plot_pose_errors([0.0, 1.0], est, true)


def test_html_table_escapes_and_checks_row_lengths():
    from pfslam.plotting import html_table

    out = html_table(["file", "kept"], [["a&b", 3], ["c", 4]])
    assert out.count("<tr>") == 3 and "<td>a&amp;b</td><td>3</td>" in out
    with pytest.raises(ValueError, match="row 1 has 1 cells"):
        html_table(["a", "b"], [[1, 2], [3]])
