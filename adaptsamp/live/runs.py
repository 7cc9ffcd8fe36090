"""A study's runs on the live page, as they go (``adaptsamp run ... --live``)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from adaptsamp.engine.simulation import SAMPLE_HOOKS, Simulation
from adaptsamp.live.feed import LiveFeed


@contextmanager
def showing_runs(feed: LiveFeed) -> Iterator[None]:
    """Publish every run of this process to ``feed`` after each of its samples.

    Only runs in this process are seen: the study must run them here (the
    serial executor). A new run starts a new mission on the page.
    """
    current: list[Simulation] = []

    def show(simulation: Simulation) -> None:
        setup = simulation.setup
        title = f"{setup.scenario.name}, {setup.variant_name} (seed {setup.seed})"
        if not current or current[0] is not simulation:
            current[:] = [simulation]
            feed.reset(title)
        feed.update(simulation.session, title)

    SAMPLE_HOOKS.append(show)
    try:
        yield
    finally:
        SAMPLE_HOOKS.remove(show)
