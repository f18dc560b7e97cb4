"""Touches coded after the session from its video: BORIS, ELAN and plain CSV files.

:mod:`study.coding.mapping` reads the mapping file (codes to objects and trial
markers), :mod:`study.coding.readers` turns each tool's export into coded
events, and :mod:`study.coding.importer` cuts them into trials, validates them
and writes them as ``source=video`` touches.
"""

from study.coding.importer import CodingError, ImportResult, import_video_coding
from study.coding.mapping import VideoCodingMapping, load_mapping
from study.coding.readers import CodedEvent, read_boris, read_coded, read_elan, read_plain_csv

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
