"""The playback page renders in a real headless Chromium: it loads with no network request,
plays, pauses and seeks, and shows the robot (Fetch blue) where the camera looks.

Skips when Chromium or playwright is missing, except under CI (``CI`` set), where it fails.
The browser is ``$WBC_CHROMIUM``, else ``chromium`` on PATH, else /usr/bin/chromium.
Playwright drives that system Chromium; its own browsers are never
downloaded.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from wbc.viz import playback as pb

CHROMIUM = os.environ.get("WBC_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
LOAD_TIMEOUT_MS = 90_000
VIEWPORT = {"width": 900, "height": 640}


def _need(condition: bool, reason: str) -> None:
    if not condition:
        if os.environ.get("CI"):
            pytest.fail(f"{reason} (required under CI)")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def browser_page(robot, run, tmp_path_factory):
    _need(Path(CHROMIUM).is_file(), f"Chromium not found at {CHROMIUM}")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _need(False, "the playwright package is not installed")
    log, world, _ = run
    out = pb.write_playback(log, robot, world, tmp_path_factory.mktemp("playback"))
    profile = tmp_path_factory.mktemp("chromium-profile")
    requests, errors = [], []
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(profile), executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
            viewport=VIEWPORT, timeout=LOAD_TIMEOUT_MS)
        try:
            page = ctx.new_page()
            page.on("request", lambda r: requests.append(r.url))
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(out.resolve().as_uri(), timeout=LOAD_TIMEOUT_MS)
            page.wait_for_function("window.wbcPlayback && window.wbcPlayback.ready",
                                   timeout=LOAD_TIMEOUT_MS)
            yield page, out, requests, errors
        finally:
            ctx.close()


def _screenshot(page, at_time: float, path: Path) -> np.ndarray:
    page.evaluate("t => { viewer.animator.pause(); viewer.animator.seek(t); "
                  "viewer.animator.display_progress(t); viewer.set_dirty(); }", at_time)
    # two animation frames so the viewer renders the new pose
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    page.screenshot(path=str(path))
    return np.asarray(Image.open(path).convert("RGB")).astype(float)


def _blue_pixels(img: np.ndarray) -> int:
    """Pixels of a saturated blue like Fetch's (0.086, 0.506, 0.767) under any shading."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(np.sum((b > 90) & (b > r + 60) & (b > g + 15) & (g > r + 20)))


def test_playback_renders_plays_and_seeks_in_chromium(browser_page, tmp_path):
    page, out, requests, errors = browser_page
    assert errors == []
    remote = [u for u in requests if u.startswith(("http:", "https:", "ws:", "wss:"))]
    assert remote == [], remote
    info = page.evaluate("window.wbcPlayback")
    assert info["frames"] == 121 and info["fps"] == 30
    assert page.evaluate("viewer.animator.duration") == pytest.approx(info["duration"], abs=1e-3)
    assert page.evaluate("viewer.animator.actions.length") >= 10

    start = _screenshot(page, 0.0, tmp_path / "start.png")
    end = _screenshot(page, info["duration"] - 0.01, tmp_path / "end.png")
    shutil.copy(tmp_path / "end.png", out.with_name("screenshot_end.png"))
    assert start.std() > 20 and end.std() > 20, "a blank page"
    h, w = start.shape[:2]
    centre = (slice(h // 4, 3 * h // 4), slice(w // 5, 3 * w // 5))  # the GUI is on the right
    assert _blue_pixels(start[centre]) > 100, "the robot's blue parts are not where it stands"
    assert _blue_pixels(end[centre]) > 100
    # ... and that blue is the robot's: hide the robot and it is gone
    page.evaluate("() => viewer.set_property(['meshcat', 'wbc', 'robot'], 'visible', false)")
    hidden = _screenshot(page, info["duration"] - 0.01, tmp_path / "hidden.png")
    page.evaluate("() => viewer.set_property(['meshcat', 'wbc', 'robot'], 'visible', true)")
    assert _blue_pixels(hidden[centre]) < 10
    moved = np.abs(start[centre] - end[centre]).max(axis=2) > 30
    assert moved.mean() > 0.005, "seeking did not move anything"

    # play: the clock runs; pause: it stops
    page.evaluate("() => { viewer.animator.seek(0); viewer.animator.play(); }")
    page.wait_for_function("viewer.animator.time > 0.2", timeout=20_000)
    page.evaluate("() => viewer.animator.pause()")
    t_paused = page.evaluate("viewer.animator.time")
    page.wait_for_timeout(300)
    assert page.evaluate("viewer.animator.time") == t_paused
