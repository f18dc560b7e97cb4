"""The BIDS dataset files of a data folder: its description, README, ``.bidsignore`` and
``participants.tsv``.

A data folder is a BIDS dataset (raw: the participants' records) with the robot runs
as a derivative dataset inside it (``derivatives/tart-robot/``). The suite writes the
dataset files when it first writes records into a folder and never overwrites what a
lab has written there: an existing ``dataset_description.json`` only gains a
``GeneratedBy`` entry for a new tart version, an existing ``.bidsignore`` only the
patterns it lacks, an existing ``participants.tsv`` keeps its other columns and rows.

Examples
--------
>>> import tempfile, pathlib
>>> root = pathlib.Path(tempfile.mkdtemp()) / "data"
>>> _ = ensure_dataset(root)
>>> sorted(p.name for p in root.iterdir())
['.bidsignore', 'README.md', 'dataset_description.json']
>>> _ = update_participant(root, "01", "human", "passed")
>>> (root / "participants.tsv").read_text()
'participant_id\\tagent_kind\\tscreening\\nsub-01\\thuman\\tpassed\\n'
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd

from protocols.atomic import atomic_write_text
from protocols.errors import TartError
from protocols.paths import TASK, check_label, robot_derivative
from protocols.records import PARTICIPANTS
from protocols.tsv import MISSING, parse_table, read_sidecar, read_text_table

__all__ = [
    "BIDS_VERSION",
    "DESCRIPTION",
    "PARTICIPANTS_TSV",
    "ensure_dataset",
    "ensure_derivative",
    "ensure_robot_derivative",
    "participant_screening",
    "read_participants",
    "register_participant",
    "update_participant",
]

BIDS_VERSION = "1.9.0"
"""The BIDS version the data folders follow (``BIDSVersion``)."""
DESCRIPTION = "dataset_description.json"
README = "README.md"
BIDSIGNORE = ".bidsignore"
PARTICIPANTS_TSV = "participants.tsv"
DEFAULT_NAME = "Fabric recognition by touch (TART, task fabric4afc)"

RAW_IGNORED = (
    ("the session's event log: the history its records are rebuilt from (tart session)",
     ("*_log.jsonl",)),
    ("a blinded session's setup sheet, for the assistant who lays out the fabrics",
     ("*_setupsheet.txt",)),
    ("trial orders and their setup sheets (tart design --out into a data folder)",
     ("*_design.tsv", "*_design.json", "*_setup.html")),
    ("robot runs as earlier versions of tart wrote them (tart records upgrade moves them "
     "to derivatives/tart-robot/)", ("/robot/",)),
)
"""What the raw dataset's ``.bidsignore`` lists, and why: the suite's files BIDS has no
name for. They stay beside the records they belong to."""

ROBOT_IGNORED = (
    ("the robot learner's state after every round (tart robot run): BIDS has no suffix "
     "for it", ("*_rounds.tsv", "*_rounds.json")),
    ("trials the arm gave up on (tart robot run on hardware)", ("*_aborted.json",)),
    ("the supervised experiment (tart robot classify): one table of a whole experiment",
     ("/classify/",)),
)
"""What the robot derivative's ``.bidsignore`` lists, and why."""


def _version() -> str:
    from protocols import __version__

    return __version__


def _tart_entry(description: str) -> dict[str, Any]:
    return {"Name": "tart", "Version": _version(), "Description": description}


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise TartError(f"{path}: not valid JSON ({exc})") from None


def _write_json(path: Path, value: Any) -> None:
    atomic_write_text(path, json.dumps(value, indent=2, ensure_ascii=False) + "\n")


def _ensure_description(folder: Path, fresh: dict[str, Any], what: str) -> None:
    """Write ``fresh`` as the folder's description, or add this tart to an existing one."""
    path = folder / DESCRIPTION
    if not path.exists():
        _write_json(path, fresh)
        return
    description = _read_json(path)
    if not isinstance(description, dict):
        raise TartError(f"{path}: must hold a JSON object (BIDS dataset_description)")
    generated = description.get("GeneratedBy", [])
    if not isinstance(generated, list):
        raise TartError(f"{path}: 'GeneratedBy' must be a list (BIDS)")
    if any(isinstance(g, dict) and g.get("Name") == "tart" and g.get("Version") == _version()
           for g in generated):
        return
    _write_json(path, {**description, "GeneratedBy": [*generated, _tart_entry(what)]})


def _ensure_ignored(folder: Path, ignored: tuple[tuple[str, tuple[str, ...]], ...]) -> None:
    path = folder / BIDSIGNORE
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    have = {line.strip() for line in text.splitlines()}
    lines = []
    for why, patterns in ignored:
        missing = [p for p in patterns if p not in have]
        if missing:
            lines += [f"# {why}", *missing]
    if not lines:
        return
    if not text:
        lines = ["# Files of the TART suite that BIDS has no name for; the BIDS validator",
                 "# skips what this file lists (gitignore patterns).", *lines]
    atomic_write_text(path, text + ("\n" if text and not text.endswith("\n") else "")
                      + "\n".join(lines) + "\n")


def _ensure_readme(folder: Path, text: str) -> None:
    path = folder / README
    if not any(folder.glob("README*")):
        atomic_write_text(path, text)


def _raw_readme(name: str) -> str:
    return f"""# {name}

Records of a fabric-recognition study by touch (BIDS task `{TASK}`): an agent touches
a reference fabric and four comparison fabrics and says which comparison is the
reference's fabric. Written by the TART suite (tart {_version()}); a BIDS dataset
(behavioural data, BIDS {BIDS_VERSION}).

- `participants.tsv` — one row per participant: `agent_kind` (`human`, or
  `simulated`: a model-made participant of `tart simulate participants`, not a
  person) and `screening`.
- `sub-<p>/ses-<s>/beh/sub-<p>_ses-<s>_task-{TASK}_beh.tsv` — one row per completed
  trial: layout, response, `correct`, `n_touches`, `response_time`.
- `..._events.tsv` — one row per touch: `onset` and `duration` in seconds from the
  start of the touch's trial (the `trial` column), the touched `object` (0 = the
  reference, 1-4 = the comparisons), and its `source` (live, video or robot).
- Each table's `.json` sidecar describes its columns and holds its provenance
  (tart version, command, seed) and, for a session, the screening, every
  confirmation and correction of a response, and the aborted attempts.
- `..._log.jsonl` — a session's event log, listed in `.bidsignore` with the suite's
  other files that BIDS has no name for.
- `derivatives/tart-robot/` — the robot runs, a BIDS derivative dataset.

Before publishing, fill in `Authors`, `License` and the other fields of
`dataset_description.json`, and describe the study (fabrics, participants,
apparatus) in this file.
"""


def _robot_readme() -> str:
    return f"""# TART robot runs

The robot side of the study (tart robot run), as a BIDS derivative dataset: tart
{_version()} made it, and matched runs take each trial's touch budget from the
participants' records in `../../`. Each robot run is one robot agent (one strategy,
seed and, for matched runs, participant), so each is a subject here:

- `sub-<run>/beh/sub-<run>_task-{TASK}_beh.tsv` — one row per trial, with the columns
  of the participants' trials (`agent_kind` = `robot`, `strategy`, `matched_to`).
- `..._events.tsv` — one row per press: `onset`, `duration`, `object`, and on hardware
  the contact forces and depth.
- `..._rounds.tsv` — the learner's state after every round (predicted probabilities,
  MC-dropout variances, entropy); `.bidsignore` lists it, as BIDS has no suffix for it.
- Each sidecar describes its columns and holds the run's provenance: protocol,
  settings, seed, and each trial's trajectory id (trials with one id replay one
  trajectory: one sample, not several).
"""


def ensure_dataset(root: str | Path, name: str | None = None) -> Path:
    """Make ``root`` a BIDS dataset: its description, README and ``.bidsignore``.

    Parameters
    ----------
    root : path
        The data folder (made if missing).
    name : str, optional
        The dataset's ``Name`` when the description is new.

    Returns
    -------
    Path
        ``root/dataset_description.json``. A malformed existing one raises
        :class:`protocols.TartError` naming it.
    """
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    _ensure_description(root, {
        "Name": name or DEFAULT_NAME, "BIDSVersion": BIDS_VERSION, "DatasetType": "raw",
        "GeneratedBy": [_tart_entry("the records of the study's sessions")],
    }, "the records of the study's sessions")
    _ensure_readme(root, _raw_readme(name or DEFAULT_NAME))
    _ensure_ignored(root, RAW_IGNORED)
    return root / DESCRIPTION


def ensure_robot_derivative(root: str | Path) -> Path:
    """Make ``root`` a dataset and ``root/derivatives/tart-robot`` its robot derivative.

    Returns the derivative's folder.
    """
    ensure_dataset(root)
    folder = robot_derivative(root)
    folder.mkdir(parents=True, exist_ok=True)
    what = "robot runs (tart robot run)"
    _ensure_description(folder, {
        "Name": "TART robot runs", "BIDSVersion": BIDS_VERSION, "DatasetType": "derivative",
        "GeneratedBy": [_tart_entry(what)],
    }, what)
    _ensure_readme(folder, _robot_readme())
    _ensure_ignored(folder, ROBOT_IGNORED)
    return folder


def ensure_derivative(folder: str | Path, name: str, what: str, readme: str,
                      ignored: tuple[tuple[str, tuple[str, ...]], ...] = ()) -> Path:
    """Make ``folder`` (``DATA/derivatives/<name>/``) a BIDS derivative dataset of tart's.

    Its description (``DatasetType: derivative``, tart in ``GeneratedBy`` for ``what``),
    ``readme`` as its README unless it has one, and ``ignored`` in its ``.bidsignore`` (the
    files BIDS has no name for, each group with why). Returns the folder.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    _ensure_description(folder, {
        "Name": name, "BIDSVersion": BIDS_VERSION, "DatasetType": "derivative",
        "GeneratedBy": [_tart_entry(what)],
    }, what)
    _ensure_readme(folder, readme)
    if ignored:
        _ensure_ignored(folder, ignored)
    return folder


# --- participants.tsv ---------------------------------------------------------------------

@contextlib.contextmanager
def _locked(root: Path) -> Iterator[None]:
    """Hold the data folder's participants lock (processes writing into one folder at once)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - no advisory locks (Windows): one writer at a time
        yield
        return
    with open(root / ".participants.lock", "a", encoding="utf-8") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def read_participants(root: str | Path) -> pd.DataFrame:
    """The data folder's ``participants.tsv`` as text (every column; empty if none).

    The suite's columns are checked like any record's (file, row and column named in a
    :class:`protocols.RecordError`); a lab's own columns are kept as they are.
    """
    path = Path(root) / PARTICIPANTS_TSV
    if not path.exists():
        return pd.DataFrame(columns=PARTICIPANTS.column_names, dtype=object)
    frame = read_text_table(path, required="participant_id")
    ours = frame.reindex(columns=PARTICIPANTS.column_names, fill_value=MISSING)
    parse_table(ours, PARTICIPANTS, path)
    return frame


def update_participant(root: str | Path, participant: str, agent_kind: str,
                       screening: str | None = None) -> Path:
    """Set one participant's row of ``participants.tsv`` (added if new), and its JSON.

    Parameters
    ----------
    root : path
        The data folder.
    participant : str
        The label (``sub-<label>``).
    agent_kind : {"human", "simulated"}
    screening : {"passed", "overridden"} or None
        Over all of the participant's sessions (None: none recorded one).

    Returns
    -------
    Path
        ``root/participants.tsv``. The lab's other columns of the row are kept.
    """
    root = Path(root)
    subject = f"sub-{check_label(participant, 'participant')}"
    values = {"participant_id": subject, "agent_kind": agent_kind,
              "screening": MISSING if screening is None else screening}
    root.mkdir(parents=True, exist_ok=True)
    with _locked(root):
        frame = read_participants(root)
        for name in PARTICIPANTS.column_names:
            if name not in frame.columns:
                frame[name] = MISSING
        rows = frame.index[frame["participant_id"] == subject]
        row = rows[0] if len(rows) else len(frame)
        if not len(rows):
            frame.loc[row] = [MISSING] * len(frame.columns)
        for name, value in values.items():
            frame.loc[row, name] = value
        parse_table(frame[PARTICIPANTS.column_names], PARTICIPANTS, root / PARTICIPANTS_TSV)
        side = root / "participants.json"
        dictionary = _read_json(side) if side.exists() else {}
        if not isinstance(dictionary, dict):
            raise TartError(f"{side}: must hold a JSON object (BIDS data dictionary)")
        _write_json(side, {**dictionary,
                           **{c.name: c.sidecar() for c in PARTICIPANTS.columns}})
        body = "\t".join(frame.columns) + "\n" + "".join(
            "\t".join(str(v) for v in row) + "\n"
            for row in frame.itertuples(index=False, name=None))
        atomic_write_text(root / PARTICIPANTS_TSV, body)
    return root / PARTICIPANTS_TSV


def participant_screening(root: str | Path, participant: str) -> str | None:
    """``passed``, ``overridden`` or None, over the participant's recorded sessions.

    Read from each session's trials sidecar (``Screening``, which ``tart session``
    writes): ``overridden`` when any screening was failed and overridden (with a
    reason), ``passed`` when every recorded one was passed, None when no session
    recorded one (sessions run without screening, simulated participants).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> participant_screening(pathlib.Path(tempfile.mkdtemp()), "01") is None
    True
    """
    label = check_label(participant, "participant")
    results = []
    for path in sorted((Path(root) / f"sub-{label}").glob(
            f"ses-*/beh/sub-{label}_ses-*_task-{TASK}_beh.tsv")):
        screening = read_sidecar(path).get("Screening")
        if isinstance(screening, dict) and "passed" in screening:
            results.append(bool(screening["passed"]))
    if not results:
        return None
    return "passed" if all(results) else "overridden"


def register_participant(root: str | Path, participant: str, agent_kind: str) -> Path:
    """Write the participant's row of ``root/participants.tsv`` from their records.

    The screening is :func:`participant_screening`'s, so the row says the same
    whichever session, import or simulation wrote it last.

    Parameters
    ----------
    root : path
        The data folder.
    participant : str
        The label.
    agent_kind : {"human", "simulated"}

    Returns
    -------
    Path
        The ``participants.tsv``.
    """
    return update_participant(root, participant, agent_kind,
                              participant_screening(root, participant))
