"""Figures as SVG text: axes, line and bar charts, and matplotlib's markers.

The apps draw every chart as SVG text shown with ``solara.HTML``, because it was measured to
be needed (docs/app.md): a matplotlib figure took about 100 ms to render to PNG (and about as
long to SVG), an altair chart about 60 ms to build and validate on the server; this text takes
about a millisecond. Matplotlib still gives the marker shapes, the tick values and the
colours, so the figures look as matplotlib's would. Nothing here knows about Mesa or Solara.
"""

from __future__ import annotations

import functools
import html
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.colors import to_hex
from matplotlib.markers import MarkerStyle
from matplotlib.path import Path as MplPath
from matplotlib.ticker import MaxNLocator

__all__ = [
    "FONT",
    "PX_PER_POINT",
    "Frame",
    "Series",
    "axes_svg",
    "chart_svg",
    "colour",
    "marker_path",
    "svg",
    "thin",
]

PX_PER_POINT = 90 / 72  # matplotlib sizes are in points; the earlier PNGs were drawn at 90 dpi
SVG_NS = "http://www.w3.org/2000/svg"
FONT = 'font-family="sans-serif" font-size="11"'
_PATH_CODES = {MplPath.MOVETO: "M", MplPath.LINETO: "L", MplPath.CURVE3: "Q", MplPath.CURVE4: "C"}


@functools.lru_cache(maxsize=64)
def marker_path(marker: Any, size: float) -> tuple[str, bool]:
    """SVG path data of a matplotlib marker of ``size`` points², centred on 0; and if filled.

    ``size`` is what ``scatter(s=...)`` and Mesa's ``AgentPortrayalStyle`` mean by size: the
    marker's width is ``sqrt(size)`` points.
    """
    style = MarkerStyle(marker)
    path = style.get_path().transformed(style.get_transform())
    scale = math.sqrt(size) * PX_PER_POINT
    parts = []
    for vertices, code in path.iter_segments(simplify=False, curves=True):
        if code == MplPath.CLOSEPOLY:
            parts.append("Z")
            continue
        xy = " ".join(
            f"{vertices[i] * scale:.2f} {-vertices[i + 1] * scale:.2f}"  # SVG's y points down
            for i in range(0, len(vertices), 2)
        )
        parts.append(f"{_PATH_CODES[code]}{xy}")
    return "".join(parts), style.is_filled()


@functools.lru_cache(maxsize=256)
def _hex(value: Any) -> str:
    return to_hex(value, keep_alpha=False)


def colour(value: Any) -> str:
    """A matplotlib colour as SVG's ``#rrggbb`` (cached: the same few colours every step)."""
    try:
        return _hex(value)
    except TypeError:  # unhashable, such as a list of RGB values
        return to_hex(value, keep_alpha=False)


def svg(width: float, height: float, body: list[str], label: str) -> str:
    """An ``<svg>`` of ``width`` x ``height`` pixels that shrinks with its container."""
    return (
        f'<svg xmlns="{SVG_NS}" viewBox="0 0 {width:.0f} {height:.0f}" width="100%" '
        f'style="max-width:{width:.0f}px;display:block" role="img" '
        f'aria-label="{html.escape(label)}">' + "".join(body) + "</svg>"
    )


@dataclass(frozen=True)
class Frame:
    """A plot area of ``width`` x ``height`` pixels at ``(left, top)``, showing xlim x ylim."""

    left: float
    top: float
    width: float
    height: float
    xlim: tuple[float, float]
    ylim: tuple[float, float]

    def x(self, values: Any) -> Any:
        """Pixel columns of data x values (a number or an array)."""
        low, high = self.xlim
        return self.left + (np.asarray(values, dtype=float) - low) / (high - low) * self.width

    def y(self, values: Any) -> Any:
        """Pixel rows of data y values; y grows upwards, as in the paper's figures."""
        low, high = self.ylim
        return self.top + (high - np.asarray(values, dtype=float)) / (high - low) * self.height

    @property
    def scale(self) -> float:
        """Pixels per data unit along x."""
        return self.width / (self.xlim[1] - self.xlim[0])


#: About the width of a tick label's character in :data:`FONT`, pixels.
CHAR_PX = 6.0


def ticks(low: float, high: float, integer: bool = False) -> np.ndarray:
    """Matplotlib's ticks (``MaxNLocator``, 6 bins) between ``low`` and ``high``."""
    values = MaxNLocator(nbins=6, integer=integer).tick_values(low, high)
    return values[(values >= low - 1e-9) & (values <= high + 1e-9)]


def tick_labels(low: float, high: float, integer: bool = False) -> list[str]:
    """The labels of the :func:`ticks` between ``low`` and ``high``, as the axes draw them."""
    return [f"{t:g}" for t in ticks(low, high, integer)]


def _label_room(ylim: tuple[float, float], integer: bool) -> float:
    """Pixels the y tick labels take left of the axis (at most four characters: 24)."""
    return CHAR_PX * max(4, *(len(label) for label in tick_labels(*ylim, integer)))


@functools.lru_cache(maxsize=64)
def axes_svg(frame: Frame, xlabel: str = "", ylabel: str = "", integer: bool = False) -> str:
    """The frame, its ticks and labels (matplotlib's tick values), and the axis labels.

    Cached: the same axes are drawn step after step.
    """
    bottom = frame.top + frame.height
    out = [
        f'<rect x="{frame.left:.1f}" y="{frame.top:.1f}" width="{frame.width:.1f}" '
        f'height="{frame.height:.1f}" fill="none" stroke="black" stroke-width="0.8"/>'
    ]
    for axis, (low, high) in (("x", frame.xlim), ("y", frame.ylim)):
        for tick in ticks(low, high, integer):
            label = f"{tick:g}"
            if axis == "x":
                px = frame.x(tick)
                out.append(f'<path d="M{px:.1f} {bottom:.1f}v4" stroke="black"/>')
                out.append(
                    f'<text x="{px:.1f}" y="{bottom + 15:.1f}" text-anchor="middle" '
                    f"{FONT}>{label}</text>"
                )
            else:
                py = frame.y(tick)
                out.append(f'<path d="M{frame.left:.1f} {py:.1f}h-4" stroke="black"/>')
                out.append(
                    f'<text x="{frame.left - 6:.1f}" y="{py + 4:.1f}" text-anchor="end" '
                    f"{FONT}>{label}</text>"
                )
    if xlabel:
        out.append(
            f'<text x="{frame.left + frame.width / 2:.1f}" y="{bottom + 30:.1f}" '
            f'text-anchor="middle" {FONT}>{html.escape(xlabel)}</text>'
        )
    if ylabel:  # beside the widest tick label
        cx, cy = frame.left - 12 - _label_room(frame.ylim, integer), frame.top + frame.height / 2
        out.append(
            f'<text x="{cx:.1f}" y="{cy:.1f}" text-anchor="middle" '
            f'transform="rotate(-90 {cx:.1f} {cy:.1f})" {FONT}>{html.escape(ylabel)}</text>'
        )
    return "".join(out)


@dataclass(frozen=True)
class Series:
    """One curve of :func:`chart_svg`: a line through ``(x, y)``, or bars.

    Attributes:
        label: Its name in the legend.
        x: Data x values, increasing.
        y: Data y values.
        colour: A matplotlib colour (for bars, one per bar may be given).
        dash: An SVG ``stroke-dasharray`` (None: solid).
        width: Line width, pixels.
        filled: For a line with points: True (filled point) or False (hollow) per point.
        bars: Draw bars from 0 instead of a line.
    """

    label: str
    x: Any
    y: Any
    colour: Any
    dash: str | None = None
    width: float = 1.3
    filled: Any = None
    bars: bool = False


def thin(x: np.ndarray, y: np.ndarray, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """At most four points per pixel column: first, lowest, highest and last (M4).

    The line drawn through them covers the same pixels as the line through every point, so
    a long run draws as fast as a short one.
    """
    if len(x) <= 4 * columns:
        return x, y
    low, high = x[0], x[-1]
    column = np.minimum(((x - low) / (high - low) * columns).astype(int), columns - 1)
    order = np.lexsort((y, column))  # by column, then by y
    starts = np.flatnonzero(np.r_[True, np.diff(column) > 0])
    ends = np.r_[starts[1:] - 1, len(x) - 1]
    keep = np.unique(np.concatenate([starts, ends, order[starts], order[ends]]))
    return x[keep], y[keep]


def _points(xs: np.ndarray, ys: np.ndarray) -> str:
    return " ".join(f"{a:.1f},{b:.1f}" for a, b in zip(xs.tolist(), ys.tolist(), strict=True))


def _series_svg(s: Series, frame: Frame) -> list[str]:
    x, y = np.asarray(s.x, dtype=float), np.asarray(s.y, dtype=float)
    name = html.escape(s.label, quote=True)
    if s.bars:
        colours = [s.colour] * len(x) if isinstance(s.colour, str) else list(s.colour)
        half = 0.4 * frame.width / max(frame.xlim[1] - frame.xlim[0], 1)
        zero = frame.y(0.0)
        return [
            f'<rect class="bar" data-series="{name}" x="{px - half:.1f}" '
            f'y="{min(py, zero):.1f}" width="{2 * half:.1f}" height="{abs(zero - py):.1f}" '
            f'fill="{colour(c)}"/>'
            for px, py, c in zip(frame.x(x), frame.y(y), colours, strict=True)
        ]
    stroke = colour(s.colour)
    dash = f' stroke-dasharray="{s.dash}"' if s.dash else ""
    tx, ty = thin(x, y, int(frame.width)) if s.filled is None else (x, y)
    points = _points(frame.x(tx), frame.y(ty))
    out = [
        f'<polyline class="series" data-series="{name}" points="{points}" fill="none" '
        f'stroke="{stroke}" stroke-width="{s.width}"{dash}/>'
    ]
    if s.filled is not None:
        out.extend(
            f'<circle class="point" cx="{px:.1f}" cy="{py:.1f}" r="{2.2 if f else 2.8}" '
            f'fill="{stroke if f else "white"}" stroke="{stroke}"/>'
            for px, py, f in zip(frame.x(x), frame.y(y), np.asarray(s.filled, bool), strict=True)
        )
    return out


def _legend_svg(series: list[Series], left: float, right: float) -> tuple[list[str], float]:
    """A line sample and the label of each series, in rows under the title; and its height."""
    out, x, y = [], left, 30.0
    for s in series:
        width = 34 + 6.2 * len(s.label)  # about 6 px a character at 11 px
        if x + width > right and x > left:
            x, y = left, y + 16
        stroke = colour(s.colour if isinstance(s.colour, str) else "grey")
        dash = f' stroke-dasharray="{s.dash}"' if s.dash else ""
        out.append(
            f'<path d="M{x:.1f} {y:.1f}h16" stroke="{stroke}" stroke-width="2"{dash}/>'
            f'<text x="{x + 20:.1f}" y="{y + 4:.1f}" {FONT}>{html.escape(s.label)}</text>'
        )
        x += width
    return out, y - 30 + 16


def chart_svg(
    series: list[Series],
    *,
    title: str,
    xlabel: str = "",
    ylabel: str = "",
    xlim: tuple[float, float] | None = None,
    ylim: tuple[float, float] | None = None,
    hline: float | None = None,
    size: tuple[float, float] = (540, 300),
    legend: bool = True,
    integer_x: bool = True,
) -> str:
    """A chart of ``series`` as SVG: title, legend, axes with ticks, the curves.

    Limits default to the data's range (y from 0 at most); ``hline`` draws a dotted line.
    """
    xs = [np.asarray(s.x, dtype=float) for s in series]
    ys = [np.asarray(s.y, dtype=float) for s in series]
    if xlim is None:
        low = min((a.min() for a in xs if len(a)), default=0.0)
        high = max((a.max() for a in xs if len(a)), default=1.0)
        xlim = (low, high) if high > low else (low - 0.5, low + 0.5)
    if ylim is None:
        low = min([0.0, *(a.min() for a in ys if len(a))])
        high = max([0.0, *(a.max() for a in ys if len(a))])
        high = high if high > low else low + 1.0
        margin = 0.05 * (high - low)  # as matplotlib's autoscale; bars start at 0
        ylim = (low - margin if low < 0 else low, high + margin)
    width, height = size
    left, right = 30 + _label_room(ylim, integer_x), width - 12  # 54 for labels of 4 characters
    body = [
        f'<text x="{width / 2:.1f}" y="15" text-anchor="middle" font-family="sans-serif" '
        f'font-size="12.5">{html.escape(title)}</text>'
    ]
    top = 24.0
    if legend:
        marks, rows = _legend_svg(series, left, right)
        body += marks
        top += rows
    frame = Frame(left, top, right - left, height - top - 38, xlim, ylim)
    body.append(axes_svg(frame, xlabel, ylabel, integer_x))
    if hline is not None:
        py = frame.y(hline)
        body.append(
            f'<path d="M{frame.left:.1f} {py:.1f}h{frame.width:.1f}" stroke="grey" '
            'stroke-width="0.8" stroke-dasharray="1 3"/>'
        )
    for s in series:
        body += _series_svg(s, frame)
    return svg(width, height, body, title)
