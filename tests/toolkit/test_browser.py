"""The Solara app in a real headless Chromium, served on 127.0.0.1.

Needs Debian's ``chromium`` on the PATH (or ``SEQQ_CHROMIUM`` naming the executable), the
``playwright`` package and the offline Solara asset
cache, which the ``assets`` fixture builds with ``scripts/solara-assets`` when it is missing.
Without Chromium the tests are skipped, unless ``SEQQ_REQUIRE_BROWSER=1`` (as in CI), when they
fail. The server is ``benchmarks.app_fps.serve``, the one the speed benchmark measures; it
is always stopped, by its own process group.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from benchmarks import app_fps
from benchmarks.app_fps import FLAGS, serve, set_size, type_value, typed

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]
APP = app_fps.APP
CACHE = app_fps.CACHE
ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = Path(app_fps.CHROMIUM)
STEP_TEXT = re.compile(r"^Step: (\d+)$")


def _missing(reason: str) -> None:
    """Skip, or fail when the browser test is required (CI sets SEQQ_REQUIRE_BROWSER=1)."""
    if os.environ.get("SEQQ_REQUIRE_BROWSER") == "1":
        pytest.fail(f"{reason} (SEQQ_REQUIRE_BROWSER=1)")
    pytest.skip(reason)


@pytest.fixture(scope="module")
def assets() -> Path:
    """The offline Solara asset cache, built on first use."""
    if not (CACHE / ".built").is_file():
        if shutil.which("npm") is None:
            _missing("npm is needed to build the Solara asset cache (apt-get install -y npm)")
        subprocess.run([str(ROOT / "scripts" / "solara-assets"), str(CACHE)], check=True,
                       timeout=600)  # fmt: skip
    return CACHE


@pytest.fixture(scope="module")
def server(assets: Path):
    """``solara run`` on a free port; yields the URL; always stopped by its process group.

    The same server as ``benchmarks/app_fps.py`` measures (``--production``: no reloading
    when files change under the server).
    """
    pytest.importorskip("solara", reason="the app needs solara, one of seqq's dependencies")
    if not CHROMIUM.exists():
        _missing(f"{CHROMIUM} is missing (apt-get install -y chromium)")
    with serve(APP, assets) as url:
        yield url


@pytest.fixture(scope="module")
def browser(server: str):
    sync_api = pytest.importorskip("playwright.sync_api", reason="pip install playwright")
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=FLAGS, headless=True)
        try:
            yield chromium
        finally:
            chromium.close()


class Session:
    """One browser context on the app, recording console errors and uncaught exceptions."""

    def __init__(self, browser, url: str, width: int = 1600) -> None:
        self.context = browser.new_context(viewport={"width": width, "height": 1150})
        self.page = self.context.new_page()
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else 0)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(url)
        self.page.get_by_text("Step: 0", exact=True).wait_for(timeout=90_000)
        # The sidebar's counter shows before the rest of the page has arrived; a click then,
        # on a loaded machine, was once lost (the counter stayed at 0). Wait for the arena.
        self.arena(0)

    def steps(self) -> int:
        try:
            text = self.page.get_by_text(STEP_TEXT).inner_text(timeout=60_000)
        except Exception:
            ARTIFACTS.mkdir(exist_ok=True)
            self.page.screenshot(path=str(ARTIFACTS / "app-failure.png"), full_page=True)
            raise
        return int(STEP_TEXT.match(text.strip()).group(1))

    def click(self, name: str) -> None:
        self.page.get_by_role("button", name=name, exact=True).click()

    def wait_steps(self, at_least: int, timeout: float = 60) -> int:
        deadline = time.monotonic() + timeout
        while (n := self.steps()) < at_least:
            assert time.monotonic() < deadline, f"stuck at step {n}, waiting for {at_least}"
            time.sleep(0.1)
        return n

    def arena(self, step: int):
        """The arena's canvas once the browser has drawn ``step`` (it waits for it)."""
        canvas = self.page.locator(f'canvas[aria-label="arena at step {step}"][data-drawn]')
        canvas.wait_for(timeout=60_000)
        return canvas

    def drawn(self, step: int) -> dict[str, int]:
        """What the browser drew at ``step``: marks by name (predator, prey, sensing, ...)."""
        return json.loads(self.arena(step).get_attribute("data-drawn"))

    def wait_drawn(self, name: str, count: int) -> None:
        """Wait until the arena shows ``count`` marks called ``name`` (a Reset arrived)."""
        ends = (",", "}")
        selector = ", ".join(f"canvas[data-drawn*='\"{name}\":{count}{end}']" for end in ends)
        self.page.locator(selector).first.wait_for(timeout=120_000)

    def tab(self, name: str) -> None:
        self.page.get_by_role("tab", name=name).click()

    def messages(self) -> list[str]:
        """The messages in the sidebar (a bad value, a bad file), once there is one."""
        error = self.page.locator(".seqq-error")
        error.first.wait_for(timeout=30_000)
        return [e.inner_text() for e in error.all()]

    def assert_healthy(self) -> None:
        assert self.errors == []
        assert self.page.get_by_text("Traceback").count() == 0

    def close(self) -> None:
        self.context.close()


def test_step_play_and_screenshot(browser, server):
    s = Session(browser, server)
    try:
        assert [t.inner_text() for t in s.page.get_by_role("tab").all()] == [
            "ARENA", "KNOWLEDGE", "COMPARE"]  # fmt: skip
        assert s.page.title() == "Pursuit: robots learning to surround preys"  # the tab's name
        for n in (1, 2, 3):
            s.click("Step")
            s.wait_steps(n)
        assert s.steps() == 3
        drawn = s.drawn(3)  # drawn by the browser: 20 predators and 4 preys, with a legend
        assert (drawn["predator"], drawn["prey"], drawn["sensing"]) == (20, 4, 24)
        arena = s.arena(3)
        box = arena.bounding_box()
        assert box["width"] > 400  # the arena uses the room it has
        # and it is what a person sees there: not hidden in, or under, another element
        # (solara.lab.Tabs put the page inside its tab bar with ipyvuetify 3)
        centre = [box["x"] + box["width"] / 2, box["y"] + box["height"] / 2]
        shown = "(el, [x, y]) => el.contains(document.elementFromPoint(x, y))"
        assert arena.evaluate(shown, centre)
        legend = s.page.locator(".seqq-legend text", has_text="tracking")
        assert legend.count() == 1
        searching = s.page.locator('polyline[data-series="Searching"]').first
        assert len(searching.get_attribute("points").split()) == 4  # steps 0 to 3
        s.click("▶")
        start, t0 = s.steps(), time.monotonic()
        s.wait_steps(start + 3, timeout=90)
        time.sleep(8)
        end, t1 = s.steps(), time.monotonic()
        s.click("❚❚")
        time.sleep(1.5)  # the step under way, and its redraw, may still arrive
        paused = s.steps()
        time.sleep(1.5)
        assert s.steps() == paused  # pausing stops it
        # soon: 1.5 s more of Play would be about 15 steps (a loaded machine delays the
        # click by a few steps)
        assert paused <= end + 10
        s.arena(paused)  # the arena shows the step the counter shows
        rate = (end - start) / (t1 - t0)
        print(f"\nplaying at the default interval: {rate:.1f} steps/s rendered")
        ARTIFACTS.mkdir(exist_ok=True)
        (ARTIFACTS / "app-speed.txt").write_text(f"{rate:.2f} steps/s\n")
        s.page.screenshot(path=str(ARTIFACTS / "app.png"), full_page=True)
        for name, text in (("Knowledge", "Rules repository R"), ("Compare", "New pair")):
            s.tab(name)
            s.page.get_by_text(text).first.wait_for()
            time.sleep(2)
            s.page.screenshot(path=str(ARTIFACTS / f"app-{name.lower()}.png"), full_page=True)
        s.click("Step both")
        s.page.get_by_text(re.compile(r"^Seed \d+, step 1$")).wait_for(timeout=30_000)
        s.assert_healthy()
    finally:
        s.close()


#: Each table's width and its scrolling wrapper's, on the page.
TABLE_WIDTHS = """() => [...document.querySelectorAll('table')].map(
  t => [t.offsetWidth, t.parentElement.clientWidth])"""


def test_the_knowledge_tables_fit_a_laptop_window(browser, server):
    # R's weights wrap instead of pushing its last columns out of sight (1,400 px: a laptop)
    s = Session(browser, server, width=1400)
    try:
        for _ in range(3):
            s.click("Step")
        s.wait_steps(3)
        s.tab("Knowledge")
        s.page.get_by_text("Rules repository R").first.wait_for()
        s.page.get_by_role("columnheader", name="uses").first.wait_for()
        widths = s.page.evaluate(TABLE_WIDTHS)
        assert len(widths) >= 3  # R, K, the settings
        assert all(table <= room + 1 for table, room in widths), widths
        s.assert_healthy()
    finally:
        s.close()


def test_a_value_is_shown_and_typing_one_changes_the_model(browser, server):
    s = Session(browser, server)
    try:
        field = typed(s.page, "number of predators")
        assert field.input_value() == "20"  # shown without dragging
        assert typed(s.page, "learning rate (eq. 11)").input_value() == "0.3"
        s.page.get_by_text("an integer in [1, 1000000]").first.wait_for()  # the table's range
        type_value(s.page, "number of predators", "7")
        s.click("Reset")
        s.wait_drawn("predator", 7)
        type_value(s.page, "number of predators", "0")
        assert s.messages() == ["n_predators must be an integer in [1, 1000000], actual value: 0"]
        type_value(s.page, "lowest epsilon", "0.9")
        assert s.messages()[1] == "epsilon_min must be in [0, epsilon=0.5], actual value: 0.9"
        type_value(s.page, "number of predators", "9")
        s.click("Reset")  # the last good values: 9 predators, epsilon_min as it was
        s.wait_drawn("predator", 9)
        assert s.page.locator(".seqq-error").count() == 1  # epsilon_min's message stays
        s.assert_healthy()
    finally:
        s.close()


def test_trails_show_each_robots_last_steps(browser, server):
    s = Session(browser, server)
    try:
        s.page.get_by_text("trails", exact=True).click()
        s.page.get_by_text("last 20 steps").wait_for()
        for n in (1, 2, 3, 4):
            s.click("Step")
            s.wait_steps(n)
        drawn = s.drawn(4)
        assert drawn["trail-predator"] == 4 * 20 and drawn["trail-prey"] == 4 * 4
        s.page.locator(".seqq-legend text", has_text="trail").wait_for()
        ARTIFACTS.mkdir(exist_ok=True)
        s.page.screenshot(path=str(ARTIFACTS / "app-trails.png"), full_page=True)
        s.assert_healthy()
    finally:
        s.close()


def test_an_upload_warm_starts_and_a_bad_one_shows_its_message(browser, server, tmp_path):
    from models.pursuit import PursuitModel

    model = PursuitModel(seed=3, n_trials=2, max_trial_steps=30)
    for _ in range(40):
        model.step()
    good = model.knowledge.save(tmp_path / "team.json")
    rules = len(model.knowledge.rules)
    (bad := tmp_path / "bad.json").write_text("{not json")
    s = Session(browser, server)
    try:
        chooser = s.page.locator(".solara-file-drop input[type=file]")
        chooser.set_input_files(str(bad))
        (message,) = s.messages()
        assert message.startswith("knowledge file 'bad.json': not valid JSON")
        chooser.set_input_files(str(good))
        s.page.get_by_text(re.compile(f"Warm start from team.json: {rules} rules")).wait_for(
            timeout=60_000
        )
        assert s.page.locator(".seqq-error").count() == 0
        s.tab("Knowledge")
        s.page.get_by_text(f"{rules} of at most").wait_for(timeout=30_000)  # R came with it
        s.assert_healthy()
    finally:
        s.close()


#: Collects, at every animation frame, the step the arena's canvas has drawn.
SHOWN_STEPS = """() => {
  window.__shown = new Set();
  const tick = () => {
    const canvas = document.querySelector('canvas[data-step]');
    if (canvas) window.__shown.add(canvas.getAttribute('data-step'));
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}"""


def test_a_large_team_plays(browser, server):
    s = Session(browser, server)
    try:
        set_size(s.page, "2000,400")
        assert s.drawn(0)["predator"] == 2000 and s.drawn(0)["prey"] == 400
        # the steps the arena showed: its canvas's data-step, read at every animation frame
        s.page.evaluate(SHOWN_STEPS)
        s.click("▶")
        s.wait_steps(3, timeout=90)
        time.sleep(4)
        s.click("❚❚")
        time.sleep(1.5)
        played = s.steps()
        assert played >= 10  # a few seconds of Play advanced (about 9 steps a second here)
        assert s.drawn(played)["predator"] == 2000
        shown = s.page.evaluate("() => window.__shown.size")
        assert shown >= played // 2  # the arena followed the steps, not only the counter
        ARTIFACTS.mkdir(exist_ok=True)
        s.page.screenshot(path=str(ARTIFACTS / "app-large.png"), full_page=True)
        s.assert_healthy()
    finally:
        s.close()


def test_two_sessions_do_not_share_a_model(browser, server):
    one, two = Session(browser, server), Session(browser, server)
    try:
        for n in (1, 2, 3):
            one.click("Step")
            one.wait_steps(n)
        time.sleep(1)
        assert one.steps() == 3
        assert two.steps() == 0
        two.click("Step")
        two.wait_steps(1)
        assert one.steps() == 3
        one.assert_healthy()
        two.assert_healthy()
    finally:
        one.close()
        two.close()
