"""The Solara app in a real headless Chromium, served on 127.0.0.1.

Needs Debian's ``chromium`` on the PATH (or ``SEQQ_CHROMIUM`` naming the executable), the
``playwright`` package and the offline Solara asset
cache, which the ``assets`` fixture builds with ``scripts/solara-assets`` when it is missing.
Without Chromium the tests are skipped, unless ``SEQQ_REQUIRE_BROWSER=1`` (as in CI), when they
fail. The server is started here and stopped here, by its own process group.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "models" / "pursuit" / "app.py"
CACHE = ROOT / ".cache" / "solara-assets"
ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = Path(os.environ.get("SEQQ_CHROMIUM") or shutil.which("chromium") or "chromium")
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
]  # fmt: skip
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


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(assets: Path, tmp_path_factory: pytest.TempPathFactory):
    """``solara run`` on a free port; yields the URL; always stopped by its process group."""
    pytest.importorskip("solara", reason="the app needs the viz extra: pip install -e .[viz]")
    if not CHROMIUM.exists():
        _missing(f"{CHROMIUM} is missing (apt-get install -y chromium)")
    port = _free_port()
    env = {
        **os.environ,
        "SOLARA_ASSETS_PROXY_CACHE_DIR": str(assets),
        "SOLARA_TELEMETRY_MIXPANEL_ENABLE": "False",
        "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
    }
    log = tmp_path_factory.mktemp("solara") / "server.log"
    # --production: no reloading when files change under the server (others edit this tree)
    command = [sys.executable, "-m", "solara", "run", str(APP), "--host", "127.0.0.1",
               "--port", str(port), "--no-open", "--production"]  # fmt: skip
    with open(log, "wb") as out:
        proc = subprocess.Popen(command, cwd=ROOT, env=env, stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True)  # fmt: skip
    url = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.monotonic() + 90
        while True:
            if proc.poll() is not None:
                pytest.fail(f"solara exited with {proc.returncode}:\n{log.read_text()[-3000:]}")
            try:
                with urllib.request.urlopen(url, timeout=5) as response:
                    if response.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"solara did not answer on {url}:\n{log.read_text()[-3000:]}")
            time.sleep(0.5)
        yield url
    finally:
        _stop(proc)


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server's process group (it was started in a session of its own)."""
    if proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=15)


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
