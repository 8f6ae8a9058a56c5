"""The world as SVG: a continuous space or a Mesa grid, drawn as a :class:`Portrayal` says."""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np
import solara
from mesa.visualization.components import AgentPortrayalStyle
from mesa.visualization.utils import update_counter

from seqq.toolkit.viz.session import reading, show
from seqq.toolkit.viz.svg import (
    FONT,
    PX_PER_POINT,
    Frame,
    axes_svg,
    colour,
    marker_path,
    svg,
)

__all__ = [
    "LEGEND_PX",
    "RING_PX",
    "SENSING_COLOUR",
    "SURROUND_COLOUR",
    "TARGET_COLOUR",
    "TARGET_PX",
    "WORLD_PX",
    "Mark",
    "Portrayal",
    "agent_mark",
    "box_svg",
    "cells_svg",
    "circles_svg",
    "default_title",
    "draw_world",
    "make_world_component",
    "mark_svg",
    "position",
    "ring_mark",
    "ring_svg",
    "sensing_mark",
    "swatch",
    "target_svg",
    "world_limits",
    "world_svg",
]

#: Side of the world's square plot area, pixels (the page's grid cell is about 390 px high).
WORLD_PX = 290
#: Width of the legend right of the world, pixels.
LEGEND_PX = 130
SURROUND_COLOUR = "#2ca02c"
SENSING_COLOUR = "#1f77b4"
TARGET_COLOUR = "#9467bd"
#: Rings and target squares, as wide as a matplotlib scatter of 320 and 140 points².
RING_PX = math.sqrt(320) * PX_PER_POINT / 2
TARGET_PX = math.sqrt(140) * PX_PER_POINT
_MESA_STYLE = AgentPortrayalStyle()

#: A legend row's mark: drawn centred on pixel ``(x, y)``.
Mark = Callable[[float, float], str]


def _style(style: AgentPortrayalStyle, name: str) -> Any:
    """A field of ``style``; where it is None, Mesa's default."""
    value = getattr(style, name)
    return getattr(_MESA_STYLE, name) if value is None else value


def mark_svg(style: AgentPortrayalStyle, x: float, y: float, name: str = "agent") -> str:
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
    return functools.partial(mark_svg, style, name="legend")


def ring_svg(x: float, y: float, name: str = "surrounded") -> str:
    """A green ring round pixel ``(x, y)`` (the pursuit's surrounded prey)."""
    return (
        f'<circle class="{name}" cx="{x:.1f}" cy="{y:.1f}" r="{RING_PX:.1f}" fill="none" '
        f'stroke="{SURROUND_COLOUR}" stroke-width="2.75"/>'
    )


def target_svg(x: float, y: float, name: str = "target") -> str:
    """A dashed square on pixel ``(x, y)``: a target of K."""
    return (
        f'<rect class="{name}" x="{x - TARGET_PX / 2:.1f}" y="{y - TARGET_PX / 2:.1f}" '
        f'width="{TARGET_PX:.1f}" height="{TARGET_PX:.1f}" fill="none" '
        f'stroke="{TARGET_COLOUR}" stroke-width="1.5" stroke-dasharray="4 2"/>'
    )


def ring_mark(x: float, y: float) -> str:
    """The legend mark of the rings."""
    return ring_svg(x, y, "legend")


def sensing_mark(x: float, y: float) -> str:
    """The legend mark of the sensing circles."""
    return (
        f'<circle cx="{x:.1f}" cy="{y:.1f}" r="9" fill="none" stroke="{SENSING_COLOUR}" '
        'stroke-opacity="0.5"/>'
    )


def swatch(fill: str, stroke: str = "none", width: float = 1.0) -> Mark:
    """A legend mark: a square of ``fill`` with an edge of ``stroke``."""
    return lambda x, y: (
        f'<rect x="{x - 6:.1f}" y="{y - 6:.1f}" width="12" height="12" fill="{colour(fill)}" '
        f'stroke="{stroke}" stroke-width="{width:g}"/>'
    )


def circles_svg(frame: Frame, points: Iterable[Any], radius: float, name: str = "sensing") -> str:
    """A circle of ``radius`` (data units) round every point, clipped to the frame (the walls)."""
    left, top, width, height = frame.left, frame.top, frame.width, frame.height
    clip = f"walls-{width:g}x{height:g}"
    r = radius * frame.scale
    return (
        f'<clipPath id="{clip}"><rect x="{left}" y="{top}" width="{width:.1f}" '
        f'height="{height:.1f}"/></clipPath><g clip-path="url(#{clip})" fill="none" '
        f'stroke="{SENSING_COLOUR}" stroke-width="0.75" stroke-opacity="0.35">'
        + "".join(
            f'<circle class="{name}" cx="{frame.x(x):.1f}" cy="{frame.y(y):.1f}" r="{r:.1f}"/>'
            for x, y in points
        )
        + "</g>"
    )


def cells_svg(frame: Frame, values: np.ndarray, fill: str, top: float, name: str = "cell") -> str:
    """A square per grid cell ``(x, y)`` whose value is above 0, shaded by ``value / top``."""
    side, paint = frame.scale, colour(fill)
    return "".join(
        f'<rect class="{name}" x="{frame.x(x - 0.5):.1f}" y="{frame.y(y + 0.5):.1f}" '
        f'width="{side:.1f}" height="{side:.1f}" fill="{paint}" '
        f'fill-opacity="{min(1.0, values[x, y] / top):.3f}"/>'
        for x, y in zip(*np.nonzero(values > 0), strict=True)
    )


def box_svg(
    frame: Frame,
    low: tuple[float, float],
    high: tuple[float, float],
    stroke: str,
    width: float = 1.0,
    name: str = "box",
) -> str:
    """The outline of the rectangle from data point ``low`` to ``high``."""
    return (
        f'<rect class="{name}" x="{frame.x(low[0]):.1f}" y="{frame.y(high[1]):.1f}" '
        f'width="{(high[0] - low[0]) * frame.scale:.1f}" '
        f'height="{(high[1] - low[1]) * frame.scale:.1f}" fill="none" '
        f'stroke="{colour(stroke)}" stroke-width="{width:g}"/>'
    )


def world_limits(model: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """The x and y range of the model's world: Mesa's grid (cells centred on integers) or space."""
    grid = getattr(model, "grid", None)
    if grid is not None:
        width, height = grid.dimensions
        return (-0.5, width - 0.5), (-0.5, height - 0.5)
    (x0, x1), (y0, y1) = np.asarray(model.space.dimensions, dtype=float).tolist()
    return (x0, x1), (y0, y1)


def position(agent: Any) -> tuple[float, float]:
    """Where an agent is: its cell's coordinate on a grid, else its position."""
    cell = getattr(agent, "cell", None)
    x, y = cell.coordinate if cell is not None else agent.position
    return float(x), float(y)


def default_title(model: Any) -> str:
    """The algorithm, trial, step of the trial and epsilon."""
    return (
        f"{model.params['algorithm']} · trial {model.trial}/{model.n_trials} · step "
        f"{model.trial_step} · ε {model.epsilon:.3f}"
    )


def _no_layers(model: Any, frame: Frame, options: Mapping[str, bool]) -> list[str]:
    return []


class Portrayal:
    """How a model's world is drawn.

    Args:
        agent: ``agent(agent, options) -> AgentPortrayalStyle``, as Mesa's
            ``agent_portrayal`` but also given the display switches (``name -> on``). A style
            with ``x`` and ``y`` places the agent itself; otherwise it is drawn at its cell or
            position. Its marks have the class of the agent's type in lower case (the type
            ``model.agents_by_type`` files it under).
        legend: ``legend(options) -> [(label, mark)]``, the rows of the legend (the targets
            of K are added when they are shown).
        layers: ``layers(model, frame, options) -> [svg]``, drawn under the agents (cells,
            rings, sensing circles); the helpers of this module draw them.
        title: ``title(model) -> str``, shown above the world (default :func:`default_title`).
        switches: ``name -> (label, default)``: the checkboxes above the world. A switch
            named ``targets`` shows the targets of K (without one they are always shown).
        name: The world's name; its SVG is labelled "NAME at step N".
        integer_ticks: Whole-number ticks (a grid).

    Attributes:
        switches: ``name -> (label, reactive)``; the reactives are per browser session.
    """

    def __init__(
        self,
        agent: Callable[[Any, Mapping[str, bool]], AgentPortrayalStyle],
        *,
        legend: Callable[[Mapping[str, bool]], list[tuple[str, Mark]]],
        layers: Callable[[Any, Frame, Mapping[str, bool]], list[str]] = _no_layers,
        title: Callable[[Any], str] = default_title,
        switches: Mapping[str, tuple[str, bool]] | None = None,
        name: str = "world",
        integer_ticks: bool = False,
    ) -> None:
        self.agent = agent
        self.legend = legend
        self.layers = layers
        self.title = title
        self.name = name
        self.integer_ticks = integer_ticks
        self.switches = {
            key: (label, solara.reactive(default))
            for key, (label, default) in (switches or {}).items()
        }

    def options(self) -> dict[str, bool]:
        """The display switches as they are set now (read in a component: it follows them)."""
        return {key: reactive.value for key, (_, reactive) in self.switches.items()}


@functools.lru_cache(maxsize=32)
def _legend(portrayal: Portrayal, left: float, top: float, options: tuple) -> str:
    """The legend right of the world, one row per mark, drawn as the world draws it."""
    rows = list(portrayal.legend(dict(options)))
    if dict(options).get("targets", True):
        rows.append(("target in K", lambda x, y: target_svg(x, y, "legend")))
    x = left + 10
    return "".join(
        draw(x, top + 10 + 24 * i) + f'<text x="{x + 16:.1f}" y="{top + 14 + 24 * i:.1f}" '
        f"{FONT}>{label}</text>"
        for i, (label, draw) in enumerate(rows)
    )


def world_svg(
    model: Any,
    portrayal: Portrayal,
    options: Mapping[str, bool] | None = None,
    *,
    size: float = WORLD_PX,
) -> str:
    """The world as SVG, with ticks (the walls are the frame) and a legend on its right.

    Under the agents: the portrayal's layers, then the targets of K as dashed squares. Every
    agent is drawn as the portrayal says, in its ``zorder``.

    Args:
        model: The model.
        portrayal: How to draw it.
        options: The display switches (default: as the page sets them).
        size: The longer side of the world, pixels.
    """
    options = portrayal.options() if options is None else dict(options)
    xlim, ylim = world_limits(model)
    scale = size / max(xlim[1] - xlim[0], ylim[1] - ylim[0])
    width, height = (xlim[1] - xlim[0]) * scale, (ylim[1] - ylim[0]) * scale
    frame = Frame(36, 10, width, height, xlim, ylim)
    body = list(portrayal.layers(model, frame, options))
    if options.get("targets", True):
        records = model.knowledge.targets.records()
        body.extend(target_svg(frame.x(t["x"]), frame.y(t["y"])) for t in records)
    styled = [
        (kind.__name__.lower(), agent, portrayal.agent(agent, options))
        for kind, agents in model.agents_by_type.items()
        for agent in agents
    ]
    styled.sort(key=lambda item: _style(item[2], "zorder"))
    for kind, agent, style in styled:
        x, y = position(agent) if style.x is None else (style.x, style.y)
        body.append(mark_svg(style, frame.x(x), frame.y(y), kind))
    body.append(axes_svg(frame, integer=portrayal.integer_ticks))
    right = frame.left + frame.width
    body.append(_legend(portrayal, right + 14, frame.top, tuple(sorted(options.items()))))
    label = f"{portrayal.name} at step {model.steps}"
    return svg(right + LEGEND_PX, frame.top + frame.height + 22, body, label)


def draw_world(model: Any, portrayal: Portrayal, size: float) -> None:
    """The world's title, then the world as the display switches say."""
    title = f"<b>{portrayal.title(model)}</b>"
    solara.HTML(tag="div", unsafe_innerHTML=title, style="font-size: 0.85em")
    show(world_svg(model, portrayal, size=size))


@solara.component
def _Switches(portrayal: Portrayal) -> None:
    if not portrayal.switches:
        return
    with solara.Row(gap="12px", style={"height": "30px", "align-items": "center"}):
        for label, value in portrayal.switches.values():
            solara.Checkbox(label=label, value=value, style="margin-top: 0px")


def make_world_component(portrayal: Portrayal, size: float = WORLD_PX) -> Callable:
    """A component that draws the world after every step, with the portrayal's switches."""

    @solara.component
    def World(model: Any) -> None:
        update_counter.get()
        with solara.Column(gap="0px"):
            _Switches(portrayal)
            with reading(model):
                draw_world(model, portrayal, size)

    return World
