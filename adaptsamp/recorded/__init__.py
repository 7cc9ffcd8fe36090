"""Recorded: measurements the world supplied (files, bags), mapped or replayed against a variant.

A file is read into a :class:`Recording` (CSV, Parquet, ROS 1 and ROS 2
bags), screened into a :class:`Survey` on a workspace (what is unusable is
counted, never used), then mapped (:func:`map_survey`; its figure is the report's
:func:`adaptsamp.report.map_figure`)
or replayed against a variant (:func:`replay`).
"""

from adaptsamp.recorded import ros_bags, table_files  # noqa: F401  (each registers its readers)
from adaptsamp.recorded.readers import READERS, RecordReader, read_recording, reader_for
from adaptsamp.recorded.recording import OptionError, Recording, RecordingError, VariantOptionError
from adaptsamp.recorded.replay import Replay, replay
from adaptsamp.recorded.survey import Survey, survey
from adaptsamp.recorded.survey_map import RecordedMap, map_survey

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
