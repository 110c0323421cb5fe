import numpy as np
import pytest

from pfslam.grid import GridSpec, fill_polygon


def test_world_cell_round_trip_and_half_open_bounds():
    spec = GridSpec(resolution_m=0.05, x_min_m=-2.0, y_min_m=-1.0, rows=40, cols=80)
    rng = np.random.default_rng(1)
    cells = np.stack([rng.integers(0, 40, 200), rng.integers(0, 80, 200)], axis=-1)
    assert np.array_equal(spec.world_to_cell(spec.cell_to_world(cells)), cells)
    x_max, y_max = spec.extent[1], spec.extent[3]
    assert spec.contains(spec.world_to_cell([[-2.0, -1.0]])).all()
    assert not spec.contains(spec.world_to_cell([[x_max, 0.0]])).any()
    assert not spec.contains(spec.world_to_cell([[0.0, y_max]])).any()
    assert not spec.contains(spec.world_to_cell([[-2.0 - 1e-9, 0.0]])).any()


def test_rows_follow_y_and_cols_follow_x():
    spec = GridSpec(1.0, 0.0, 0.0, 3, 5)
    assert spec.world_to_cell([4.5, 0.5]).tolist() == [0, 4]
    assert spec.world_to_cell([0.5, 2.5]).tolist() == [2, 0]


def test_centred_grid_has_origin_in_the_middle_cell():
    spec = GridSpec.centred(0.05, 20.0)
    assert spec.shape == (801, 801)
    assert spec.world_to_cell([0.0, 0.0]).tolist() == [400, 400]


def test_grown_keeps_world_positions():
    spec = GridSpec(0.1, 0.0, 0.0, 10, 10)
    big = spec.grown(3, 1, 2, 4)
    assert big.shape == (14, 16)
    assert np.allclose(big.cell_to_world([[3, 2]]), spec.cell_to_world([[0, 0]]))


def test_fill_polygon_flips_row_col_for_opencv():
    # a horizontal strip along row 1: columns 0..3
    m = fill_polygon((5, 5), [[1, 0], [1, 3]])
    assert m.sum() == 4 and m[1, :4].all()
    # a vertical strip along column 1: rows 0..3
    m = fill_polygon((5, 5), [[0, 1], [3, 1]])
    assert m.sum() == 4 and m[:4, 1].all()


def test_bad_grid_is_refused():
    with pytest.raises(ValueError):
        GridSpec(0.0, 0, 0, 1, 1)
    with pytest.raises(ValueError):
        GridSpec(0.1, 0, 0, 0, 1)
