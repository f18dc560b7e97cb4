"""Touches coded after the session from its video: BORIS, ELAN and plain tables.

:mod:`study.coding.mapping` reads the mapping file (codes to objects and trial
markers); :mod:`study.coding.readers` chooses the reader of a file:
:mod:`~study.coding.boris` (every BORIS 7-9 export layout, TSV/CSV/XLSX),
:mod:`~study.coding.elan` (every ELAN tier type, times from
:mod:`~study.coding.elan_times`) or :mod:`~study.coding.plain`, after
:mod:`~study.coding.filekind` has refused files that are not exports;
:mod:`study.coding.windows` finds the trials in the video, and
:mod:`study.coding.importer` cuts the events into trials, validates them and
writes them as ``source=video`` touches.
"""

from study.coding.errors import CodingError
from study.coding.events import CodedEvent
from study.coding.importer import ImportResult, import_video_coding
from study.coding.mapping import VideoCodingMapping, load_mapping
from study.coding.readers import read_boris, read_coded, read_elan, read_plain_csv

__all__ = [
    "CodedEvent",
    "CodingError",
    "ImportResult",
    "VideoCodingMapping",
    "import_video_coding",
    "load_mapping",
    "read_boris",
    "read_coded",
    "read_elan",
    "read_plain_csv",
]
