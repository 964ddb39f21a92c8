"""Loads a report page in headless Chromium and prints what the tests check, as JSON.

Usage: check_page.py PAGE.html SCREENSHOT.png [--viewport]

The screenshot is of the whole page, or with --viewport of its first 1280 x 900 pixels.

Prints one JSON object: the page title, every figure's plot size in CSS pixels, the console
messages of type error and the uncaught page errors, every request other than the page
itself (a self-contained page makes none), the load time in ms (navigation start to the
load event) and the screenshot's path. Uses the system Chromium (/usr/bin/chromium, or
QUADBOAT_CHROMIUM); never downloads a browser.
"""

import json
import os
import pathlib
import sys
import tempfile

from playwright.sync_api import sync_playwright

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def main() -> int:
    if len(sys.argv) not in (3, 4) or sys.argv[3:] not in ([], ["--viewport"]):
        print(__doc__, file=sys.stderr)
        return 2
    full_page = sys.argv[3:] != ["--viewport"]
    page_path = pathlib.Path(sys.argv[1]).resolve()
    shot = pathlib.Path(sys.argv[2]).resolve()
    url = page_path.as_uri()
    chromium = os.environ.get("QUADBOAT_CHROMIUM", "/usr/bin/chromium")
    errors, requests = [], []
    with tempfile.TemporaryDirectory() as profile, sync_playwright() as p:
        browser = p.chromium.launch_persistent_context(
            profile,
            executable_path=chromium,
            headless=True,
            args=FLAGS,
            viewport={"width": 1280, "height": 900},
        )
        page = browser.new_page()
        page.on(
            "console",
            lambda m: errors.append(m.text) if m.type == "error" else None,
        )
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on(
            "request", lambda r: requests.append(r.url) if r.url != url else None
        )
        page.goto(url, wait_until="load")
        load_ms = page.evaluate(
            "() => { const n = performance.getEntriesByType('navigation')[0];"
            " return n ? n.loadEventEnd - n.startTime : null; }"
        )
        plots = page.evaluate(
            "() => [...document.querySelectorAll('figure.plot')].map(f => {"
            " const s = f.querySelector('svg');"
            " const r = s ? s.getBoundingClientRect() : {width: 0, height: 0};"
            " const c = f.querySelector('figcaption');"
            " return {caption: c ? c.textContent : '', width: r.width, height: r.height}; })"
        )
        title = page.title()
        shot.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(shot), full_page=full_page)
        browser.close()
    print(
        json.dumps(
            {
                "title": title,
                "plots": plots,
                "errors": errors,
                "requests": requests,
                "load_ms": load_ms,
                "screenshot": str(shot),
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
