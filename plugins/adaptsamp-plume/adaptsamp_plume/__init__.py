"""Fields with several sources for adaptsamp: a gas plume (``plume``) and radiation (``radiation``).

Installed, they are fields by name in a study config (entry points of the
group ``adaptsamp.fields``); ``sources`` lists every source, and the study's
localisation table reports each source and whether all were found::

    field: {name: plume, sources: [[2, 2], [6, 6]], release_rates: [2, 1.5], wind_speed: 1}
"""

from adaptsamp_plume.plume import GaussianPlume
from adaptsamp_plume.radiation import PointSources

__all__ = ["GaussianPlume", "PointSources"]
