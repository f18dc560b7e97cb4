"""The experimenter session: a pure state machine, its crash-safe runner, and the window.

:mod:`study.session.machine` holds the logic (no PsychoPy, testable without a
display), :mod:`study.session.runner` the event log and record files, and
:mod:`study.session.window` the PsychoPy view (imported only when a window is
opened).
"""

from study.session.machine import SessionMachine, normalise_key
from study.session.runner import SessionError, SessionRunner, load_design, session_paths

__all__ = ["SessionError", "SessionMachine", "SessionRunner", "load_design", "normalise_key",
           "session_paths"]
