"""Parts of the page that follow the model's steps without redrawing the page: :func:`use_live`.

Mesa's controller redraws the page after a step by bumping a counter that every component
reading it re-renders on: reacton then runs each of those components again and diffs their
widgets, and every widget that changed sends a message. At 2,400 robots that cost about 31 ms
of the one interpreter per drawn frame, more than three steps (docs/app.md). A live part is
instead drawn by a thread of its own: it waits for the model's next step, makes the new
values of one widget under the model's lock and sets them on the widget at once, as one
message. reacton is not involved; the component re-renders only when its own inputs (the
display switches) change. When the model steps faster than the thread draws, the thread draws
the newest step and skips the others, as Mesa's drawing thread does.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
import weakref
from collections.abc import Callable, Mapping
from typing import Any

import solara

from seqq.toolkit.viz.session import reading, show

__all__ = ["Follower", "live_html", "settle", "use_live"]

LOG = logging.getLogger(__name__)
#: How often a follower looks at a model that does not announce its steps (an AppModel does).
POLL_SECONDS = 0.02

_FOLLOWERS: weakref.WeakSet[Follower] = weakref.WeakSet()


class Follower:
    """A thread that sets a widget's traits to ``make()`` after each step of ``model``.

    Args:
        model: The model followed. An :class:`~seqq.toolkit.viz.AppModel` wakes the thread
            when it has stepped (``model.stepped``); any other model is looked at every
            :data:`POLL_SECONDS`.
        widget: ``widget() -> the widget`` to set (None: not yet on the page).
        make: ``make() -> {trait: value}``, called under the model's lock.
        key: ``key(model) -> a value`` that changes when the widget should be redrawn
            (default: ``model.changes`` of an AppModel, which counts its steps and its
            ``changed()`` calls; else the step).
        period: At least this many seconds between two redraws (0: as fast as it can); a
            redraw put off is made when the period is over, so the newest step is shown.
    """

    def __init__(
        self,
        model: Any,
        widget: Callable[[], Any],
        make: Callable[[], Mapping[str, Any]],
        *,
        key: Callable[[Any], Any] | None = None,
        period: float = 0.0,
    ) -> None:
        self.model, self.widget, self.make = model, widget, make
        self.key = key or _changes
        self.period = period
        self.shown: Any = None  # the key of the state the widget shows
        self.drawn = 0  # redraws made
        # redraws asked for by refresh() and served: the first one comes at once
        self._asked, self._served = 1, 0
        self.error: Exception | None = None  # the last redraw's error (the first is logged)
        self._stop = threading.Event()
        self._busy = threading.Event()
        self._thread = threading.Thread(target=self._run, name="seqq-live", daemon=True)

    def start(self) -> Follower:
        """Start the thread; the follower itself."""
        _FOLLOWERS.add(self)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop the thread (it ends within one wait; a redraw under way is finished)."""
        self._stop.set()
        self._wake()
        _FOLLOWERS.discard(self)

    def refresh(self) -> None:
        """Redraw, even if the model has not changed (the widget may show something else).

        A redraw already under way does not count: it may have made its values before.
        """
        self._asked += 1
        self._wake()

    def _wake(self) -> None:
        stepped = getattr(self.model, "stepped", None)
        if stepped is not None and stepped.acquire(timeout=1.0):
            try:
                stepped.notify_all()
            finally:
                stepped.release()

    @property
    def pending(self) -> bool:
        """The model has moved on from what the widget shows, or a redraw is under way."""
        return self._busy.is_set() or (not self._stop.is_set() and self._changed())

    def _changed(self) -> bool:
        return self._asked != self._served or self.key(self.model) != self.shown

    def _wait(self) -> None:
        """Until the model has changed or the follower is stopped."""
        stepped = getattr(self.model, "stepped", None)
        if stepped is None:
            while not self._stop.is_set() and not self._changed():
                self._stop.wait(POLL_SECONDS)
            return
        with stepped:
            # the timeout only bounds a wait the stop's notify missed
            while not self._stop.is_set() and not self._changed():
                stepped.wait(0.5)

    def _run(self) -> None:
        last = -float("inf")
        while True:
            self._wait()
            if self._stop.is_set():
                return
            wait = last + self.period - time.monotonic()
            if wait > 0 and self._stop.wait(wait):
                return
            self._busy.set()
            asked = self._asked
            try:
                self._draw()
            except Exception as exc:  # a redraw that fails must not end the following
                self.shown = self.key(self.model)
                if self.error is None:
                    LOG.exception("a live part of the page failed to redraw; it goes on")
                self.error = exc
            finally:
                self._served = asked
                self._busy.clear()
            last = time.monotonic()

    def _draw(self) -> None:
        with reading(self.model):
            shown = self.key(self.model)
            values = self.make()
        widget = self.widget()
        if widget is not None:
            with widget.hold_sync():  # one message for all the traits
                for name, value in values.items():
                    setattr(widget, name, value)
        self.shown = shown
        self.drawn += 1


def _changes(model: Any) -> int:
    changes = getattr(model, "changes", None)
    return model.steps if changes is None else changes


def settle(timeout: float = 10.0) -> None:
    """Wait until every follower shows its model's newest state (for tests and scripts)."""
    deadline = time.monotonic() + timeout
    while any(f.pending for f in list(_FOLLOWERS)):
        if time.monotonic() > deadline:
            raise TimeoutError(f"the page's live parts did not catch up within {timeout} s")
        time.sleep(0.002)


def use_live(
    model: Any,
    element: Any,
    make: Callable[[], Mapping[str, Any]],
    *,
    key: Callable[[Any], Any] | None = None,
    period: float = 0.0,
) -> None:
    """Redraw ``element``'s widget after each step of ``model`` by a :class:`Follower`.

    Call it in a component, after making ``element`` with the values of the model as it is
    now: the element is rendered by reacton as usual (and again whenever the component
    re-renders), and between those renders the follower sets ``make()`` on its widget. The
    follower is started when ``model`` is first shown and stopped when it is replaced (Reset)
    or the component leaves the page; it redraws once when it starts and after every render
    of the component, so that the widget never keeps a step that reacton does not know of.
    """
    made = solara.use_ref(make)
    made.current = make  # the newest closure: it sees the newest switches
    widget, follower = solara.use_ref(None), solara.use_ref(None)

    def find() -> None:
        # an element equal to the one before keeps its widget under the earlier element
        with contextlib.suppress(KeyError):
            widget.current = solara.get_widget(element)
        if follower.current is not None:
            # reacton sets only the values that differ from its last render's, which may
            # equal this one's while the widget shows a later step (a Reset to the same seed)
            follower.current.refresh()

    solara.use_effect(find)  # after every render: the element may have a new widget

    def follow() -> Callable[[], None]:
        follower.current = Follower(
            model, lambda: widget.current, lambda: made.current(), key=key, period=period
        )
        return follower.current.start().stop

    solara.use_effect(follow, [model])


def live_html(
    model: Any,
    make: Callable[[], str],
    *,
    key: Callable[[Any], Any] | None = None,
    period: float = 0.0,
) -> None:
    """HTML (an SVG figure) made by ``make()`` when ``model`` is first shown, then by a follower.

    ``key`` and ``period`` as for :class:`Follower`. Call it in a component.
    """
    figure = show(solara.use_memo(make, [model]))
    use_live(model, figure, lambda: {"unsafe_innerHTML": make()}, key=key, period=period)
