"""The live page in Debian's Chromium (Playwright through ``executable_path``; Playwright's own
browser downloads are never used): it loads, shows the first map, and shows each new sample."""

from __future__ import annotations

from contextlib import contextmanager

import pytest
import yaml

from adaptsamp.live import LiveView
from adaptsamp.recorded.mcap_files import read_log
from tests.browser import new_page, playwright
from tests.live.conftest import step
from tests.study.conftest import long_config

#: Longest a test waits for the page (ms): a bound against hanging, not a speed figure.
WAIT_MS = 30_000


@pytest.fixture(scope="module")
def chromium():
    return playwright()


@contextmanager
def opened(chromium, url, tmp_path):
    """The page at ``url`` in a fresh profile; (page, console errors, requests elsewhere)."""
    viewport = {"width": 1000, "height": 800}
    elsewhere = lambda r: not r.startswith(url)  # noqa: E731
    with new_page(chromium, tmp_path / "profile", viewport, elsewhere) as (page, errors, out):
        page.goto(url, wait_until="load", timeout=WAIT_MS)
        yield page, errors, out


def text(page, id_):
    return page.text_content(f"#{id_}")


def wait_text(page, id_, value):
    page.wait_for_function(
        f"document.getElementById({id_!r}).textContent === {value!r}", timeout=WAIT_MS
    )


def colours(page, canvas):
    """Distinct colours drawn on ``canvas`` (1 for a blank one)."""
    return page.evaluate(
        """id => { const c = document.getElementById(id), d = c.getContext("2d")
              .getImageData(0, 0, c.width, c.height).data, seen = new Set();
              for (let i = 0; i < d.length; i += 4) seen.add(d[i] << 16 | d[i+1] << 8 | d[i+2]);
              return seen.size; }""",
        canvas,
    )


def test_the_page_shows_the_first_map_and_each_new_sample(chromium, session, tmp_path):
    with LiveView(session) as view, opened(chromium, view.url, tmp_path) as (page, errors, out):
        wait_text(page, "samples", "1")
        assert text(page, "mapstate") == "after 1 measurement"
        assert colours(page, "mean") > 20 and colours(page, "variance") > 20  # a map, drawn
        assert text(page, "status") == "live"
        before = page.screenshot()
        x, y, _ = step(session)
        view.update()
        wait_text(page, "samples", "2")
        assert text(page, "mapstate") == "after 2 measurements"
        assert f"robot 0 at ({x:.2f}, {y:.2f})" in text(page, "latest")
        assert page.screenshot() != before
    assert errors == [] and out == []


@pytest.mark.slow
def test_session_serve_shows_a_tell_from_another_process(chromium, command, tmp_path):
    from tests.conftest import small_study

    config = tmp_path / "study.yaml"
    config.write_text(yaml.safe_dump(small_study(["RW"], ["MaxVar"])))
    state, log = tmp_path / "robot.session", tmp_path / "mission.mcap"
    new = command("session", "new", str(config), "--state", str(state))
    assert new.proc.wait(timeout=120) == 0
    serve = command("session", "serve", str(state), "--port", "0", "--mcap", str(log))
    url = serve.line(containing="serving the live map").split(" at ")[1].split()[0]
    with opened(chromium, url, tmp_path) as (page, errors, out):
        wait_text(page, "samples", "0")
        assert text(page, "mapstate") == "no map yet"
        tell = command("session", "tell", str(state), "4.5", "3", "-52.5")
        assert tell.proc.wait(timeout=120) == 0
        wait_text(page, "samples", "1")
        assert text(page, "mapstate") == "after 1 measurement"
        assert "(4.50, 3.00): -52.50" in text(page, "latest")
        assert colours(page, "mean") > 20
    assert errors == [] and out == []
    assert serve.interrupt() == 130
    assert "interrupted" in serve.line("err", containing="adaptsamp:")
    samples = read_log(log).samples
    assert samples[["x", "y", "value"]].values.tolist() == [[4.5, 3.0, -52.5]]


@pytest.mark.slow
def test_run_live_shows_the_run_as_it_goes(chromium, command, tmp_path):
    config = tmp_path / "long.yaml"
    config.write_text(yaml.safe_dump(long_config()))
    run = command(
        "run", str(config), "--out", str(tmp_path / "out"), "--live", "--live-port", "0", "--quiet"
    )
    url = run.line("err", containing="live map at").split(" at ")[1]
    with opened(chromium, url, tmp_path) as (page, errors, out):
        page.wait_for_function(
            "Number(document.getElementById('samples').textContent) >= 3", timeout=WAIT_MS
        )
        seen = int(text(page, "samples"))
        page.wait_for_function(
            f"Number(document.getElementById('samples').textContent) > {seen}", timeout=WAIT_MS
        )
        assert text(page, "title").startswith("RW, MaxVar")
        assert colours(page, "variance") > 20
    assert errors == [] and out == []
    assert run.interrupt() == 130


def test_a_burst_of_tells_ends_on_the_last_one(chromium, session, tmp_path):
    # Messages faster than the page draws merge; the drawing shows the latest state.
    with LiveView(session) as view, opened(chromium, view.url, tmp_path) as (page, errors, out):
        wait_text(page, "samples", "1")
        for _ in range(40):
            step(session)
            view.update()
        wait_text(page, "samples", "41")
        assert text(page, "mapstate") == "after 41 measurements"
        drawn = int(page.evaluate("document.body.dataset.version"))
        assert drawn == view.feed.version
    assert errors == [] and out == []
