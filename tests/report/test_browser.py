"""report.html in a real headless Chromium: every image loads, no console error, not blank.

Chromium is Debian's ``chromium`` package (``.ci/run`` installs it), driven by
Playwright's Python package through ``executable_path``; Playwright's own
browser downloads are never used.
"""

import shutil

import pytest
from PIL import Image, ImageStat

from tests.browser import new_page, playwright


@pytest.fixture(scope="module")
def chromium():
    return playwright()


def render(chromium, html, screenshot, tmp_path):
    """Open ``html`` in a fresh profile; (natural widths of the images, console errors,
    requests other than the page and its data URIs)."""
    viewport = {"width": 1280, "height": 900}
    with new_page(chromium, tmp_path / "profile", viewport) as (page, errors, requests):
        page.goto(html.as_uri(), wait_until="load", timeout=60_000)
        widths = page.evaluate(
            "Array.from(document.images).map(i => i.complete ? i.naturalWidth : 0)"
        )
        page.screenshot(path=str(screenshot), full_page=True)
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
