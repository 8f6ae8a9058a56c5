"""The foraging model's Solara app: ``solara run models/foraging/app.py``.

The grid (food in green, the nest in brown, robots in blue, orange while they carry food and
ringed while K guides them), the team's curves, and every parameter as an input made from the
model's parameter table.
"""

from __future__ import annotations

import solara
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from mesa.visualization import SolaraViz, make_plot_component
from mesa.visualization.utils import update_counter

from models.foraging import PARAMETERS, ForagingModel
from seqq.toolkit import model_params

#: Slider ranges for a page (the table allows far larger teams and grids).
RANGES = {
    "n_robots": (1, 60, 1),
    "width": (10, 60, 1),
    "height": (10, 60, 1),
    "n_patches": (1, 10, 1),
    "food_per_cell": (1, 10, 1),
    "reward_approach": (-1.0, 1.0, 0.05),
    "reward_away": (-1.0, 1.0, 0.05),
    "reward_pickup": (0.0, 5.0, 0.1),
    "reward_deliver": (0.0, 5.0, 0.1),
    "n_trials": (1, 200, 1),
    "max_trial_steps": (50, 2000, 50),
    "share_every": (1, 20, 1),
    "epsilon_decay": (0.5, 1.0, 0.01),
    "seed": (0, 1000, 1),
}


@solara.component
def Grid(model: ForagingModel) -> None:  # noqa: N802 (a component, named as Solara names them)
    """The grid: food, the nest and the robots."""
    update_counter.get()
    figure = Figure(figsize=(4.4, 4.6))
    ax = figure.subplots()
    ax.imshow(
        model.food.T, origin="lower", cmap="Greens", vmin=0, vmax=model.food_per_cell,
        extent=(-0.5, model.width - 0.5, -0.5, model.height - 0.5),
    )  # fmt: skip
    r = model.nest_radius
    nx, ny = model.nest
    ax.add_patch(
        Rectangle((nx - r - 0.5, ny - r - 0.5), 2 * r + 1, 2 * r + 1, fill=False,
                  edgecolor="saddlebrown", linewidth=2.5)
    )  # fmt: skip
    xs = [robot.cell.coordinate[0] for robot in model.robots]
    ys = [robot.cell.coordinate[1] for robot in model.robots]
    colours = ["darkorange" if robot.carrying else "royalblue" for robot in model.robots]
    edges = ["black" if robot.mode == "guided" else "white" for robot in model.robots]
    ax.scatter(xs, ys, c=colours, edgecolors=edges, s=70, linewidths=1.5, zorder=3)
    ax.set_xlim(-0.5, model.width - 0.5)
    ax.set_ylim(-0.5, model.height - 0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(
        f"trial {model.trial}, step {model.trial_step}: {model.delivered} of "
        f"{model.food_total} home, {model.n_targets} patches in K",
        fontsize=9,
    )
    solara.FigureMatplotlib(figure)


model = ForagingModel(seed=1)
page = SolaraViz(
    model,
    components=[
        Grid,
        make_plot_component(["Carrying", "Searching", "Targets"]),
        make_plot_component(["Delivered", "FoodLeft"]),
    ],
    model_params=model_params(PARAMETERS, RANGES),
    name="Foraging: robots learning to bring food home",
)
