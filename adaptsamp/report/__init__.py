"""Report: a study's run files -> figures, tables, a self-contained HTML page and Markdown.

data (a study directory opened for figures) + scene (what a run's spec rebuilds:
truth, candidates, sources, cells) -> timeseries, maps, localization_figure, sources
(the figures, drawn in one style) + formatted_tables -> pages (report.html, report.md)
-> writer (the report directory); animation draws one run sample by sample;
map_figure draws a map without a simulated run (recorded data, a session).
"""

from adaptsamp.deprecation import renamed
from adaptsamp.report.animation import animate_run
from adaptsamp.report.data import RunData, Study, locate_run, open_study
from adaptsamp.report.maps import map_figure, run_figure
from adaptsamp.report.scene import Scene, scene_of
from adaptsamp.report.writer import MapSelection, Report, write_report

__all__ = [
    "Report",
    "RunData",
    "Scene",
    "MapSelection",
    "Study",
    "animate_run",
    "locate_run",
    "map_figure",
    "open_study",
    "run_figure",
    "scene_of",
    "write_report",
]

__getattr__ = renamed(__name__, {"Selection": "adaptsamp.report.writer.MapSelection"})
