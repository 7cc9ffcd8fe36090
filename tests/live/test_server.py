"""The live server without a browser: the page, the state, the event stream, stopping."""

import socket
import threading
import time
import urllib.error
import urllib.request

import pytest

from adaptsamp.live import LiveFeed, LiveServer, LiveServerError, LiveView
from tests.live.conftest import EventStream, get_json, step


def test_the_page_is_self_contained(session):
    with LiveView(session) as view, urllib.request.urlopen(view.url, timeout=10) as response:
        page = response.read().decode()
        assert response.headers["Content-Type"].startswith("text/html")
    assert "<canvas" in page and 'EventSource("events")' in page
    # Nothing from another address: no script, style or image source of its own.
    assert "http://" not in page and "https://" not in page and " src=" not in page


def test_the_state_holds_the_map_the_robots_and_the_samples(session):
    with LiveView(session) as view:
        message = get_json(view.url + "state")
    state = message["state"]
    assert message["first"] == 0 and len(message["samples"]) == 1
    robot, x, y, value, time_s = message["samples"][0]
    assert (robot, x, y, value) == (0, *session.points()[0].tolist(), session.events[1][4])
    assert state["samples"] == 1 and len(state["map"]["mean"]) == len(session.candidates)
    assert state["grid"]["columns"] == 10 and state["grid"]["rows"] == 15
    mean, _ = session.map()
    assert state["map"]["mean"] == pytest.approx(mean.tolist(), abs=1e-4)


def test_each_update_sends_only_the_new_samples(session):
    with LiveView(session) as view:
        stream = EventStream(view.url)
        first = stream.next()
        assert first["first"] == 0 and len(first["samples"]) == 1
        told = step(session)
        view.update()
        second = stream.next()
        assert second["first"] == 1 and [s[1:4] for s in second["samples"]] == [list(told)]
        assert second["state"]["samples"] == 2 and second["version"] > first["version"]
    stream.close()


def test_a_new_mission_resets_the_page(session):
    feed = LiveFeed("t")
    feed.update(session)
    with LiveServer(feed) as server:
        stream = EventStream(server.url)
        assert stream.next()["samples"]
        feed.reset("next run")
        message = stream.next()
        assert (
            message["reset"] is True
            and message["samples"] == []
            and message["title"] == ("next run")
        )
        feed.close()
    stream.close()


def test_stop_ends_every_stream_and_thread(session):
    before = threading.active_count()
    view = LiveView(session)
    streams = [EventStream(view.url) for _ in range(3)]
    for s in streams:
        assert s.next() is not None
    start = time.monotonic()
    view.close()
    for s in streams:
        while s.next(timeout=10) is not None:  # the feed's last message, then the end
            pass
        s.thread.join(timeout=10)
    assert time.monotonic() - start < 30  # bounded, not a speed figure: nothing hangs
    deadline = time.monotonic() + 10
    while threading.active_count() > before and time.monotonic() < deadline:
        time.sleep(0.05)
    assert threading.active_count() == before
    with pytest.raises(urllib.error.URLError):
        urllib.request.urlopen(view.url, timeout=5)


def test_a_port_in_use_is_refused_by_name(session):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        with pytest.raises(LiveServerError, match=f"cannot serve on 127.0.0.1:{port}"):
            LiveServer(LiveFeed(), port=port)


def test_an_unknown_path_is_not_found(session):
    with LiveView(session) as view, pytest.raises(urllib.error.HTTPError) as err:
        urllib.request.urlopen(view.url + "nothing", timeout=10)
    assert err.value.code == 404
