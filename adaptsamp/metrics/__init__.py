"""Metrics: what is recorded about the map and the team after every sample."""

from adaptsamp.metrics.localization import localized, nearest_source, source_error, sources_found
from adaptsamp.metrics.map_quality import mean_variance, rmse

__all__ = ["localized", "mean_variance", "nearest_source", "rmse", "source_error", "sources_found"]
