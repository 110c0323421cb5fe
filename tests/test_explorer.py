import re

import numpy as np
import pytest
from matplotlib.figure import Figure

from pfslam.explorer import MAX_IMAGES, Explorer, dropdown, live, near, slider
from pfslam.grid import GridSpec
from pfslam.plotting import plot_slam_map


def _line(slope: float, colour: str = "k") -> Figure:
    fig = Figure(figsize=(2, 2))
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, slope], color=colour)
    ax.set_ylim(-3, 3)
    return fig


def test_every_combination_is_drawn_once_and_equal_figures_are_stored_once():
    calls = []

    def draw(slope, colour):
        calls.append((slope, colour))
        return _line(slope if colour != "r" else 0.0, colour="k")  # 'r' draws the same figure for every slope

    ex = Explorer(draw, [slider("slope", [-1.0, 0.0, 2.0], fmt="{:.1f}", default=0.0), dropdown("colour", ["k", "r"])])
    assert sorted(calls) == sorted((s, c) for s in (-1.0, 0.0, 2.0) for c in ("k", "r"))
    assert len(ex.index) == 6 and len(ex.images) == 3  # slope 0 and every 'r' are one figure
    assert ex.index["0,1"] == ex.index["2,1"] == ex.index["1,0"]
    assert all(p.startswith(b"\x89PNG") for p in ex.images)


def test_the_html_is_self_contained_and_starts_on_the_default():
    ex = Explorer(lambda slope: _line(slope), [slider("slope", [0.0, 1.0, 2.0], default=1.0, label="slope (m/m)")])
    page = ex._repr_html_()
    assert "://" not in page  # no remote resource: images are data: URIs, the script is inline
    assert page.count("data:image/png;base64,") == len(ex.images) + 1  # the default is shown first, then all
    assert re.search(r'<input type="range" min="0" max="2" step="1" value="1"', page)
    assert "<output data-readout=\"0\">1.0</output>" in page and "slope (m/m)" in page
    assert page == Explorer(lambda slope: _line(slope), [slider("slope", [0.0, 1.0, 2.0], default=1.0,
                                                                   label="slope (m/m)")]).html()  # deterministic


def test_bad_explorers_are_refused():
    with pytest.raises(ValueError, match="at most"):
        Explorer(lambda a, b: _line(0.0), [slider("a", range(MAX_IMAGES)), slider("b", [0, 1])])
    with pytest.raises(ValueError, match="default"):
        slider("a", [0, 1], default=3)
    with pytest.raises(ValueError, match="repeat"):
        Explorer(lambda a: _line(0.0), [slider("a", [0]), slider("a", [1])])
    with pytest.raises(TypeError, match="Figure"):
        Explorer(lambda a: None, [slider("a", [0])])  # type: ignore[arg-type, return-value]
    assert near([0.0, 0.5, 1.0], 0.8) == 1.0


def test_a_map_explorer_keeps_the_map_resolution():
    from PIL import Image
    import io

    grid = GridSpec(0.1, 0.0, 0.0, 50, 50)
    lo = np.full(grid.shape, -5.0)
    ex = Explorer(lambda wall: plot_slam_map(np.where(np.arange(50) == wall, 5.0, lo), grid, crop_margin_m=None),
                  [slider("wall", [10, 20])])
    assert len(ex.images) == 2
    assert Image.open(io.BytesIO(ex.images[0])).size[0] >= 1000


def test_live_displays_the_figure(monkeypatch):
    shown = []
    monkeypatch.setattr("IPython.display.display", lambda obj: shown.append(obj))
    live(lambda slope: _line(slope))(slope=1.0)
    assert len(shown) == 1 and shown[0].data.startswith(b"\x89PNG")
