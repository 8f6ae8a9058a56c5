"""The pursuit model in the browser: watch the predators learn, change parameters, inspect K and R.

Run it with ``solara run models/pursuit/app.py`` (or ``seqq app``). It is Mesa's ``SolaraViz``
with three pages:

- **Page 0, the run.** The arena in the style of the paper's Figure 3 (predators are asterisks,
  coloured by mode; preys are black dots, ringed green once surrounded; optional sensing circles
  and the targets of the knowledge base K), and live plots: searching predators and surrounded
  preys against steps (Figure 4) and the execution time of each finished trial (Figure 6).
- **Page 1, the knowledge inspector.** The rules of R (state bits, weight vector, most likely
  action, uses) and their number against steps, the targets of K, for algorithms with the
  robots' own tables each robot's expertise (eq. 12) and the team weights, and the settings of
  the running model.
- **Page 2, side by side.** ``improved`` and ``conventional`` on the same seed and settings,
  stepped together.

Mesa's controller drives page 0 (play, pause, step, reset); the sidebar has one input per model
parameter, with the defaults and meanings of :data:`models.pursuit.model.PARAMETERS`. Every
browser session builds its own model.

The arena and the plots are SVG text built here and shown with ``solara.HTML`` (a millisecond
to build, where a matplotlib PNG took about 100 ms). With reacton's fast renderer (set below)
and Mesa's "Use Threads", Play keeps close to its interval with every step drawn
(docs/app.md).
"""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import functools
import html
import math
import os
import secrets
import threading
import time
from collections.abc import Iterable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from typing import Any

import mesa
import numpy as np
import pandas as pd
import solara
import solara.lab
from matplotlib.colors import to_hex
from matplotlib.markers import MarkerStyle
from matplotlib.path import Path as MplPath
from matplotlib.ticker import MaxNLocator
from mesa.visualization import SolaraViz
from mesa.visualization.components import AgentPortrayalStyle
from mesa.visualization.utils import update_counter

from models.pursuit.agents import Predator
from models.pursuit.model import PARAMETERS, LastRowCollector, PursuitModel
from seqq import persist
from seqq.params import Param, describe_range
from seqq.sensing import key_to_bits
from seqq.sharing import wss_weights

__all__ = [
    "MODEL_PARAMS",
    "Page",
    "PursuitAppModel",
    "Series",
    "agent_portrayal",
    "arena_svg",
    "axes_svg",
    "chart_svg",
    "expertise_svg",
    "figure4_svg",
    "from_text",
    "marker_path",
    "page",
    "predator_style",
    "prey_style",
    "reading",
    "rules_frame",
    "rules_svg",
    "sharing_svg",
    "targets_frame",
    "thin",
    "trials_svg",
]

# Reacton's own fast renderer (opt in with REACTON_FAST=1; reacton reads it for each new
# session) skips the parts of the page that did not change. The default renderer walks Mesa's
# whole sidebar, one input per parameter, on every step: a redraw took 18 ms instead of 4 on
# the project's machine, and too long for Mesa's drawing thread to show every step under load
# (docs/app.md). REACTON_FAST=0 in the environment keeps the default.
os.environ.setdefault("REACTON_FAST", "1")

# -- parameters ----------------------------------------------------------------------------
#: Slider range and step of each numeric parameter (the table's ranges are far wider than a
#: slider can show); defaults, meanings and the checks themselves come from PARAMETERS.
SLIDERS: dict[str, tuple[float, float, float]] = {
    "n_predators": (1, 60, 1),
    "n_preys": (1, 12, 1),
    "width": (4.0, 30.0, 1.0),
    "height": (4.0, 30.0, 1.0),
    "sensing_radius": (0.1, 4.0, 0.1),
    "max_step": (0.1, 2.0, 0.1),
    "prey_step": (0.0, 2.0, 0.1),
    "min_distance": (0.0, 1.5, 0.05),
    "n_sectors": (2, 16, 1),
    "alpha": (0.0, 1.0, 0.01),
    "gamma": (0.0, 1.0, 0.01),
    "epsilon": (0.0, 1.0, 0.01),
    "epsilon_decay": (0.5, 1.0, 0.01),
    "epsilon_min": (0.0, 0.5, 0.01),
    "reward_approach": (-1.0, 1.0, 0.05),
    "reward_away": (-1.0, 1.0, 0.05),
    "n_trials": (1, 200, 1),
    "max_trial_steps": (10, 2000, 10),
    "share_every": (1, 20, 1),
    "impressibility": (0.0, 1.0, 0.05),
}

#: The order of the sidebar: what a user reaches for first comes first.
ORDER = (
    "algorithm",
    "seed",
    "n_predators",
    "n_preys",
    "sensing_radius",
    "alpha",
    "gamma",
    "epsilon",
    "epsilon_decay",
    "epsilon_min",
    "reward_approach",
    "reward_away",
    "n_trials",
    "max_trial_steps",
    "surround",
    "width",
    "height",
    "max_step",
    "prey_step",
    "min_distance",
    "n_sectors",
    "frame",
    "share_every",
    "impressibility",
    "expertise",
    "body_radius",
    "target_ttl",
    "closing_step",
)


#: Short sidebar labels (a slider shares its row with its label); the full meaning of each
#: parameter is PARAMETERS[name].help, shown on the inspector page.
LABELS = {
    "algorithm": "algorithm",
    "seed": "seed",
    "n_predators": "predators",
    "n_preys": "preys",
    "sensing_radius": "sensing radius",
    "alpha": "α learning rate",
    "gamma": "γ discount",
    "epsilon": "ε in trial 1",
    "epsilon_decay": "ε decay / trial",
    "epsilon_min": "ε minimum",
    "reward_approach": "reward: nearer",
    "reward_away": "reward: away",
    "n_trials": "trials",
    "max_trial_steps": "steps / trial max",
    "surround": "surround rule",
    "width": "width",
    "height": "height",
    "max_step": "predator step",
    "prey_step": "prey step",
    "min_distance": "min distance",
    "n_sectors": "sectors",
    "frame": "sector frame",
    "share_every": "WSS every n trials",
    "impressibility": "impressibility",
    "expertise": "expertise measure",
    "body_radius": "body radius",
    "target_ttl": "target TTL (steps)",
    "closing_step": "closing step after the last trial",
    "knowledge": "warm start from knowledge file",
    "resume": "resume the saved run",
    "step_data": "per-step rows kept",
}


def _user_input(param: Param) -> dict[str, Any]:
    """The Mesa ``model_params`` entry of one declared parameter."""
    label = LABELS.get(param.name, param.name)
    if param.choices is not None:
        return {
            "type": "Select",
            "label": label,
            "value": param.default,
            "values": list(param.choices),
        }
    if param.kind is bool:
        return {"type": "Checkbox", "label": label, "value": param.default}
    if param.allow_none or param.name not in SLIDERS:
        # Solara's text input gives a string; PursuitAppModel turns it into a number.
        text = "" if param.default is None else str(param.default)
        hint = " (empty: none)" if param.allow_none else ""
        return {"type": "InputText", "label": label + hint, "value": text}
    low, high, step = SLIDERS[param.name]
    kind = "SliderInt" if param.kind is int else "SliderFloat"
    return {
        "type": kind,
        "label": label,
        "value": param.default,
        "min": low,
        "max": high,
        "step": step,
    }


#: Mesa's ``model_params``: one input per model parameter, in sidebar order.
MODEL_PARAMS: dict[str, dict[str, Any]] = {
    name: _user_input(PARAMETERS[name])
    for name in [
        *(n for n in ORDER if n in PARAMETERS),
        *(n for n in PARAMETERS if n not in ORDER),
    ]
}


def _parse(param: Param, text: str) -> int | float | None:
    """One number typed into a text input; empty (or ``None``) is None where allowed."""
    text = text.strip()
    if param.allow_none and text.lower() in ("", "none"):
        return None
    try:
        return int(text) if param.kind is int else float(text)
    except ValueError:
        none = " or empty" if param.allow_none else ""
        raise ValueError(
            f"{param.name} must be {describe_range(param)}{none}, actual value: {text!r}"
        ) from None


def from_text(values: dict[str, Any]) -> dict[str, Any]:
    """Turn the text of numeric inputs into numbers; everything else is passed on as given.

    ``Model(seed="42")`` and ``Model(seed=42)`` give different random streams, so the seed typed
    into the app must become an ``int`` before the model sees it.
    """
    out = dict(values)
    for name, value in values.items():
        param = PARAMETERS.get(name)
        if param is None or not isinstance(value, str) or param.choices is not None:
            continue
        if param.kind is not str:
            out[name] = _parse(param, value)
        elif param.allow_none and value.strip().lower() in ("", "none"):
            out[name] = None
    return out


class _Snapshots:
    """Frames that are consistent while another thread is collecting.

    Mesa's Play steps the model in a worker thread while the page renders; a row being
    appended column by column would otherwise give columns of different lengths.
    """

    def get_model_vars_dataframe(self) -> pd.DataFrame:
        return pd.DataFrame(_aligned(self.model_vars))

    def get_table_dataframe(self, table_name: str) -> pd.DataFrame:
        return pd.DataFrame(_aligned(self.tables[table_name]))


class SnapshotDataCollector(_Snapshots, mesa.DataCollector):
    """The model's DataCollector (``step_data="all"``), read as consistent snapshots."""


class SnapshotLastRowCollector(_Snapshots, LastRowCollector):
    """The model's collector for ``step_data="last"``, read as consistent snapshots."""


#: The snapshot class of each collector class the model may use.
SNAPSHOTS = {mesa.DataCollector: SnapshotDataCollector, LastRowCollector: SnapshotLastRowCollector}


def _aligned(columns: dict[str, Any]) -> dict[str, list]:
    """Copies of the columns cut to their common length (Play may be appending a row)."""
    copies = {name: list(values) for name, values in columns.items()}
    n = min((len(v) for v in copies.values()), default=0)
    return {name: v[:n] for name, v in copies.items()}


class PursuitAppModel(PursuitModel):
    """:class:`PursuitModel` built from the app's inputs: numbers typed as text become numbers.

    Mesa's Reset builds ``type(model)(**inputs)``, so the conversion lives here, and so does the
    thread safety: with Mesa's "Use Threads" the page is drawn in one thread while the model
    steps in another, so a step holds :attr:`lock` and so does every component reading the
    model (:func:`reading`); the collected data are read as consistent snapshots.

    Attributes:
        lock: Held for the whole of a step, and while the page reads the model.
    """

    def __init__(self, **kwargs: Any) -> None:
        self.lock = threading.RLock()
        super().__init__(**from_text(kwargs))
        collector = self.datacollector
        collector.__class__ = SNAPSHOTS.get(type(collector), type(collector))

    def step(self) -> None:
        """One step of the model, holding :attr:`lock`."""
        with self.lock:
            super().step()

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["lock"]  # a lock does not pickle
        return state

    def __setstate__(self, state: dict) -> None:
        super().__setstate__(state)
        self.lock = threading.RLock()


def reading(model: PursuitModel) -> AbstractContextManager:
    """Hold ``model``'s lock while a component reads it (no lock: a plain PursuitModel)."""
    return getattr(model, "lock", None) or nullcontext()


def initial_values() -> dict[str, Any]:
    """The sidebar's starting values, as the model receives them."""
    return {name: spec["value"] for name, spec in MODEL_PARAMS.items()}


# -- drawing in SVG ------------------------------------------------------------------------
# Hand-written because it was measured to be needed (docs/app.md): on the project's machine a
# matplotlib figure takes about 100 ms to render to PNG (and about as long to SVG), an altair
# chart about 60 ms to build and validate on the server before the browser draws it; the SVG
# text below takes about a millisecond. Matplotlib still gives the marker shapes, the tick
# values and the colours, so the figures look as they did.
PX_PER_POINT = 90 / 72  # matplotlib sizes are in points; the PNGs were drawn at 90 dpi
SVG_NS = "http://www.w3.org/2000/svg"
FONT = 'font-family="sans-serif" font-size="11"'
_PATH_CODES = {MplPath.MOVETO: "M", MplPath.LINETO: "L", MplPath.CURVE3: "Q", MplPath.CURVE4: "C"}


@functools.lru_cache(maxsize=64)
def marker_path(marker: Any, size: float) -> tuple[str, bool]:
    """SVG path data of a matplotlib marker of ``size`` points², centred on 0; and if filled.

    ``size`` is what ``scatter(s=...)`` and :class:`AgentPortrayalStyle` mean by size: the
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
        ticks = MaxNLocator(nbins=6, integer=integer).tick_values(low, high)
        for tick in ticks[(ticks >= low - 1e-9) & (ticks <= high + 1e-9)]:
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
    if ylabel:
        cx, cy = frame.left - 36, frame.top + frame.height / 2
        out.append(
            f'<text x="{cx:.1f}" y="{cy:.1f}" text-anchor="middle" '
            f'transform="rotate(-90 {cx:.1f} {cy:.1f})" {FONT}>{html.escape(ylabel)}</text>'
        )
    return "".join(out)


def svg(width: float, height: float, body: list[str], label: str) -> str:
    """An ``<svg>`` of ``width`` x ``height`` pixels that shrinks with its container."""
    return (
        f'<svg xmlns="{SVG_NS}" viewBox="0 0 {width:.0f} {height:.0f}" width="100%" '
        f'style="max-width:{width:.0f}px;display:block" role="img" '
        f'aria-label="{html.escape(label)}">' + "".join(body) + "</svg>"
    )


@functools.lru_cache(maxsize=256)
def _hex(value: Any) -> str:
    return to_hex(value, keep_alpha=False)


def _colour(value: Any) -> str:
    """A matplotlib colour as SVG's ``#rrggbb`` (cached: the same few colours every step)."""
    try:
        return _hex(value)
    except TypeError:  # unhashable, such as a list of RGB values
        return to_hex(value, keep_alpha=False)


# -- the arena -----------------------------------------------------------------------------
#: Predator colour by mode when colouring by mode; otherwise every predator is red.
MODE_COLOURS = {"tracking": "#d62728", "guided": "#ff7f0e", "searching": "#8c8c8c"}
ASTERISK = (6, 2, 0)  # a six-armed asterisk, the paper's predator marker
SURROUND_COLOUR = "#2ca02c"
SENSING_COLOUR = "#1f77b4"
TARGET_COLOUR = "#9467bd"
#: Side of the arena's square plot area, pixels (the page's grid cell is about 390 px high).
ARENA_PX = 290
#: Surround rings and target squares, as wide as a matplotlib scatter of 320 and 140 points².
RING_PX = math.sqrt(320) * PX_PER_POINT / 2
TARGET_PX = math.sqrt(140) * PX_PER_POINT
#: Per-session display switches of the arena (Solara scopes module reactives per session).
show_circles = solara.reactive(True)
show_modes = solara.reactive(True)
show_targets = solara.reactive(True)


def predator_style(mode: str | None = None) -> AgentPortrayalStyle:
    """A predator: an asterisk, coloured by ``mode`` (None: red, as in the paper)."""
    colour = "red" if mode is None else MODE_COLOURS[mode]
    return AgentPortrayalStyle(color=colour, marker=ASTERISK, size=110, linewidths=1.6, zorder=3)


def prey_style() -> AgentPortrayalStyle:
    """A prey: a black dot."""
    return AgentPortrayalStyle(color="black", marker="o", size=45, zorder=3)


def agent_portrayal(agent: Any, *, by_mode: bool = True) -> AgentPortrayalStyle:
    """Predators as asterisks (red, or coloured by mode), preys as black dots (Figure 3)."""
    if isinstance(agent, Predator):
        return predator_style(agent.mode if by_mode else None)
    return prey_style()


def _style(style: AgentPortrayalStyle, field: str) -> Any:
    """A field of ``style``; where it is None, Mesa's default."""
    value = getattr(style, field)
    return getattr(_MESA_STYLE, field) if value is None else value


_MESA_STYLE = AgentPortrayalStyle()


def _mark_svg(style: AgentPortrayalStyle, x: float, y: float, name: str) -> str:
    """A marker drawn as ``style`` says (marker, size, colour, edge, width, alpha) at pixels."""
    d, filled = marker_path(_style(style, "marker"), _style(style, "size"))
    colour = _colour(_style(style, "color"))
    edge = colour if style.edgecolors is None else _colour(style.edgecolors)
    paint = f'fill="{colour}" stroke="{edge}"' if filled else f'fill="none" stroke="{colour}"'
    width = _style(style, "linewidths") * PX_PER_POINT
    return (
        f'<path class="{name}" d="{d}" transform="translate({x:.1f} {y:.1f})" {paint} '
        f'stroke-width="{width:.2f}" opacity="{_style(style, "alpha"):g}"/>'
    )


def _ring_svg(x: float, y: float, name: str = "surrounded") -> str:
    return (
        f'<circle class="{name}" cx="{x:.1f}" cy="{y:.1f}" r="{RING_PX:.1f}" fill="none" '
        f'stroke="{SURROUND_COLOUR}" stroke-width="2.75"/>'
    )


def _target_svg(x: float, y: float, name: str = "target") -> str:
    return (
        f'<rect class="{name}" x="{x - TARGET_PX / 2:.1f}" y="{y - TARGET_PX / 2:.1f}" '
        f'width="{TARGET_PX:.1f}" height="{TARGET_PX:.1f}" fill="none" '
        f'stroke="{TARGET_COLOUR}" stroke-width="1.5" stroke-dasharray="4 2"/>'
    )


@functools.lru_cache(maxsize=32)
def _arena_legend(left: float, top: float, *, circles: bool, modes: bool, targets: bool) -> str:
    """The legend right of the arena, one row per mark, drawn as the arena draws it."""
    predators = [(predator_style(m), m) for m in MODE_COLOURS] if modes else []
    agents = [*(predators or [(predator_style(), "predator")]), (prey_style(), "prey")]
    labels = [label for _, label in agents] + ["surrounded"]
    labels += ["target in K"] * targets + ["sensing radius"] * circles
    x, rows = left + 10, iter([top + 10 + 24 * i for i in range(len(labels))])
    out = [_mark_svg(style, x, y, "legend") for (style, _), y in zip(agents, rows, strict=False)]
    out.append(_ring_svg(x, next(rows), "legend"))
    if targets:
        out.append(_target_svg(x, next(rows), "legend"))
    if circles:
        out.append(
            f'<circle cx="{x:.1f}" cy="{next(rows):.1f}" r="9" fill="none" '
            f'stroke="{SENSING_COLOUR}" stroke-opacity="0.5"/>'
        )
    out += [
        f'<text x="{x + 16:.1f}" y="{top + 14 + 24 * i:.1f}" {FONT}>{label}</text>'
        for i, label in enumerate(labels)
    ]
    return "".join(out)


def arena_svg(
    model: PursuitModel,
    *,
    circles: bool = True,
    modes: bool = True,
    targets: bool = True,
    size: float = ARENA_PX,
) -> str:
    """The arena as SVG in the style of the paper's Figure 3, with ticks and a legend.

    Every agent is drawn as :func:`agent_portrayal` says, in its ``zorder``; under them are
    the sensing circles (``circles``), the targets of K as dashed squares (``targets``) and a
    green ring round every surrounded prey. The walls are the frame.
    """
    arena = model.arena
    scale = size / max(arena.width, arena.height)
    width, height = arena.width * scale, arena.height * scale
    frame = Frame(36, 10, width, height, (0, arena.width), (0, arena.height))
    xs, ys = frame.x(np.asarray(arena.x)).tolist(), frame.y(np.asarray(arena.y)).tolist()
    body = []
    if circles:  # clipped to the walls, as a robot senses nothing beyond them
        r, clip = model.sensing_radius * scale, f"walls-{width:g}x{height:g}"
        body.append(
            f'<clipPath id="{clip}"><rect x="{frame.left}" y="{frame.top}" width="{width:.1f}" '
            f'height="{height:.1f}"/></clipPath><g clip-path="url(#{clip})" fill="none" '
            f'stroke="{SENSING_COLOUR}" stroke-width="0.75" stroke-opacity="0.35">'
            + "".join(
                f'<circle class="sensing" cx="{x:.1f}" cy="{y:.1f}" r="{r:.1f}"/>'
                for x, y in zip(xs, ys, strict=True)
            )
            + "</g>"
        )
    if targets:
        records = model.knowledge.targets.records()
        body.extend(_target_svg(frame.x(t["x"]), frame.y(t["y"])) for t in records)
    body.extend(_ring_svg(xs[p.index], ys[p.index]) for p in model.preys if p.surrounded)
    styled = [(a, agent_portrayal(a, by_mode=modes)) for a in model.space.agents]
    styled.sort(key=lambda pair: _style(pair[1], "zorder"))
    for agent, style in styled:
        if style.x is None:
            x, y = xs[agent.index], ys[agent.index]
        else:  # a portrayal may place an agent itself
            x, y = frame.x(style.x), frame.y(style.y)
        body.append(_mark_svg(style, x, y, "predator" if isinstance(agent, Predator) else "prey"))
    body.append(axes_svg(frame))
    right = frame.left + frame.width
    body.append(
        _arena_legend(right + 14, frame.top, circles=circles, modes=modes, targets=targets)
    )
    return svg(right + 130, frame.top + frame.height + 22, body, f"arena at step {model.steps}")


def _arena_title(model: PursuitModel) -> str:
    return (
        f"{model.algorithm} · trial {model.trial}/{model.n_trials} · step {model.trial_step}"
        f" · surrounded {model.n_surrounded}/{model.n_preys} · ε {model.epsilon:.3f}"
    )


def _arena(model: PursuitModel, size: float = ARENA_PX) -> None:
    """The arena's title, then the arena as the display switches say."""
    title = f"<b>{_arena_title(model)}</b>"
    solara.HTML(tag="div", unsafe_innerHTML=title, style="font-size: 0.85em")
    chart = arena_svg(
        model,
        circles=show_circles.value,
        modes=show_modes.value,
        targets=show_targets.value,
        size=size,
    )
    solara.HTML(tag="div", unsafe_innerHTML=chart)


@solara.component
def ArenaView(model: PursuitModel) -> None:
    """The arena, redrawn after every step, with its display switches."""
    update_counter.get()
    with solara.Column(gap="0px"):
        _DisplaySwitches()
        with reading(model):
            _arena(model)


@solara.component
def _DisplaySwitches() -> None:
    with solara.Row(gap="12px", style={"height": "30px", "align-items": "center"}):
        for label, value in (
            ("sensing circles", show_circles),
            ("colour by mode", show_modes),
            ("targets of K", show_targets),
        ):
            solara.Checkbox(label=label, value=value, style="margin-top: 0px")


# -- plots ---------------------------------------------------------------------------------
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
            f'fill="{_colour(c)}"/>'
            for px, py, c in zip(frame.x(x), frame.y(y), colours, strict=True)
        ]
    colour = _colour(s.colour)
    dash = f' stroke-dasharray="{s.dash}"' if s.dash else ""
    tx, ty = thin(x, y, int(frame.width)) if s.filled is None else (x, y)
    points = _points(frame.x(tx), frame.y(ty))
    out = [
        f'<polyline class="series" data-series="{name}" points="{points}" fill="none" '
        f'stroke="{colour}" stroke-width="{s.width}"{dash}/>'
    ]
    if s.filled is not None:
        out.extend(
            f'<circle class="point" cx="{px:.1f}" cy="{py:.1f}" r="{2.2 if f else 2.8}" '
            f'fill="{colour if f else "white"}" stroke="{colour}"/>'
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
        colour = _colour(s.colour if isinstance(s.colour, str) else "grey")
        dash = f' stroke-dasharray="{s.dash}"' if s.dash else ""
        out.append(
            f'<path d="M{x:.1f} {y:.1f}h16" stroke="{colour}" stroke-width="2"{dash}/>'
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
    left, right = 54, width - 12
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


def collected(model: PursuitModel, names: Iterable[str]) -> tuple[np.ndarray, dict[str, list]]:
    """The steps and the collected values of the model reporters ``names``.

    With ``step_data="last"`` only the latest row is kept; it is placed at its step.
    """
    columns = _aligned({n: model.datacollector.model_vars[n] for n in names})
    rows = len(next(iter(columns.values()), []))
    first = max(0, model.steps + 1 - rows) if model.params["step_data"] == "last" else 0
    return np.arange(first, first + rows), columns


#: The curves of Figure 4 and their colours.
FIGURE4 = {"Searching": "#d62728", "S0": "#ff9896", "Surrounded": "black"}
TRIAL_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd")


def _html(content: str) -> None:
    solara.HTML(tag="div", unsafe_innerHTML=content)


def figure4_svg(model: PursuitModel) -> str:
    """Searching predators, ``S0`` and surrounded preys against steps (Figure 4)."""
    steps, columns = collected(model, FIGURE4)
    return chart_svg(
        [Series(n, steps, columns[n], c) for n, c in FIGURE4.items()],
        title="Searching predators and surrounded preys (Figure 4)",
        xlabel="step",
        ylabel="robots",
        xlim=(0, max(10, model.steps)),
        ylim=(0, max(model.n_predators, model.n_preys) * 1.05),
    )


@solara.component
def SearchingPlot(model: PursuitModel) -> None:
    """Figure 4, redrawn after every step."""
    update_counter.get()
    with reading(model):
        chart = figure4_svg(model)
    _html(chart)


def rules_svg(model: PursuitModel) -> str:
    """The number of rules in the shared repository R against steps."""
    steps, columns = collected(model, ["Rules"])
    return chart_svg(
        [Series("rules", steps, columns["Rules"], "#1f77b4")],
        title="Rules in the shared repository R",
        xlabel="step",
        ylabel="rules",
        xlim=(0, max(10, model.steps)),
        legend=False,
    )


@solara.component
def RulesPlot(model: PursuitModel) -> None:
    """The number of rules against steps, redrawn after every step."""
    update_counter.get()
    with reading(model):
        chart = rules_svg(model)
    _html(chart)


def trials_svg(frames: dict[str, pd.DataFrame], max_steps: int) -> str:
    """Execution time (steps) of every finished trial, one line per model (Figure 6).

    A filled point is a trial that caught every prey; a hollow one hit the step limit.
    """
    series = [
        Series(name, f["trial"], f["steps"], colour, filled=f["completed"].astype(bool))
        for (name, f), colour in zip(frames.items(), TRIAL_COLOURS, strict=False)
    ]
    return chart_svg(
        series,
        title="Execution time per trial (Figure 6; hollow: not completed)",
        xlabel="trial",
        ylabel="steps",
        xlim=(0.5, max(2, *(len(f) for f in frames.values())) + 0.5),
        ylim=(0, max_steps * 1.05),
        hline=max_steps,
    )


@solara.component
def TrialsPlot(model: PursuitModel) -> None:
    """The learning curve, redrawn when a trial has finished."""
    update_counter.get()

    def draw() -> str:
        with reading(model):
            return trials_svg({model.algorithm: model.trials_frame()}, model.max_trial_steps)

    _html(solara.use_memo(draw, [model, model.trials_done]))


# -- the knowledge inspector ---------------------------------------------------------------
def _fmt(values: Any, digits: int = 2) -> str:
    return " ".join(f"{v:.{digits}f}" for v in values)


def rules_frame(model: PursuitModel) -> pd.DataFrame:
    """The rules repository R as a table: state bits, weight vector W (eq. 3), best action, uses.

    The most likely action is numbered from 1 as in the paper; "any" means all weights are
    equal (``R_0``, or a rule not yet learned).
    """
    rules = model.knowledge.rules
    rows = []
    n = min(len(rules.keys), len(rules.q), len(rules.uses))  # a rule may be being appended
    for r, key in enumerate(rules.keys[:n]):
        w = np.asarray(model.rule_weights(key))
        best = "any" if np.ptp(w) < 1e-12 else str(int(np.argmax(w)) + 1)
        rows.append(
            {
                "rule": f"R{r}",
                "state S": "".join(str(int(b)) for b in key_to_bits(key, model.n_sectors)),
                "weights W": _fmt(w),
                "best action": best,
                "max Q": round(max(rules.q[r]), 4),
                "uses": rules.uses[r],
            }
        )
    return pd.DataFrame(
        rows, columns=["rule", "state S", "weights W", "best action", "max Q", "uses"]
    )


def targets_frame(model: PursuitModel) -> pd.DataFrame:
    """The knowledge base K (eq. 1): each target's last seen position, moving flag and step."""
    rows = [
        {
            "target": t["prey"] - model.n_predators + 1,
            "x": round(t["x"], 3),
            "y": round(t["y"], 3),
            "moving m": t["moving"],
            "seen at step": t["seen_at"],
        }
        for t in model.knowledge.targets.records()
    ]
    return pd.DataFrame(rows, columns=["target", "x", "y", "moving m", "seen at step"])


def expertise_svg(model: PursuitModel) -> str | None:
    """Each robot's expertise (eq. 12) in this trial and the team weights (None: no own tables)."""
    learner = model.learner
    if learner.settings.table not in ("private", "team"):
        return None
    robots = np.arange(1, learner.n + 1)
    xlim = (0.5, learner.n + 0.5)
    e = np.asarray(learner.expertise(model.trial), dtype=float)
    note = "" if learner.settings.table == "team" else " (unused: private tables)"
    expertise = chart_svg(
        [Series("expertise", robots, e, np.where(e >= 0, "#2ca02c", "#d62728"), bars=True)],
        title=f"Expertise (eq. 12, {learner.settings.expertise}) in trial {model.trial}",
        ylabel="expertise",
        xlim=xlim,
        size=(540, 140),
        legend=False,
    )
    omega = np.asarray(learner.omega, dtype=float)
    weights = chart_svg(
        [Series("team weight", robots, omega, "#1f77b4", bars=True)],
        title="Weights of the robots' tables in R" + note,
        xlabel="robot",
        ylabel="weight ω",
        xlim=xlim,
        size=(540, 150),
        legend=False,
    )
    return expertise + weights


def sharing_svg(model: PursuitModel) -> str | None:
    """Eq. (13)'s sharing weights ``W`` as a heat map (None: the algorithm does not share).

    Row ``i``, column ``j``: the share of robot ``j``'s table that robot ``i`` takes at a
    sharing step with this trial's expertise; every row sums to 1. The shade is the square
    root of the weight, so that the small shares beside the diagonal still show.
    """
    learner = model.learner
    if not learner.settings.wss or learner.n == 0:
        return None
    e = np.asarray(learner.expertise(model.trial), dtype=float)
    w = wss_weights(e, learner.settings.impressibility)
    n = len(e)
    width, height = 540.0, 300.0
    top, left = 26.0, 70.0
    side = height - top - 40.0
    cell = side / n
    body = [
        f'<text x="{width / 2:.1f}" y="15" text-anchor="middle" {FONT}>Sharing weights W '
        f"(eq. 13), impressibility {learner.settings.impressibility:g}, trial "
        f"{model.trial}</text>"
    ]
    for i, row in enumerate(w.tolist()):
        for j, share in enumerate(row):
            body.append(
                f'<rect class="share" data-i="{i + 1}" data-j="{j + 1}" data-w="{share!r}" '
                f'x="{left + j * cell:.2f}" y="{top + i * cell:.2f}" width="{cell:.2f}" '
                f'height="{cell:.2f}" fill="#1f77b4" '
                f'fill-opacity="{math.sqrt(share):.3f}"><title>robot {i + 1} takes '
                f"{share:.3f} of robot {j + 1}'s table</title></rect>"
            )
    body.append(
        f'<rect x="{left:.1f}" y="{top:.1f}" width="{side:.1f}" height="{side:.1f}" '
        'fill="none" stroke="black" stroke-width="0.8"/>'
    )
    for k in MaxNLocator(nbins=5, integer=True).tick_values(1, n):
        if 1 <= k <= n:
            c = (k - 0.5) * cell
            body.append(
                f'<text x="{left + c:.1f}" y="{top + side + 13:.1f}" text-anchor="middle" '
                f'{FONT}>{k:.0f}</text><text x="{left - 5:.1f}" y="{top + c + 4:.1f}" '
                f'text-anchor="end" {FONT}>{k:.0f}</text>'
            )
    body.append(
        f'<text x="{left + side / 2:.1f}" y="{top + side + 30:.1f}" text-anchor="middle" '
        f"{FONT}>robot j (whose table)</text>"
    )
    cy = top + side / 2
    body.append(
        f'<text x="{left - 32:.1f}" y="{cy:.1f}" text-anchor="middle" '
        f'transform="rotate(-90 {left - 32:.1f} {cy:.1f})" {FONT}>robot i (who learns)</text>'
    )
    key = left + side + 30
    body.append(
        f'<text x="{key:.1f}" y="{top + 12:.1f}" {FONT}>shade: the weight</text>'
        + "".join(
            f'<rect x="{key:.1f}" y="{top + 22 + 20 * k:.1f}" width="14" height="14" '
            f'fill="#1f77b4" fill-opacity="{math.sqrt(v):.3f}" stroke="#ccc"/>'
            f'<text x="{key + 20:.1f}" y="{top + 33 + 20 * k:.1f}" {FONT}>{v:g}</text>'
            for k, v in enumerate((1.0, 0.5, 0.1, 0.01))
        )
    )
    return svg(width, height, body, "Sharing weights W (eq. 13)")


@solara.component
def SharingWeights(model: PursuitModel) -> None:
    """Eq. (13)'s sharing weights between the robots, for the algorithms that share."""
    update_counter.get()
    with reading(model):
        chart = sharing_svg(model)
    with solara.Column(style={"overflow": "auto", "height": "100%"}):
        if chart is None:
            _note(
                f"<b>Sharing weights W</b> (eq. 13): <code>{model.algorithm}</code> does not "
                "share tables between robots (no WSS)."
            )
        else:
            _html(chart)


def _note(content: str) -> None:
    # not solara.Markdown: it loads mermaid from a CDN, which offline is an error
    solara.HTML(tag="div", unsafe_innerHTML=content, style="margin: 4px 0")


@solara.component
def RulesTable(model: PursuitModel) -> None:
    """The shared rules repository R, refreshed after every step."""
    update_counter.get()
    with reading(model):
        frame = rules_frame(model)
    with solara.Column(style={"overflow": "auto", "height": "100%"}):
        _note(
            f"<b>Rules repository R</b>: {len(frame)} of at most {2**model.n_sectors} rules "
            f"(eq. 6). Weights are eq. (3) at ε = {model.epsilon:.3f}"
            + (
                ", averaged over the robots' private tables."
                if model.learner.settings.table == "private"
                else "."
            )
        )
        solara.DataFrame(frame, items_per_page=10)


@solara.component
def TargetsAndExpertise(model: PursuitModel) -> None:
    """The knowledge base K, and the robots' expertise and team weights."""
    update_counter.get()
    with reading(model):
        frame = targets_frame(model)
        chart = expertise_svg(model)
    with solara.Column(style={"overflow": "auto", "height": "100%"}):
        uses_k = model.learner.settings.knowledge_base
        _note(
            f"<b>Knowledge base K</b> (eq. 1): {len(frame)} target(s)"
            + ("" if uses_k else f"; <code>{model.algorithm}</code> does not use K")
        )
        solara.DataFrame(frame, items_per_page=8)
        solara.FileDownload(
            lambda: knowledge_bytes(model),
            filename=f"knowledge-{model.algorithm}-trial{model.trial}.json",
            label="Download the knowledge (JSON)",
        )
        if chart is None:
            _note(
                f"<code>{model.algorithm}</code> learns one shared table: no per-robot expertise."
            )
        else:
            _html(chart)


def knowledge_bytes(model: PursuitModel) -> bytes:
    """The model's knowledge as a knowledge file (docs/knowledge-format.md), for download.

    Load it with ``SharedKnowledge.load`` or pass its path as ``PursuitModel(knowledge=...)``.
    """
    with reading(model):
        return persist.encode(persist.document(model.knowledge)).encode()


def settings_frame(model: PursuitModel) -> pd.DataFrame:
    """Every parameter of ``model``: the value in effect, the default and what it means."""
    rows = [
        {
            "parameter": name,
            "value": str(model.params[name]),
            "default": str(param.default),
            "meaning": param.help,
        }
        for name, param in PARAMETERS.items()
    ]
    return pd.DataFrame(rows, columns=["parameter", "value", "default", "meaning"])


@solara.component
def SettingsTable(model: PursuitModel) -> None:
    """The parameters of the running model (the sidebar's inputs take effect on Reset)."""
    frame = solara.use_memo(lambda: settings_frame(model), [model])
    with solara.Column(style={"overflow": "auto", "height": "100%"}):
        _note("<b>Settings of the running model</b> (sidebar changes apply on Reset)")
        solara.DataFrame(frame, items_per_page=10)


# -- side by side --------------------------------------------------------------------------
COMPARED = ("improved", "conventional")


@dataclass
class Pair:
    """The two models of the comparison page, built from the same settings and seed."""

    models: dict[str, PursuitModel]
    seed: int

    @classmethod
    def like(cls, model: PursuitModel) -> Pair:
        """Both algorithms with ``model``'s settings; its seed, or a fresh one if it has none."""
        seed = model.params["seed"]
        if seed is None:
            seed = secrets.randbelow(2**31)
        params = {**model.params, "seed": seed}
        return cls({a: PursuitAppModel(**{**params, "algorithm": a}) for a in COMPARED}, seed)

    def step(self) -> None:
        """One step of each model that is still running."""
        for m in self.models.values():
            if m.running:
                m.step()

    @property
    def running(self) -> bool:
        """True while either model still runs."""
        return any(m.running for m in self.models.values())


#: Per-session state of the comparison page (it outlives switching tabs).
pair: solara.Reactive[Pair | None] = solara.reactive(None)
pair_tick = solara.reactive(0)
STEPS_PER_TICK = [1, 5, 25, 100]
COMPARE_ARENA_PX = 250


@solara.component
def CompareControls(model: PursuitModel) -> None:
    """Buttons that step the two models together, and the improved model's arena."""
    playing = solara.use_reactive(False)
    per_tick = solara.use_reactive(1)

    if pair.value is None:
        # built while rendering, not in an effect: a first pass without the pair would make
        # widgets that the browser is asked to show and to close at once, and sometimes it
        # fails ("widget model not found")
        pair.value = Pair.like(model)
    current = pair.value

    def advance() -> None:
        for _ in range(per_tick.value):
            current.step()
        pair_tick.value += 1

    def play() -> None:
        while playing.value and current.running:
            advance()
            time.sleep(0.05)
        playing.value = False

    solara.lab.use_task(play, dependencies=[playing.value, current], prefer_threaded=True)

    def renew() -> None:
        playing.value = False
        pair.value = Pair.like(model)
        pair_tick.value += 1

    pair_tick.get()
    steps = next(iter(current.models.values())).steps
    with solara.Column(gap="2px"):
        with solara.Row(gap="6px", style={"align-items": "center"}):
            solara.Button("New pair", color="primary", on_click=renew, small=True)
            solara.Button(
                "❚❚" if playing.value else "▶",
                color="primary",
                small=True,
                on_click=lambda: playing.set(not playing.value),
                disabled=not current.running,
            )
            solara.Button(
                "Step both",
                color="primary",
                on_click=advance,
                small=True,
                disabled=playing.value or not current.running,
            )
            solara.ToggleButtonsSingle(value=per_tick, values=STEPS_PER_TICK, dense=True)
        solara.Text(f"Seed {current.seed}, step {steps}; steps per click {per_tick.value}")
        _CompareArena(current.models["improved"])


@solara.component
def _CompareArena(model: PursuitModel) -> None:
    pair_tick.get()
    with reading(model):
        _arena(model, COMPARE_ARENA_PX)  # smaller: the controls share its grid cell


@solara.component
def CompareConventional(model: PursuitModel) -> None:
    """The conventional model's arena."""
    pair_tick.get()
    if pair.value is not None:
        _CompareArena(pair.value.models["conventional"])


@solara.component
def CompareSearching(model: PursuitModel) -> None:
    """Searching predators and surrounded preys of both models (Figure 4a against 4b)."""
    pair_tick.get()
    if pair.value is None:
        return
    series = []
    for (name, m), colour in zip(pair.value.models.items(), TRIAL_COLOURS, strict=False):
        with reading(m):
            steps, columns = collected(m, ["Searching", "Surrounded"])
        series.append(Series(f"{name} searching", steps, columns["Searching"], colour))
        series.append(
            Series(f"{name} surrounded", steps, columns["Surrounded"], colour, dash="5 3", width=2)
        )
    first = next(iter(pair.value.models.values()))
    _html(
        chart_svg(
            series,
            title="Searching predators and surrounded preys (Figure 4a vs 4b)",
            xlabel="step",
            ylabel="robots",
            xlim=(0, max(10, first.steps)),
            ylim=(0, max(first.n_predators, first.n_preys) * 1.05),
        )
    )


@solara.component
def CompareTrials(model: PursuitModel) -> None:
    """Execution time per trial of both models (Figure 6)."""
    pair_tick.get()
    if pair.value is None:
        return
    models = pair.value.models
    frames = {}
    for name, m in models.items():
        with reading(m):
            frames[name] = m.trials_frame()
    _html(trials_svg(frames, next(iter(models.values())).max_trial_steps))


# -- the page ------------------------------------------------------------------------------
COMPONENTS = [
    (ArenaView, 0),
    (SearchingPlot, 0),
    (TrialsPlot, 0),
    (RulesTable, 1),
    (TargetsAndExpertise, 1),
    (RulesPlot, 1),
    (SettingsTable, 1),
    (SharingWeights, 1),
    (CompareControls, 2),
    (CompareConventional, 2),
    (CompareSearching, 2),
    (CompareTrials, 2),
]


@solara.component
def Page(model: solara.Reactive[PursuitModel] | None = None) -> None:
    """The app; each session (each mounted page) builds its own model unless one is given."""
    own = solara.use_memo(lambda: PursuitAppModel(**initial_values()), [])
    SolaraViz(
        model if model is not None else own,
        components=COMPONENTS,
        model_params=MODEL_PARAMS,
        name="Pursuit: sequential Q-learning with knowledge sharing (Song et al. 2014)",
        # Mesa's "Use Threads", ticked: Play steps on time while the page is drawn in another
        # thread (a redraw takes 10-20 ms); unticked, each step waits for its redraw. Every
        # step is still drawn at the default interval (docs/app.md).
        use_threads=True,
    )


page = Page()
