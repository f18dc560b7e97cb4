"""BIDS names for record files.

Humans (the raw BIDS dataset of a data folder)::

    sub-<label>/ses-<label>/beh/sub-<label>_ses-<label>_task-fabric4afc_<suffix>.tsv

Robot runs (a BIDS derivative dataset inside it, ``derivatives/tart-robot/``; each run
is one robot agent, so it is a subject of that dataset)::

    derivatives/tart-robot/sub-<run>/beh/sub-<run>_task-fabric4afc_<suffix>.tsv

Earlier versions of the suite wrote robot runs to ``robot/<run>/run-<run>_task-...``:
those are still found and read (:func:`find_records` looks everywhere), a run begun
there continues there (:func:`robot_path`), and ``tart records upgrade`` moves them.
"""

from __future__ import annotations

import re
from pathlib import Path

from protocols.errors import TartError
from protocols.records import LABEL_PATTERN, SCHEMAS, TASK

__all__ = ["LEGACY_ROBOT_DIR", "ROBOT_DERIVATIVE", "TASK", "check_label", "find_records",
           "human_path", "legacy_robot_path", "robot_derivative", "robot_path"]

ROBOT_DERIVATIVE = Path("derivatives") / "tart-robot"
"""Where a data folder keeps its robot runs: a BIDS derivative dataset of its own."""
LEGACY_ROBOT_DIR = "robot"
"""The robot runs' folder of earlier versions (``robot/<run>/``), still read."""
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


def robot_derivative(root: str | Path) -> Path:
    """The robot runs' derivative dataset of a data folder.

    >>> robot_derivative("data").as_posix()
    'data/derivatives/tart-robot'
    """
    return Path(root) / ROBOT_DERIVATIVE


def legacy_robot_path(root: str | Path, run: str, suffix: str, ext: str = ".tsv") -> Path:
    """Where earlier versions of the suite put a robot run's record file.

    >>> legacy_robot_path("data", "variance01", "rounds").as_posix()
    'data/robot/variance01/run-variance01_task-fabric4afc_rounds.tsv'
    """
    run = check_label(run, "run")
    return Path(root) / LEGACY_ROBOT_DIR / run / f"run-{run}_task-{TASK}_{suffix}{ext}"


def robot_path(root: str | Path, run: str, suffix: str, ext: str = ".tsv") -> Path:
    """Path of a robot run's record file.

    A run that an earlier version began in ``robot/<run>/`` continues there, so a
    resumed run never lies in two places (``tart records upgrade`` moves it).

    >>> robot_path("data", "variance01", "rounds").as_posix()
    'data/derivatives/tart-robot/sub-variance01/beh/sub-variance01_task-fabric4afc_rounds.tsv'
    """
    legacy = legacy_robot_path(root, run, suffix, ext)
    if legacy.parent.is_dir():
        return legacy
    stem = f"sub-{run}_task-{TASK}_{suffix}{ext}"
    return robot_derivative(root) / f"sub-{run}" / "beh" / stem


def find_records(root: str | Path) -> dict[str, list[Path]]:
    """All record TSVs under ``root``, by table name (design, trials, touches, rounds).

    Found by their suffix wherever they lie, so the layouts of earlier versions read too.
    """
    root = Path(root)
    found: dict[str, list[Path]] = {name: [] for name in SCHEMAS}
    for schema in SCHEMAS.values():
        found[schema.name] = sorted(root.rglob(f"*_{schema.suffix}.tsv"))
    return found
