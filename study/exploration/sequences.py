"""Participants' trials as visit sequences: what the exploration model is fitted to.

A trial's touches (``*_events.tsv``) become the sequence of objects visited, in onset
order, from one touch source per trial — its video-coded touches when it has any, else
its live-coded ones (``--touches prefer-video``, the rule of every touch statistic of
the suite, ``docs/architecture.md``; ``video`` or ``live`` keep only that source). Then:

- two touches of one object in a row are one visit (the model's visit lasts from arriving
  on an object until leaving it for another); how many were merged is kept;
- the *opening* is the visits until every object has been visited once. It is a
  ``left_to_right`` sweep (``0 1 2 3 4``), a ``right_to_left`` one (``0 4 3 2 1``) or
  ``other`` (any other order, or a trial that never visits all five: all of it is then
  opening);
- the *later visits* follow the opening: each is one choice of the next object, given
  the object visited last and the comparison finally chosen (``response``). A trial
  without a response (``n/a``) gives no later visits to score.

The trial's touch count (for the count part of the model) is its number of touches of
the source used, before merging.

Examples
--------
>>> opening_kind((0, 4, 3, 2, 1, 2, 0))
('right_to_left', 5)
>>> opening_kind((1, 0, 2, 3, 4, 0))
('other', 5)
>>> merge_repeats([0, 1, 1, 2, 3, 4])
((0, 1, 2, 3, 4), 1)
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from protocols import TOUCHES, TRIALS, TartError, find_records, read_table
from protocols.exploration import OPENINGS
from protocols.records import OBJECTS, PARTICIPANT_KINDS

__all__ = ["TOUCH_RULES", "merge_repeats", "one_source_per_trial", "opening_kind",
           "read_participant_records", "trial_visits"]

TOUCH_RULES = ("prefer-video", "video", "live")
"""Which touch source a trial's visits come from (as ``tart analyze --touches``)."""

_KEY = ["agent", "session", "trial"]


def merge_repeats(objects: Sequence[int]) -> tuple[tuple[int, ...], int]:
    """Consecutive touches of one object as one visit; returns the visits and how many merged."""
    visits: list[int] = []
    for obj in objects:
        if not visits or visits[-1] != int(obj):
            visits.append(int(obj))
    return tuple(visits), len(objects) - len(visits)


def opening_kind(visits: Sequence[int]) -> tuple[str, int]:
    """The opening's kind and length (the later visits start at that index).

    ``left_to_right`` or ``right_to_left`` for the model's two sweeps (length 5),
    ``other`` otherwise: its length is the visits until the fifth distinct object (all of
    the trial when it never visits all five).
    """
    head = tuple(int(v) for v in visits[:len(OBJECTS)])
    for name, order in OPENINGS.items():
        if head == order:
            return name, len(OBJECTS)
    seen: set[int] = set()
    for index, obj in enumerate(visits):
        seen.add(int(obj))
        if len(seen) == len(OBJECTS):
            return "other", index + 1
    return "other", len(visits)


def one_source_per_trial(touches: pd.DataFrame, rule: str = "prefer-video") -> pd.DataFrame:
    """The touches of one source per trial (``rule``: see :data:`TOUCH_RULES`).

    ``prefer-video`` keeps a trial's video touches when it has any, else its live ones;
    ``video`` and ``live`` only that source. Robot touches are dropped (a participant's
    trial has none). The same choice as the analysis's (``tests/study/test_exploration_fit.py``
    checks the two agree).
    """
    if rule not in TOUCH_RULES:
        raise TartError(f"--touches {rule!r} is not one of {', '.join(TOUCH_RULES)}")
    touches = touches[touches["source"].astype(str).isin(("live", "video"))]
    if touches.empty:
        return touches
    if rule != "prefer-video":
        return touches[touches["source"].astype(str) == rule]
    has_video = (touches["source"].astype(str) == "video").groupby(
        [touches[k].astype(object) for k in _KEY]).transform("any")
    wanted = np.where(has_video.to_numpy(bool), "video", "live")
    return touches[touches["source"].astype(str).to_numpy(object) == wanted]


def read_participant_records(data_dir: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Every participant's (human or simulated) trials and touches under ``data_dir``.

    Robot runs in the same folder are skipped. A malformed record stops it with the
    reader's one-line error (file, row, column).
    """
    data_dir = Path(data_dir)
    if not data_dir.is_dir():
        raise TartError(f"{data_dir}: no such folder")
    found = find_records(data_dir)
    trials = [read_table(p, TRIALS) for p in found["trials"]]
    trials = [t[t["agent_kind"].isin(PARTICIPANT_KINDS)] for t in trials]
    trials = [t for t in trials if not t.empty]
    if not trials:
        raise TartError(f"{data_dir}: no participant trial records (*_beh.tsv of humans or "
                        "simulated participants)")
    frame = pd.concat(trials, ignore_index=True)
    agents = set(frame["agent"].astype(str))
    events = [read_table(p, TOUCHES) for p in found["touches"]]
    events = [e[e["agent"].astype(str).isin(agents)] for e in events]
    events = [e for e in events if not e.empty]
    touches = (pd.concat(events, ignore_index=True) if events
               else pd.DataFrame(columns=TOUCHES.column_names))
    duplicated = frame.duplicated(_KEY)
    if duplicated.any():
        row = frame[duplicated].iloc[0]
        raise TartError(f"{data_dir}: participant {row['agent']} session {row['session']} "
                        f"has trial {row['trial']} in two trials records")
    return frame, touches


def trial_visits(trials: pd.DataFrame, touches: pd.DataFrame,
                 rule: str = "prefer-video") -> pd.DataFrame:
    """One row per participant trial with touches: its visits, opening and counts.

    Parameters
    ----------
    trials : pandas.DataFrame
        Participants' trials records (the trials columns).
    touches : pandas.DataFrame
        Their touches records.
    rule : str
        The touch source per trial (:data:`TOUCH_RULES`).

    Returns
    -------
    pandas.DataFrame
        The trials' columns with ``source`` (the one used), ``n_recorded`` (its touches),
        ``merged`` (repeats merged), ``visits`` (a tuple of objects), ``opening``
        (``left_to_right``, ``right_to_left`` or ``other``) and ``later`` (the index where
        the later visits start). Trials without a touch of the chosen source are left
        out.

    Examples
    --------
    >>> t = pd.DataFrame({"agent": ["a"], "agent_kind": ["human"], "session": ["1"],
    ...                   "trial": [1], "response": [2]})
    >>> e = pd.DataFrame({"agent": ["a"] * 7, "session": ["1"] * 7, "trial": [1] * 7,
    ...                   "onset": [0, 1, 2, 3, 4, 5, 6], "object": [0, 1, 2, 3, 4, 2, 0],
    ...                   "source": ["live"] * 7})
    >>> row = trial_visits(t, e).iloc[0]
    >>> row["visits"], row["opening"], int(row["later"]), int(row["n_recorded"])
    ((0, 1, 2, 3, 4, 2, 0), 'left_to_right', 5, 7)
    """
    kept = one_source_per_trial(touches, rule)
    columns = [*trials.columns, "source", "n_recorded", "merged", "visits", "opening", "later"]
    if kept.empty:
        return pd.DataFrame(columns=columns)
    kept = kept.assign(_order=np.arange(len(kept)))
    kept = kept.sort_values([*_KEY, "onset", "_order"], kind="stable")
    per_trial: dict[tuple, tuple] = {}
    for key, rows in kept.groupby([kept[k].astype(object) for k in _KEY], sort=False):
        objects = rows["object"].to_numpy(np.int64).tolist()
        visits, merged = merge_repeats(objects)
        kind, later = opening_kind(visits)
        per_trial[tuple(str(k) if i < 2 else int(k) for i, k in enumerate(key))] = (
            str(rows["source"].iloc[0]), len(objects), merged, visits, kind, later)
    out = []
    for row in trials.to_dict("records"):
        key = (str(row["agent"]), str(row["session"]), int(row["trial"]))
        if key in per_trial:
            out.append({**row, **dict(zip(columns[len(trials.columns):], per_trial[key],
                                          strict=True))})
    return pd.DataFrame(out, columns=columns)
