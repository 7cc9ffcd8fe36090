"""A live map of a mission in the operator's browser, served from this machine.

:class:`LiveFeed` holds what the page shows and is updated by the process that
drives the session (after each ``ask`` and ``tell``); :class:`LiveServer`
serves the page and its server-sent events on localhost with the standard
library. :class:`LiveView` is both for a session in this process;
``adaptsamp session serve STATE`` follows a state file, and ``adaptsamp run
... --live`` a study's runs as they go.
"""

from adaptsamp.live.feed import LiveFeed
from adaptsamp.live.server import LiveServer, LiveServerError
from adaptsamp.live.view import LiveView

__all__ = ["LiveFeed", "LiveServer", "LiveServerError", "LiveView"]
