"""The live map's web server: one page and its server-sent events, on localhost.

Standard library only (:mod:`http.server`): ``/`` is the page (everything inline,
nothing fetched from elsewhere), ``/events`` a stream of server-sent events, one
message per update of the feed, and ``/state`` the whole state as JSON. Every
thread of the server is stoppable: :meth:`LiveServer.stop` ends the event
streams (each waits at most :data:`TICK_S` between looks at the stop flag) and
the listening thread, and joins them.
"""

from __future__ import annotations

import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from types import TracebackType

from adaptsamp.live.feed import LiveFeed
from adaptsamp.live.page import PAGE

#: Longest an event stream waits for an update before it looks at the stop flag.
TICK_S = 0.25
#: Seconds between keep-alive comments on an idle stream (proxies drop silent ones).
KEEPALIVE_S = 15.0
#: Longest a write to a page may block (a page that stopped reading is dropped).
WRITE_TIMEOUT_S = 10.0


class LiveServerError(OSError):
    """The server cannot start (the port is taken, say); ``str(err)`` says where and why."""


class _Server(ThreadingHTTPServer):
    # Daemon threads never hold the process up; stop() joins the streams itself.
    daemon_threads = True
    feed: LiveFeed
    stopping: threading.Event
    streams: set[threading.Thread]


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    timeout = WRITE_TIMEOUT_S
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: object) -> None:  # noqa: A002
        """Quiet: a page's requests are not the command's output."""

    def do_GET(self) -> None:  # noqa: N802 (http.server's name)
        """Serve the page, its event stream or the state."""
        path = self.path.split("?", 1)[0]
        if path == "/":
            self._send(HTTPStatus.OK, "text/html; charset=utf-8", PAGE.encode())
        elif path == "/state":
            body, _, _ = self.server.feed.message(-1, 0)
            self._send(HTTPStatus.OK, "application/json", body.encode())
        elif path == "/events":
            self._events()
        else:
            self._send(HTTPStatus.NOT_FOUND, "text/plain", b"not found\n")

    def _send(self, status: HTTPStatus, kind: str, body: bytes) -> None:
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _events(self) -> None:
        """One message now, then one per update, until the page goes or the server stops."""
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Connection", "close")
        self.end_headers()
        self.close_connection = True
        feed, stopping = self.server.feed, self.server.stopping
        epoch, sent, version, idle = -1, 0, -1, 0.0
        me = threading.current_thread()
        self.server.streams.add(me)
        try:
            while not stopping.is_set():
                now = feed.wait(version, TICK_S)
                if now != version:
                    version = now
                    body, epoch, sent = feed.message(epoch, sent)
                    self.wfile.write(b"data: " + body.encode() + b"\n\n")
                    idle = 0.0
                else:
                    idle += TICK_S
                    if idle >= KEEPALIVE_S:
                        self.wfile.write(b": keep-alive\n\n")
                        idle = 0.0
                self.wfile.flush()
                if feed.closed:
                    break
        except (BrokenPipeError, ConnectionResetError, TimeoutError):
            return  # the page went away
        finally:
            self.server.streams.discard(me)


class LiveServer:
    """Serves the live page of ``feed`` on ``host:port`` in a thread of its own.

    Args:
        feed: What the page shows.
        host: The address to listen on (localhost by default: the page is the
            operator's, not the network's).
        port: The port; 0 takes a free one (see :attr:`url`).

    Raises:
        LiveServerError: If it cannot listen there.
    """

    def __init__(self, feed: LiveFeed, host: str = "127.0.0.1", port: int = 0) -> None:
        try:
            self._server = _Server((host, port), _Handler)
        except OSError as err:
            raise LiveServerError(
                f"cannot serve on {host}:{port} ({err.strerror or err})"
            ) from None
        self._server.feed = feed
        self._server.stopping = threading.Event()
        self._server.streams = set()
        self.feed = feed
        self._thread = threading.Thread(
            target=self._server.serve_forever,
            kwargs={"poll_interval": TICK_S},
            name="adaptsamp-live",
            daemon=True,
        )
        self._thread.start()

    @property
    def url(self) -> str:
        """The page's address."""
        address = self._server.server_address
        return f"http://{address[0]!s}:{address[1]}/"

    def stop(self) -> None:
        """End every stream and the listening thread; return once they have ended."""
        self._server.stopping.set()
        self._server.shutdown()
        self._thread.join()
        for stream in list(self._server.streams):  # each ends within TICK_S (or a write's timeout)
            stream.join(WRITE_TIMEOUT_S + TICK_S)
        self._server.server_close()

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.stop()
