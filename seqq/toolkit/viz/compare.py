"""Two algorithms on one seed and one set of settings, stepped together: :class:`Comparison`."""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import secrets
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import solara
import solara.lab

from seqq.toolkit.viz.charts import DASHES, MODEL_COLOURS, Chart, collected, trials_svg
from seqq.toolkit.viz.session import reading, show
from seqq.toolkit.viz.svg import (
    Series,
)
from seqq.toolkit.viz.world import Portrayal, draw_world

__all__ = ["COMPARE_WORLD_PX", "STEPS_PER_TICK", "Comparison", "Pair"]


@dataclass
class Pair:
    """The models of the comparison page, one per algorithm, from the same settings and seed."""

    models: dict[str, Any]
    seed: int

    @classmethod
    def like(cls, model: Any, algorithms: Sequence[str]) -> Pair:
        """``algorithms`` with ``model``'s settings; its seed, or a fresh one if it has none."""
        seed = model.params["seed"]
        if seed is None:
            seed = secrets.randbelow(2**31)
        params = {**model.params, "seed": seed}
        return cls({a: type(model)(**{**params, "algorithm": a}) for a in algorithms}, seed)

    def step(self) -> None:
        """One step of each model that is still running."""
        for m in self.models.values():
            if m.running:
                m.step()

    @property
    def running(self) -> bool:
        """True while any model still runs."""
        return any(m.running for m in self.models.values())


#: Steps per click (and per tick of play) on the comparison page.
STEPS_PER_TICK = [1, 5, 25, 100]
#: The comparison page's worlds are at most this high (pixels), so that both fit a window.
COMPARE_WORLD_PX = 420


class Comparison:
    """A page of two (or more) algorithms built with the running model's settings and seed.

    Args:
        portrayal: How the worlds are drawn.
        chart: Its reporters are drawn for every model, a colour per model and a dash per
            reporter; its title is the chart's.
        algorithms: The algorithms compared; the first two worlds are shown.

    Attributes:
        pair: The per-session :class:`Pair` (it outlives switching tabs).
        tick: Bumped when the pair steps or is renewed.
    """

    def __init__(
        self,
        portrayal: Portrayal,
        chart: Chart,
        algorithms: Sequence[str] = ("improved", "conventional"),
    ) -> None:
        self.portrayal = portrayal
        self.chart = chart
        self.algorithms = tuple(algorithms)
        self.pair: solara.Reactive[Pair | None] = solara.reactive(None)
        self.tick = solara.reactive(0)

    def components(self) -> list[Callable]:
        """The controls with the first world, the second world, the chart and the trials."""
        return [self._controls(), self._second(), self._chart(), self._trials()]

    def _world(self, legend: bool = True) -> Callable:
        portrayal, tick = self.portrayal, self.tick

        @solara.component
        def CompareWorld(model: Any) -> None:
            tick.get()
            with reading(model):
                draw_world(model, portrayal, COMPARE_WORLD_PX, legend=legend)

        return CompareWorld

    def _controls(self) -> Callable:
        this, world = self, self._world()

        @solara.component
        def CompareControls(model: Any) -> None:
            playing = solara.use_reactive(False)
            per_tick = solara.use_reactive(1)
            if this.pair.value is None:
                # built while rendering, not in an effect: a first pass without the pair
                # would make widgets that the browser is asked to show and to close at once,
                # and sometimes it fails ("widget model not found")
                this.pair.value = Pair.like(model, this.algorithms)
            current = this.pair.value

            def advance() -> None:
                for _ in range(per_tick.value):
                    current.step()
                this.tick.value += 1

            def play() -> None:
                while playing.value and current.running:
                    advance()
                    time.sleep(0.05)
                playing.value = False

            solara.lab.use_task(play, dependencies=[playing.value, current], prefer_threaded=True)

            def renew() -> None:
                playing.value = False
                this.pair.value = Pair.like(model, this.algorithms)
                this.tick.value += 1

            this.tick.get()
            steps = next(iter(current.models.values())).steps
            idle = not current.running
            with solara.Column(gap="2px"):
                with solara.Row(gap="6px", style={"align-items": "center", "flex-wrap": "wrap"}):
                    solara.Button("New pair", color="primary", on_click=renew, small=True)
                    solara.Button(
                        "❚❚" if playing.value else "▶",
                        color="primary",
                        small=True,
                        on_click=lambda: playing.set(not playing.value),
                        disabled=idle,
                    )
                    solara.Button(
                        "Step both",
                        color="primary",
                        on_click=advance,
                        small=True,
                        disabled=playing.value or idle,
                    )
                # on a line of its own: wrapped under the buttons, it covered their shadows
                with solara.Row(gap="8px", style={"align-items": "center", "margin-top": "4px"}):
                    solara.Text("Steps per click")
                    solara.ToggleButtonsSingle(value=per_tick, values=STEPS_PER_TICK, dense=True)
                solara.Text(f"Seed {current.seed}, step {steps}")
                world(current.models[this.algorithms[0]])

        return CompareControls

    def _second(self) -> Callable:
        this, world = self, self._world(legend=False)  # the first world's legend is its too

        @solara.component
        def CompareSecond(model: Any) -> None:
            this.tick.get()
            if this.pair.value is not None:
                world(this.pair.value.models[this.algorithms[1]])

        return CompareSecond

    def _chart(self) -> Callable:
        this = self

        @solara.component
        def CompareChart(model: Any) -> None:
            this.tick.get()
            if this.pair.value is None:
                return
            series = []
            models = this.pair.value.models
            for (name, m), paint in zip(models.items(), MODEL_COLOURS, strict=False):
                with reading(m):
                    steps, columns = collected(m, this.chart.reporters)
                for reporter, dash in zip(this.chart.reporters, DASHES, strict=False):
                    label, width = f"{name} {reporter.lower()}", 1.3 if dash is None else 2
                    series.append(Series(label, steps, columns[reporter], paint, dash, width))
            show(this.chart.svg(next(iter(models.values())), series))

        return CompareChart

    def _trials(self) -> Callable:
        this = self

        @solara.component
        def CompareTrials(model: Any) -> None:
            this.tick.get()
            if this.pair.value is None:
                return
            models = this.pair.value.models
            frames = {}
            for name, m in models.items():
                with reading(m):
                    frames[name] = m.trials_frame()
            show(trials_svg(frames, next(iter(models.values())).max_trial_steps))

        return CompareTrials
