"""Acquisitions for adaptsamp: a travel-cost-aware wrapper over any variant (``TravelCost``)
and a batch UCB that chooses with the team's pending targets (``qUCB``).

Installed, they are variants by name in a study config (entry points of the
group ``adaptsamp.variants``)::

    sweep:
      variants:
        - {name: TravelCost, inner: Alpha0.25, per_metre: 0.2}
        - {name: TravelCost, inner: {name: UCB, beta: 4}, per_second: 0.05}
        - {name: qUCB, beta: 2}
"""

from adaptsamp_acquisitions.batch import BatchUCB
from adaptsamp_acquisitions.travel import TravelCost, TravelDiscounted, straight_lines

__all__ = ["BatchUCB", "TravelCost", "TravelDiscounted", "straight_lines"]
