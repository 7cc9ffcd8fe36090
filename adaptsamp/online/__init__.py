"""Online: the map and the planner on measurements the world supplies (recorded files).

A file is read into a :class:`Recording` (CSV, Parquet, ROS 1 and ROS 2
bags), screened into a :class:`Survey` on a workspace (what is unusable is
counted, never used), then mapped (:func:`map_survey`; its figure is the report's
:func:`adaptsamp.report.map_figure`)
or replayed against a variant (:func:`replay`).
"""

from adaptsamp.mcap_log import reader as _mcap  # noqa: F401  (registers mcap)
from adaptsamp.online import bags, tables  # noqa: F401  (each registers its readers)
from adaptsamp.online.mapping import RecordedMap, map_survey
from adaptsamp.online.readers import READERS, RecordReader, read_recording, reader_for
from adaptsamp.online.records import OptionError, Recording, RecordingError, VariantOptionError
from adaptsamp.online.replay import Replay, replay
from adaptsamp.online.survey import Survey, survey

__all__ = [
    "READERS",
    "OptionError",
    "RecordReader",
    "RecordedMap",
    "Recording",
    "RecordingError",
    "Replay",
    "Survey",
    "VariantOptionError",
    "map_survey",
    "read_recording",
    "reader_for",
    "replay",
    "survey",
]
