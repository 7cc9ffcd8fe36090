"""Metrics: what is recorded about the map and the team after every sample."""

from adaptsamp.metrics.interest import interest_area, interest_trace
from adaptsamp.metrics.localization import localized, nearest_source, source_error, sources_found
from adaptsamp.metrics.map_quality import mean_variance, nlpd, rmse

__all__ = [
    "interest_area",
    "interest_trace",
    "localized",
    "mean_variance",
    "nearest_source",
    "nlpd",
    "rmse",
    "source_error",
    "sources_found",
]
