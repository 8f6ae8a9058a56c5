"""The page's live parts (seqq.toolkit.viz.live): a thread per part follows the model's steps."""

from __future__ import annotations

import threading
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from types import SimpleNamespace

import pytest

pytest.importorskip("solara", reason="the app needs solara, one of seqq's dependencies")

import solara

from models.foraging import ForagingModel
from seqq.toolkit import viz
from seqq.toolkit.viz import live

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


class AppForaging(viz.AppModel, ForagingModel):
    """The foraging model as an app builds it."""


def _model(**kwargs) -> AppForaging:
    return AppForaging(n_robots=4, width=10, height=10, n_patches=2, seed=3, **kwargs)


class Box:
    """A stand-in widget: records the values set and the messages (one per hold_sync)."""

    def __init__(self) -> None:
        self.steps, self.messages = None, 0

    def hold_sync(self):
        box = self

        class Hold:
            def __enter__(self):
                return box

            def __exit__(self, *exc):
                box.messages += 1

        return Hold()


@contextmanager
def _following(model, box, make=None, **kwargs) -> Iterator[viz.live.Follower]:
    """A follower of ``model`` setting ``box`` (by default to the model's step), then stopped."""
    make = make or (lambda: {"steps": model.steps})
    follower = viz.live.Follower(model, lambda: box, make, **kwargs).start()
    try:
        yield follower
    finally:
        follower.stop()


def _wait_for(condition, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.002)


def test_a_follower_shows_each_step_of_an_app_model_in_one_message():
    model, box = _model(), Box()
    with _following(model, box) as follower:
        viz.live.settle()
        assert box.steps == 0 and follower.drawn == 1  # a first redraw when it starts
        for n in range(1, 4):
            model.step()
            viz.live.settle()
            assert box.steps == n == model.steps
        assert box.messages == follower.drawn == 4  # one message a redraw


def test_a_follower_redraws_on_changed_outside_a_step():
    model, box = _model(), Box()
    with _following(model, box) as follower:
        viz.live.settle()
        model.changed()
        viz.live.settle()
        assert follower.drawn == 2 and box.steps == 0


def test_a_follower_polls_a_model_that_does_not_announce_its_steps():
    model, box = SimpleNamespace(steps=0), Box()
    with _following(model, box):
        model.steps = 5
        viz.live.settle()
        assert box.steps == 5


def test_a_key_redraws_only_when_it_changes():
    model, box = _model(), Box()
    with _following(model, box, key=lambda m: m.steps // 3) as follower:
        viz.live.settle()
        for _ in range(2):
            model.step()
        viz.live.settle()
        assert follower.drawn == 1 and box.steps == 0
        model.step()
        viz.live.settle()
        assert follower.drawn == 2 and box.steps == 3


def test_a_period_spaces_the_redraws_and_the_newest_step_is_shown():
    model, box = _model(), Box()
    began = time.monotonic()
    with _following(model, box, period=0.3) as follower:
        for _ in range(5):  # within one period of the first redraw: one more, of the last
            model.step()
        viz.live.settle()
        assert time.monotonic() - began >= 0.3
        assert box.steps == 5 and follower.drawn == 2


def test_the_newest_step_is_drawn_when_steps_come_faster_than_redraws():
    model, box = _model(), Box()
    slow = threading.Event()

    def make() -> dict:
        slow.wait(0.05)  # a redraw of 50 ms
        return {"steps": model.steps}

    with _following(model, box, make) as follower:
        for _ in range(20):
            model.step()
        viz.live.settle()
        assert box.steps == 20 and follower.drawn < 20


def test_a_failed_redraw_is_logged_once_and_the_following_goes_on(caplog):
    model, box = _model(), Box()
    failing = [True]

    def make() -> dict:
        if failing[0]:
            raise ValueError("a portrayal's bug")
        return {"steps": model.steps}

    with _following(model, box, make) as follower:
        viz.live.settle()
        model.step()
        viz.live.settle()
        assert isinstance(follower.error, ValueError) and box.steps is None
        assert caplog.text.count("failed to redraw") == 1
        failing[0] = False
        model.step()
        viz.live.settle()
        assert box.steps == 2


def test_a_refresh_during_a_redraw_gets_a_redraw_of_its_own():
    model, box = _model(), Box()
    began, release = threading.Event(), threading.Event()

    def make() -> dict:
        began.set()
        release.wait(5)
        return {"steps": model.steps}

    with _following(model, box, make) as follower:
        try:
            assert began.wait(5)  # the first redraw is under way, its values not yet made
            follower.refresh()
            release.set()
            viz.live.settle()
            assert follower.drawn == 2
        finally:
            release.set()


def test_stop_ends_the_thread():
    model = _model()
    follower = viz.live.Follower(model, lambda: None, lambda: {}).start()
    follower.stop()
    follower._thread.join(2)
    assert not follower._thread.is_alive()
    assert follower not in live._FOLLOWERS


def test_a_redraw_waits_for_a_step_under_way():
    model, box = _model(), Box()
    with _following(model, box) as follower:
        viz.live.settle()
        with viz.session.reading(model):  # a step under way holds the lock
            model.changed()
            time.sleep(0.1)
            assert follower.drawn == 1
        viz.live.settle()
        assert follower.drawn == 2


def test_settle_names_a_part_that_does_not_catch_up():
    model, box = _model(), Box()
    stuck = threading.Event()
    with _following(model, box, lambda: (stuck.wait(5), {})[1]):
        try:
            with pytest.raises(TimeoutError, match=r"did not catch up within 0\.2 s"):
                viz.live.settle(0.2)
        finally:
            stuck.set()


def test_use_live_follows_the_model_and_a_new_model_gets_a_new_follower():
    model = solara.reactive(_model())

    @solara.component
    def Steps() -> None:  # noqa: N802 - a component, named as Solara's are
        m = model.value
        element = solara.HTML(tag="div", unsafe_innerHTML=str(m.steps))
        viz.live.use_live(m, element, lambda: {"unsafe_innerHTML": str(m.steps)})

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, rc = solara.render(Steps(), handle_error=False)
    try:
        widget = rc.find(solara.widgets.HTML).widget
        first = model.value
        for _ in range(2):
            first.step()
        viz.live.settle()
        assert widget.unsafe_innerHTML == "2"
        followers = {f.model for f in live._FOLLOWERS}
        assert first in followers
        model.value = _model()  # as Reset does: the same seed, so the same first element
        viz.live.settle()
        assert widget.unsafe_innerHTML == "0"  # which reacton alone would not send again
        _wait_for(lambda: first not in {f.model for f in live._FOLLOWERS})
        first.step()  # the old model is no longer followed
        model.value.step()
        viz.live.settle()
        assert widget.unsafe_innerHTML == "1"
    finally:
        rc.close()
    _wait_for(lambda: not any(f.model is model.value for f in live._FOLLOWERS))
