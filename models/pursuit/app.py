"""The pursuit model in the browser: ``solara run models/pursuit/app.py`` (or ``seqq app``).

Mesa's ``SolaraViz`` with three pages, built from :mod:`seqq.toolkit.viz`:

- **Page 0, the run.** The arena in the style of the paper's Figure 3 (predators are asterisks,
  coloured by mode; preys are black dots, ringed green once surrounded; optional sensing
  circles and the targets of K), searching predators and surrounded preys against steps
  (Figure 4) and the execution time of each finished trial (Figure 6).
- **Page 1, the knowledge inspector.** The rules of R, the targets of K, each robot's
  expertise (eq. 12), the sharing weights (eq. 13) and the settings of the running model.
- **Page 2, side by side.** ``improved`` and ``conventional`` on one seed, stepped together.

The sidebar has one input per model parameter (:data:`models.pursuit.model.PARAMETERS`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from mesa.visualization.components import AgentPortrayalStyle

from models.pursuit.agents import Predator
from models.pursuit.model import PARAMETERS, PursuitModel
from seqq.toolkit import model_params, viz

__all__ = ["MODEL_PARAMS", "PORTRAYAL", "Page", "PursuitAppModel", "agent_portrayal", "page"]

#: Predator colour by mode when colouring by mode; otherwise every predator is red.
MODE_COLOURS = {"tracking": "#d62728", "guided": "#ff7f0e", "searching": "#8c8c8c"}
ASTERISK = (6, 2, 0)  # a six-armed asterisk, the paper's predator marker


def predator_style(mode: str | None = None) -> AgentPortrayalStyle:
    """A predator: an asterisk, coloured by ``mode`` (None: red, as in the paper)."""
    paint = "red" if mode is None else MODE_COLOURS[mode]
    return AgentPortrayalStyle(color=paint, marker=ASTERISK, size=110, linewidths=1.6, zorder=3)


PREY = AgentPortrayalStyle(color="black", marker="o", size=45, zorder=3)


def agent_portrayal(agent: Any, options: Mapping[str, bool]) -> AgentPortrayalStyle:
    """Predators as asterisks (red, or coloured by mode), preys as black dots (Figure 3)."""
    if isinstance(agent, Predator):
        return predator_style(agent.mode if options.get("modes", True) else None)
    return PREY


def legend(options: Mapping[str, bool]) -> list[tuple[str, viz.Mark]]:
    """The predators (by mode, or all red), the prey, the ring and the sensing circles."""
    modes = MODE_COLOURS if options["modes"] else {None: "predator"}
    rows = [(mode or "predator", viz.agent_mark(predator_style(mode))) for mode in modes]
    rows += [("prey", viz.agent_mark(PREY)), ("surrounded", viz.ring_mark)]
    return rows + [("sensing radius", viz.sensing_mark)] * options["circles"]


def layers(model: PursuitModel, frame: viz.Frame, options: Mapping[str, bool]) -> list[str]:
    """The sensing circles, cut at the walls, and a ring round every surrounded prey."""
    circles = viz.circles_svg(frame, map(viz.position, model.agents), model.sensing_radius)
    caught = [viz.position(prey) for prey in model.preys if prey.surrounded]
    rings = [viz.ring_svg(frame.x(x), frame.y(y)) for x, y in caught]
    return [circles] * options["circles"] + rings


def title(model: PursuitModel) -> str:
    """Algorithm, trial, step in the trial, preys surrounded and epsilon."""
    return (
        f"{model.algorithm} · trial {model.trial}/{model.n_trials} · step {model.trial_step}"
        f" · surrounded {model.n_surrounded}/{model.n_preys} · ε {model.epsilon:.3f}"
    )


PORTRAYAL = viz.Portrayal(
    agent_portrayal,
    legend=legend,
    layers=layers,
    title=title,
    switches={
        "circles": ("sensing circles", True),
        "modes": ("colour by mode", True),
        "targets": ("targets of K", True),
    },
    name="arena",
)


def team_size(model: PursuitModel) -> tuple[float, float]:
    """From 0 to a little over the larger team."""
    return 0, max(model.n_predators, model.n_preys) * 1.05


FIGURE4 = viz.Chart(
    "Searching predators and surrounded preys (Figure 4)",
    {"Searching": "#d62728", "S0": "#ff9896", "Surrounded": "black"},
    "robots",
    team_size,
)
COMPARED = viz.Chart(
    "Searching predators and surrounded preys (Figure 4a vs 4b)",
    {"Searching": "", "Surrounded": ""},  # a colour per algorithm, a dash per reporter
    "robots",
    team_size,
)
COMPARISON = viz.Comparison(PORTRAYAL, COMPARED, ("improved", "conventional"))

# -- the sidebar: short labels (a slider shares its row with its label), slider ranges ------
LABELS = {
    "n_predators": "predators", "n_preys": "preys", "alpha": "α learning rate",
    "gamma": "γ discount", "epsilon": "ε in trial 1", "epsilon_decay": "ε decay / trial",
    "epsilon_min": "ε minimum", "reward_approach": "reward: nearer",
    "reward_away": "reward: away", "n_trials": "trials", "max_trial_steps": "steps / trial max",
    "surround": "surround rule", "max_step": "predator step", "n_sectors": "sectors",
    "frame": "sector frame", "share_every": "WSS every n trials",
    "expertise": "expertise measure", "target_ttl": "target TTL (steps)",
    "closing_step": "closing step after the last trial",
    "knowledge": "warm start from knowledge file", "resume": "resume the saved run",
    "step_data": "per-step rows kept",
}  # fmt: skip
SLIDERS = {
    "n_predators": (1, 60, 1), "n_preys": (1, 12, 1), "width": (4.0, 30.0, 1.0),
    "height": (4.0, 30.0, 1.0), "sensing_radius": (0.1, 4.0, 0.1), "max_step": (0.1, 2.0, 0.1),
    "prey_step": (0.0, 2.0, 0.1), "min_distance": (0.0, 1.5, 0.05), "n_sectors": (2, 16, 1),
    "alpha": (0.0, 1.0, 0.01), "gamma": (0.0, 1.0, 0.01), "epsilon": (0.0, 1.0, 0.01),
    "epsilon_decay": (0.5, 1.0, 0.01), "epsilon_min": (0.0, 0.5, 0.01),
    "reward_approach": (-1.0, 1.0, 0.05), "reward_away": (-1.0, 1.0, 0.05),
    "n_trials": (1, 200, 1), "max_trial_steps": (10, 2000, 10), "share_every": (1, 20, 1),
    "impressibility": (0.0, 1.0, 0.05),
}  # fmt: skip
#: What a user reaches for first comes first.
ORDER = (
    "algorithm", "seed", "n_predators", "n_preys", "sensing_radius", "alpha", "gamma",
    "epsilon", "epsilon_decay", "epsilon_min", "reward_approach", "reward_away", "n_trials",
    "max_trial_steps", "surround", "width", "height", "max_step", "prey_step", "min_distance",
    "n_sectors", "frame", "share_every", "impressibility", "expertise", "body_radius",
    "target_ttl", "closing_step",
)  # fmt: skip
#: Mesa's ``model_params``: one input per model parameter; numbers without a slider are text.
MODEL_PARAMS = model_params(
    PARAMETERS, SLIDERS, leave_out=(), labels=LABELS, order=ORDER, text=True
)


def prey_number(model: PursuitModel, key: int) -> int:
    """A target of K is a prey: numbered from 1, as the paper numbers them."""
    return key - model.n_predators + 1


class PursuitAppModel(viz.AppModel, PursuitModel):
    """:class:`PursuitModel` built from the app's inputs and stepped under a lock."""


COMPONENTS = [
    (viz.make_world_component(PORTRAYAL), 0),
    (viz.make_chart_component(FIGURE4), 0),
    (viz.TrialsChart, 0),
    *viz.inspector_components(1, number=prey_number),
    *COMPARISON.components(2),
]
Page = viz.make_page(
    PursuitAppModel,
    components=COMPONENTS,
    model_params=MODEL_PARAMS,
    name="Pursuit: sequential Q-learning with knowledge sharing (Song et al. 2014)",
)
page = Page()
