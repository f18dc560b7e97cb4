"""Where each trial lies in the video: from trial markers in the coding, or from the session log.

A window is ``trial -> (start, stop)`` in media seconds. Markers are states
coded in the video (a behaviour, an annotation value, or every annotation of
an ELAN tier): the n-th marker is the n-th trial of the trials record, or,
when the mapping says the markers are *numbered*, each marker names its
trial. The session log gives each confirmed trial's start and answer keys in
session time; ``offset`` turns them into media time. A session without a
log (one not run with ``tart session``, e.g. a simulated participant) has
no such times: the trials must then be marked in the coding, or the touches
given as a plain table timed from each trial's start.
"""

from __future__ import annotations

import re
from pathlib import Path

from protocols import read_event_log
from study.coding.errors import CodingError
from study.coding.events import CodedEvent
from study.coding.mapping import TrialMarker

__all__ = ["NO_LOG_HINT", "log_trial_windows", "log_windows", "marker_windows"]

Window = tuple[float, float]

NO_LOG_HINT = ("mark each trial in the coding file (a state spanning the trial, named with "
               "'trial:' in the mapping file; in ELAN also a tier of trials) or give the touches "
               "as a plain table timed from each trial's start (trial, object, start, stop)")


def log_trial_windows(log_path: str | Path) -> dict[int, Window]:
    """Session-time windows ``trial -> (start, answer)`` of the confirmed attempts in a log.

    Session time is seconds of wall clock since the log's ``session_start``;
    aborted attempts are left out (a rerun trial has its last attempt's times).

    Raises
    ------
    CodingError
        When the file is not a session log.
    """
    events = list(read_event_log(log_path))
    if not events or events[0].get("event") != "session_start":
        raise CodingError([f"{log_path}: line 1: not a session log (no session_start)"])
    zero = float(events[0]["wall"])
    started: dict[int, float] = {}
    answered: dict[int, float] = {}
    windows: dict[int, Window] = {}
    for event in events:
        kind = event.get("event")
        if kind == "trial_start":
            started[event["trial"]] = float(event["wall"]) - zero
            answered.pop(event["trial"], None)
        elif kind == "answer":
            answered[event["trial"]] = float(event["wall"]) - zero
        elif kind == "confirm" and event["trial"] in answered:
            windows[event["trial"]] = (started[event["trial"]], answered[event["trial"]])
    return windows


def log_windows(log_path: Path, trial_numbers: list[int], offset: float
                ) -> tuple[dict[int, Window], list[str]]:
    """Media-time windows of the trials from the session log (``offset`` = media time of its zero).

    A missing log is one fault saying what to give instead (:data:`NO_LOG_HINT`).
    """
    if not log_path.exists():
        return {}, [f"{log_path}: no session log, so trials cannot be cut by the log (this "
                    "session was not run with 'tart session', e.g. a simulated participant); "
                    f"{NO_LOG_HINT}"]
    logged = log_trial_windows(log_path)
    windows, faults = {}, []
    for n in trial_numbers:
        if n not in logged:
            faults.append(f"{log_path}: no confirmed attempt of trial {n}")
        else:
            windows[n] = (logged[n][0] + offset, logged[n][1] + offset)
    return windows, faults


def _marker_number(event: CodedEvent, marker: TrialMarker) -> str:
    if marker.tier is not None:
        return event.code
    return next((m for m in event.modifiers if m), "")


def marker_windows(markers: list[CodedEvent], marker: TrialMarker, trial_numbers: list[int],
                   source: Path, trials_path: Path) -> tuple[dict[int, Window], list[str]]:
    """Windows of the trials from the marker states of a coding.

    Parameters
    ----------
    markers : list of CodedEvent
        The marker states (each with a stop).
    marker : TrialMarker
        How markers map to trials: in order, or ``numbered``.
    trial_numbers : list of int
        The trials of the trials record.
    source, trials_path : Path
        The coding file and the trials record, for messages.

    Returns
    -------
    windows, faults
    """
    markers = sorted(markers, key=lambda e: e.start)
    windows: dict[int, Window] = {}
    faults: list[str] = []
    if not marker.numbered:
        if len(markers) != len(trial_numbers):
            faults.append(f"{source}: {len(markers)} trial markers, but {trials_path} has "
                          f"{len(trial_numbers)} trials")
        for n, m in zip(trial_numbers, markers, strict=False):
            assert m.stop is not None
            windows[n] = (m.start, m.stop)
        return windows, faults
    first: dict[int, CodedEvent] = {}
    for m in markers:
        assert m.stop is not None
        text = _marker_number(m, marker).strip()
        if re.fullmatch(r"\d+(\.0)?", text):
            n = int(float(text))
        else:
            where = "its annotation value" if marker.tier is not None else "its first modifier"
            faults.append(f"{m.where}: trial marker at {m.span()}: {where}, {text!r}, is not a "
                          "trial number")
            continue
        if n not in trial_numbers:
            faults.append(f"{m.where}: trial marker of trial {n}, which {trials_path} does not "
                          f"have (trials {trial_numbers[0]}-{trial_numbers[-1]})"
                          if trial_numbers else f"{m.where}: trial {n}: no trials in "
                                                f"{trials_path}")
        elif n in first:
            faults.append(f"{m.where}: a second trial marker of trial {n} (the first at "
                          f"{first[n].span()})")
        else:
            first[n] = m
            windows[n] = (m.start, m.stop)
    unmarked = [n for n in trial_numbers if n not in first]
    if unmarked:
        shown = ", ".join(map(str, unmarked[:10])) + (" ..." if len(unmarked) > 10 else "")
        faults.append(f"{source}: no trial marker of trial(s) {shown} ({len(unmarked)} of "
                      f"{len(trial_numbers)} trials in {trials_path})")
    return windows, faults
