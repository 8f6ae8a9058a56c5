"""Rendered steps per second of the Solara app while it plays, in a real headless Chromium.

Run from the repository root (it needs the ``viz`` extra, ``playwright``, Debian's
``chromium`` and the offline asset cache that ``scripts/solara-assets`` builds)::

    python -m benchmarks.app_fps                       # 100 ms (default), 50 and 200 ms; 5 repeats
    python -m benchmarks.app_fps --intervals 100 --repeats 3 --seconds 8
    python -m benchmarks.app_fps --size 2000,400 --intervals 100,21   # a large team
    python -m benchmarks.app_fps --baseline old_app.py # and another version, in the same run

Method: ``solara run --production`` serves the app on a free port of 127.0.0.1 (and the
baseline app on another); playwright drives headless Chromium (the flags of
tests/toolkit/test_browser.py) at 1600 x 1150. The app runs at the paper's size, its default
parameters (20 predators, 4 preys), or with ``--size N,M`` at N predators and M preys in a
square arena of the paper's density (20 predators in 10 x 10, so 2,000 in 100 x 100): the sizes
are typed into the sidebar and Reset pressed. Each repeat opens a fresh browser context (a
fresh model), types the play interval, presses Play, waits for the first played step, then
reads the sidebar's step counter ("Step: N") after a fixed wall time. The figure is the
counter's gain per second, as the browser shows it. The page also counts, on every animation
frame, how often the displayed counter changed: that is "frames/s", the redraws the browser
actually showed (equal to steps/s with Mesa's default render interval of 1, unless updates are
dropped). Mesa's controller sleeps one interval between steps, so ``1000 / interval`` is the
limit; each median is printed as a share of it, and with a baseline as a ratio to the
baseline's median. Medians over the repeats, with the range, because the machine may be shared;
repeats rotate over the intervals and the apps, so that drift spreads over all. A Play that
shows no step within 60 s has stalled: it counts as 0 steps/s and is reported.

An app whose inputs cannot be typed (an earlier version, as a baseline) is measured as it
starts: give it the size in its own defaults. Its play interval is set with its slider, which
runs from 1 ms in steps of 10 (1, 11, 21, ...; 100 becomes 101 there).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

__all__ = ["main", "measure", "serve"]

ROOT = Path(__file__).resolve().parents[1]
APP = ROOT / "models" / "pursuit" / "app.py"
CACHE = ROOT / ".cache" / "solara-assets"
CHROMIUM = os.environ.get("SEQQ_CHROMIUM") or shutil.which("chromium") or "chromium"
FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run",
]  # fmt: skip
DEFAULT_INTERVAL = 100  # Mesa's SolaraViz default, in ms
SLIDER = "Play Interval (ms)"  # Mesa's own slider, in an app that has no typed inputs
TYPED_INTERVAL = "Play interval (ms)"
#: The paper's density: 20 predators and 4 preys in a 10 x 10 arena.
PAPER = (20, 4, 10.0)
THREADS = "Use Threads"
#: Play that shows no step within this many seconds has stalled (it counts as 0 steps/s).
STALL_SECONDS = 60

#: In the page: ``__counter()`` reads the sidebar's "Step: N" and ``__arena()`` the step the
#: arena's canvas last drew (its ``data-step``, set when it is drawn); once per animation
#: frame, ``__frames`` counts how often the displayed counter changed and ``__drawn`` how often
#: the drawn arena did.
WATCH_COUNTER = """() => {
  window.__counter = () => {
    const el = [...document.querySelectorAll('.v-navigation-drawer *')]
      .find(e => e.childElementCount === 0 && /^Step: \\d+$/.test(e.textContent.trim()));
    return el ? parseInt(el.textContent.trim().slice(6)) : null;
  };
  window.__arena = () => {
    const el = document.querySelector('canvas[data-step]');
    return el ? el.getAttribute('data-step') : null;
  };
  window.__frames = 0;
  window.__drawn = 0;
  let last = window.__counter(), drawn = window.__arena();
  const tick = () => {
    const now = window.__counter(), arena = window.__arena();
    if (now !== last) { window.__frames += 1; last = now; }
    if (arena !== drawn) { window.__drawn += 1; drawn = arena; }
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}"""
#: The figures at one instant: the counter, and the changes seen since the last call.
READ = """() => {
  const r = [window.__counter(), window.__frames, window.__drawn];
  window.__frames = 0; window.__drawn = 0;
  return r;
}"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def checkout(app: Path) -> Path:
    """The checkout an app file belongs to (the nearest folder with a pyproject.toml)."""
    return next((p for p in Path(app).resolve().parents if (p / "pyproject.toml").is_file()), ROOT)


@contextmanager
def serve(app: Path, cache: Path = CACHE) -> Iterator[str]:
    """``solara run`` on a free port of 127.0.0.1; yields the URL; stops its process group.

    The app imports from its own checkout (a baseline may be another version of seqq).
    """
    if not (cache / ".built").is_file():
        subprocess.run([str(ROOT / "scripts" / "solara-assets"), str(cache)], check=True)
    port = _free_port()
    root = checkout(app)
    env = {
        **os.environ,
        "SOLARA_ASSETS_PROXY_CACHE_DIR": str(cache),
        "SOLARA_TELEMETRY_MIXPANEL_ENABLE": "False",
        "PYTHONPATH": os.pathsep.join(filter(None, [str(root), os.environ.get("PYTHONPATH")])),
    }
    command = [sys.executable, "-m", "solara", "run", str(app), "--host", "127.0.0.1",
               "--port", str(port), "--no-open", "--production"]  # fmt: skip
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(command, cwd=root, env=env, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)  # fmt: skip
        try:
            yield _wait_for(f"http://127.0.0.1:{port}/", proc, log)
        finally:
            _stop(proc)


def _wait_for(url: str, proc: subprocess.Popen, log: Any) -> str:
    """Wait until the server answers on ``url``; raise if it exits or takes over 120 s."""
    deadline = time.monotonic() + 120
    while True:
        if proc.poll() is not None:
            log.seek(0)
            raise RuntimeError(f"solara exited with {proc.returncode}: {log.read()[-2000:]}")
        try:
            with urllib.request.urlopen(url, timeout=5) as response:
                if response.status == 200:
                    return url
        except OSError:
            pass
        if time.monotonic() > deadline:
            raise RuntimeError(f"solara did not answer on {url} within 120 s")
        time.sleep(0.5)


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


def typed(page: Any, label: str) -> Any:
    """The text field of the sidebar's number called ``label`` (None: the app has none)."""
    field = page.locator(".seqq-number", has=page.get_by_text(label, exact=True)).locator("input")
    return field.first if field.count() else None


def type_value(page: Any, label: str, value: Any) -> None:
    """Type ``value`` into the number called ``label``, as a user does (then Enter)."""
    field = typed(page, label)
    field.fill(str(value))
    field.press("Enter")
    time.sleep(0.3)


def _set_interval(page: Any, interval: int) -> int:
    """Type ``interval`` into the play interval; or move Mesa's slider; return its value."""
    if typed(page, TYPED_INTERVAL) is not None:
        if interval != DEFAULT_INTERVAL:
            type_value(page, TYPED_INTERVAL, interval)
        return int(typed(page, TYPED_INTERVAL).input_value())
    if interval == DEFAULT_INTERVAL:
        return interval  # untouched (the slider shows 101, the grid point nearest to 100)
    slider = page.locator(".v-input", has_text=SLIDER).get_by_role("slider")
    slider.focus()
    slider.press("Home")
    for _ in range(round((interval - 1) / 10)):
        slider.press("ArrowRight")
    page.keyboard.press("Tab")
    time.sleep(0.5)
    return int(slider.get_attribute("aria-valuenow"))


def team(size: str) -> tuple[int, int, float]:
    """``paper`` or ``N,M``: predators, preys and the arena's side at the paper's density."""
    if size == "paper":
        return PAPER
    predators, preys = (int(x) for x in size.split(","))
    return predators, preys, round(PAPER[2] * math.sqrt(predators / PAPER[0]), 3)


def set_size(page: Any, size: str) -> None:
    """Type the team and arena of ``size`` into the sidebar and press Reset (if it can)."""
    if size == "paper" or typed(page, "number of predators") is None:
        return
    predators, preys, side = team(size)
    values = {"arena width": side, "arena height": side, "number of predators": predators,
              "number of preys": preys}  # fmt: skip
    for label, value in values.items():
        type_value(page, label, value)
    page.get_by_role("button", name="Reset", exact=True).click()
    page.locator(f"canvas[data-drawn*='\"predator\":{predators}']").first.wait_for(timeout=120_000)


def _set_threads(page: Any, threads: str) -> bool:
    """Tick or untick Mesa's "Use Threads" box (``threads``: on, off or default); its state."""
    box = page.get_by_role("checkbox", name=THREADS)
    if threads != "default" and box.is_checked() != (threads == "on"):
        page.get_by_text(THREADS, exact=True).click()
        time.sleep(0.5)
    return box.is_checked()


def measure(
    browser: Any,
    url: str,
    interval: int,
    seconds: float,
    threads: str = "default",
    size: str = "paper",
) -> dict[str, Any]:
    """One repeat: a fresh session plays for ``seconds``; returns steps/s and frames/s."""
    context = browser.new_context(viewport={"width": 1600, "height": 1150})
    try:
        page = context.new_page()
        page.goto(url)
        page.get_by_text("Step: 0", exact=True).wait_for(timeout=120_000)
        time.sleep(1.0)  # let the first render settle
        set_size(page, size)
        actual = _set_interval(page, interval)
        threaded = _set_threads(page, threads)
        page.evaluate(WATCH_COUNTER)
        start, *_ = page.evaluate(READ)
        page.get_by_role("button", name="▶", exact=True).click()
        deadline = time.monotonic() + STALL_SECONDS
        while (first := page.evaluate(READ))[0] == start:  # the first played step
            if time.monotonic() > deadline:  # a stall: as a user sees it, 0 steps/s
                stalled = {"steps_per_s": 0.0, "frames_per_s": 0.0, "arena_per_s": 0.0,
                           "stalled": True}  # fmt: skip
                return {"interval_ms": actual, "use_threads": threaded, **stalled}
            time.sleep(0.01)
        t0 = time.monotonic()
        time.sleep(seconds)
        end, frames, drawn = page.evaluate(READ)
        t1 = time.monotonic()
        page.get_by_role("button", name="❚❚", exact=True).click()
        return {
            "interval_ms": actual,
            "use_threads": threaded,
            "steps_per_s": (end - first[0]) / (t1 - t0),
            "frames_per_s": frames / (t1 - t0),
            "arena_per_s": drawn / (t1 - t0),
            "stalled": False,
        }
    finally:
        context.close()


def machine() -> dict[str, Any]:
    """What the figures were measured on."""
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "load_average": [round(x, 2) for x in load],
    }


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    rates = [r["steps_per_s"] for r in rows]
    frames = [r["frames_per_s"] for r in rows]
    arena = [r["arena_per_s"] for r in rows]
    interval = rows[0]["interval_ms"]
    median = statistics.median(rates)
    return {
        "interval_ms": interval,
        "use_threads": rows[0]["use_threads"],
        "repeats": len(rows),
        "stalled": sum(r["stalled"] for r in rows),
        "steps_per_s_median": round(median, 2),
        "steps_per_s_min": round(min(rates), 2),
        "steps_per_s_max": round(max(rates), 2),
        "frames_per_s_median": round(statistics.median(frames), 2),
        "arena_per_s_median": round(statistics.median(arena), 2),
        "share_of_limit": round(median * interval / 1000, 3),
    }


def _shown(path: Path) -> str:
    """``path`` relative to the repository when it is inside it."""
    path = path.resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else path.name


def main(argv: Sequence[str] | None = None) -> int:
    """Measure and print; with ``--json FILE`` also write the figures there."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--app", type=Path, default=APP, help="the app file to serve")
    parser.add_argument(
        "--baseline", type=Path, help="another app file, measured in the same run, for a ratio"
    )
    parser.add_argument("--intervals", default="100,50,200", help="play intervals, ms")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per interval")
    parser.add_argument("--seconds", type=float, default=10.0, help="wall time of one repeat")
    parser.add_argument(
        "--threads",
        choices=("default", "on", "off"),
        default="default",
        help="Mesa's Use Threads box: as the app sets it, ticked or unticked",
    )
    parser.add_argument(
        "--size",
        default="paper",
        help="paper, or N,M: N predators and M preys at the paper's density (2000,400)",
    )
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.seconds <= 0:
        parser.error(f"--repeats and --seconds must be positive, actual: {args.repeats}, "
                     f"{args.seconds}")  # fmt: skip
    intervals = [int(x) for x in args.intervals.split(",")]
    apps = {"app": args.app, **({"baseline": args.baseline} if args.baseline else {})}
    from playwright.sync_api import sync_playwright

    rows: dict[str, dict[int, list]] = {name: {i: [] for i in intervals} for name in apps}
    with ExitStack() as stack:
        urls = {name: stack.enter_context(serve(path.resolve())) for name, path in apps.items()}
        p = stack.enter_context(sync_playwright())
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS, headless=True)
        stack.callback(browser.close)
        # interleave intervals and apps, rotating the order, so that drift of a shared
        # machine spreads over all of them
        for repeat in range(args.repeats):
            names = list(apps)[repeat % len(apps) :] + list(apps)[: repeat % len(apps)]
            for interval in intervals:
                for name in names:
                    row = measure(
                        browser, urls[name], interval, args.seconds, args.threads, args.size
                    )
                    rows[name][interval].append(row)
                    print(
                        f"repeat {repeat + 1}/{args.repeats}  {name:8}  "
                        f"{row['interval_ms']:>3} ms  {row['steps_per_s']:5.2f} steps/s  "
                        f"{row['frames_per_s']:5.2f} frames/s  {row['arena_per_s']:5.2f} arena/s"
                        + (f"  (stalled: no step in {STALL_SECONDS} s)" if row["stalled"] else ""),
                        flush=True,
                    )
    result = {
        "seconds": args.seconds,
        "size": dict(zip(("predators", "preys", "side"), team(args.size), strict=True)),
        "machine": machine(),
        **{
            name: {"file": _shown(path), "results": [_summary(rows[name][i]) for i in intervals]}
            for name, path in apps.items()
        },
    }
    print(f"\n{'':9} {'interval':>9} {'steps/s':>8} {'range':>13} {'frames/s':>9} {'arena/s':>8}"
          f" {'of limit':>9}")  # fmt: skip
    for name in apps:
        for r in result[name]["results"]:
            spread = f"{r['steps_per_s_min']:.2f}-{r['steps_per_s_max']:.2f}"
            print(
                f"{name:9} {r['interval_ms']:>6} ms {r['steps_per_s_median']:8.2f} {spread:>13}"
                f" {r['frames_per_s_median']:9.2f} {r['arena_per_s_median']:8.2f}"
                f" {r['share_of_limit']:9.0%}"
                + (f"  ({r['stalled']} stalled)" if r["stalled"] else "")
            )
    if args.baseline:
        for new, old in zip(result["app"]["results"], result["baseline"]["results"], strict=True):
            if old["steps_per_s_median"] > 0:
                ratio = new["steps_per_s_median"] / old["steps_per_s_median"]
                print(f"at {new['interval_ms']} ms: {ratio:.1f} times the baseline's steps/s")
    load = machine()["load_average"]
    print(f"medians of {args.repeats} repeats of {args.seconds:g} s; load average now {load}")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
