"""The experimenter session as a pure state machine: keys in, events out, state from events.

Nothing here draws, waits or touches the disk. :meth:`SessionMachine.press`
turns one key press (a key name and its timestamp) into the events it causes,
without changing the state; :meth:`SessionMachine.apply` changes the state by
one event. The runner logs each event (fsynced) *before* applying it, so the
log always holds at least what the state shows, and replaying the log through
:meth:`apply` rebuilds the state after a crash.

Screens (``phase``) and their keys
----------------------------------
``screening``  ``y`` passed; ``o`` override (then type a reason, ``Return``)
``setup``      ``space`` start the trial clock; ``c`` correct the last confirmed
               answer; ``p`` pause; ``Escape`` quit
``running``    ``0``-``4`` the finger is now on that object (ends the previous
               touch); ``l`` finger lifted; ``a`` the participant has answered
               (stops the trial clock); ``p`` pause; ``Escape`` quit
``response``   ``1``-``4`` choose (can be changed); ``Return`` confirm
``correcting`` ``1``-``4`` choose the corrected answer; ``Return`` record the
               correction; ``Escape`` cancel
``paused``     ``p`` continue
``quitting``   ``y`` quit (a running trial is aborted and rerun on resume);
               ``n`` or ``Escape`` go back
``done``       all trials confirmed; ``c`` correct the last answer; ``Escape`` close

Numeric keypad keys (``num_3``) count as the digits.

Touches are visits: a digit key starts a touch of that object and ends the
one in progress; ``l``, ``a`` and ``p`` end it too. Onsets are seconds of trial
clock (time since the start key, pauses excluded).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from protocols.records import DesignRow, TouchRecord, TrialRecord

__all__ = [
    "PHASES",
    "AbortedAttempt",
    "SessionMachine",
    "TrialState",
    "normalise_key",
]

PHASES = ("screening", "setup", "running", "response", "correcting", "paused", "quitting",
          "done", "closed")

_DIGITS = {str(i): i for i in range(10)}


def normalise_key(key: str) -> str:
    """Map a backend's key name to the machine's (``num_3`` and ``kp_3`` -> ``3``).

    >>> normalise_key("num_3"), normalise_key("Return"), normalise_key("escape")
    ('3', 'return', 'escape')
    """
    name = str(key).lower()
    for prefix in ("num_", "kp_", "keypad"):
        if name.startswith(prefix) and name[len(prefix):] in _DIGITS:
            return name[len(prefix):]
    return {"enter": "return", "kp_enter": "return", "num_enter": "return"}.get(name, name)


@dataclass
class TrialState:
    """The live state of one design trial (its current attempt)."""

    row: DesignRow
    attempt: int = 0  # attempts started so far
    t_start: float | None = None
    paused_total: float = 0.0
    paused_at: float | None = None
    touches: list[tuple[float, float, int]] = field(default_factory=list)
    current: tuple[int, float] | None = None  # (object, onset) of the touch in progress
    response_time: float | None = None
    selected: int | None = None
    response: int | None = None  # the final answer: confirmed, or the latest correction
    history: list[dict[str, Any]] = field(default_factory=list)  # confirm and corrections
    done: bool = False
    start_wall: float | None = None  # wall-clock time of the start key (for video import)
    answer_wall: float | None = None

    def clock(self, t: float) -> float:
        """Trial-clock time of machine time ``t`` (seconds since start, pauses excluded)."""
        if self.t_start is None:
            return 0.0
        paused = self.paused_total + ((t - self.paused_at) if self.paused_at is not None else 0)
        return max(0.0, t - self.t_start - paused)


@dataclass(frozen=True)
class AbortedAttempt:
    """An attempt at a trial that ended without a confirmed answer (kept, never erased)."""

    trial: int
    attempt: int
    reason: str
    touches: tuple[tuple[float, float | None, int], ...]
    wall: float | None


class SessionMachine:
    """State of one participant's session, built from events.

    Parameters
    ----------
    participant, session
        BIDS labels of the participant and the session.
    design
        The participant's design rows, in presentation order.
    screening_required
        Whether a screening record is needed before the first trial.

    Examples
    --------
    >>> row = DesignRow("01", 1, 1, "F1", "F2", "F1", "F3", "F4", 2)
    >>> m = SessionMachine("01", "01", [row], screening_required=False)
    >>> for key, t in [("space", 10.0), ("0", 10.5), ("2", 12.0), ("a", 13.0),
    ...                ("2", 13.5), ("return", 14.0)]:
    ...     for event in m.press(key, t):
    ...         m.apply(event)
    >>> m.phase, m.trial_records()[0].response, m.trial_records()[0].n_touches
    ('done', 2, 2)
    >>> [(t.onset, t.duration, t.object) for t in m.touch_records()]
    [(0.5, 1.5, 0), (2.0, 1.0, 2)]
    """

    def __init__(self, participant: str, session: str, design: Sequence[DesignRow],
                 *, screening_required: bool = True):
        self.participant = participant
        self.session = session
        self.trials = [TrialState(row) for row in design]
        self.screening_required = screening_required
        self.screening: dict[str, Any] | None = None
        self.aborted: list[AbortedAttempt] = []
        self.phase = "screening" if screening_required else "setup"
        self._before: str = self.phase  # the phase to return to from paused/quitting
        self.index = 0  # the trial shown on setup / running / response
        self.correcting: int | None = None  # index of the trial being corrected
        self.correction_choice: int | None = None
        self.reason_text: str | None = None  # override reason being typed
        self._applied = 0  # events applied so far (orders confirmations without a log)
        self._advance()

    # --- queries ------------------------------------------------------------------------

    @property
    def current(self) -> TrialState | None:
        return self.trials[self.index] if self.index < len(self.trials) else None

    @property
    def n_done(self) -> int:
        return sum(t.done for t in self.trials)

    @property
    def n_left(self) -> int:
        return len(self.trials) - self.n_done

    def last_done(self) -> int | None:
        """Index of the most recently confirmed trial (the one ``c`` corrects)."""
        best, when = None, -1
        for i, trial in enumerate(self.trials):
            if trial.done and trial.history and trial.history[0]["seq"] > when:
                best, when = i, trial.history[0]["seq"]
        return best

    def in_attempt(self) -> bool:
        """Whether a trial attempt has started and is not confirmed yet."""
        cur = self.current
        return cur is not None and cur.t_start is not None and not cur.done

    # --- keys -> events -----------------------------------------------------------------

    def press(self, key: str, t: float) -> list[dict[str, Any]]:
        """Events caused by pressing ``key`` at machine time ``t``; the state is not changed.

        A key that means nothing on the current screen gives one ``key`` event
        with ``ignored`` set, so that every press is in the log.
        """
        key = normalise_key(key)
        base = {"t": float(t), "key": key}
        handler = getattr(self, f"_press_{self.phase}", None)
        events = handler(key, base) if handler else None
        if not events:
            return [{"event": "key", **base, "phase": self.phase, "ignored": True}]
        return events

    def _trial_fields(self) -> dict[str, Any]:
        cur = self.current
        assert cur is not None
        return {"trial": cur.row.trial, "attempt": cur.attempt}

    def _press_screening(self, key: str, base: dict[str, Any]) -> list[dict[str, Any]] | None:
        if self.reason_text is None:
            if key == "y":
                return [{"event": "screening", **base, "passed": True, "override_reason": None}]
            if key == "o":
                return [{"event": "reason_text", **base, "text": ""}]
            if key == "escape":
                return self._quit_prompt(base)
            return None
        if key == "return" and self.reason_text.strip():
            return [{"event": "screening", **base, "passed": False,
                     "override_reason": self.reason_text.strip()}]
        if key == "backspace":
            return [{"event": "reason_text", **base, "text": self.reason_text[:-1]}]
        if key == "escape":
            return [{"event": "reason_text", **base, "text": None}]
        if key == "space":
            return [{"event": "reason_text", **base, "text": self.reason_text + " "}]
        if len(key) == 1:
            return [{"event": "reason_text", **base, "text": self.reason_text + key}]
        return None

    def _quit_prompt(self, base: dict[str, Any]) -> list[dict[str, Any]]:
        return [{"event": "screen", **base, "screen": "quitting"}]

    def _press_setup(self, key: str, base: dict[str, Any]) -> list[dict[str, Any]] | None:
        if key == "space" and self.current is not None:
            cur = self.current
            return [{"event": "trial_start", **base, "trial": cur.row.trial,
                     "attempt": cur.attempt + 1}]
        if key == "c" and self.last_done() is not None:
            trial = self.trials[self.last_done()].row.trial
            return [{"event": "screen", **base, "screen": "correcting", "trial": trial}]
        if key == "p":
            return [{"event": "pause", **base}]
        if key == "escape":
            return self._quit_prompt(base)
        return None

    _press_done = _press_setup

    def _press_running(self, key: str, base: dict[str, Any]) -> list[dict[str, Any]] | None:
        cur = self.current
        assert cur is not None
        if key in ("0", "1", "2", "3", "4"):
            obj = int(key)
            if cur.current is not None and cur.current[0] == obj:
                return None  # already on that object: not a new visit
            return [{"event": "touch", **base, **self._trial_fields(), "object": obj}]
        if key == "l":
            return [{"event": "lift", **base, **self._trial_fields()}] if cur.current else None
        if key == "a":
            return [{"event": "answer", **base, **self._trial_fields()}]
        if key == "p":
            return [{"event": "pause", **base}]
        if key == "escape":
            return self._quit_prompt(base)
        return None

    def _press_response(self, key: str, base: dict[str, Any]) -> list[dict[str, Any]] | None:
        cur = self.current
        assert cur is not None
        if key in ("1", "2", "3", "4"):
            return [{"event": "select", **base, **self._trial_fields(), "response": int(key)}]
        if key == "return" and cur.selected is not None:
            return [{"event": "confirm", **base, **self._trial_fields(),
                     "response": cur.selected}]
        if key == "escape":
            return self._quit_prompt(base)
        return None

    def _press_correcting(self, key: str, base: dict[str, Any]) -> list[dict[str, Any]] | None:
        assert self.correcting is not None
        trial = self.trials[self.correcting]
        if key in ("1", "2", "3", "4"):
            return [{"event": "correction_choice", **base, "trial": trial.row.trial,
                     "response": int(key)}]
        if key == "return" and self.correction_choice is not None:
            return [{"event": "correct", **base, "trial": trial.row.trial,
                     "response": self.correction_choice, "previous": trial.response}]
        if key == "escape":
            return [{"event": "screen", **base, "screen": self._before}]
        return None

    def _press_paused(self, key: str, base: dict[str, Any]) -> list[dict[str, Any]] | None:
        return [{"event": "unpause", **base}] if key == "p" else None

    def _press_quitting(self, key: str, base: dict[str, Any]) -> list[dict[str, Any]] | None:
        if key == "y":
            events = []
            if self.in_attempt():
                events.append({"event": "abort", **base, **self._trial_fields(),
                               "reason": "quit"})
            events.append({"event": "quit", **base})
            return events
        if key in ("n", "escape"):
            return [{"event": "screen", **base, "screen": self._before}]
        return None

    # --- events -> state ----------------------------------------------------------------

    def replay(self, events: Sequence[dict[str, Any]]) -> None:
        """Apply logged events in order (the state after a crash is the log's)."""
        for event in events:
            self.apply(event)

    def apply(self, event: dict[str, Any]) -> None:
        """Change the state by one event (as :meth:`press` made it, or as read from the log)."""
        kind = event["event"]
        self._applied += 1
        handler = getattr(self, f"_apply_{kind}", None)
        if handler is not None:
            handler(event)

    def _trial(self, number: int) -> TrialState:
        for trial in self.trials:
            if trial.row.trial == number:
                return trial
        raise KeyError(number)

    def _end_touch(self, cur: TrialState, t: float) -> None:
        if cur.current is not None:
            obj, onset = cur.current
            cur.touches.append((onset, max(0.0, cur.clock(t) - onset), obj))
            cur.current = None

    def _advance(self) -> None:
        """Move ``index`` to the first unconfirmed trial; ``done`` when none is left."""
        self.index = next((i for i, t in enumerate(self.trials) if not t.done),
                          len(self.trials))
        if self.index >= len(self.trials) and self.phase in ("setup", "response"):
            self.phase = "done"

    def _apply_screening(self, event: dict[str, Any]) -> None:
        self.screening = {k: event.get(k) for k in ("passed", "override_reason", "wall", "seq")}
        self.reason_text = None
        self.phase = "setup"
        self._advance()

    def _apply_reason_text(self, event: dict[str, Any]) -> None:
        self.reason_text = event["text"]

    def _apply_screen(self, event: dict[str, Any]) -> None:
        screen = event["screen"]
        if screen == "quitting":
            self._before = self.phase
        elif screen == "correcting":
            self._before = self.phase
            self.correcting = self.trials.index(self._trial(event["trial"]))
            self.correction_choice = None
        elif self.phase == "correcting":
            self.correcting = None
            self.correction_choice = None
        self.phase = screen

    def _apply_trial_start(self, event: dict[str, Any]) -> None:
        cur = self._trial(event["trial"])
        cur.attempt = event["attempt"]
        cur.t_start = event["t"]
        cur.paused_total, cur.paused_at = 0.0, None
        cur.touches, cur.current = [], None
        cur.response_time, cur.selected = None, None
        cur.start_wall, cur.answer_wall = event.get("wall"), None
        self.phase = "running"

    def _apply_touch(self, event: dict[str, Any]) -> None:
        cur = self._trial(event["trial"])
        self._end_touch(cur, event["t"])
        cur.current = (event["object"], cur.clock(event["t"]))

    def _apply_lift(self, event: dict[str, Any]) -> None:
        self._end_touch(self._trial(event["trial"]), event["t"])

    def _apply_answer(self, event: dict[str, Any]) -> None:
        cur = self._trial(event["trial"])
        self._end_touch(cur, event["t"])
        cur.response_time = cur.clock(event["t"])
        cur.answer_wall = event.get("wall")
        self.phase = "response"

    def _apply_select(self, event: dict[str, Any]) -> None:
        self._trial(event["trial"]).selected = event["response"]

    def _apply_confirm(self, event: dict[str, Any]) -> None:
        cur = self._trial(event["trial"])
        cur.response = event["response"]
        cur.history.append({"kind": "confirm", "response": event["response"],
                            "seq": event.get("seq", self._applied), "wall": event.get("wall")})
        cur.done = True
        self.phase = "setup"
        self._advance()

    def _apply_correction_choice(self, event: dict[str, Any]) -> None:
        self.correction_choice = event["response"]

    def _apply_correct(self, event: dict[str, Any]) -> None:
        trial = self._trial(event["trial"])
        trial.response = event["response"]
        trial.history.append({"kind": "correct", "response": event["response"],
                              "previous": event.get("previous"),
                              "seq": event.get("seq", self._applied),
                              "wall": event.get("wall")})
        self.correcting, self.correction_choice = None, None
        self.phase = self._before if self._before in ("setup", "done") else "setup"

    def _apply_pause(self, event: dict[str, Any]) -> None:
        self._before = self.phase
        if self.phase == "running" and self.current is not None:
            self._end_touch(self.current, event["t"])
            self.current.paused_at = event["t"]
        self.phase = "paused"

    def _apply_unpause(self, event: dict[str, Any]) -> None:
        cur = self.current
        if self._before == "running" and cur is not None and cur.paused_at is not None:
            cur.paused_total += event["t"] - cur.paused_at
            cur.paused_at = None
        self.phase = self._before

    def _apply_abort(self, event: dict[str, Any]) -> None:
        cur = self._trial(event["trial"])
        if cur.done or cur.t_start is None:
            return
        touches = list(cur.touches)
        if cur.current is not None:  # a touch cut off by the crash: its end is unknown
            touches.append((cur.current[1], None, cur.current[0]))
        self.aborted.append(AbortedAttempt(cur.row.trial, event["attempt"], event["reason"],
                                           tuple(touches), event.get("wall")))
        cur.t_start, cur.touches, cur.current = None, [], None
        cur.paused_total, cur.paused_at = 0.0, None
        cur.response_time, cur.selected = None, None
        self.phase = "setup"
        self._advance()

    def _apply_quit(self, event: dict[str, Any]) -> None:
        self.phase = "closed"

    def _apply_session_resume(self, event: dict[str, Any]) -> None:
        """After a crash: back to the first unconfirmed trial (its attempt is aborted first)."""
        self.correcting, self.correction_choice, self.reason_text = None, None, None
        if self.screening_required and self.screening is None:
            self.phase = "screening"
            return
        self.phase = "setup"
        self._advance()

    # --- records ------------------------------------------------------------------------

    def trial_records(self) -> list[TrialRecord]:
        """One record per confirmed trial, with the final (corrected) answer."""
        out = []
        for trial in self.trials:
            if not trial.done:
                continue
            row = trial.row
            out.append(TrialRecord(
                agent=self.participant, agent_kind="human", strategy=None, matched_to=None,
                session=self.session, trial=row.trial, design_trial=row.design_trial,
                reference=row.reference, comparison_1=row.comparison_1,
                comparison_2=row.comparison_2, comparison_3=row.comparison_3,
                comparison_4=row.comparison_4, match_position=row.match_position,
                response=trial.response, correct=int(trial.response == row.match_position),
                n_touches=len(trial.touches), response_time=trial.response_time))
        return out

    def touch_records(self) -> list[TouchRecord]:
        """The live-coded touches of every confirmed trial, in order."""
        out = []
        for trial in self.trials:
            if trial.done:
                for onset, duration, obj in trial.touches:
                    # round the ends, not the length, so that a touch ends where the next begins
                    start = round(onset, 6)
                    length = round(round(onset + duration, 6) - start, 6)
                    out.append(TouchRecord(onset=start, duration=length,
                                           agent=self.participant, session=self.session,
                                           trial=trial.row.trial, object=obj, source="live"))
        return out

    def corrections(self) -> list[dict[str, Any]]:
        """Every confirmation and correction, in order: the history the records supersede."""
        out = []
        for trial in self.trials:
            out.extend({"trial": trial.row.trial, **h} for h in trial.history)
        return sorted(out, key=lambda h: h["seq"])

    def snapshot(self) -> dict[str, Any]:
        """A plain summary of the state (for the view and for tests)."""
        cur = self.current
        return {"phase": self.phase, "trial": cur.row.trial if cur else None,
                "n_done": self.n_done, "n_left": self.n_left,
                "touching": cur.current[0] if cur and cur.current else None,
                "selected": cur.selected if cur else None}

