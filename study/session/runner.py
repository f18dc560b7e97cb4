"""The session runner: the state machine plus its event log and record files.

The runner is what makes a session crash-safe. Every event goes to an
append-only, fsynced :class:`protocols.EventLog` *before* the state changes;
after each confirmed trial, correction or aborted attempt the trials
(``_beh.tsv``) and touches (``_events.tsv``) records are rewritten atomically
from the state. ``resume`` rebuilds the state by replaying the log, marks an
interrupted attempt as aborted (it stays in the log and in the trials
sidecar) and continues at the first unconfirmed trial.

Every key press is one fsynced line (``key`` when it meant nothing on that
screen); a change of screen adds a ``screen_shown`` line after it, which
replay ignores.

Files, under ``<data>/sub-<p>/ses-<s>/beh/``:

- ``..._log.jsonl`` the event log (one JSON object a line; the history);
- ``..._beh.tsv`` + ``.json`` the trials record; the sidecar holds the
  screening, every confirmation and correction, and the aborted attempts;
- ``..._events.tsv`` + ``.json`` the live-coded touches of confirmed trials;
- ``..._setupsheet.txt`` (blinded mode) the layouts for the second person.

The data folder is a BIDS dataset (:func:`protocols.dataset.ensure_dataset`, made
before the session's first event) whose ``participants.tsv`` gets the participant's
row with the session's first records.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

from protocols import (
    DESIGN,
    TOUCHES,
    TRIALS,
    DesignRow,
    EventLog,
    TartError,
    TouchRecord,
    __version__,
    atomic_write_text,
    human_path,
    read_event_log,
    read_sidecar,
    read_table,
    records_from_frame,
    write_table,
)
from protocols.atomic import fsync_dir
from protocols.dataset import ensure_dataset, read_participants, register_participant
from protocols.paths import check_label
from study.session.machine import SessionMachine

__all__ = ["SessionError", "SessionRunner", "load_design", "session_paths"]

# Events after which the records are rewritten.
_WRITE_AFTER = {"confirm", "correct", "abort", "quit", "session_resume", "screening"}


class SessionError(TartError):
    """A session cannot be started or resumed as asked."""


def session_paths(root: str | Path, participant: str, session: str) -> dict[str, Path]:
    """The files of one session (see the module docstring)."""
    return {
        "log": human_path(root, participant, session, "log", ext=".jsonl"),
        "trials": human_path(root, participant, session, TRIALS.suffix),
        "touches": human_path(root, participant, session, TOUCHES.suffix),
        "sheet": human_path(root, participant, session, "setupsheet", ext=".txt"),
        "design": human_path(root, participant, session, DESIGN.suffix),
    }


def load_design(path: str | Path, participant: str) -> list[DesignRow]:
    """The participant's rows of a design file, in presentation order.

    Raises :class:`SessionError` naming the file when the participant has no
    rows or the trial numbers are not 1..N.
    """
    rows = records_from_frame(read_table(path, DESIGN), DESIGN)
    mine = sorted((r for r in rows if r.participant == participant), key=lambda r: r.trial)
    if not mine:
        found = sorted({r.participant for r in rows})
        shown = ", ".join(found[:10]) + (" ..." if len(found) > 10 else "")
        raise SessionError(f"{path}: no trials for participant {participant!r} "
                           f"(the design has: {shown})")
    numbers = [r.trial for r in mine]
    if numbers != list(range(1, len(mine) + 1)):
        raise SessionError(f"{path}: participant {participant!r}: trials must be numbered "
                           f"1..{len(mine)}, found {numbers[:8]}")
    return mine


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class SessionRunner:
    """One participant's session: keys in, fsynced events and atomic records out.

    Parameters
    ----------
    root
        The data folder (BIDS root).
    participant, session
        Labels (letters and digits).
    design
        The design file (``tart design``); by default the participant's
        ``..._design.tsv`` in the data folder. Optional to resume (the log
        keeps the rows; a given file must agree with them).
    resume
        Continue the session from its event log.
    blind
        Blinded-experimenter mode: the window never shows the layout; a setup
        sheet is written for a second person.
    screening_required
        Whether a screening record is needed before the first trial.
    wall
        Wall-clock source (seconds since the epoch), injectable for tests.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from protocols import write_table, DESIGN, DesignRow
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = write_table(d / "design.tsv", [DesignRow("01", 1, 1, "F1", "F2", "F1", "F3", "F4", 2)],
    ...                 DESIGN)
    >>> r = SessionRunner(d / "data", "01", "01", d / "design.tsv", screening_required=False)
    >>> for key, t in [("space", 1.0), ("2", 1.5), ("a", 3.0), ("2", 3.2), ("return", 3.4)]:
    ...     _ = r.press(key, t)
    >>> r.machine.phase, read_table(r.paths["trials"])["response"].tolist()
    ('done', [2])
    >>> r.close()
    """

    def __init__(self, root: str | Path, participant: str, session: str,
                 design: str | Path | None = None, *, resume: bool = False, blind: bool = False,
                 screening_required: bool = True, wall: Callable[[], float] = time.time):
        self.root = Path(root)
        self.participant = check_label(participant, "participant")
        self.session = check_label(session, "session")
        self.paths = session_paths(root, participant, session)
        self._wall = wall
        self._registered: object = None  # the screening last written to participants.tsv
        log_path = self.paths["log"]
        # the dataset files, and a participants.tsv the session can update, before any event
        ensure_dataset(self.root)
        read_participants(self.root)
        if resume:
            self._open_resume(design, blind)
        else:
            if design is None:  # `tart design --out <data>` puts it here
                design = self.paths["design"]
                if not design.exists():
                    raise SessionError(f"no --design given and no design at {design} (make one "
                                       "with `tart design --out <data>`)")
            if log_path.exists() or self.paths["trials"].exists():
                raise SessionError(f"{log_path.parent}: a session sub-{participant} ses-{session} "
                                   "already exists; continue it with --resume, or choose "
                                   "another session label")
            rows = load_design(design, participant)
            self.blind = blind
            self.machine = SessionMachine(participant, session, rows,
                                          screening_required=screening_required)
            self.log = EventLog(log_path)
            self._log({"event": "session_start", "t": 0.0, "participant": participant,
                       "session": session, "design": str(Path(design).resolve()),
                       "design_sha256": _sha256(Path(design)), "blind": blind,
                       "screening_required": screening_required, "tool_version": __version__,
                       "rows": [asdict(r) for r in rows]})
            if blind:
                self._write_sheet()

    # --- opening --------------------------------------------------------------------------

    def _open_resume(self, design: str | Path | None, blind: bool) -> None:
        log_path = self.paths["log"]
        if not log_path.exists():
            raise SessionError(f"{log_path}: no session log to resume (start the session "
                               "without --resume)")
        events = list(read_event_log(log_path))
        if not events or events[0].get("event") != "session_start":
            raise SessionError(f"{log_path}: line 1: the log does not begin with session_start")
        start = events[0]
        try:
            who = (start["participant"], start["session"])
            rows = [DesignRow(**r) for r in start["rows"]]
            screening_required = bool(start["screening_required"])
        except (KeyError, TypeError, ValueError) as exc:
            raise SessionError(f"{log_path}: line 1: not a session_start this tool wrote "
                               f"({type(exc).__name__}: {exc}); the log is left as it is"
                               ) from None
        if who != (self.participant, self.session):
            raise SessionError(f"{log_path}: line 1: the log is of sub-{who[0]} ses-{who[1]}")
        if design is not None and load_design(design, self.participant) != rows:
            raise SessionError(f"{design}: participant {self.participant!r}'s trials differ from "
                               f"those the session began with ({log_path}, line 1)")
        self.blind = bool(start.get("blind")) or blind
        self.machine = SessionMachine(self.participant, self.session, rows,
                                      screening_required=screening_required)
        for number, event in enumerate(events, start=1):  # the tool writes no blank lines
            try:
                self.machine.apply(event)
            except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
                raise SessionError(f"{log_path}: line {number}: an event this tool cannot "
                                   f"replay ({type(exc).__name__}: {exc}); the log is left as "
                                   "it is") from None
        self.log = EventLog(log_path)
        removed = self._remove_temp_files()
        cur = self.machine.current
        if self.machine.in_attempt() and cur is not None:
            self._log({"event": "abort", "t": 0.0, "trial": cur.row.trial,
                       "attempt": cur.attempt, "reason": "interrupted"})
        self._log({"event": "session_resume", "t": 0.0, "removed_temp_files": removed})

    def _remove_temp_files(self) -> list[str]:
        """Delete the temp files a kill mid-rewrite left (``.<file>.XXXX.tmp``); their names.

        Only this session's: the hidden temp files of its own records and setup sheet.
        """
        folder = self.paths["log"].parent
        prefix = f"sub-{self.participant}_ses-{self.session}_"
        removed = []
        for tmp in sorted(folder.glob(f".{prefix}*.tmp")):
            if tmp.is_file():
                tmp.unlink()
                removed.append(tmp.name)
        if removed:
            fsync_dir(folder)
        return removed

    # --- events ---------------------------------------------------------------------------

    def _log(self, event: dict[str, Any]) -> dict[str, Any]:
        """Append one event (fsynced), then apply it; rewrite the records when it matters."""
        event = {**event}
        event.setdefault("wall", self._wall())
        before = self.machine.phase
        logged = self.log.append(event)
        self.machine.apply(logged)
        if logged["event"] in _WRITE_AFTER:
            self.write_records()
        if self.machine.phase != before:
            # the history of screens, for the record; replay does not need it
            self.log.append({"event": "screen_shown", "t": event.get("t", 0.0),
                             "wall": event["wall"], "screen": self.machine.phase,
                             "after": logged["seq"]})
        return logged

    def press(self, key: str, t: float, wall: float | None = None) -> list[dict[str, Any]]:
        """Handle one key press at time ``t`` (seconds of the key clock); return the events."""
        out = []
        for event in self.machine.press(key, t):
            if wall is not None:
                event["wall"] = wall
            out.append(self._log(event))
        return out

    def log_keyboard(self, info: dict[str, Any]) -> None:
        """Log how the window takes keys and their times (a ``keyboard`` line; replay skips it).

        Parameters
        ----------
        info
            JSON-serialisable fields: the key source, the timestamp source, the clock's zero.
        """
        self._log({"event": "keyboard", "t": 0.0, **info})

    def record_screening(self, passed: bool, override_reason: str | None, t: float = 0.0) -> None:
        """Record the screening given on the command line (instead of on the screen)."""
        if self.machine.phase != "screening":
            raise SessionError("the screening of this session is already recorded")
        if not passed and not (override_reason or "").strip():
            raise SessionError("a screening override needs a reason")
        self._log({"event": "screening", "t": t, "passed": passed,
                   "override_reason": None if passed else override_reason.strip()})

    # --- records --------------------------------------------------------------------------

    def write_records(self) -> None:
        """Rewrite the trials and touches records atomically from the state."""
        m = self.machine
        provenance = {"event_log": self.paths["log"].name, "blind": self.blind}
        description = {
            "Screening": m.screening,
            "Responses": m.corrections(),
            "AbortedAttempts": [
                {"trial": a.trial, "attempt": a.attempt, "reason": a.reason, "wall": a.wall,
                 "touches": [{"onset": o, "duration": d, "object": obj}
                             for o, d, obj in a.touches]}
                for a in m.aborted],
        }
        touches = m.touch_records()
        trials = m.trial_records()
        # Touches imported from video (`tart coding import`) are not in the log: keep them,
        # and their counts, when the session is resumed (e.g. for a correction) afterwards.
        video = self._imported_touches()
        if video:
            side = read_sidecar(self.paths["trials"])
            if "VideoCoding" in side:
                description["VideoCoding"] = side["VideoCoding"]
            counts = {n: sum(1 for t in video if t.trial == n) for n in {t.trial for t in video}}
            trials = [replace(t, n_touches=counts.get(t.trial, t.n_touches)) for t in trials]
            touches = sorted(touches + video, key=lambda t: (t.trial, t.source != "live",
                                                             t.onset))
        write_table(self.paths["touches"], touches, TOUCHES, provenance)
        write_table(self.paths["trials"], trials, TRIALS, provenance, description)
        if self._registered != ("written", m.screening):
            register_participant(self.root, self.participant, "human")
            self._registered = ("written", m.screening)

    def _imported_touches(self) -> list[TouchRecord]:
        path = self.paths["touches"]
        if not path.exists():
            return []
        return [t for t in records_from_frame(read_table(path, TOUCHES), TOUCHES)
                if t.source != "live"]

    def _write_sheet(self) -> None:
        lines = [f"Setup sheet: sub-{self.participant} ses-{self.session} "
                 "(for the assistant; do not show the experimenter)", "",
                 "trial  ref     1       2       3       4"]
        for t in self.machine.trials:
            r = t.row
            cells = [r.reference, r.comparison_1, r.comparison_2, r.comparison_3, r.comparison_4]
            lines.append((f"{r.trial:>5}  " + "  ".join(f"{c:<6}" for c in cells)).rstrip())
        atomic_write_text(self.paths["sheet"], "\n".join(lines) + "\n")

    def close(self) -> None:
        self.log.close()
