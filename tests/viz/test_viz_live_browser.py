"""A real browser opening the live view is seen by ``wait_for_browser`` (the wait ``wbc run
--viz`` does before it starts), and the page then shows the robot's scene."""

from __future__ import annotations

from viz_fixtures import CHROMIUM, CHROMIUM_ARGS, playwright_or_skip

from wbc.viz.live import LiveViewer

LOAD_TIMEOUT_MS = 90_000


def test_wait_for_browser_sees_a_chromium_that_opens_the_page(robot, run, tmp_path):
    sync_playwright = playwright_or_skip()
    log, world, _ = run
    with LiveViewer(robot, world, realtime_factor=None, timeout=30.0) as viewer:
        assert viewer.update(log.t[0], log.q[0], world)
        assert not viewer.wait_for_browser(0.3)  # nobody has opened it yet
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(
                str(tmp_path / "profile"), executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                headless=True, timeout=LOAD_TIMEOUT_MS)
            try:
                page = ctx.new_page()
                page.goto(viewer.url, timeout=LOAD_TIMEOUT_MS)
                assert viewer.wait_for_browser(60.0)
                assert viewer.server.browser_connected
                assert page.evaluate("() => document.querySelectorAll('canvas').length") >= 1
            finally:
                ctx.close()
