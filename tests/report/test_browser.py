"""report.html in a real headless Chromium: every image loads, no console error, not blank.

Chromium is Debian's ``chromium`` package (``.ci/run`` installs it), driven by
Playwright's Python package through ``executable_path``; Playwright's own
browser downloads are never used.
"""

import shutil
from pathlib import Path

import pytest
from PIL import Image, ImageStat

from tests.optional import needs_file, needs_module

CHROMIUM = Path("/usr/bin/chromium")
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


@pytest.fixture(scope="module")
def chromium():
    needs_file(CHROMIUM, "apt-get install chromium")
    return needs_module("playwright.sync_api", "pip install playwright")


def render(chromium, html, screenshot, tmp_path):
    """Open ``html`` in a fresh profile; (natural widths of the images, console errors,
    requests other than the page and its data URIs)."""
    errors, requests = [], []
    with chromium.sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path / "profile"),
            executable_path=str(CHROMIUM),
            headless=True,
            args=FLAGS,
            viewport={"width": 1280, "height": 900},
        )
        try:
            page = context.new_page()
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            page.goto(html.as_uri(), wait_until="load", timeout=60_000)
            widths = page.evaluate(
                "Array.from(document.images).map(i => i.complete ? i.naturalWidth : 0)"
            )
            page.screenshot(path=str(screenshot), full_page=True)
        finally:
            context.close()
    outside = [u for u in requests if not u.startswith(("data:", html.as_uri()))]
    return widths, errors, outside


def test_report_renders_with_every_image_and_no_error(chromium, report, tmp_path):
    shot = tmp_path / "report.png"
    widths, errors, outside = render(chromium, report.html, shot, tmp_path)
    assert len(widths) == len(list(report.out.glob("*.png")))
    assert all(w > 0 for w in widths), widths
    assert errors == []
    assert outside == []
    with Image.open(shot) as image:
        assert image.height > 2000  # the whole page: tables and ten figures
        grey = image.convert("L")
        assert ImageStat.Stat(grey).stddev[0] > 20  # not a blank page
        assert len(grey.getcolors(maxcolors=1 << 16) or range(1 << 16)) > 64


@pytest.mark.slow
def test_report_of_a_copy_elsewhere_still_renders(chromium, report, tmp_path):
    # Self-contained: moved alone to another folder, nothing it shows goes missing.
    alone = tmp_path / "alone" / "page.html"
    alone.parent.mkdir()
    shutil.copy(report.html, alone)
    widths, errors, outside = render(chromium, alone, tmp_path / "shot.png", tmp_path)
    assert widths and all(w > 0 for w in widths)
    assert errors == [] and outside == []
