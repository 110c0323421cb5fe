"""Explorers that answer without a kernel: figures precomputed on a grid of settings, swapped in the browser.

A chapter's explorer is a function ``draw(**settings) -> Figure``. :class:`Explorer` draws it once for
every combination of a few values per control (:func:`slider`, :func:`dropdown`), keeps each figure as a
small PNG and shows them as self-contained HTML: range inputs and selects whose ``input`` events swap the
image, all in one inline script with the images as ``data:`` URIs (nothing remote, so it works in the
built book from ``file://`` and in Jupyter, where it is the cell's HTML output)::

    ex = Explorer(draw, [slider("noise", [0.0, 0.01, 0.03]), dropdown("model", ["additive", "se2"])])
    ex                                   # the last expression of a cell: displayed

In a live kernel the same ``draw`` can also be explored continuously with ipywidgets::

    widgets.interact(live(draw), noise=widgets.FloatSlider(...), model=...)

The book hides that cell (tag ``remove-cell``, which the book's build honours): without a kernel its
controls would move and its figure would not.

A figure that holds an occupancy map (:func:`pfslam.plotting.plot_slam_map`) is stored at the figure's
own resolution, as :func:`pfslam.report.save_figure` saves it; other figures at ``dpi``.
"""

from __future__ import annotations

import base64
import hashlib
import html
import io
import itertools
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from matplotlib.figure import Figure

MAX_IMAGES = 40
"""At most this many figures per explorer (the book's size and build time)."""

EXPLORER_DPI = 72
"""Resolution of an explorer's figures, except maps (see the module docstring)."""

EXPLORER_COLOURS = 128
"""Palette size of an explorer's PNGs (a quarter of the bytes of full colour, no visible loss)."""


@dataclass(frozen=True)
class Control:
    """One control of an :class:`Explorer`: the keyword ``name`` of ``draw`` and the values it takes.

    ``kind`` is ``"slider"`` (a range input over the values in order) or ``"dropdown"`` (a select);
    ``default`` is the value shown first; ``labels`` are the readouts, one per value.
    """

    name: str
    values: tuple[Any, ...]
    label: str
    kind: str
    default: Any
    labels: tuple[str, ...]

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"a control's name is a keyword argument of draw, got {self.name!r}")
        if len(self.values) == 0:
            raise ValueError(f"control {self.name!r} has no values")
        if self.kind not in ("slider", "dropdown"):
            raise ValueError(f"control {self.name!r}: kind must be 'slider' or 'dropdown', got {self.kind!r}")
        if self.default not in self.values:
            raise ValueError(f"control {self.name!r}: default {self.default!r} is not one of its values {self.values!r}")
        if len(self.labels) != len(self.values):
            raise ValueError(f"control {self.name!r}: {len(self.labels)} labels for {len(self.values)} values")


def _control(kind: str, name: str, values: Sequence[Any], label: str | None, default: Any, fmt: str | Callable[[Any], str]) -> Control:
    vals = tuple(values)
    show = fmt if callable(fmt) else fmt.format
    return Control(name, vals, name if label is None else label, kind, vals[0] if default is None else default,
                   tuple(show(v) for v in vals))


def slider(
    name: str,
    values: Sequence[Any],
    label: str | None = None,
    default: Any = None,
    fmt: str | Callable[[Any], str] = "{}",
) -> Control:
    """A slider over ``values`` (in the order given), readout ``fmt.format(value)``; default the first value.

    >>> slider("noise", [0.0, 0.05], fmt="{:.2f}").labels
    ('0.00', '0.05')
    """
    return _control("slider", name, values, label, default, fmt)


def dropdown(
    name: str,
    values: Sequence[Any],
    label: str | None = None,
    default: Any = None,
    fmt: str | Callable[[Any], str] = "{}",
) -> Control:
    """A drop-down list of ``values``, each shown as ``fmt.format(value)``; default the first value."""
    return _control("dropdown", name, values, label, default, fmt)


def near(values: Sequence[float], x: float) -> float:
    """The value of ``values`` closest to ``x`` (a default that is not on an explorer's grid).

    >>> near([0.0, 0.5, 1.0], 0.7)
    0.5
    """
    return min(values, key=lambda v: abs(float(v) - float(x)))


def figure_png(fig: Figure, dpi: float = EXPLORER_DPI, colours: int | None = None) -> bytes:
    """The figure as PNG bytes (no metadata: the same figure gives the same bytes); maps at ``fig.dpi``.

    ``colours`` reduces the image to that many palette colours (median cut, no dithering): about a
    quarter of the bytes for figures of lines, dots and flat map cells. ``None`` keeps every colour.
    """
    from .plotting import holds_map

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=max(dpi, float(fig.dpi)) if holds_map(fig) else dpi, metadata={"Software": None})
    if colours is None:
        return buf.getvalue()
    from PIL import Image

    buf.seek(0)
    small = Image.open(buf).convert("RGB").quantize(colors=colours, method=Image.Quantize.MEDIANCUT,
                                                      dither=Image.Dither.NONE)
    out = io.BytesIO()
    small.save(out, format="PNG", optimize=True)
    return out.getvalue()


def _close(fig: Figure) -> None:
    if getattr(fig.canvas, "manager", None) is not None:  # a pyplot figure: forget it, or it shows twice
        import matplotlib.pyplot as plt

        plt.close(fig)


class Explorer:
    """``draw`` precomputed on every combination of the controls' values, shown as HTML + JavaScript.

    Parameters
    ----------
    draw : callable
        ``draw(**{control.name: value}) -> matplotlib.figure.Figure``.
    controls : sequence of Control
        At most :data:`MAX_IMAGES` combinations in all (the product of the numbers of values).
    dpi : float
        Resolution of the stored figures (maps: their own, see :func:`figure_png`).
    caption : str, optional
        A line under the figure.
    colours : int or None
        Palette size of the stored PNGs (:func:`figure_png`); ``None``: lossless.

    Attributes
    ----------
    images : list of bytes
        The distinct PNGs.
    index : dict of str to int
        ``"i,j,..."`` (one value index per control) → position in ``images``.
    """

    def __init__(self, draw: Callable[..., Figure], controls: Sequence[Control], dpi: float = EXPLORER_DPI,
                 caption: str | None = None, colours: int | None = EXPLORER_COLOURS) -> None:
        self.controls = list(controls)
        if not self.controls:
            raise ValueError("an explorer needs at least one control")
        names = [c.name for c in self.controls]
        if len(set(names)) != len(names):
            raise ValueError(f"control names repeat: {names}")
        n = 1
        for c in self.controls:
            n *= len(c.values)
        if n > MAX_IMAGES:
            raise ValueError(f"{n} combinations of {', '.join(f'{c.name} ({len(c.values)})' for c in self.controls)}: "
                             f"at most {MAX_IMAGES} figures per explorer")
        self.caption = caption
        self.images: list[bytes] = []
        self.index: dict[str, int] = {}
        seen: dict[bytes, int] = {}
        for combo in itertools.product(*(range(len(c.values)) for c in self.controls)):
            fig = draw(**{c.name: c.values[i] for c, i in zip(self.controls, combo)})
            if not isinstance(fig, Figure):
                raise TypeError(f"draw must return a matplotlib Figure, got {type(fig).__name__}")
            png = figure_png(fig, dpi, colours)
            _close(fig)
            self.index[",".join(map(str, combo))] = seen.setdefault(png, len(seen))
            if seen[png] == len(self.images):
                self.images.append(png)

    def default_key(self) -> str:
        return ",".join(str(c.values.index(c.default)) for c in self.controls)

    def html(self) -> str:
        """Self-contained HTML: the controls, the default figure, the other figures and the script."""
        uris = ["data:image/png;base64," + base64.b64encode(p).decode("ascii") for p in self.images]
        digest = hashlib.sha256(b"".join(self.images) + repr([(c.name, c.labels) for c in self.controls]).encode())
        uid = "pfslam-explorer-" + digest.hexdigest()[:12]
        key = self.default_key()
        rows = []
        for k, c in enumerate(self.controls):
            i = c.values.index(c.default)
            label = html.escape(c.label)
            if c.kind == "slider":
                widget = (f'<input type="range" min="0" max="{len(c.values) - 1}" step="1" value="{i}" '
                          f'data-control="{k}" aria-label="{label}" style="vertical-align: middle; width: 12em">'
                          f' <output data-readout="{k}">{html.escape(c.labels[i])}</output>')
            else:
                options = "".join(f'<option value="{j}"{" selected" if j == i else ""}>{html.escape(s)}</option>'
                                  for j, s in enumerate(c.labels))
                widget = f'<select data-control="{k}" aria-label="{label}">{options}</select>'
            rows.append(f'<label style="display: inline-block; margin: 0 1.5em 0.3em 0">'
                        f'<span style="display: inline-block; min-width: 6em">{label}</span> {widget}</label>')
        n = len(self.index)
        note = (f"Precomputed for {n} setting{'s' if n != 1 else ''} of these controls"
                + (f"; {html.escape(self.caption)}" if self.caption else "") + ".")
        data = json.dumps({"images": uris, "index": self.index,
                           "labels": [list(c.labels) for c in self.controls]}, separators=(",", ":"))
        script = (
            "(function () {\n"
            f'  var root = document.getElementById("{uid}");\n'
            f"  var data = {data};\n"
            '  var inputs = root.querySelectorAll("[data-control]");\n'
            '  var img = root.querySelector("img");\n'
            "  function update() {\n"
            "    var key = [];\n"
            "    for (var k = 0; k < inputs.length; k++) {\n"
            "      var c = inputs[k], i = parseInt(c.value, 10);\n"
            "      key[parseInt(c.getAttribute('data-control'), 10)] = i;\n"
            "      var out = root.querySelector('[data-readout=\"' + c.getAttribute('data-control') + '\"]');\n"
            "      if (out) out.textContent = data.labels[c.getAttribute('data-control')][i];\n"
            "    }\n"
            "    var j = data.index[key.join(',')];\n"
            "    if (j !== undefined) img.src = data.images[j];\n"
            "  }\n"
            "  for (var k = 0; k < inputs.length; k++) inputs[k].addEventListener('input', update);\n"
            "})();"
        )
        return (f'<div class="pfslam-explorer" id="{uid}" data-images="{len(self.images)}">\n'
                f'<div class="pfslam-explorer-controls">{"".join(rows)}</div>\n'
                f'<img src="{uris[self.index[key]]}" alt="explorer figure" style="max-width: 100%">\n'
                f'<div style="font-size: 0.85em; color: #555">{note}</div>\n'
                f"<script>\n{script}\n</script>\n</div>")

    def _repr_html_(self) -> str:
        return self.html()

    def __repr__(self) -> str:
        return f"Explorer({', '.join(f'{c.name}: {len(c.values)}' for c in self.controls)}; {len(self.images)} images)"


def live(draw: Callable[..., Figure], dpi: float = 100.0) -> Callable[..., None]:
    """``draw`` for ``ipywidgets.interact`` in a live kernel: each call displays the figure it returns."""

    def show(**settings: Any) -> None:
        from IPython.display import Image, display

        fig = draw(**settings)
        png = figure_png(fig, dpi)
        _close(fig)
        display(Image(data=png, format="png"))

    return show
