"""BIDS-style names for record files.

Humans: ``sub-<label>/ses-<label>/beh/sub-<label>_ses-<label>_task-fabric4afc_<suffix>.tsv``.
Robot runs: ``robot/<run>/run-<run>_task-fabric4afc_<suffix>.tsv``.
"""

from __future__ import annotations

import re
from pathlib import Path

from protocols.errors import TartError
from protocols.records import LABEL_PATTERN, SCHEMAS

__all__ = ["TASK", "check_label", "find_records", "human_path", "robot_path"]

TASK = "fabric4afc"
_LABEL = re.compile(LABEL_PATTERN)


def check_label(label: str, what: str = "label") -> str:
    """Return ``label`` if it is a BIDS label (letters and digits), else raise."""
    if not _LABEL.fullmatch(str(label)):
        raise TartError(f"{what} {label!r} must be letters and digits only (BIDS label)")
    return str(label)


def human_path(root: str | Path, participant: str, session: str, suffix: str,
               ext: str = ".tsv") -> Path:
    """Path of a participant's record file.

    >>> human_path("data", "01", "01", "beh").as_posix()
    'data/sub-01/ses-01/beh/sub-01_ses-01_task-fabric4afc_beh.tsv'
    """
    sub, ses = check_label(participant, "participant"), check_label(session, "session")
    stem = f"sub-{sub}_ses-{ses}_task-{TASK}_{suffix}"
    return Path(root) / f"sub-{sub}" / f"ses-{ses}" / "beh" / f"{stem}{ext}"


def robot_path(root: str | Path, run: str, suffix: str, ext: str = ".tsv") -> Path:
    """Path of a robot run's record file.

    >>> robot_path("data", "variance01", "rounds").as_posix()
    'data/robot/variance01/run-variance01_task-fabric4afc_rounds.tsv'
    """
    run = check_label(run, "run")
    return Path(root) / "robot" / run / f"run-{run}_task-{TASK}_{suffix}{ext}"


def find_records(root: str | Path) -> dict[str, list[Path]]:
    """All record TSVs under ``root``, by table name (design, trials, touches, rounds)."""
    root = Path(root)
    found: dict[str, list[Path]] = {name: [] for name in SCHEMAS}
    for schema in SCHEMAS.values():
        found[schema.name] = sorted(root.rglob(f"*_{schema.suffix}.tsv"))
    return found
