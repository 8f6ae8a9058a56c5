"""The foraging model's Solara app: ``solara run models/foraging/app.py``.

Three named pages, built from :mod:`seqq.toolkit.viz` around Mesa's controller:

- **Grid.** The grid (food in green, the nest in brown, robots in blue, orange while they
  carry food and ringed in black while K guides them; the patches in K as dashed squares;
  optional trails), the team's curves and the execution time of each finished trial.
- **Knowledge.** The rules of R, the patches in K, each robot's expertise and the sharing
  weights, and the settings of the running model.
- **Compare.** ``improved`` and ``conventional`` on one seed, stepped together.

The sidebar has Mesa's controller, an input per parameter, made from the model's parameter
table, and the warm start from a knowledge file.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

from mesa.visualization.components import AgentPortrayalStyle

from models.foraging import PARAMETERS, ForagingModel
from seqq.toolkit import model_params, viz

__all__ = ["MODEL_PARAMS", "PORTRAYAL", "Page", "agent_portrayal", "page"]

FOOD, NEST = "#2ca02c", "saddlebrown"


@functools.cache  # one style per look: the world draws agents by look
def robot_style(carrying: bool, guided: bool) -> AgentPortrayalStyle:
    """A robot: blue, orange while it carries food; a black edge while K guides it."""
    return AgentPortrayalStyle(
        color="darkorange" if carrying else "royalblue",
        edgecolors="black" if guided else "white",
        marker="o",
        size=70,
        linewidths=1.5,
        zorder=3,
    )


def agent_portrayal(agent: Any, options: Mapping[str, bool]) -> AgentPortrayalStyle:
    """A robot, as :func:`robot_style` says."""
    return robot_style(agent.carrying, agent.mode == "guided")


def legend(options: Mapping[str, bool]) -> list[tuple[str, viz.Mark]]:
    """The robots' three looks, food and the nest."""
    return [
        ("empty-handed", viz.agent_mark(robot_style(False, False))),  # any mode but guided
        ("carrying food", viz.agent_mark(robot_style(True, False))),
        ("guided by K", viz.agent_mark(robot_style(False, True))),
        ("food", viz.swatch(FOOD)),
        ("nest", viz.swatch("white", NEST, 2.5)),
    ]


def layers(model: ForagingModel, options: Mapping[str, bool]) -> list[viz.Layer]:
    """Food, shaded by the units a cell holds, and the nest's outline."""
    (nx, ny), r = model.nest, model.nest_radius + 0.5
    nest = viz.box((nx - r, ny - r), (nx + r, ny + r), NEST, 2.5, "nest")
    return [viz.cells(model.food, FOOD, model.food_per_cell, "food"), nest]


def title(model: ForagingModel) -> str:
    """Trial, step, food home and patches in K."""
    return (
        f"{model.params['algorithm']} · trial {model.trial}/{model.n_trials} · step "
        f"{model.trial_step} · {model.delivered} of {model.food_total} home · "
        f"{model.n_targets} patches in K"
    )


PORTRAYAL = viz.Portrayal(
    agent_portrayal,
    legend=legend,
    layers=layers,
    title=title,
    switches={"targets": ("patches in K", True)},
    trail_colours={"forager": "royalblue"},
    name="grid",
    integer_ticks=True,
)
ROBOTS = viz.Chart(
    "Robots carrying food and searching; patches in K",
    {"Carrying": "darkorange", "Searching": "royalblue", "Targets": "#9467bd"},
    "robots, patches",
)
FOOD_CHART = viz.Chart("Food delivered and left", {"Delivered": NEST, "FoodLeft": FOOD}, "units")
COMPARISON = viz.Comparison(
    PORTRAYAL, viz.Chart("Food delivered and robots carrying", {"Delivered": "", "Carrying": ""})
)

#: Slider ranges for a page (the table allows far larger teams and grids).
RANGES = {
    "n_robots": (1, 60, 1), "width": (10, 60, 1), "height": (10, 60, 1),
    "n_patches": (1, 10, 1), "food_per_cell": (1, 10, 1), "reward_approach": (-1.0, 1.0, 0.05),
    "reward_away": (-1.0, 1.0, 0.05), "reward_pickup": (0.0, 5.0, 0.1),
    "reward_deliver": (0.0, 5.0, 0.1), "n_trials": (1, 200, 1),
    "max_trial_steps": (50, 2000, 50), "share_every": (1, 20, 1),
    "epsilon_decay": (0.5, 1.0, 0.01), "seed": (0, 1000, 1),
}  # fmt: skip
MODEL_PARAMS = model_params(PARAMETERS, RANGES)


class ForagingAppModel(viz.AppModel, ForagingModel):
    """:class:`ForagingModel` built from the app's inputs and stepped under a lock."""


Page = viz.model_page(
    ForagingAppModel,
    PORTRAYAL,
    [ROBOTS, FOOD_CHART],
    COMPARISON,
    model_params=MODEL_PARAMS,
    name="Foraging: robots learning to bring food home",
    world="Grid",
)
page = Page()
