"""A model per browser session, stepped under a lock: :class:`AppModel`, :func:`make_page`."""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import functools
import os
import threading
from collections.abc import Callable, Mapping, Sequence
from contextlib import AbstractContextManager, nullcontext
from typing import Any

import mesa
import pandas as pd
import solara
from mesa.visualization import SolaraViz

from seqq.toolkit.app import from_text, initial_values

__all__ = ["AppModel", "aligned", "make_page", "note", "reading", "scrolling", "show"]


# Reacton's own fast renderer (opt in with REACTON_FAST=1; reacton reads it for each new
# session) skips the parts of the page that did not change. The default renderer walks Mesa's
# whole sidebar, one input per parameter, on every step: a redraw took 18 ms instead of 4 on
# the project's machine, and too long for Mesa's drawing thread to show every step under load
# (docs/app.md). REACTON_FAST=0 in the environment keeps the default.
os.environ.setdefault("REACTON_FAST", "1")


class _Snapshots:
    """Frames that are consistent while another thread is collecting.

    Mesa's Play steps the model in a worker thread while the page renders; a row being
    appended column by column would otherwise give columns of different lengths.
    """

    def get_model_vars_dataframe(self) -> pd.DataFrame:
        return pd.DataFrame(aligned(self.model_vars))

    def get_table_dataframe(self, table_name: str) -> pd.DataFrame:
        return pd.DataFrame(aligned(self.tables[table_name]))


@functools.cache
def _snapshot_class(cls: type) -> type:
    return type(f"Snapshot{cls.__name__}", (_Snapshots, cls), {"__module__": __name__})


def aligned(columns: Mapping[str, Any]) -> dict[str, list]:
    """Copies of the columns cut to their common length (Play may be appending a row)."""
    copies = {name: list(values) for name, values in columns.items()}
    n = min((len(v) for v in copies.values()), default=0)
    return {name: v[:n] for name, v in copies.items()}


class AppModel:
    """A mixin for the app's model class: built from the app's inputs, stepped under a lock.

    ``class MyAppModel(AppModel, MyModel): pass``. Mesa's Reset builds ``type(model)(**inputs)``,
    so the conversion of typed text into numbers (:func:`~seqq.toolkit.app.from_text`, by the
    class's ``PARAMETERS``) lives here, and so does the thread safety: with Mesa's "Use
    Threads" the page is drawn in one thread while the model steps in another, so a step
    holds :attr:`lock` and so does every component reading the model (:func:`reading`); the
    collected data are read as consistent snapshots.

    Attributes:
        lock: Held for the whole of a step, and while the page reads the model.
    """

    PARAMETERS: Mapping[str, Any]
    datacollector: mesa.DataCollector

    def __init__(self, **kwargs: Any) -> None:
        self.lock = threading.RLock()
        super().__init__(**from_text(type(self).PARAMETERS, kwargs))
        self.datacollector.__class__ = _snapshot_class(type(self.datacollector))

    def step(self) -> None:
        """One step of the model, holding :attr:`lock`."""
        with self.lock:
            super().step()

    def __getstate__(self) -> dict:
        state = dict(super().__getstate__())
        del state["lock"]  # a lock does not pickle
        # pickled as the collector's own class, which a fresh process can import
        own = next(c for c in type(self.datacollector).__mro__ if not issubclass(c, _Snapshots))
        plain = state["datacollector"] = object.__new__(own)
        plain.__dict__.update(self.datacollector.__dict__)
        return state

    def __setstate__(self, state: dict) -> None:
        parent = getattr(super(), "__setstate__", None)
        if parent is None:
            self.__dict__.update(state)
        else:
            parent(state)
        self.lock = threading.RLock()
        self.datacollector.__class__ = _snapshot_class(type(self.datacollector))


def reading(model: Any) -> AbstractContextManager:
    """Hold ``model``'s lock while a component reads it (no lock: a plain model)."""
    return getattr(model, "lock", None) or nullcontext()


def make_page(
    model_class: type,
    *,
    components: Sequence[tuple[Callable, int]],
    model_params: Mapping[str, Any],
    name: str,
    use_threads: bool = True,
) -> Callable:
    """The app's page: Mesa's ``SolaraViz``, with a model of its own for each session.

    Args:
        model_class: Built from the inputs' starting values (best an :class:`AppModel`).
        components: ``(component, page)`` pairs, as ``SolaraViz`` takes them.
        model_params: The sidebar's inputs.
        name: The page's title.
        use_threads: Mesa's "Use Threads", ticked (default): Play steps on time while the
            page is drawn in another thread (a redraw takes 10-20 ms); unticked, each step
            waits for its redraw (docs/app.md).

    Returns:
        A component ``Page(model=None)``; a given (reactive) model replaces the session's own.
    """

    @solara.component
    def Page(model: solara.Reactive | None = None) -> None:
        own = solara.use_memo(lambda: model_class(**initial_values(model_params)), [])
        SolaraViz(
            model if model is not None else own,
            components=list(components),
            model_params=dict(model_params),
            name=name,
            use_threads=use_threads,
        )

    return Page


def show(content: str) -> None:
    """Put HTML (an SVG figure) on the page."""
    solara.HTML(tag="div", unsafe_innerHTML=content)


def note(content: str) -> None:
    """A line of HTML text above a table or figure."""
    # not solara.Markdown: it loads mermaid from a CDN, which offline is an error
    solara.HTML(tag="div", unsafe_innerHTML=content, style="margin: 4px 0")


def scrolling() -> Any:
    """A column that scrolls inside its grid cell."""
    return solara.Column(style={"overflow": "auto", "height": "100%"})
