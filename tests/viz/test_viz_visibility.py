"""The robot stays in view: every shipped scenario's playback, rendered in a real headless
Chromium and sampled every 2 s of the run, shows the robot in >= 95 % of the samples.

"Shows" is measured, not guessed: at each sample the page is drawn twice, with the robot and
with the robot's scene node hidden; the robot is in view when hiding it changes at least
0.2 % of the 3D pane's pixels (a channel changes by more than 12 of 255). The page's camera
(chase, the default) and its occluder fading are what is tested; hiding the robot does not
change what is faded (the fading looks at the robot's meshes whether drawn or not).

Skips when Chromium or playwright is missing, except under CI, where it fails.
"""

from __future__ import annotations

import io
from dataclasses import replace

import numpy as np
import pytest
from PIL import Image
from viz_fixtures import CHROMIUM, CHROMIUM_ARGS, playwright_or_skip

from wbc import scenario as scenario_mod
from wbc.runner import run
from wbc.scenarios import available, resolve

SAMPLE_EVERY_S = 2.0
MIN_CHANGED = 0.002  # share of the pane's pixels
MIN_IN_VIEW = 0.95  # share of the samples
CHANNEL_STEP = 12  # of 255: a pixel "changed"
VIEWPORT = {"width": 800, "height": 562}
BAR_PX = 62  # the page's control bar under the 3D pane
LOAD_TIMEOUT_MS = 90_000


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    sync_playwright = playwright_or_skip()
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
                              timeout=LOAD_TIMEOUT_MS)
        try:
            yield b
        finally:
            b.close()


def _frame(page) -> np.ndarray:
    page.evaluate("() => { viewer.set_dirty(); return new Promise(r => requestAnimationFrame("
                  "() => requestAnimationFrame(r))); }")
    img = Image.open(io.BytesIO(page.screenshot())).convert("RGB")
    return np.asarray(img, dtype=np.int16)[: VIEWPORT["height"] - BAR_PX]


def robot_in_view(page, t: float) -> float:
    """Share of the pane's pixels that hiding the robot changes at animation time t [s]."""
    page.evaluate("t => { viewer.animator.pause(); wbcPlayback.seek(t); }", t)
    shown = _frame(page)
    page.evaluate("() => viewer.set_property(['meshcat', 'wbc', 'robot'], 'visible', false)")
    hidden = _frame(page)
    page.evaluate("() => viewer.set_property(['meshcat', 'wbc', 'robot'], 'visible', true)")
    return float(np.mean(np.abs(shown - hidden).max(axis=2) > CHANNEL_STEP))


@pytest.mark.parametrize("name", available())
def test_the_robot_is_in_view_in_95_percent_of_the_playback(name, browser, tmp_path):
    s = scenario_mod.load(resolve(name))
    s = replace(s, output=replace(s.output, playback=True, plots=False))  # the page only
    result = run(s, tmp_path)
    page_path = tmp_path / "playback.html"
    assert page_path.is_file(), result.report.failure_reason
    page = browser.new_page(viewport=VIEWPORT)
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(page_path.resolve().as_uri(), timeout=LOAD_TIMEOUT_MS)
        page.wait_for_function("window.wbcPlayback && window.wbcPlayback.ready",
                               timeout=LOAD_TIMEOUT_MS)
        assert page.evaluate("wbcPlayback.mode()") == s.output.camera
        duration = page.evaluate("wbcPlayback.duration")
        times = np.arange(0.0, duration + 1e-9, SAMPLE_EVERY_S)
        changed = np.array([robot_in_view(page, float(t)) for t in times])
    finally:
        page.close()
    assert errors == []
    in_view = changed >= MIN_CHANGED
    missing = [f"{t:.0f} s ({100 * c:.2f} %)" for t, c, ok in zip(times, changed, in_view,
                                                                  strict=True) if not ok]
    assert in_view.mean() >= MIN_IN_VIEW, f"{name}: robot out of view at {', '.join(missing)}"
