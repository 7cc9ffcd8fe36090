"""Metrics: what is recorded about the map and the team after every sample."""

from adaptsamp.metrics.map_quality import localized, mean_variance, rmse

__all__ = ["localized", "mean_variance", "rmse"]
