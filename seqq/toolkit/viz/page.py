"""A model's whole app in one call: its world, charts, inspector and comparison on named pages."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from seqq.toolkit.viz.charts import Chart, TrialsChart, make_chart_component
from seqq.toolkit.viz.compare import Comparison
from seqq.toolkit.viz.inspector import inspector_components, target_number
from seqq.toolkit.viz.session import make_page
from seqq.toolkit.viz.world import Portrayal, make_world_component

__all__ = ["model_page"]


def model_page(
    model_class: type,
    portrayal: Portrayal,
    charts: Sequence[Chart],
    comparison: Comparison,
    *,
    model_params: Mapping[str, Any],
    name: str,
    world: str = "Arena",
    number: Callable[[Any, int], Any] = target_number,
    notice: Callable[[Any], str | None] | None = None,
) -> Callable:
    """The page every seqq model's app shows (:func:`~seqq.toolkit.viz.session.make_page`).

    - ``world`` (default "Arena"): the world drawn as ``portrayal`` says, the ``charts`` and
      the execution time of every finished trial (Figure 6);
    - "Knowledge": the inspector (K's targets named by ``number``);
    - "Compare": the ``comparison``;

    and ``notice`` (optional) under the step counter, as ``make_page`` says.
    """
    run = [make_world_component(portrayal), *map(make_chart_component, charts), TrialsChart]
    pages = {
        world: run,
        "Knowledge": inspector_components(number=number),
        "Compare": comparison.components(),
    }
    return make_page(model_class, pages=pages, model_params=model_params, name=name, notice=notice)
