"""Revisits of a path (pfslam.eval.revisits): the loop-closure candidates chapter 12 looks at."""

from __future__ import annotations

import numpy as np
import pytest

from pfslam.eval.revisits import first_revisit, path_length, returns


def _circle(turns: float, points_per_turn: int = 100, radius_m: float = 5.0) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi * turns, int(points_per_turn * turns) + 1)
    return np.c_[radius_m * np.cos(a), radius_m * np.sin(a), a]


def test_path_length_of_a_circle() -> None:
    s = path_length(_circle(1.0, 1000))
    assert s[0] == 0.0 and np.all(np.diff(s) > 0)
    assert s[-1] == pytest.approx(2 * np.pi * 5.0, rel=1e-5)


def test_a_circle_driven_past_its_start_revisits_it_once_round() -> None:
    c = _circle(1.2)
    k, j = first_revisit(c, radius_m=0.2, min_travel_m=10.0)  # type: ignore[misc]
    assert j == 0 and k == 100  # exactly one turn later (the start repeated)
    assert first_revisit(c[:100], radius_m=0.2, min_travel_m=10.0) is None  # never back within 0.2 m


def test_standing_still_and_going_back_and_forth_within_the_travel_are_not_revisits() -> None:
    still = np.zeros((50, 2))
    assert first_revisit(still, radius_m=1.0, min_travel_m=0.5) is None
    shuttle = np.c_[np.tile(np.r_[np.linspace(0, 1, 11), np.linspace(1, 0, 11)], 3), np.zeros(66)]
    assert first_revisit(shuttle, radius_m=0.05, min_travel_m=5.0) is not None  # 2 m per shuttle, 3 shuttles
    assert first_revisit(shuttle, radius_m=0.05, min_travel_m=10.0) is None  # only 6 m travelled in all


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match="positive"):
        first_revisit(np.zeros((3, 2)), 0.0, 1.0)
    with pytest.raises(ValueError, match="shape"):
        path_length(np.zeros(3))
    with pytest.raises(ValueError, match="NaN"):
        path_length([[0.0, 0.0], [np.nan, 1.0]])


def test_every_return_is_found_once_with_the_place_it_returns_to() -> None:
    c = _circle(3.5)  # back at the start after one turn and after two, and again past it
    rs = returns(c, radius_m=0.2, min_travel_m=10.0)
    assert [k for k, _ in rs] == [100]  # from one turn on, every point revisits: one return
    shuttle = np.r_[np.c_[np.linspace(0, 20, 201), np.zeros(201)], np.c_[np.full(100, 20.0), np.linspace(0.1, 10, 100)],
                    np.c_[np.linspace(20, 0, 201), np.full(201, 10.0)], np.c_[np.zeros(100), np.linspace(10, 0.1, 100)]]
    # a 20 x 10 m rectangle, once round: the only return is at the end, to the start
    rs = returns(shuttle, radius_m=0.3, min_travel_m=15.0)
    assert len(rs) == 1 and rs[0][1] == 0 and rs[0][0] > 590
    assert returns(shuttle[:500], radius_m=0.3, min_travel_m=15.0) == []
