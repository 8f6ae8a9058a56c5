"""The pursuit model in the browser: ``solara run models/pursuit/app.py`` (or ``seqq app``).

Three named pages, built from :mod:`seqq.toolkit.viz` around Mesa's controller:

- **Arena.** The arena in the style of the paper's Figure 3 (predators are asterisks,
  coloured by mode; preys are black dots, ringed green once surrounded; optional sensing
  circles, the targets of K and each robot's trail), searching predators and surrounded
  preys against steps (Figure 4) and the execution time of each finished trial (Figure 6).
- **Knowledge.** The rules of R, the targets of K, each robot's expertise (eq. 12), the
  sharing weights (eq. 13) and the settings of the running model.
- **Compare.** ``improved`` and ``conventional`` on one seed, stepped together.

The sidebar has Mesa's controller, one input per model parameter
(:data:`models.pursuit.model.PARAMETERS`) and the warm start from a knowledge file.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

import numpy as np
from mesa.visualization.components import AgentPortrayalStyle

from models.pursuit.agents import Predator
from models.pursuit.fast import MODES, will_compile
from models.pursuit.model import PARAMETERS, PursuitModel
from models.pursuit.warmup import wait_for_background, warm_up_in_background
from seqq.toolkit import model_params, viz

__all__ = [
    "COMPILE_NOTICE",
    "MODEL_PARAMS",
    "PORTRAYAL",
    "Page",
    "PursuitAppModel",
    "agent_portrayal",
    "compile_notice",
    "page",
]

#: Predator colour by mode when colouring by mode; otherwise every predator is red.
MODE_COLOURS = {"tracking": "#d62728", "guided": "#ff7f0e", "searching": "#8c8c8c"}
ASTERISK = (6, 2, 0)  # a six-armed asterisk, the paper's predator marker


@functools.cache  # one style per look: the world draws agents by look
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


def looks(model: PursuitModel, options: Mapping[str, bool]) -> list[tuple[Any, np.ndarray]]:
    """:func:`agent_portrayal` for every robot at once (2,400 calls took 6 ms a frame).

    The modes come from :meth:`PursuitModel.mode_codes` (on either engine).
    """
    agents, _, names = viz.located(model)
    kinds = np.asarray(names)
    predators = np.flatnonzero(kinds == "predator")
    preys = (PREY, np.flatnonzero(kinds == "prey"))
    if not options.get("modes", True):
        return [(predator_style(None), predators), preys]
    rows = np.fromiter((agents[i].index for i in predators), dtype=int, count=len(predators))
    codes = model.mode_codes(rows)
    groups = [(predator_style(mode), predators[codes == c]) for c, mode in enumerate(MODES)]
    return [group for group in groups if len(group[1])] + [preys]


def legend(options: Mapping[str, bool]) -> list[tuple[str, viz.Mark]]:
    """The predators (by mode, or all red), the prey, the ring and the sensing circles."""
    modes = MODE_COLOURS if options["modes"] else {None: "predator"}
    rows = [(mode or "predator", viz.agent_mark(predator_style(mode))) for mode in modes]
    rows += [("prey", viz.agent_mark(PREY)), ("surrounded", viz.ring_mark)]
    return rows + [("sensing radius", viz.sensing_mark)] * options["circles"]


def layers(model: PursuitModel, options: Mapping[str, bool]) -> list[viz.Layer]:
    """The sensing circles, cut at the walls, and a ring round every surrounded prey."""
    rings = viz.rings(viz.position(prey) for prey in model.preys if prey.surrounded)
    if not options["circles"]:
        return [rings]
    return [viz.circles(viz.located(model)[1], model.sensing_radius), rings]


def targets(model: PursuitModel) -> np.ndarray:
    """The targets of K (:meth:`PursuitModel.target_positions`: no copy of the learning state)."""
    return model.target_positions()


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
    targets=targets,
    looks=looks,
    trail_colours={"predator": "#d62728", "prey": "black"},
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

#: The sliders' spans where the table's range is too wide for one (a value outside can be typed).
SLIDERS = {
    "n_predators": (1, 2000, 1), "n_preys": (1, 400, 1), "width": (4.0, 100.0, 1.0),
    "height": (4.0, 100.0, 1.0), "sensing_radius": (0.1, 4.0, 0.1), "max_step": (0.1, 2.0, 0.1),
    "prey_step": (0.0, 2.0, 0.1), "min_distance": (0.0, 1.5, 0.05),
    "reward_approach": (-1.0, 1.0, 0.05), "reward_away": (-1.0, 1.0, 0.05),
    "n_trials": (1, 200, 1), "max_trial_steps": (10, 2000, 10), "share_every": (1, 20, 1),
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
MODEL_PARAMS = model_params(PARAMETERS, SLIDERS, order=ORDER, text=True)


def prey_number(model: PursuitModel, key: int) -> int:
    """A target of K is a prey: numbered from 1, as the paper numbers them."""
    return key - model.n_predators + 1


#: What the page says while the fast engine is not compiled yet.
COMPILE_NOTICE = (
    "The fast engine compiles (numba) once per machine: about 1 to 4 minutes, started when "
    "this page first showed. Until it is done, Step and Play wait for it; numba keeps it on "
    "disk for every later run (python -m models.pursuit.warmup compiles it ahead)."
)


def compile_notice(model: PursuitModel) -> str | None:
    """:data:`COMPILE_NOTICE` while the model's next step would compile its kernel, else None.

    The first time it says so, it starts that compile in a process of its own
    (:func:`~models.pursuit.warmup.warm_up_in_background`), which the app's steps wait for, so
    that the user's first step waits less or not at all.
    """
    if model.engine != "fast" or not will_compile():
        return None
    warm_up_in_background()
    return COMPILE_NOTICE


class PursuitAppModel(viz.AppModel, PursuitModel):
    """:class:`PursuitModel` built from the app's inputs and stepped under a lock."""

    def step(self) -> None:
        """A step, after the engine's background compile if one runs (:func:`compile_notice`)."""
        wait_for_background()  # before the lock: the page draws meanwhile
        super().step()


Page = viz.model_page(
    PursuitAppModel,
    PORTRAYAL,
    [FIGURE4],
    COMPARISON,
    model_params=MODEL_PARAMS,
    name="Pursuit: robots learning to surround preys",  # fits the app bar of a laptop
    number=prey_number,
    notice=compile_notice,
)
page = Page()
