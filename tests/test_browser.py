"""The Solara app in a real headless Chromium, served on 127.0.0.1.

Needs Debian's ``chromium`` on the PATH (or ``SEQQ_CHROMIUM`` naming the executable), the
``playwright`` package and the offline Solara asset
cache, which the ``assets`` fixture builds with ``scripts/solara-assets`` when it is missing.
Without Chromium the tests are skipped, unless ``SEQQ_REQUIRE_BROWSER=1`` (as in CI), when they
fail. The server is ``benchmarks.app_fps.serve``, the one the speed benchmark measures; it
is always stopped, by its own process group.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from benchmarks import app_fps
from benchmarks.app_fps import FLAGS, serve

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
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

    def __init__(self, browser, url: str) -> None:
        self.context = browser.new_context(viewport={"width": 1600, "height": 1150})
        self.page = self.context.new_page()
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else 0)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(url)
        self.page.get_by_text("Step: 0", exact=True).wait_for(timeout=90_000)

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
        """The arena's SVG as the browser shows it at ``step`` (it waits for it)."""
        arena = self.page.locator(f'svg[aria-label="arena at step {step}"]')
        arena.wait_for(timeout=30_000)
        return arena

    def assert_healthy(self) -> None:
        assert self.errors == []
        assert self.page.get_by_text("Traceback").count() == 0

    def close(self) -> None:
        self.context.close()


def test_step_play_and_screenshot(browser, server):
    s = Session(browser, server)
    try:
        for n in (1, 2, 3):
            s.click("Step")
            s.wait_steps(n)
        assert s.steps() == 3
        arena = s.arena(3)  # drawn by the browser: 20 predators and 4 preys, with a legend
        assert arena.locator("path.predator").count() == 20
        assert arena.locator("path.prey").count() == 4
        assert arena.bounding_box()["width"] > 300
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
        for tab in (1, 2):
            s.page.get_by_role("tab", name=f"Page {tab}").click()
            s.page.get_by_text("Rules repository R" if tab == 1 else "New pair").first.wait_for()
            time.sleep(2)
            s.page.screenshot(path=str(ARTIFACTS / f"app-page{tab}.png"), full_page=True)
        s.click("Step both")
        s.page.get_by_text(re.compile(r"Seed \d+, step 1;")).wait_for(timeout=30_000)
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
