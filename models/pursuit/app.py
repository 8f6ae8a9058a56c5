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
"""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mesa
import numpy as np
import pandas as pd
import solara
import solara.lab
from matplotlib.collections import PatchCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Rectangle
from mesa.visualization import SolaraViz, make_plot_component
from mesa.visualization.components import AgentPortrayalStyle
from mesa.visualization.utils import update_counter

from models.pursuit.agents import Predator
from models.pursuit.model import PARAMETERS, PursuitModel
from seqq import persist
from seqq.params import Param, describe_range
from seqq.sensing import key_to_bits

__all__ = [
    "MODEL_PARAMS",
    "Page",
    "PursuitAppModel",
    "agent_portrayal",
    "arena_figure",
    "from_text",
    "page",
    "rules_frame",
    "targets_frame",
]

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


class SnapshotDataCollector(mesa.DataCollector):
    """A DataCollector whose frames are consistent while another thread is collecting.

    Mesa's Play steps the model in a worker thread while the page renders; a row being
    appended column by column would otherwise give columns of different lengths.
    """

    def get_model_vars_dataframe(self) -> pd.DataFrame:
        columns = {k: list(v) for k, v in self.model_vars.items()}
        n = min((len(v) for v in columns.values()), default=0)
        return pd.DataFrame({k: v[:n] for k, v in columns.items()})

    def get_table_dataframe(self, table_name: str) -> pd.DataFrame:
        columns = {k: list(v) for k, v in self.tables[table_name].items()}
        n = min((len(v) for v in columns.values()), default=0)
        return pd.DataFrame({k: v[:n] for k, v in columns.items()})


class PursuitAppModel(PursuitModel):
    """:class:`PursuitModel` built from the app's inputs: numbers typed as text become numbers.

    Mesa's Reset builds ``type(model)(**inputs)``, so the conversion lives here, and so does the
    thread-safe reading of the collected data.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**from_text(kwargs))
        self.datacollector.__class__ = SnapshotDataCollector


def initial_values() -> dict[str, Any]:
    """The sidebar's starting values, as the model receives them."""
    return {name: spec["value"] for name, spec in MODEL_PARAMS.items()}


# -- the arena -----------------------------------------------------------------------------
#: Predator colour by mode when colouring by mode; otherwise every predator is red.
MODE_COLOURS = {"tracking": "#d62728", "guided": "#ff7f0e", "searching": "#8c8c8c"}
ASTERISK = (6, 2, 0)  # a six-armed asterisk, the paper's predator marker
SURROUND_COLOUR = "#2ca02c"
DPI = 90
PLOT_MARGINS = {"left": 0.12, "right": 0.97, "bottom": 0.14, "top": 0.9}
#: Per-session display switches of the arena (Solara scopes module reactives per session).
show_circles = solara.reactive(True)
show_modes = solara.reactive(True)
show_targets = solara.reactive(True)


def agent_portrayal(agent: Any, *, by_mode: bool = True) -> AgentPortrayalStyle:
    """Predators as asterisks (red, or coloured by mode), preys as black dots (Figure 3)."""
    if isinstance(agent, Predator):
        colour = MODE_COLOURS[agent.mode] if by_mode else "red"
        return AgentPortrayalStyle(
            color=colour, marker=ASTERISK, size=110, linewidths=1.6, zorder=3
        )
    return AgentPortrayalStyle(color="black", marker="o", size=45, zorder=3)


def _draw_agents(ax: Any, model: PursuitModel, modes: bool) -> None:
    """Scatter every agent as its :class:`AgentPortrayalStyle` says, one call per marker."""
    groups: dict[Any, list[AgentPortrayalStyle]] = {}
    for agent in model.space.agents:
        style = agent_portrayal(agent, by_mode=modes)
        if style.x is None:
            style.x, style.y = agent.position
        groups.setdefault(style.marker, []).append(style)
    for marker, styles in groups.items():
        ax.scatter(
            [s.x for s in styles],
            [s.y for s in styles],
            marker=marker,
            s=[s.size for s in styles],
            c=[s.color for s in styles],
            linewidths=[s.linewidths for s in styles],
            alpha=styles[0].alpha,
            zorder=styles[0].zorder,
        )


def arena_figure(
    model: PursuitModel,
    *,
    circles: bool = True,
    modes: bool = True,
    targets: bool = True,
    title: str | None = None,
    size: float = 5.6,
    legend: bool = True,
) -> Figure:
    """Draw the arena with Mesa's ``draw_space``, then the marks the paper's figures need.

    ``legend=False`` leaves out the legend and the title: text is most of a render's cost, so
    the live view shows them once, as HTML (:func:`legend_html`).
    """
    if legend:
        fig = Figure(figsize=(size, size * 0.7), dpi=DPI)
        fig.subplots_adjust(left=0.06, right=0.75, bottom=0.07, top=0.92)
    else:  # a square arena, with room for the tick labels
        fig = Figure(figsize=(size * 0.66, size * 0.66), dpi=DPI)
        fig.subplots_adjust(left=0.1, right=0.98, bottom=0.08, top=0.98)
    ax = fig.add_subplot()
    _draw_agents(ax, model, modes)
    arena = model.arena
    xs, ys = np.asarray(arena.x), np.asarray(arena.y)
    ax.add_patch(Rectangle((0, 0), arena.width, arena.height, fill=False, lw=1.2, zorder=0))
    if circles:
        r = model.sensing_radius
        rings = [Circle((xs[i], ys[i]), r) for i in range(arena.n)]
        ax.add_collection(
            PatchCollection(
                rings, facecolor="none", edgecolor="#1f77b4", lw=0.6, alpha=0.35, zorder=0
            )
        )
    caught = [p.index for p in model.preys if p.surrounded]
    if caught:
        ax.scatter(
            xs[caught],
            ys[caught],
            s=320,
            facecolors="none",
            edgecolors=SURROUND_COLOUR,
            linewidths=2.2,
            zorder=2,
        )
    records = model.knowledge.targets.records() if targets else []
    if records:
        ax.scatter(
            [t["x"] for t in records],
            [t["y"] for t in records],
            marker="s",
            s=140,
            facecolors="none",
            edgecolors="#9467bd",
            linewidths=1.2,
            linestyle="--",
            zorder=0,
        )
    ax.set_aspect("equal")
    ax.set_xlim(-0.3, arena.width + 0.3)
    ax.set_ylim(-0.3, arena.height + 0.3)
    ax.tick_params(labelsize=8)
    if not legend:
        return fig
    ax.set_title(title or _arena_title(model), fontsize=10)
    handles = [
        Line2D([], [], ls="", marker=ASTERISK, ms=9, mew=1.6, color=MODE_COLOURS[m], label=m)
        for m in (MODE_COLOURS if modes else ())
    ] or [Line2D([], [], ls="", marker=ASTERISK, ms=9, mew=1.6, color="red", label="predator")]
    handles += [
        Line2D([], [], ls="", marker="o", ms=5, color="black", label="prey"),
        Line2D(
            [],
            [],
            ls="",
            marker="o",
            ms=13,
            mfc="none",
            mec=SURROUND_COLOUR,
            mew=2,
            label="surrounded",
        ),
    ]
    if targets:
        handles.append(
            Line2D([], [], ls="", marker="s", ms=9, mfc="none", mec="#9467bd", label="target in K")
        )
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        frameon=False,
        borderaxespad=0,
    )
    return fig


def legend_html(model: PursuitModel, modes: bool, targets: bool = True) -> str:
    """The arena's title and legend as one line of HTML (cheaper than drawing them)."""
    marks = [(MODE_COLOURS[m], "&#10033;", m) for m in (MODE_COLOURS if modes else ())] or [
        ("red", "&#10033;", "predator")
    ]
    marks += [("black", "&#9679;", "prey"), (SURROUND_COLOUR, "&#9711;", "surrounded")]
    if targets:
        marks.append(("#9467bd", "&#9633;", "target in K"))
    items = " ".join(
        f'<span style="color:{c};font-size:1.1em">{sym}</span>&nbsp;{label}'
        for c, sym, label in marks
    )
    return f'<div style="font-size:0.85em"><b>{_arena_title(model)}</b><br>{items}</div>'


def _arena_title(model: PursuitModel) -> str:
    return (
        f"{model.algorithm} · trial {model.trial}/{model.n_trials} · step {model.trial_step}"
        f" · surrounded {model.n_surrounded}/{model.n_preys} · ε {model.epsilon:.3f}"
    )


@solara.component
def ArenaView(model: PursuitModel) -> None:
    """The arena, redrawn after every step, with its display switches."""
    update_counter.get()
    with solara.Column(gap="0px"):
        _DisplaySwitches()
        solara.HTML(
            tag="div", unsafe_innerHTML=legend_html(model, show_modes.value, show_targets.value)
        )
        fig = arena_figure(
            model,
            circles=show_circles.value,
            modes=show_modes.value,
            targets=show_targets.value,
            legend=False,
        )
        solara.FigureMatplotlib(fig, format="png")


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
def _titled(title: str, ylabel: str) -> Callable[[Any], None]:
    def post_process(ax: Any) -> None:
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(ylabel)
        ax.figure.set_size_inches(5.6, 3.4)
        ax.figure.set_dpi(DPI)

    return post_process


SEARCHING_PLOT = make_plot_component(
    {"Searching": "#d62728", "S0": "#ff9896", "Surrounded": "black"},
    post_process=_titled("Searching predators and surrounded preys (Figure 4)", "robots"),
)
RULES_MEASURE = {"Rules": "#1f77b4"}
RULES_TITLE = _titled("Rules in the shared repository R", "rules")


def trials_figure(frames: dict[str, pd.DataFrame], max_steps: int, size: float = 5.6) -> Figure:
    """Execution time (steps) of every finished trial, one line per model (Figure 6)."""
    fig = Figure(figsize=(size, size * 0.6), dpi=DPI)
    fig.subplots_adjust(**PLOT_MARGINS)
    ax = fig.add_subplot()
    colours = iter(("#d62728", "#1f77b4", "#2ca02c", "#9467bd"))
    for name, frame in frames.items():
        colour = next(colours)
        if len(frame):
            done = frame["completed"].astype(bool)
            ax.plot(frame["trial"], frame["steps"], color=colour, lw=1, label=name)
            ax.scatter(frame["trial"][done], frame["steps"][done], color=colour, s=14)
            ax.scatter(
                frame["trial"][~done],
                frame["steps"][~done],
                facecolors="none",
                edgecolors=colour,
                s=24,
            )
        else:
            ax.plot([], [], color=colour, label=name)
    ax.axhline(max_steps, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("trial")
    ax.set_ylabel("steps")
    ax.set_ylim(0, max_steps * 1.05)
    ax.set_xlim(0.5, max(2, *(len(f) for f in frames.values())) + 0.5)
    ax.set_title("Execution time per trial (Figure 6; hollow: not completed)", fontsize=10)
    ax.legend(loc="upper right", fontsize=8)
    return fig


@solara.component
def TrialsPlot(model: PursuitModel) -> None:
    """The learning curve; it is redrawn only when a trial has finished."""
    update_counter.get()
    done = model.trials_done

    def draw() -> Figure:
        return trials_figure({model.algorithm: model.trials_frame()}, model.max_trial_steps)

    fig = solara.use_memo(draw, [model, done])
    solara.FigureMatplotlib(fig, format="png", dependencies=[model, done])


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


def expertise_figure(model: PursuitModel, size: float = 5.6) -> Figure | None:
    """Each robot's expertise (eq. 12) in this trial and the team weights (None: no own tables)."""
    learner = model.learner
    if learner.settings.table not in ("private", "team"):
        return None
    fig = Figure(figsize=(size, size * 0.7), dpi=DPI)
    fig.subplots_adjust(**{**PLOT_MARGINS, "bottom": 0.16}, hspace=0.55)
    top, bottom = fig.subplots(2, 1, sharex=True)
    robots = np.arange(1, learner.n + 1)
    e = np.asarray(learner.expertise(model.trial), dtype=float)
    top.bar(robots, e, color=np.where(e >= 0, "#2ca02c", "#d62728"))
    top.set_ylabel("expertise", fontsize=9)
    top.set_title(
        f"Expertise (eq. 12, {learner.settings.expertise}) in trial {model.trial}", fontsize=10
    )
    bottom.bar(robots, np.asarray(learner.omega, dtype=float), color="#1f77b4")
    bottom.set_ylabel("team weight ω", fontsize=9)
    bottom.set_xlabel("robot")
    note = "" if learner.settings.table == "team" else " (unused: private tables)"
    bottom.set_title("Weights of the robots' tables in R" + note, fontsize=10)
    for ax in (top, bottom):
        ax.tick_params(labelsize=8)
    return fig


def _note(html: str) -> None:
    # not solara.Markdown: it loads mermaid from a CDN, which offline is an error
    solara.HTML(tag="div", unsafe_innerHTML=html, style="margin: 4px 0")


@solara.component
def RulesTable(model: PursuitModel) -> None:
    """The shared rules repository R, refreshed after every step."""
    update_counter.get()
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
        solara.DataFrame(frame, items_per_page=15)


@solara.component
def TargetsAndExpertise(model: PursuitModel) -> None:
    """The knowledge base K, and the robots' expertise and team weights."""
    update_counter.get()
    with solara.Column(style={"overflow": "auto", "height": "100%"}):
        frame = targets_frame(model)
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
        fig = expertise_figure(model)
        if fig is None:
            _note(
                f"<code>{model.algorithm}</code> learns one shared table: no per-robot expertise."
            )
        else:
            solara.FigureMatplotlib(fig, format="png")


def knowledge_bytes(model: PursuitModel) -> bytes:
    """The model's knowledge as a knowledge file (docs/knowledge-format.md), for download.

    Load it with ``SharedKnowledge.load`` or pass its path as ``PursuitModel(knowledge=...)``.
    """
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


@solara.component
def CompareControls(model: PursuitModel) -> None:
    """Buttons that step the two models together, and the improved model's arena."""
    playing = solara.use_reactive(False)
    per_tick = solara.use_reactive(1)

    def build_first() -> None:
        if pair.value is None:
            pair.value = Pair.like(model)

    solara.use_effect(build_first, [])
    current = pair.value

    def advance() -> None:
        for _ in range(per_tick.value):
            current.step()
        pair_tick.value += 1

    def play() -> None:
        while playing.value and current is not None and current.running:
            advance()
            time.sleep(0.05)
        playing.value = False

    solara.lab.use_task(play, dependencies=[playing.value, current], prefer_threaded=True)

    def renew() -> None:
        playing.value = False
        pair.value = Pair.like(model)
        pair_tick.value += 1

    pair_tick.get()
    if current is None:
        solara.Text("Building the pair ...")
        return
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
    title = (
        f"{model.algorithm} · trial {model.trial} · step {model.trial_step}"
        f" · {model.n_surrounded}/{model.n_preys} surrounded"
    )
    fig = arena_figure(
        model,
        circles=show_circles.value,
        modes=show_modes.value,
        targets=show_targets.value,
        size=5.0,
        title=title,
    )
    solara.FigureMatplotlib(fig, format="png")


@solara.component
def CompareConventional(model: PursuitModel) -> None:
    """The conventional model's arena."""
    pair_tick.get()
    if pair.value is not None:
        _CompareArena(pair.value.models["conventional"])


@solara.component
def CompareSearching(model: PursuitModel) -> None:
    """Searching predators of both models against steps (Figure 4a against 4b)."""
    pair_tick.get()
    if pair.value is None:
        return
    fig = Figure(figsize=(5.6, 3.4), dpi=DPI)
    fig.subplots_adjust(**PLOT_MARGINS)
    ax = fig.add_subplot()
    for (name, m), colour in zip(pair.value.models.items(), ("#d62728", "#1f77b4"), strict=True):
        frame = m.datacollector.get_model_vars_dataframe()
        ax.plot(frame.index, frame["Searching"], color=colour, lw=0.9, label=f"{name} searching")
        ax.plot(
            frame.index,
            frame["Surrounded"],
            color=colour,
            lw=1.4,
            ls="--",
            label=f"{name} surrounded",
        )
    ax.set_xlabel("step")
    ax.set_ylabel("robots")
    ax.set_title("Searching predators and surrounded preys (Figure 4a vs 4b)", fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    solara.FigureMatplotlib(fig, format="png")


@solara.component
def CompareTrials(model: PursuitModel) -> None:
    """Execution time per trial of both models (Figure 6), redrawn when a trial finishes."""
    pair_tick.get()
    current = pair.value
    models = current.models if current is not None else {}
    done = tuple(m.trials_done for m in models.values())

    def draw() -> Figure | None:
        if not models:
            return None
        frames = {name: m.trials_frame() for name, m in models.items()}
        return trials_figure(frames, next(iter(models.values())).max_trial_steps)

    fig = solara.use_memo(draw, [current, done])
    if fig is not None:
        solara.FigureMatplotlib(fig, format="png", dependencies=[current, done])


# -- the page ------------------------------------------------------------------------------
COMPONENTS = [
    (ArenaView, 0),
    SEARCHING_PLOT,
    (TrialsPlot, 0),
    (RulesTable, 1),
    (TargetsAndExpertise, 1),
    make_plot_component(RULES_MEASURE, post_process=RULES_TITLE, page=1),
    (SettingsTable, 1),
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
    )


page = Page()
