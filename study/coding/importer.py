"""Cut video-coded touches into trials, validate them, and add them to a session's records.

The coded stream is in media time. Trials are cut either by **marker**
states (the mapping's ``trial``: a code, or an ELAN tier; the n-th marker is
the n-th trial of the trials record, or each numbered marker names its
trial) or by the **session log** (each confirmed trial runs from its start
key to its answer key, in seconds since the session began; media time minus
``offset`` is session time); see :mod:`study.coding.windows`. The plain
table already names its trials and times touches from the trial start.

Before that, the events of the file are narrowed to the participant's
touches: the BORIS observation and subject to keep (``No focal subject`` is
also an empty Subject cell), and, when objects are coded as modifiers of one
behaviour, each such event's code becomes its modifier.

Everything is checked before anything is written, and every fault is
reported with its place (at most 20 lines, then "… and N more"): unpaired
states, overlapping touches (a fingertip is on one object at a time),
touches outside every trial or across a trial's edge, codes the mapping does
not know, point events coded as touches, and trials left with no touch. Then
the touches record gets the touches with ``source=video`` (replacing an
earlier import; live touches stay) and each trial's ``n_touches`` becomes
the count of its video-coded touches.
"""

from __future__ import annotations

import hashlib
from collections import defaultdict
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

import pandas as pd

from protocols import (
    TOUCHES,
    TRIALS,
    TouchRecord,
    read_sidecar,
    read_table,
    records_from_frame,
    write_table,
)
from protocols.dataset import ensure_dataset, read_participants, register_participant
from protocols.records import OBJECTS
from protocols.tsv import sidecar_extras, sidecar_path
from study.coding.errors import CodingError
from study.coding.events import CodedEvent
from study.coding.mapping import VideoCodingMapping
from study.coding.readers import read_coded
from study.coding.windows import log_trial_windows, log_windows, marker_windows
from study.session.runner import session_paths

__all__ = ["CodingError", "ImportResult", "import_video_coding", "log_trial_windows"]


@dataclass(frozen=True)
class ImportResult:
    """What an import wrote (or, with ``dry_run``, would write)."""

    format: str
    touches: list[TouchRecord]
    n_touches: dict[int, int]  # trial -> video-coded touches
    n_live: dict[int, int]  # trial -> live-coded touches (for comparison)
    trials_from: str
    paths: dict[str, Path]
    layout: str = ""


def _object_of(event: CodedEvent, mapping: VideoCodingMapping | None, fmt: str) -> int | None:
    if mapping is not None and event.code in mapping.objects:
        return mapping.objects[event.code]
    if fmt == "csv" and event.code.isdigit() and int(event.code) in OBJECTS:
        return int(event.code)
    return None


def _known(mapping: VideoCodingMapping | None) -> str:
    if mapping is None:
        return "objects are 0-4 (or give a mapping file)"
    what = "modifiers" if mapping.modifier else "codes"
    text = f"the mapping knows the {what}: {', '.join(sorted(mapping.objects))}"
    return text + (f", {mapping.trial.describe()}" if mapping.trial else "")


def _choose(events: list[CodedEvent], attribute: str, wanted: str | None, noun: str, key: str,
            source: Path, faults: list[str]) -> list[CodedEvent]:
    """Keep the events of one observation / subject, or report that one must be chosen."""
    values = sorted({getattr(e, attribute) or "" for e in events})
    if wanted is not None:
        kept = [e for e in events if getattr(e, attribute) == wanted]
        if not kept:
            faults.append(f"{source}: no events of {noun} {wanted!r} ({noun}s: "
                          f"{', '.join(values)})")
        return kept
    if len(values) > 1:
        faults.append(f"{source}: events of several {noun}s ({', '.join(values)}); name the one "
                      f"to import with '{key}:' in the mapping file")
    return events


def _modifier_codes(events: list[CodedEvent], mapping: VideoCodingMapping,
                    faults: list[str]) -> list[CodedEvent]:
    """Give each event of the touch behaviour its modifier as code."""
    spec = mapping.modifier
    assert spec is not None
    out = []
    for e in events:
        if e.code != spec.behavior:
            out.append(e)
            continue
        value = e.modifiers[spec.set - 1] if len(e.modifiers) >= spec.set else ""
        if not value:
            faults.append(f"{e.where}: {e.code!r} at {e.span()} has no modifier #{spec.set}; "
                          "the object must be its modifier (see 'modifier:' in the mapping)")
            continue
        out.append(replace(e, code=value))
    return out


def import_video_coding(
    source: str | Path,
    data_root: str | Path,
    participant: str,
    session: str,
    mapping: VideoCodingMapping | None = None,
    *,
    fmt: str | None = None,
    offset: float = 0.0,
    trials_from: Literal["markers", "log"] | None = None,
    tolerance: float = 0.0,
    dry_run: bool = False,
) -> ImportResult:
    """Import a video coding into a session's touches and trials records.

    Parameters
    ----------
    source
        A BORIS export (tabular or aggregated, TSV/CSV/XLSX), an ELAN ``.eaf``
        or a plain table.
    data_root, participant, session
        Which session's records to update (they must exist: run the session first).
    mapping
        Codes to objects and the trial marker (needed for BORIS and ELAN).
    fmt
        ``"boris"``, ``"elan"`` or ``"csv"``; by default from the file.
    offset
        Media time of session time zero (seconds), for ``trials_from="log"``.
    trials_from
        ``"markers"`` (default when the mapping names a trial marker) or ``"log"``.
    tolerance
        Seconds a touch may reach past a trial's edge; it is clipped to the trial.
    dry_run
        Check and report, but write nothing.

    Returns
    -------
    ImportResult

    Raises
    ------
    CodingError
        With one located line per fault (at most 20 shown); nothing is written then.

    Examples
    --------
    >>> # tart coding import coded.tsv --mapping map.yaml --data data -p 01 -s 01
    >>> # (see tests/study/test_coding_import*.py for complete runs)
    """
    source = Path(source)
    paths = session_paths(data_root, participant, session)
    trials = read_table(paths["trials"], TRIALS)
    existing = read_table(paths["touches"], TOUCHES) if paths["touches"].exists() else None
    coding = read_coded(source, fmt, mapping.read_tiers() if mapping else None)
    fmt, events, faults = coding.format, coding.events, list(coding.faults)
    if fmt != "csv" and mapping is None:
        raise CodingError([f"{source}: {fmt.upper()} files need a mapping file (--mapping)"])

    # --- whose events -----------------------------------------------------------------------
    if fmt == "boris":
        assert mapping is not None
        chosen: list[str] = []  # a missing choice makes every later fault noise: stop here
        events = _choose(events, "observation", mapping.observation, "observation",
                         "observation", source, chosen)
        if not chosen:
            events = _choose(events, "subject", mapping.subject, "subject", "subject", source,
                             chosen)
        if chosen:
            raise CodingError(chosen)
        if mapping.modifier is not None:
            events = _modifier_codes(events, mapping, faults)

    # --- classify -------------------------------------------------------------------------
    marker = mapping.trial if mapping else None
    touches: list[tuple[CodedEvent, int]] = []
    markers: list[CodedEvent] = []
    unknown: dict[str, list[CodedEvent]] = defaultdict(list)
    ignored = set(mapping.ignore) if mapping else set()
    for event in events:
        is_marker = marker is not None and (
            event.tier == marker.tier if marker.tier is not None else event.code == marker.code)
        if is_marker:
            if event.stop is None:
                faults.append(f"{event.where}: trial marker {event.code!r} at {event.span()} is "
                              "a point; a trial marker must be a state spanning the trial")
            else:
                markers.append(event)
            continue
        if event.code in ignored:
            continue
        obj = _object_of(event, mapping, fmt)
        if obj is None:
            unknown[event.code].append(event)
        elif event.stop is None:
            faults.append(f"{event.where}: {event.code!r} at {event.span()} is a point event; "
                          "a touch must be a state with a start and a stop")
        else:
            touches.append((event, obj))
    for code, where in unknown.items():
        extra = f" (and {len(where) - 1} more)" if len(where) > 1 else ""
        faults.append(f"{where[0].where}: unknown code {code!r}{extra}; {_known(mapping)}")

    # --- overlaps -------------------------------------------------------------------------
    by_stream: dict[int | None, list[tuple[CodedEvent, int]]] = defaultdict(list)
    for item in touches:
        by_stream[item[0].trial].append(item)
    for stream in by_stream.values():
        stream.sort(key=lambda item: (item[0].start, item[0].stop))
        reach: CodedEvent | None = None  # the touch reaching furthest so far
        for b, _ in stream:
            if reach is not None and reach.stop is not None and b.start < reach.stop:
                faults.append(f"{b.where}: {b.code!r} at {b.span()} overlaps {reach.code!r} at "
                              f"{reach.span()} ({reach.where.split(': ', 1)[-1]}); a fingertip "
                              "is on one object at a time")
            if reach is None or (b.stop or 0) > (reach.stop or 0):
                reach = b

    # --- trial windows --------------------------------------------------------------------
    trial_numbers = sorted(int(t) for t in trials["trial"])
    response_time = dict(zip(trials["trial"].astype(int), trials["response_time"], strict=True))
    windows: dict[int, tuple[float, float]] = {}  # trial -> (start, stop) in coded time
    if fmt == "csv":
        mode = "csv"
        for n in trial_numbers:
            rt = response_time[n]
            windows[n] = (0.0, float(rt) if pd.notna(rt) else float("inf"))
    else:
        mode = trials_from or ("markers" if marker else "log")
        if mode == "markers":
            if marker is None:
                faults.append(f"{source}: cutting trials by markers needs 'trial:' in the "
                              "mapping file (or use the session log)")
            else:
                windows, more = marker_windows(markers, marker, trial_numbers, source,
                                               paths["trials"])
                faults += more
        else:
            windows, more = log_windows(paths["log"], trial_numbers, offset)
            faults += more

    # --- assign ---------------------------------------------------------------------------
    out: list[TouchRecord] = []
    counts: dict[int, int] = {n: 0 for n in trial_numbers}
    for event, obj in touches:
        assert event.stop is not None
        if fmt == "csv":
            assert event.trial is not None
            candidates = [event.trial] if event.trial in windows else []
            if not candidates:
                faults.append(f"{event.where}: trial {event.trial} is not in {paths['trials']}")
                continue
        elif not windows:
            continue  # no trial windows: that fault is reported already
        else:
            candidates = [n for n, (w0, w1) in windows.items()
                          if event.stop > w0 - tolerance and event.start < w1 + tolerance]
        if not candidates:
            faults.append(f"{event.where}: {event.code!r} at {event.span()} lies outside every "
                          "trial")
            continue
        if len(candidates) > 1:
            faults.append(f"{event.where}: {event.code!r} at {event.span()} spans trials "
                          f"{', '.join(map(str, candidates))}")
            continue
        n = candidates[0]
        w0, w1 = windows[n]
        if event.start < w0 - tolerance or event.stop > w1 + tolerance:
            edge = "start" if event.start < w0 - tolerance else "end"
            faults.append(f"{event.where}: {event.code!r} at {event.span()} crosses the {edge} "
                          f"of trial {n} ({w0:.3f}-{w1:.3f} s)")
            continue
        start, stop = max(event.start, w0), min(event.stop, w1)
        out.append(TouchRecord(onset=round(start - w0, 6),
                               duration=round(max(0.0, stop - start), 6), agent=participant,
                               session=session, trial=n, object=obj, source="video"))
        counts[n] += 1
    if not faults:
        for n in trial_numbers:
            if counts[n] == 0:
                w0, w1 = windows.get(n, (float("nan"), float("nan")))
                faults.append(f"{source}: trial {n} ({w0:.3f}-{w1:.3f} s) has no video-coded "
                              "touches")
    if faults:
        raise CodingError(faults)

    # --- write ----------------------------------------------------------------------------
    kept = [] if existing is None else [
        t for t in records_from_frame(existing, TOUCHES)
        if not (t.source == "video" and t.agent == participant and t.session == session)]
    all_touches = sorted(kept + out, key=lambda t: (t.trial, t.source != "live", t.onset))
    n_live = {n: sum(1 for t in kept if t.trial == n and t.source == "live")
              for n in trial_numbers}
    result = ImportResult(fmt, out, counts, n_live, mode, paths, coding.layout)
    if dry_run:
        return result
    new_trials = trials.copy()
    new_trials["n_touches"] = [counts[int(n)] for n in new_trials["trial"]]
    info: dict[str, Any] = {"format": fmt, "layout": coding.layout,
                            "file": str(source.resolve()),
                            "sha256": hashlib.sha256(source.read_bytes()).hexdigest(),
                            "trials_from": mode, "offset": offset, "tolerance": tolerance}
    side = read_sidecar(paths["trials"])
    description = sidecar_extras(side, TRIALS)
    description["VideoCoding"] = {**info, "n_touches_from": "video"}
    recorded = side.get("Provenance", {})
    if not isinstance(recorded, dict):
        raise CodingError([f"{sidecar_path(paths['trials'])}: 'Provenance' is not an object; "
                           "nothing written"])
    earlier = {k: v for k, v in recorded.items() if k not in ("tool", "version", "command")}
    provenance = {**earlier, "video_coding": info}
    ensure_dataset(data_root)
    read_participants(data_root)  # one it could not update stops the import before writing
    write_table(paths["touches"], all_touches, TOUCHES, provenance)
    write_table(paths["trials"], new_trials, TRIALS, provenance, description)
    kinds = set(new_trials["agent_kind"].astype(str))
    if len(kinds) == 1 and kinds <= {"human", "simulated"}:
        register_participant(data_root, participant, kinds.pop())
    return result
