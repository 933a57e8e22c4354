"""The README's picture of the live page (media/live.png): ``walker serve``'s room for a world,
the page in headless Chromium walking straight into a wall, photographed when the reset shows.

    python scripts/live_screenshot.py [WORLD.yaml] [--controller NAME] [--out media/live.png]
"""

from __future__ import annotations

import argparse
import shutil

from playwright.sync_api import sync_playwright

from walker.files.worldfile import load_world
from walker.live.room import LiveRoom
from walker.live.server import ServerThread


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("world", nargs="?", default="worlds/exp1.yaml")
    ap.add_argument("--controller", default="arc")
    ap.add_argument("--out", default="media/live.png")
    ap.add_argument("--start", default="x=0&y=-2&heading=0.4", help="the page's start pose")
    args = ap.parse_args()
    served = ServerThread(LiveRoom(load_world(args.world), args.controller))
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=shutil.which("chromium"), headless=True,
                                    args=["--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1400, "height": 540})
        page.goto(f"http://127.0.0.1:{served.port}/?walk=wall&connect=1&{args.start}")
        page.wait_for_function("window.walkerLive.resets >= 2", timeout=120_000)
        page.wait_for_function(
            "document.getElementById('instruction').textContent.startsWith('RESET')",
            timeout=120_000)
        page.screenshot(path=args.out)
        browser.close()
    served.close()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
