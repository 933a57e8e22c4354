"""The browser page of ``walker serve`` (walker/live/static), in a real headless Chromium driven
by Playwright: it draws both worlds, connects, walks a replayed walk into the wall and shows the
reset the server asks for, then walks on; its WebXR button stays off without a headset."""

from __future__ import annotations

import os
import shutil

import pytest
from test_live import world  # noqa: F401  (the fixture)

from walker.live.room import LiveRoom
from walker.live.server import ServerThread

playwright = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed")

CHROMIUM = os.environ.get("WALKER_CHROMIUM") or shutil.which("chromium") or shutil.which(
    "chromium-browser")


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("no Chromium on this machine (apt-get install chromium; .ci/run does)")
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True,
                              args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


def _drawn_fraction(page, canvas_id: str) -> float:
    """The share of a canvas's pixels that are not blank."""
    return page.evaluate("""(id) => {
        const c = document.getElementById(id), d = c.getContext('2d')
            .getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0) n++;
        return n / (d.length / 4);
    }""", canvas_id)


def test_the_page_walks_into_a_wall_and_shows_the_reset(browser, world, tmp_path):  # noqa: F811
    served = ServerThread(LiveRoom(world, "s2c", users=1))
    try:
        page = browser.new_page(viewport={"width": 1500, "height": 700})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        base = served.url.replace("ws://", "http://")
        page.goto(f"{base}?walk=wall&x=0&y=-1&heading=0")
        assert _drawn_fraction(page, "physical") > 0.5  # the rooms are drawn before connecting
        assert _drawn_fraction(page, "virtual") > 0.5
        page.click("#connect")
        page.wait_for_function(
            "document.getElementById('instruction').textContent.startsWith('RESET')",
            timeout=120_000)
        assert page.text_content("#conn").startswith("user 0")
        assert page.get_attribute("#instruction", "data-action") == "reset"
        page.screenshot(path=str(tmp_path / "reset.png"))
        page.wait_for_function("window.walkerLive.answer.reset.state === 'none'"
                               " && window.walkerLive.resets >= 1", timeout=120_000)
        page.wait_for_function(
            "document.getElementById('instruction').textContent === 'walk'", timeout=60_000)
        trail = page.evaluate("window.walkerLive.trail.physical.length")
        assert trail > 100
        assert page.is_disabled("#xr")  # no headset in a headless browser
        assert errors == []
        assert (tmp_path / "reset.png").stat().st_size > 10_000
    finally:
        served.close()
