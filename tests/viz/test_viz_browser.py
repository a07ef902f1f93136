"""The playback page renders in a real headless Chromium: it loads with no network request,
plays, pauses and seeks, and shows the robot (Fetch blue) where the camera looks.

Skips when Chromium or playwright is missing, except under CI (``CI`` set), where it fails.
The browser is ``$WBC_CHROMIUM``, else ``chromium`` on PATH, else /usr/bin/chromium.
Playwright drives that system Chromium; its own browsers are never
downloaded.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from viz_fixtures import CHROMIUM, CHROMIUM_ARGS, FakeLog, playwright_or_skip

from wbc.viz import playback as pb

LOAD_TIMEOUT_MS = 90_000
VIEWPORT = {"width": 900, "height": 640}


@pytest.fixture(scope="module")
def browser_page(robot, run, tmp_path_factory):
    sync_playwright = playwright_or_skip()
    log, world, _ = run
    states = (log.t >= 1.0).astype(float) + (log.t >= 3.0)  # three states: 0-1, 1-3, 3-4 s
    log = FakeLog(log.t, log.q, {**log.channels, "state_index": states[:, None]},
                  {**log.meta, "states": ["pick/navigate", "pick/grasp", "pick/lift"]})
    out = pb.write_playback(log, robot, world, tmp_path_factory.mktemp("playback"),
                            base_paths=[np.array([[1.5, 2.0], [2.7, 2.0]])],
                            targets={"grasp": np.eye(4)})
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


def test_timeline_marks_seek_and_the_bar_switches_cameras_and_toggles(browser_page):
    page, _, _, errors = browser_page
    marks = page.locator("#wbc-marks div")
    assert marks.count() == 3
    assert [marks.nth(k).text_content() for k in range(3)] == ["pick/navigate", "pick/grasp",
                                                               "pick/lift"]
    box = page.locator("#wbc-marks").bounding_box()
    slider = page.locator("#wbc-slider").bounding_box()
    assert box["width"] >= 0.95 * VIEWPORT["width"] - 20 and slider["width"] == box["width"]
    left = marks.nth(1).bounding_box()["x"] - box["x"]
    assert left / box["width"] == pytest.approx(1.0 / 4.0, abs=0.01)  # t = 1 s of 4 s
    page.evaluate("() => viewer.animator.pause()")
    marks.nth(2).click()
    assert page.evaluate("wbcPlayback.time()") == pytest.approx(3.0, abs=1e-3)
    assert "pick/lift" in page.locator("#wbc-clock").text_content()
    assert float(page.locator("#wbc-slider").input_value()) == pytest.approx(3.0, abs=1e-3)
    # camera buttons: the top camera sits 8 m up (meshcat's camera frame is x, z, -y)
    page.locator("#wbc-cameras button", has_text="top").click()
    assert page.evaluate("wbcPlayback.mode()") == "top"
    assert page.evaluate("viewer.camera.position.y") == pytest.approx(8.0, abs=1e-6)
    page.locator("#wbc-cameras button", has_text="chase").click()
    assert page.evaluate("viewer.camera.position.y") == pytest.approx(1.75, abs=1e-6)
    # toggles: paths and targets hide, axes show (they start hidden)
    visible = "p => viewer.scene_tree.find(['meshcat'].concat(p)).object.visible"
    assert page.evaluate(visible, ["wbc", "path"]) is True
    page.locator("#wbc-toggle-paths").click()
    assert page.evaluate(visible, ["wbc", "path"]) is False
    page.locator("#wbc-toggle-paths").click()
    axes = page.evaluate("wbcPlayback.axes")
    assert len(axes) == 3 and all(page.evaluate(visible, a.split("/")) is False for a in axes)
    page.locator("#wbc-toggle-axes").click()
    assert all(page.evaluate(visible, a.split("/")) is True for a in axes)
    legend = page.locator("#wbc-legend div")
    texts = [legend.nth(k).text_content() for k in range(legend.count())]
    assert "planned base path" in texts and "gripper targets (x, y, z axes)" in texts
    assert errors == []


def test_an_occluder_between_camera_and_robot_is_faded(browser_page):
    page, _, _, errors = browser_page
    page.evaluate("() => { wbcPlayback.setCamera('fixed'); wbcPlayback.seek(0); }")
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    # put a wall of the world (an obstacle) right between the camera and the robot
    page.evaluate("""() => {
        var cam = viewer.camera.getWorldPosition(new MeshCat.THREE.Vector3());
        var ob = viewer.scene_tree.find(['meshcat', 'wbc', 'obstacles', '0']).object;
        var target = cam.clone().multiplyScalar(0.5);  // halfway to the view's origin
        ob.parent.worldToLocal(target);
        ob.position.copy(target);
        viewer.set_dirty();
    }""")
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    opacity = """() => { var o = []; viewer.scene_tree.find(['meshcat', 'wbc', 'obstacles', '0'])
        .object.traverse(m => { if (m.isMesh) o.push(m.material.opacity); }); return o; }"""
    assert page.evaluate("wbcPlayback.faded") >= 1
    assert max(page.evaluate(opacity)) < 0.2
    page.evaluate("() => wbcPlayback.toggle('fade', false)")
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    assert min(page.evaluate(opacity)) == 1.0
    page.evaluate("() => wbcPlayback.toggle('fade', true)")
    assert errors == []
