"""Metrics: what is recorded about the map and the team after every sample."""

from adaptsamp.metrics.localization import localized, nearest_source, sources_found
from adaptsamp.metrics.map_quality import mean_variance, nlpd, rmse

__all__ = ["localized", "mean_variance", "nearest_source", "nlpd", "rmse", "sources_found"]
