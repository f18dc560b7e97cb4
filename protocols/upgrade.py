"""``tart records upgrade``: bring a data folder of an earlier version into the BIDS layout.

Earlier versions of the suite wrote the robot runs to ``robot/<run>/run-<run>_...``,
the touches with ``agent, session, trial`` before ``onset, duration``, the sidecars'
column dictionary under ``Columns``, and no dataset files. Such folders read as they
are (nothing needs upgrading to be analysed); this makes one a valid BIDS dataset:

- each robot run moves to ``derivatives/tart-robot/sub-<run>/beh/`` (the supervised
  experiment's ``robot/classify/`` to ``derivatives/tart-robot/classify/``);
- every record table whose columns or sidecar are in an earlier layout is rewritten in
  the current one, its values, provenance and other sidecar keys kept (the sidecar
  gains ``Upgraded``: the tart version and the file it came from);
- the dataset files are written (:mod:`protocols.dataset`), and ``participants.tsv``
  lists every participant.

Each file is written (atomically) before its old copy is removed, so an interrupted
upgrade leaves every record readable, and running it again finishes it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from protocols.atomic import fsync_dir
from protocols.dataset import ensure_dataset, ensure_robot_derivative, register_participant
from protocols.errors import TartError
from protocols.paths import (
    LEGACY_ROBOT_DIR,
    TASK,
    find_records,
    robot_derivative,
)
from protocols.records import PARTICIPANT_KINDS, SCHEMAS, TRIALS, TableSchema
from protocols.tsv import (
    FORMER_COLUMNS,
    PROVENANCE,
    read_sidecar,
    read_table,
    sidecar_extras,
    sidecar_path,
    write_table,
)

__all__ = ["Upgrade", "upgrade_records"]


@dataclass
class Upgrade:
    """What :func:`upgrade_records` did (or, with ``dry_run``, would do)."""

    moved: list[tuple[Path, Path]] = field(default_factory=list)
    """(old, new) paths of the files moved, a table and its sidecar each."""
    rewritten: list[Path] = field(default_factory=list)
    """Tables rewritten in place in the current layout."""
    participants: list[str] = field(default_factory=list)
    """Participants whose row of ``participants.tsv`` was written."""

    @property
    def changed(self) -> bool:
        return bool(self.moved or self.rewritten)


def _schema_of(path: Path) -> TableSchema | None:
    tail = path.name.removesuffix(".tsv").rsplit("_", 1)[-1]
    return next((s for s in SCHEMAS.values() if s.suffix == tail), None)


def _is_current(path: Path, schema: TableSchema) -> bool:
    header = path.read_text(encoding="utf-8").split("\n", 1)[0].split("\t")
    side = read_sidecar(path)
    return (header == schema.column_names and FORMER_COLUMNS not in side
            and all(name in side for name in schema.column_names))


def _rewrite(source: Path, target: Path, schema: TableSchema) -> None:
    """Write ``source``'s table in the current layout at ``target``, keeping its sidecar's keys."""
    from protocols import __version__

    frame = read_table(source, schema)
    side = read_sidecar(source)
    provenance = side.get(PROVENANCE)
    extras = sidecar_extras(side, schema)
    extras["Upgraded"] = {"version": __version__, "from": source.name}
    write_table(target, frame, schema, provenance if isinstance(provenance, dict) else None,
                extras)


def _legacy_runs(root: Path) -> list[Path]:
    """The folders ``robot/<run>/`` (and ``robot/classify/``) earlier versions wrote."""
    runs = []
    for folder in sorted(root.rglob(LEGACY_ROBOT_DIR)):
        if folder.is_dir():
            runs += [run for run in sorted(folder.iterdir()) if run.is_dir() and (
                run.name == "classify" or any(run.glob(f"run-{run.name}_task-{TASK}_*")))]
    return runs


def _participant_trials(root: Path, path: Path) -> bool:
    """Whether ``path`` is a participant's ``sub-*/ses-*/beh/`` trials file of a data folder."""
    parts = path.relative_to(root).parts
    return (len(parts) >= 4 and "derivatives" not in parts and path.parent.name == "beh"
            and parts[-3].startswith("ses-") and parts[-4].startswith("sub-"))


def _move(source: Path, target: Path, schema: TableSchema | None, plan: Upgrade,
          dry_run: bool) -> None:
    if target.exists():
        raise TartError(f"{target}: exists already, so {source} cannot move there; move or "
                        "remove one of the two")
    plan.moved.append((source, target))
    if dry_run:
        return
    if schema is not None:
        _rewrite(source, target, schema)
        sidecar_path(source).unlink(missing_ok=True)
        source.unlink()
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        os.replace(source, target)
        fsync_dir(target.parent)
    fsync_dir(source.parent)


def upgrade_records(root: str | Path, dry_run: bool = False) -> Upgrade:
    """Upgrade every data folder under ``root`` to the current layout (see the module).

    Parameters
    ----------
    root : path
        A data folder, or a folder of them (e.g. a sweep's output).
    dry_run : bool
        Report what would change, change nothing.

    Returns
    -------
    Upgrade
        What was moved, rewritten and registered.
    """
    root = Path(root)
    if not root.is_dir():
        raise TartError(f"{root}: no such data folder")
    plan = Upgrade()
    data_folders: set[Path] = set()
    robot_folders: set[Path] = set()
    for run in _legacy_runs(root):
        data = run.parent.parent
        data_folders.add(data)
        robot_folders.add(data)
        new = robot_derivative(data) / ("classify" if run.name == "classify" else
                                        f"sub-{run.name}/beh")
        for source in sorted(run.iterdir()):
            schema = _schema_of(source) if source.suffix == ".tsv" else None
            if source.suffix == ".json" and source.with_suffix(".tsv").exists():
                continue  # a table's sidecar: moved with its table
            name = source.name
            if run.name != "classify":
                name = name.replace(f"run-{run.name}_", f"sub-{run.name}_", 1)
            _move(source, new / name, schema, plan, dry_run)
        if not dry_run:
            for folder in (run, run.parent):
                if folder.is_dir() and not any(folder.iterdir()):
                    folder.rmdir()
    moved = {old for old, _ in plan.moved}
    for paths in find_records(root).values():
        for path in paths:
            schema = _schema_of(path)
            if path in moved or schema is None or _is_current(path, schema):
                continue
            plan.rewritten.append(path)
            if not dry_run:
                _rewrite(path, path, schema)
    for path in find_records(root)["trials"]:
        if path in moved or not _participant_trials(root, path):
            continue
        subject = path.parents[2]
        data = subject.parent
        data_folders.add(data)
        kinds = set(read_table(path, TRIALS)["agent_kind"].astype(str))
        if len(kinds) == 1 and kinds <= set(PARTICIPANT_KINDS):
            plan.participants.append(subject.name.removeprefix("sub-"))
            if not dry_run:
                register_participant(data, plan.participants[-1], kinds.pop())
    if not dry_run:
        for data in sorted(data_folders):
            if data in robot_folders:
                ensure_robot_derivative(data)
            else:
                ensure_dataset(data)
    return plan
