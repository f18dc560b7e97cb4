"""The ground floor of TART: vocabulary, record schemas, file I/O and protocol files.

Nothing here imports the rest of the project; ``study``, ``robot`` and
``analysis`` all build on it and talk to each other only through these records.
"""

from protocols.atomic import EventLog, atomic_write_bytes, atomic_write_text, read_event_log
from protocols.errors import DesignError, ProtocolError, RecordError, TartError
from protocols.paths import TASK, find_records, human_path, robot_path
from protocols.protocol import load_protocol, packaged_protocol, register_protocol_kind
from protocols.records import (
    DESIGN,
    ROUNDS,
    SCHEMAS,
    TOUCHES,
    TRIALS,
    DesignRow,
    RoundRecord,
    TableSchema,
    TouchRecord,
    TrialRecord,
    records_from_frame,
    records_to_frame,
)
from protocols.tsv import read_sidecar, read_table, write_table

__version__ = "0.1.0"

__all__ = [
    "DESIGN",
    "ROUNDS",
    "SCHEMAS",
    "TASK",
    "TOUCHES",
    "TRIALS",
    "DesignError",
    "DesignRow",
    "EventLog",
    "ProtocolError",
    "RecordError",
    "RoundRecord",
    "TableSchema",
    "TartError",
    "TouchRecord",
    "TrialRecord",
    "__version__",
    "atomic_write_bytes",
    "atomic_write_text",
    "find_records",
    "human_path",
    "load_protocol",
    "packaged_protocol",
    "read_event_log",
    "read_sidecar",
    "read_table",
    "records_from_frame",
    "records_to_frame",
    "register_protocol_kind",
    "robot_path",
    "write_table",
]
