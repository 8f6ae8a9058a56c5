"""A model per browser session, stepped under a lock: :class:`AppModel`, :func:`make_page`."""

# ruff: noqa: N802 - Solara components are named like classes, as in Mesa

from __future__ import annotations

import concurrent.futures
import functools
import os
import sys
import threading
from collections.abc import Callable, Mapping, Sequence
from contextlib import AbstractContextManager, nullcontext
from typing import Any

import mesa
import pandas as pd
import solara
import solara.lab
from mesa.visualization.solara_viz import ModelController
from mesa.visualization.utils import update_counter

from seqq.lifetime import release_model
from seqq.toolkit.app import from_text, initial_values
from seqq.toolkit.viz.controls import NumberInput, ParameterInputs, WarmStart
from seqq.toolkit.viz.trails import Trails

__all__ = [
    "AppModel",
    "Pages",
    "aligned",
    "make_page",
    "note",
    "reading",
    "scrolling",
    "show",
    "untraced",
]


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


#: Where :func:`untraced` makes figures: one thread, outside Solara's tracing.
_DRAWER = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="seqq-draw")


def untraced(make: Callable[..., Any], *args: Any) -> Any:
    """``make(*args)``, in a thread that Python does not trace.

    Under "Use Threads", Mesa redraws the page from a ``solara.use_thread`` thread, which
    traces every line of Python so that it can be cancelled: a frame of 2,400 robots took 17
    ms there against 7 ms untraced (docs/app.md). Making it in a plain thread, while the
    redraw waits, costs a hand-over of well under a millisecond.
    """
    if sys.gettrace() is None:
        return make(*args)
    return _DRAWER.submit(make, *args).result()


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
        stepped: A condition of :attr:`lock`, notified after every step and every
            :meth:`changed`: the page's live parts (:func:`~seqq.toolkit.viz.live.use_live`)
            wait on it.
        changes: How many steps and :meth:`changed` calls there have been.
        trails: The agents' last positions, recorded after every step while the page's
            trails are on.
    """

    PARAMETERS: Mapping[str, Any]
    datacollector: mesa.DataCollector

    def __init__(self, **kwargs: Any) -> None:
        self.lock = threading.RLock()
        self.stepped = threading.Condition(self.lock)
        self.changes = 0
        self.trails = Trails()
        super().__init__(**from_text(type(self).PARAMETERS, kwargs))
        self.datacollector.__class__ = _snapshot_class(type(self.datacollector))

    #: The error of the step that failed (one line), or None; the run stops there.
    step_error: str | None = None

    def step(self) -> None:
        """One step of the model, holding :attr:`lock`; then the trails' record.

        A step that raises stops the run (``running`` False) and leaves its one-line message
        in :attr:`step_error`, which the page shows under the step counter: Mesa's Step
        button would otherwise replace the whole page with the traceback.
        """
        with self.lock:
            try:
                super().step()
            except Exception as exc:  # the task's own mistake: the page says it
                self.step_error = f"error in step {self.steps}: {' '.join(str(exc).split())}"
                self.running = False
                print(f"seqq app: {self.step_error}", file=sys.stderr)
            else:
                self.trails.record(self)
            self.changes += 1
            self.stepped.notify_all()

    def changed(self) -> None:
        """Redraw the page's live parts: the model was changed outside a step.

        A control of the app's own that edits the model (removes an agent, moves a target)
        calls it, as Mesa's ``force_update`` redraws the page.
        """
        with self.lock:
            self.changes += 1
            self.stepped.notify_all()

    def __getstate__(self) -> dict:
        state = dict(super().__getstate__())
        del state["lock"], state["stepped"]  # a lock does not pickle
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
        self.stepped = threading.Condition(self.lock)
        self.datacollector.__class__ = _snapshot_class(type(self.datacollector))


def reading(model: Any) -> AbstractContextManager:
    """Hold ``model``'s lock while a component reads it (no lock: a plain model)."""
    return getattr(model, "lock", None) or nullcontext()


#: Mesa's controller settings: ``name -> (label, min, max, step)`` of its sliders.
CONTROLS = {
    "play": ("Play interval (ms)", 1, 500, 1),
    "render": ("Render interval (steps)", 1, 100, 2),
}
#: A page's first item (the world) takes three fifths of the width, the others stack in the
#: rest; below 960 px they all stack.
LEAD, REST = "flex: 3 1 520px; min-width: 0", "flex: 2 1 420px; min-width: 0"


@solara.component
def Controls(
    model: solara.Reactive,
    values: solara.Reactive[dict],
    play: solara.Reactive[int],
    render: solara.Reactive[int],
    threads: solara.Reactive[bool],
) -> None:
    """Mesa's controller (Reset, Play/Pause, Step) with its intervals, each value shown."""
    for key, reactive in (("play", play), ("render", render)):
        label, low, high, step = CONTROLS[key]
        spec = {"type": "SliderInt", "min": low, "max": high, "step": step}

        def set_value(value: int, reactive: solara.Reactive = reactive, label: str = label,
                      low: int = low) -> str | None:  # fmt: skip
            if value < low:
                return f"{label} must be at least {low}, actual value: {value}"
            reactive.value = value
            return None

        NumberInput(label, reactive.value, set_value, spec)
    shown = solara.use_ref(None)

    def let_go() -> None:
        # a Reset or a warm start builds a new model: let the one before go (seqq.lifetime)
        if shown.current is not None and shown.current is not model.value:
            release_model(shown.current)
        shown.current = model.value

    solara.use_effect(let_go, [model.value])
    solara.Checkbox(label="Use Threads", value=threads)
    ModelController(
        model,
        model_parameters=values,
        play_interval=play,
        render_interval=render,
        use_threads=threads,
    )


@solara.component
def Pages(pages: Mapping[str, Sequence[Callable]], model: Any) -> None:
    """Named tabs: the first component on the left, the others beside it (the open tab only).

    The tab bar is Vuetify's, and the open page is drawn below it by this component, not in a
    Vuetify tab item: ``solara.lab.Tabs`` puts a page inside its bar with ipyvuetify 3 (Mesa
    3.4 and later), and Vuetify 2 and 3 name their tab items differently.
    """
    titles = list(pages)
    index, set_index = solara.use_state(0)
    open_index = min(max(int(index or 0), 0), len(titles) - 1)
    with solara.v.Tabs(v_model=open_index, on_v_model=set_index):
        for title in titles:
            solara.v.Tab(children=[title])
    lead, *rest = pages[titles[open_index]]
    solara.Style(TABLE_CSS)  # for the pages' scrolling() columns
    with solara.Row(gap="12px", style={"flex-wrap": "wrap", "margin-top": "12px"}):
        with solara.Div(style=LEAD):
            lead(model)
        with solara.Column(gap="12px", style=REST):
            for part in rest:
                part(model)


@solara.component
def ShowSteps(model: Any) -> None:
    """The model's step, as "Step: N" (Mesa 3.3's counter; from 3.4 Mesa's shows its clock)."""
    update_counter.get()
    solara.Text(f"Step: {model.steps}")


@solara.component
def ShowRunState(model: Any) -> None:
    """Under the counter: the error that stopped the run, or that the run is over."""
    update_counter.get()
    error = getattr(model, "step_error", None)
    if error:
        solara.Error(error, dense=True, classes=["seqq-step-error"])
    elif not getattr(model, "running", True):
        solara.Info("The run is over: its last trial has ended. Reset starts a new one.",
                    dense=True, classes=["seqq-run-over"])  # fmt: skip


#: Seconds between two looks at a shown notice (:func:`ShowNotice`).
NOTICE_POLL = 1.0


@solara.component
def ShowNotice(model: Any, notice: Callable[[Any], str | None]) -> None:
    """``notice(model)`` as a warning while it returns text.

    Asked again after every step and, while it shows, every :data:`NOTICE_POLL` seconds in a
    thread, so that a notice whose cause ends between steps (a compile in the background)
    goes without a step.
    """
    update_counter.get()
    text = notice(model)

    def until_gone(cancel: threading.Event) -> None:
        while text and not cancel.wait(NOTICE_POLL):
            if not notice(model):
                return  # the thread's end draws the component again: no notice

    solara.use_thread(until_gone, dependencies=[model, text])
    if text:
        solara.Warning(text, dense=True, classes=["seqq-notice"])


def make_page(
    model_class: type,
    *,
    pages: Mapping[str, Sequence[Callable]],
    model_params: Mapping[str, Any],
    name: str,
    use_threads: bool = True,
    notice: Callable[[Any], str | None] | None = None,
) -> Callable:
    """The app's page: Mesa's controller in the sidebar, named pages, a model per session.

    Mesa 3.3's ``SolaraViz`` numbers its pages ("Page 0") and its sliders show no value, so the
    page is built from Solara and Mesa's own ``ModelController``: Step, Play, Pause, Reset
    and the intervals behave as in ``SolaraViz``. The counter is :func:`ShowSteps`.

    Args:
        model_class: Built from the inputs' starting values (best an :class:`AppModel`).
        pages: ``title -> components``, each called with the model and redrawn as it steps.
        model_params: The sidebar's inputs (``seqq.toolkit.model_params``).
        name: The page's title.
        use_threads: Mesa's "Use Threads", ticked (default): Play steps on time while the
            page is drawn in another thread (a redraw takes 10-20 ms); unticked, each step
            waits for its redraw (docs/app.md).
        notice: ``notice(model)`` is text to show under the step counter (say, that the
            next step will take long), or None; asked on every redraw and, while it shows,
            every second from a thread, so it must be cheap and must not wait for a step.

    Returns:
        A component ``Page(model=None)``; a given (reactive) model replaces the session's own.
    """

    @solara.component
    def Page(model: solara.Reactive | None = None) -> None:
        start = solara.use_memo(lambda: initial_values(model_params), [])
        own = solara.use_reactive(solara.use_memo(lambda: model_class(**start), []))
        current = model if model is not None else own
        values = solara.use_reactive(start)  # the same object each time: it is not reset
        play, render = solara.use_reactive(100), solara.use_reactive(1)
        threads = solara.use_reactive(use_threads)
        solara.Title(name)  # the browser's tab
        with solara.AppBar():
            solara.AppBarTitle(name)
            solara.lab.ThemeToggle()
        with solara.Sidebar(), solara.Column():
            with solara.Card("Controls"):
                Controls(current, values, play, render, threads)
            with solara.Card("Information"):
                ShowSteps(current.value)
                ShowRunState(current.value)
                if notice is not None:
                    ShowNotice(current.value, notice)
            with solara.Card("Model parameters (on Reset)"):
                ParameterInputs(model_class, model_params, values)
            with solara.Card("Warm start"):
                WarmStart(current, values, model_class)
        Pages(pages, current.value)

    return Page


def show(content: str) -> Any:
    """Put HTML (an SVG figure) on the page; the element."""
    return solara.HTML(tag="div", unsafe_innerHTML=content)


def note(content: str) -> None:
    """A line of HTML text above a table or figure."""
    # not solara.Markdown: it loads mermaid from a CDN, which offline is an error
    solara.HTML(tag="div", unsafe_innerHTML=content, style="margin: 4px 0")


#: The class of :func:`scrolling`'s column, and what :data:`TABLE_CSS` makes of its tables.
TABLES = "seqq-tables"
#: Tables in a :func:`scrolling` column: narrower cells, and text that wraps where a column
#: is too narrow. Solara gives each cell Vuetify's ``text-no-wrap`` and ``text-truncate``,
#: which keep it on one line (R's eight weights pushed its last columns out of a laptop's
#: window); the second selector outranks Vuetify 2's ``.v-application .text-no-wrap``.
TABLE_CSS = f"""
.{TABLES} th, .{TABLES} td {{ padding: 0 8px !important; }}
.{TABLES} td, .{TABLES} td.text-no-wrap.text-truncate {{ white-space: normal !important; }}
"""


def scrolling() -> Any:
    """A column that scrolls when it is higher than most of the window (it keeps its height).

    Its tables are compact and wrap their text (:data:`TABLE_CSS`, which :func:`Pages` puts in).
    """
    return solara.Column(
        style={"overflow": "auto", "max-height": "85vh", "flex": "none"}, classes=[TABLES]
    )
