"""A live page of a session driven in this process."""

from __future__ import annotations

from types import TracebackType
from typing import TYPE_CHECKING

from adaptsamp.live.feed import LiveFeed
from adaptsamp.live.server import LiveServer

if TYPE_CHECKING:
    from adaptsamp.engine.team_session import TeamSession as Session


class LiveView:
    """Serves the live page of ``session``; call :meth:`update` after its calls.

    Example:
        >>> with LiveView(session) as view:
        ...     print("open", view.url)
        ...     target = session.ask(0)
        ...     session.tell(0, *target.tolist(), value=-52.3)
        ...     view.update()

    Args:
        session: The session to show (its state now is the page's first).
        host: The address to listen on.
        port: The port (0: a free one).
        title: The page's heading (default: the session's scenario and variant).

    Raises:
        LiveServerError: If it cannot listen there.
    """

    def __init__(
        self, session: Session, host: str = "127.0.0.1", port: int = 0, title: str | None = None
    ) -> None:
        self.session = session
        if title is None:
            names = [getattr(session, k, None) for k in ("scenario_name", "variant_title")]
            title = ", ".join(n for n in names if n) or "adaptsamp session"
        self.feed = LiveFeed(title)
        self.feed.update(session)
        self.server = LiveServer(self.feed, host, port)

    @property
    def url(self) -> str:
        """The page's address."""
        return self.server.url

    def update(self, session: Session | None = None) -> None:
        """Show the session's state now (or that of ``session``, the same mission loaded anew)."""
        if session is not None:
            self.session = session
        self.feed.update(self.session)

    def close(self) -> None:
        """Stop serving (every thread of the server ends)."""
        self.feed.close()
        self.server.stop()

    def __enter__(self) -> LiveView:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
