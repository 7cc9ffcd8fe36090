"""The live map's page: one self-contained HTML document (inline script, canvases).

It opens ``/events`` and redraws on each message: the posterior mean and
variance on the candidate grid, every sample as a dot, each robot's path (its
samples in order, then where it is), its position and its next target. The
numbers it shows are in the DOM (``#samples``, ``#latest``, ``#status``), so a
test or a screen reader reads what a person sees. Nothing is fetched from
another address.
"""

from __future__ import annotations

from importlib import resources

#: The page, as served.
PAGE = resources.files("adaptsamp.live").joinpath("page.html").read_text(encoding="utf-8")
