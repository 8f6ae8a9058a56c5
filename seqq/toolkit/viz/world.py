"""The world on a canvas: a continuous space or a Mesa grid, drawn as a :class:`Portrayal` says.

The server sends each frame as compact data (:func:`world_frame`): every agent's position as
two 16-bit integers in base64, grouped by look, and the layers under the agents (sensing
circles, rings, cells, the targets of K, trails) the same way. The browser draws it on a
canvas (``world.vue``) that takes the width of the page and the height of the window. A frame
of 2,400 robots is about 13 kB and takes a few milliseconds to build, where the SVG it
replaces was 837 kB and took 18 ms (docs/app.md). The legend stays SVG: it does not change.
"""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import base64
import functools
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import solara
from mesa.visualization.components import AgentPortrayalStyle

from seqq.toolkit.viz.live import use_live
from seqq.toolkit.viz.session import reading, untraced
from seqq.toolkit.viz.svg import FONT, PX_PER_POINT, colour, marker_path, svg, ticks
from seqq.toolkit.viz.trails import BREAK, Trails, located

__all__ = [
    "LEGEND_PX",
    "RING_PX",
    "SENSING_COLOUR",
    "SURROUND_COLOUR",
    "TARGET_COLOUR",
    "TARGET_PX",
    "Layer",
    "Mark",
    "Portrayal",
    "agent_mark",
    "box",
    "cells",
    "circles",
    "decode",
    "default_title",
    "draw_world",
    "known_targets",
    "legend_svg",
    "make_world_component",
    "ring_mark",
    "rings",
    "sensing_mark",
    "swatch",
    "world_frame",
    "world_limits",
]

#: Pixels per unit at which markers have their full size: the paper's 10 x 10 arena in 290 px.
FULL_SCALE = 29.0
#: Width of the legend beside the world, pixels.
LEGEND_PX = 130
SURROUND_COLOUR = "#2ca02c"
SENSING_COLOUR = "#1f77b4"
TARGET_COLOUR = "#9467bd"
#: Rings and target squares, as wide as a matplotlib scatter of 320 and 140 points².
RING_PX = math.sqrt(320) * PX_PER_POINT / 2
TARGET_PX = math.sqrt(140) * PX_PER_POINT
#: Trail lengths the slider offers (steps).
TRAIL_STEPS = (2, 200)
_MESA_STYLE = AgentPortrayalStyle()

#: A legend row's mark: drawn centred on pixel ``(x, y)``.
Mark = Callable[[float, float], str]


def _style(style: AgentPortrayalStyle, name: str) -> Any:
    """A field of ``style``; where it is None, Mesa's default."""
    value = getattr(style, name)
    return getattr(_MESA_STYLE, name) if value is None else value


# -- the legend (SVG, drawn once per set of switches) ----------------------------------------
def mark_svg(style: AgentPortrayalStyle, x: float, y: float, name: str = "legend") -> str:
    """A marker drawn as ``style`` says (marker, size, colour, edge, width, alpha) at pixels."""
    d, filled = marker_path(_style(style, "marker"), _style(style, "size"))
    fill = colour(_style(style, "color"))
    edge = fill if style.edgecolors is None else colour(style.edgecolors)
    paint = f'fill="{fill}" stroke="{edge}"' if filled else f'fill="none" stroke="{fill}"'
    width = _style(style, "linewidths") * PX_PER_POINT
    return (
        f'<path class="{name}" d="{d}" transform="translate({x:.1f} {y:.1f})" {paint} '
        f'stroke-width="{width:.2f}" opacity="{_style(style, "alpha"):g}"/>'
    )


def agent_mark(style: AgentPortrayalStyle) -> Mark:
    """The legend mark of an agent drawn as ``style`` says."""
    return functools.partial(mark_svg, style)


def ring_mark(x: float, y: float) -> str:
    """The legend mark of the rings."""
    return (
        f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{RING_PX:.1f}" fill="none" '
        f'stroke="{SURROUND_COLOUR}" stroke-width="2.75"/>'
    )


def sensing_mark(x: float, y: float) -> str:
    """The legend mark of the sensing circles."""
    return (
        f'<circle cx="{x:.1f}" cy="{y:.1f}" r="9" fill="none" stroke="{SENSING_COLOUR}" '
        'stroke-opacity="0.5"/>'
    )


def _target_mark(x: float, y: float) -> str:
    side = TARGET_PX
    return (
        f'<rect x="{x - side / 2:.1f}" y="{y - side / 2:.1f}" width="{side:.1f}" '
        f'height="{side:.1f}" fill="none" stroke="{TARGET_COLOUR}" stroke-width="1.5" '
        'stroke-dasharray="4 2"/>'
    )


def _trail_mark(x: float, y: float) -> str:
    return f'<path d="M{x - 9:.1f} {y + 4:.1f}q9 -12 18 -4" fill="none" stroke="grey"/>'


def swatch(fill: str, stroke: str = "none", width: float = 1.0) -> Mark:
    """A legend mark: a square of ``fill`` with an edge of ``stroke``."""
    return lambda x, y: (
        f'<rect x="{x - 6:.1f}" y="{y - 6:.1f}" width="12" height="12" fill="{colour(fill)}" '
        f'stroke="{stroke}" stroke-width="{width:g}"/>'
    )


# -- the layers under the agents ---------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Layer:
    """Marks of one kind under the agents, one per point.

    Attributes:
        kind: ``"circle"`` (``size`` is the radius) or ``"square"`` (``size`` is the side).
        points: ``(n, 2)`` data coordinates.
        size: In data units, or in pixels when ``unit`` is ``"px"``.
        name: What the browser counts them as (``data-drawn``) and the tests look for.
        fill: A matplotlib colour, or None for none.
        stroke: A matplotlib colour, or None for none.
        width: Line width, pixels.
        opacity: Of the whole layer.
        alpha: Per point, from 0 to 1 (None: all opaque), times ``opacity``.
        dash: A canvas line dash (pixels on, off).
        unit: ``"data"`` or ``"px"``.
    """

    kind: str
    points: Any
    size: float
    name: str
    fill: str | None = None
    stroke: str | None = None
    width: float = 1.0
    opacity: float = 1.0
    alpha: Any = None
    dash: tuple[float, ...] = ()
    unit: str = "data"


def circles(points: Iterable[Any], radius: float, name: str = "sensing") -> Layer:
    """A circle of ``radius`` (data units) round every point, cut at the walls (sensing)."""
    return Layer("circle", _array(points), radius, name, stroke=SENSING_COLOUR, width=0.75,
                 opacity=0.35)  # fmt: skip


def rings(points: Iterable[Any], name: str = "surrounded") -> Layer:
    """A green ring round every point (the pursuit's surrounded preys)."""
    return Layer("circle", _array(points), RING_PX, name, stroke=SURROUND_COLOUR, width=2.75,
                 unit="px")  # fmt: skip


def cells(values: np.ndarray, fill: str, top: float, name: str = "cell") -> Layer:
    """A square per grid cell ``(x, y)`` whose value is above 0, shaded by ``value / top``."""
    x, y = np.nonzero(values > 0)
    alpha = np.minimum(1.0, values[x, y] / top)
    return Layer("square", np.c_[x, y], 1.0, name, fill=colour(fill), alpha=alpha)


def box(low: tuple[float, float], high: tuple[float, float], stroke: str, width: float = 1.0,
        name: str = "box") -> Layer:  # fmt: skip
    """The outline of the square from data point ``low`` to ``high`` (a nest)."""
    side = max(high[0] - low[0], high[1] - low[1])
    centre = [((low[0] + high[0]) / 2, (low[1] + high[1]) / 2)]
    return Layer("square", np.asarray(centre), side, name, stroke=colour(stroke), width=width)


def _targets(points: np.ndarray) -> Layer:
    return Layer("square", points, TARGET_PX, "target", stroke=TARGET_COLOUR, width=1.5,
                 dash=(4, 2), unit="px")  # fmt: skip


def _array(points: Iterable[Any]) -> np.ndarray:
    out = np.asarray(list(points) if not isinstance(points, np.ndarray) else points, float)
    return out.reshape(-1, 2)


def known_targets(model: Any) -> np.ndarray:
    """The last known position of every target in K, ``(n, 2)``."""
    return _array((t["x"], t["y"]) for t in model.knowledge.targets.records())


# -- the model's world ---------------------------------------------------------------------
def world_limits(model: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """The x and y range of the model's world: Mesa's grid (cells centred on integers) or space."""
    grid = getattr(model, "grid", None)
    if grid is not None:
        width, height = grid.dimensions
        return (-0.5, width - 0.5), (-0.5, height - 0.5)
    (x0, x1), (y0, y1) = np.asarray(model.space.dimensions, dtype=float).tolist()
    return (x0, x1), (y0, y1)


def default_title(model: Any) -> str:
    """The algorithm, trial, step of the trial and epsilon."""
    return (
        f"{model.params['algorithm']} · trial {model.trial}/{model.n_trials} · step "
        f"{model.trial_step} · ε {model.epsilon:.3f}"
    )


def _no_layers(model: Any, options: Mapping[str, bool]) -> list[Layer]:
    return []


class Portrayal:
    """How a model's world is drawn.

    Args:
        agent: ``agent(agent, options) -> AgentPortrayalStyle``, as Mesa's
            ``agent_portrayal`` but also given the display switches (``name -> on``). A style
            with ``x`` and ``y`` places the agent itself; otherwise it is drawn at its cell or
            position. Its marks are counted under the name of the agent's type in lower case
            (the type ``model.agents_by_type`` files it under). Return the same style object
            for agents that look the same (cache it): agents are drawn by look.
        legend: ``legend(options) -> [(label, mark)]``, the rows of the legend (the targets
            of K and the trails are added when they are shown).
        layers: ``layers(model, options) -> [Layer]``, drawn under the agents (cells, rings,
            sensing circles); :func:`circles`, :func:`rings`, :func:`cells` and :func:`box`
            make them.
        title: ``title(model) -> str``, shown above the world (default :func:`default_title`).
        switches: ``name -> (label, default)``: the checkboxes above the world. A switch
            named ``targets`` shows the targets of K (without one they are always shown).
        targets: ``targets(model) -> (n, 2) array``, where K's targets were last seen
            (default :func:`known_targets`).
        looks: ``looks(model, options) -> [(style, rows)]``: the styles ``agent`` gives, for
            all agents at once (``rows`` index :func:`located`'s agents). For a large team,
            where calling ``agent`` for each takes milliseconds; it must give the same
            styles (the tests check it). None: ``agent`` for each.
        trail_colours: The colour of each agent type's trail (by its lower-case name; grey
            where missing).
        name: The world's name; the canvas is labelled "NAME at step N".
        integer_ticks: Whole-number ticks (a grid).

    Attributes:
        switches: ``name -> (label, reactive)``; the reactives are per browser session.
        trails: Draw the trails (a reactive, off at first).
        trail_steps: The trails' length in steps (a reactive).
    """

    def __init__(
        self,
        agent: Callable[[Any, Mapping[str, bool]], AgentPortrayalStyle],
        *,
        legend: Callable[[Mapping[str, bool]], list[tuple[str, Mark]]],
        layers: Callable[[Any, Mapping[str, bool]], list[Layer]] = _no_layers,
        title: Callable[[Any], str] = default_title,
        switches: Mapping[str, tuple[str, bool]] | None = None,
        targets: Callable[[Any], np.ndarray] = known_targets,
        looks: Callable[[Any, Mapping[str, bool]], Iterable[tuple[AgentPortrayalStyle, Any]]]
        | None = None,
        trail_colours: Mapping[str, str] | None = None,
        name: str = "world",
        integer_ticks: bool = False,
    ) -> None:
        self.agent = agent
        self.legend = legend
        self.layers = layers
        self.title = title
        self.targets = targets
        self.looks = looks
        self.trail_colours = dict(trail_colours or {})
        self.name = name
        self.integer_ticks = integer_ticks
        self.switches = {
            key: (label, solara.reactive(default))
            for key, (label, default) in (switches or {}).items()
        }
        self.trails = solara.reactive(False)
        self.trail_steps = solara.reactive(20)

    def options(self) -> dict[str, bool]:
        """The display switches as they are set now (read in a component: it follows them)."""
        return {key: reactive.value for key, (_, reactive) in self.switches.items()}


@functools.lru_cache(maxsize=32)
def legend_svg(portrayal: Portrayal, options: tuple, trails: bool = False) -> str:
    """The legend, one row per mark, drawn as the world draws it (SVG: it seldom changes)."""
    rows = list(portrayal.legend(dict(options)))
    if dict(options).get("targets", True):
        rows.append(("target in K", _target_mark))
    if trails:
        rows.append(("trail", _trail_mark))
    body = [
        draw(12, 12 + 24 * i) + f'<text x="28" y="{16 + 24 * i}" {FONT}>{label}</text>'
        for i, (label, draw) in enumerate(rows)
    ]
    return svg(LEGEND_PX, 24 * len(rows) + 4, body, "legend")


def _encode(points: np.ndarray, xlim: tuple[float, float], ylim: tuple[float, float]) -> str:
    """Points as little-endian uint16 pairs over the limits (65535 stays for a break), base64."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    scale = np.array([xlim[1] - xlim[0], ylim[1] - ylim[0]])
    q = np.rint((points - [xlim[0], ylim[0]]) / scale * 65535)
    q = np.where(np.isnan(q), BREAK, np.clip(q, 0, 65534))
    return base64.b64encode(q.astype("<u2").tobytes()).decode()


def decode(frame: Mapping[str, Any], encoded: str) -> np.ndarray:
    """The points of a frame's ``xy`` in data coordinates, ``(n, 2)`` (NaN: a break).

    The inverse of the encoding, to within a 65535th of the world's width and height.
    """
    q = np.frombuffer(base64.b64decode(encoded), dtype="<u2").reshape(-1, 2).astype(float)
    (x0, x1), (y0, y1) = frame["xlim"], frame["ylim"]
    out = q / 65535 * [x1 - x0, y1 - y0] + [x0, y0]
    out[q[:, 0] == BREAK] = np.nan
    return out


def _layer(layer: Layer, xlim: tuple, ylim: tuple) -> dict[str, Any]:
    alpha = None
    if layer.alpha is not None:
        alpha = np.rint(np.asarray(layer.alpha, float) * 255).astype(np.uint8)
        alpha = base64.b64encode(alpha.tobytes()).decode()
    return {
        "kind": layer.kind,
        "name": layer.name,
        "xy": _encode(layer.points, xlim, ylim),
        "size": layer.size,
        "unit": layer.unit,
        "fill": None if layer.fill is None else colour(layer.fill),
        "stroke": None if layer.stroke is None else colour(layer.stroke),
        "width": layer.width,
        "opacity": layer.opacity,
        "alpha": alpha,
        "dash": list(layer.dash),
    }


def _by_look(
    model: Any, portrayal: Portrayal, options: Mapping[str, bool]
) -> list[tuple[AgentPortrayalStyle, np.ndarray]]:
    """The agents' rows (into :func:`located`) by look: the same style object is one look."""
    agents, _, _ = located(model)
    if portrayal.looks is not None:
        return [
            (style, np.asarray(rows, dtype=int)) for style, rows in portrayal.looks(model, options)
        ]
    styles = [portrayal.agent(agent, options) for agent in agents]
    keys = np.fromiter(map(id, styles), dtype=np.int64, count=len(styles))
    firsts = np.sort(np.unique(keys, return_index=True)[1])  # in agent order
    return [(styles[i], np.flatnonzero(keys == keys[i])) for i in firsts]


def _looks(model: Any, portrayal: Portrayal, options: Mapping[str, bool]) -> list[dict]:
    """The agents grouped by look and type, in ``zorder``; each group's points."""
    _, points, names = located(model)
    kinds = np.array(names)
    looks = []
    for style, rows in _by_look(model, portrayal, options):
        for name in dict.fromkeys(kinds[rows].tolist()):
            chosen = rows[kinds[rows] == name]
            xy = points[chosen]
            if style.x is not None:  # the style places the agent itself
                xy = np.tile([style.x, style.y], (len(chosen), 1)).astype(float)
            d, filled = marker_path(_style(style, "marker"), _style(style, "size"))
            fill = colour(_style(style, "color"))
            looks.append(
                {
                    "name": name,
                    "path": d,
                    "filled": filled,
                    "fill": fill,
                    "stroke": fill if style.edgecolors is None else colour(style.edgecolors),
                    "width": _style(style, "linewidths") * PX_PER_POINT,
                    "alpha": _style(style, "alpha"),
                    "zorder": _style(style, "zorder"),
                    "points": xy,
                }
            )
    looks.sort(key=lambda look: look["zorder"])
    return looks


def _ticks(low: float, high: float, integer: bool) -> list[float]:
    return [float(f"{t:g}") for t in ticks(low, high, integer)]


def world_frame(
    model: Any,
    portrayal: Portrayal,
    options: Mapping[str, bool] | None = None,
    *,
    trails: Trails | None = None,
    max_px: float | None = None,
) -> dict[str, Any]:
    """One frame of the world for the canvas: the layers, the targets of K, the agents, ticks.

    Args:
        model: The model.
        portrayal: How to draw it.
        options: The display switches (default: as the page sets them).
        trails: The recorded positions to draw as trails (None: none).
        max_px: The most pixels the world may be high (None: the window's height).

    Returns:
        A JSON-ready dict; the points of each layer and look are in ``xy`` (base64).
    """
    options = portrayal.options() if options is None else dict(options)
    xlim, ylim = world_limits(model)
    layers = list(portrayal.layers(model, options))
    if trails is not None:
        for name, path in trails.paths().items():
            paint = portrayal.trail_colours.get(name, "grey")
            layers.insert(0, Layer("trail", path, 0, f"trail-{name}", stroke=paint, opacity=0.6))
    if options.get("targets", True):
        layers.append(_targets(portrayal.targets(model)))
    encoded = [_layer(layer, xlim, ylim) for layer in layers]
    for layer, out in zip(layers, encoded, strict=True):
        if layer.kind == "trail":
            out["length"] = len(layer.points) // max(1, trails.n_agents(layer.name[6:]))
    looks = _looks(model, portrayal, options)
    for look in looks:
        look["xy"] = _encode(look.pop("points"), xlim, ylim)
    return {
        "label": f"{portrayal.name} at step {model.steps}",
        "step": model.steps,
        "xlim": list(xlim),
        "ylim": list(ylim),
        "xticks": _ticks(*xlim, portrayal.integer_ticks),
        "yticks": _ticks(*ylim, portrayal.integer_ticks),
        "layers": encoded,
        "agents": looks,
        "full_scale": FULL_SCALE,
        "max_px": max_px,
    }


@solara.component_vue("world.vue")
def WorldCanvas(frame: dict, legend: str) -> None:
    """The canvas that draws a :func:`world_frame` (its title above), with the legend beside it."""


def draw_world(
    model: Any,
    portrayal: Portrayal,
    max_px: float | None = None,
    trails: bool = False,
    live: bool = False,
    legend: bool = True,
) -> None:
    """The world as the switches say, with its title (made untraced, under the lock).

    ``trails``: draw the positions the model recorded (``model.trails``), if the switch is on.
    ``live``: redraw it after every step of the model (:func:`~seqq.toolkit.viz.live.use_live`)
    without re-rendering the component; otherwise it is drawn when the component renders.
    ``legend``: the legend beside it (False: a world drawn next to another one's legend).
    """
    options = portrayal.options()
    on = trails and portrayal.trails.value and getattr(model, "trails", None) is not None

    def make() -> dict[str, Any]:
        with reading(model):
            path = model.trails if on else None
            frame = world_frame(model, portrayal, options, trails=path, max_px=max_px)
            frame["title"] = portrayal.title(model)
            return frame

    key = legend_svg(portrayal, tuple(sorted(options.items())), on) if legend else ""
    canvas = WorldCanvas(frame=untraced(make), legend=key)
    if live:
        use_live(model, canvas, lambda: {"frame": make()})


@solara.component
def _Switches(portrayal: Portrayal, trails: bool) -> None:
    with solara.Row(gap="12px", style={"align-items": "center", "flex-wrap": "wrap"}):
        for label, value in portrayal.switches.values():
            solara.Checkbox(label=label, value=value, style="margin-top: 0px")
        if trails:
            solara.Checkbox(label="trails", value=portrayal.trails, style="margin-top: 0px")
            if portrayal.trails.value:
                low, high = TRAIL_STEPS
                with solara.Div(style={"min-width": "220px"}):
                    solara.SliderInt(
                        f"last {portrayal.trail_steps.value} steps",
                        value=portrayal.trail_steps,
                        min=low,
                        max=high,
                    )


def make_world_component(portrayal: Portrayal, max_px: float | None = None) -> Callable:
    """A component that draws the world after every step, with the portrayal's switches.

    The world follows the model's steps by itself (:func:`~seqq.toolkit.viz.live.use_live`):
    the component renders only when a switch changes or the model is replaced.

    The trails switch and their length are offered when the model records positions (an
    :class:`~seqq.toolkit.viz.AppModel` does, while the trails are on).
    """

    @solara.component
    def World(model: Any) -> None:
        trails = getattr(model, "trails", None)
        if trails is not None:
            trails.keep(portrayal.trail_steps.value if portrayal.trails.value else 0)
        with solara.Column(gap="0px", style={"width": "100%"}):
            _Switches(portrayal, trails is not None)
            draw_world(model, portrayal, max_px, trails=True, live=True)

    return World
