"""End to end: the real PsychoPy window under Xvfb, driven by xdotool key events.

A three-trial session with a changed answer and a correction is killed with
SIGKILL in the middle of trial 3, resumed, and finished. The records must hold
exactly what was keyed. Screenshots of each screen are saved as artefacts
(``$TART_ARTEFACTS/session-screens`` if set, else the test's tmp folder).

Keys typed fast (bursts 1 ms apart, keys right after Enter, keys while the
window is still starting) must all be logged, in order, each with the time it
was sent. Send times are ``time.monotonic()`` taken here just before and just
after each xdotool call; the window logs its key times as seconds since
``t0_monotonic`` (its ``keyboard`` log line) of the same clock. Both processes
read CLOCK_MONOTONIC, which is one system-wide clock on Linux, so the two are
comparable directly. A key is sent somewhere inside its xdotool call, so its
logged time must fall inside that call (1 ms of slack: X times are whole,
truncated milliseconds); a key is also held to the issue's 20 ms of its send
start unless xdotool itself took longer than that to send it (on a loaded
machine), where only the first bound can be checked.

Needs PsychoPy, Xvfb and xdotool; skipped cleanly where any is missing. Run
it with the PsychoPy environment::

    PYTHONPATH=$PWD /work/venv-gui/bin/python -m pytest -m gui tests/study
"""

from __future__ import annotations

import itertools
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import pytest

pytest.importorskip("psychopy")
if not (shutil.which("Xvfb") and shutil.which("xdotool")):
    pytest.skip("needs Xvfb and xdotool", allow_module_level=True)

from protocols import DESIGN, DesignRow, read_sidecar, read_table, write_table
from tests.bids_validator import MISSING, describe, find_validator, issue_summary, validate

pytestmark = [pytest.mark.gui, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
ROWS = [DesignRow("01", 1, 5, "F01", "F02", "F01", "F03", "F04", 2),
        DesignRow("01", 2, 9, "F03", "F03", "F01", "F02", "F04", 1),
        DesignRow("01", 3, 2, "F02", "F01", "F04", "F02", "F03", 3)]


@pytest.fixture
def display():
    read, write = os.pipe()
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24",
                             "-nolisten", "tcp"], pass_fds=(write,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    number = b""
    while not number.endswith(b"\n"):
        chunk = os.read(read, 16)
        if not chunk:
            break
        number += chunk
    os.close(read)
    if not number.strip():
        xvfb.kill()
        pytest.skip("Xvfb did not start")
    yield f":{number.decode().strip()}"
    xvfb.kill()
    xvfb.wait()


class Session:
    """A `tart session` subprocess and the keys sent to it."""

    def __init__(self, display: str, args: list[str], log: Path, wait: bool = True):
        self.env = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(ROOT)}
        self.log = log
        self.proc = subprocess.Popen([sys.executable, "-m", "tart", "session", *args],
                                     cwd=ROOT, env=self.env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT)
        if not wait:  # only until the window is on screen: PsychoPy may still be setting up
            command = ["xdotool", "search", "--sync", "--onlyvisible", "--classname", "."]
        else:
            command = ["xdotool", "search", "--sync", "--name", "TART session",
                       "windowfocus", "--sync", "%1"]
        found = subprocess.run(command, env=self.env, timeout=60, capture_output=True)
        assert found.returncode == 0, found.stderr

    def events(self) -> list[dict]:
        """The complete lines of the log so far."""
        if not self.log.exists():
            return []
        return [json.loads(line) for line in self.log.read_bytes().split(b"\n")[:-1] if line]

    def presses(self) -> list[tuple[str, float, str]]:
        """``(key, monotonic time, event)`` of each logged key press of this process.

        A press that caused two events (``abort`` and ``quit``) is one press.
        """
        events = self.events()
        starts = [i for i, e in enumerate(events) if e["event"] == "keyboard"]
        if not starts:  # the window is not up yet
            return []
        zero = events[starts[-1]]["t0_monotonic"]
        out: list[tuple[str, float, str]] = []
        last = None
        for e in events[starts[-1]:]:
            if "key" in e and (e["key"], e["t"]) != last:
                out.append((e["key"], zero + e["t"], e["event"]))
                last = (e["key"], e["t"])
        return out

    def send(self, *names: str, delay_ms: int = 0) -> tuple[float, float, int]:
        """One xdotool call for ``names``; (monotonic before, after, presses logged before)."""
        n = len(self.presses())
        before = time.monotonic()
        subprocess.run(["xdotool", "key", "--delay", str(delay_ms), *names], env=self.env,
                       check=True, timeout=10)
        return before, time.monotonic(), n

    def wait_presses(self, n: int) -> list[tuple[str, float, str]]:
        """Wait until ``n`` presses are logged; return them all."""
        deadline = time.monotonic() + 20
        while len(got := self.presses()) < n:
            assert self.proc.poll() is None, self.proc.stdout.read().decode()
            assert time.monotonic() < deadline, f"{len(got)} of {n} key presses logged: {got}"
            time.sleep(0.01)
        return got

    def lines(self) -> int:
        """Logged key presses (``screen_shown`` lines carry no key)."""
        return self.log.read_bytes().count(b'"key": "') if self.log.exists() else 0

    def key(self, *names: str) -> None:
        """Press each key and wait until its event is in the log (every key logs one line)."""
        for name in names:
            before = self.lines()
            subprocess.run(["xdotool", "key", name], env=self.env, check=True, timeout=10)
            deadline = time.monotonic() + 10
            while self.lines() <= before:
                assert self.proc.poll() is None, self.proc.stdout.read().decode()
                assert time.monotonic() < deadline, f"no event logged for key {name}"
                time.sleep(0.01)
            time.sleep(0.08)  # let a frame or two show the new screen (screenshots)

    def finish(self, timeout: float = 30) -> str:
        out, _ = self.proc.communicate(timeout=timeout)
        return out.decode()


def test_session_with_correction_killed_mid_trial_then_resumed(display, tmp_path):
    design = write_table(tmp_path / "design.tsv", ROWS, DESIGN)
    data = tmp_path / "data"
    shots = Path(os.environ.get("TART_ARTEFACTS", tmp_path)) / "session-screens"
    shutil.rmtree(shots, ignore_errors=True)
    beh = data / "sub-01" / "ses-01" / "beh"
    log = beh / "sub-01_ses-01_task-fabric4afc_log.jsonl"
    args = ["-p", "01", "--design", str(design), "--data", str(data)]

    s = Session(display, [*args, "--screenshots", str(shots / "first")], log)
    # start an override reason, think better of it (Escape), record the screening as passed
    s.key("o", *"needs", "space", *"glasses", "Escape", "y")
    # trial 1: on 0, 1, 2; answered; chose 3, changed to 2, confirmed
    s.key("space", "0", "1", "2", "a", "3", "2", "Return")
    s.key("c", "4", "Return")  # correction of trial 1: 2 -> 4
    # trial 2: on 3, pause and continue, on 4, lifted; answered 1
    s.key("space", "3", "p", "p", "4", "l", "a", "1", "Return")
    s.key("Escape", "n")  # the quit prompt, declined
    s.key("space", "2")  # trial 3 running, finger on 2 ... and the power goes
    s.proc.send_signal(signal.SIGKILL)
    s.proc.wait(timeout=10)

    trials = read_table(beh / "sub-01_ses-01_task-fabric4afc_beh.tsv")
    assert trials["trial"].tolist() == [1, 2]
    assert trials["response"].tolist() == [4, 1]

    s = Session(display, [*args, "--resume", "--screenshots", str(shots / "resumed")], log)
    s.key("space", "0", "3", "a", "3", "Return")  # trial 3 rerun: on 0, on 3; answered 3
    s.key("Escape", "y")
    out = s.finish()
    assert s.proc.returncode == 0, out
    assert "3 of 3 trials confirmed" in out

    trials = read_table(beh / "sub-01_ses-01_task-fabric4afc_beh.tsv")
    assert trials["response"].tolist() == [4, 1, 3]
    assert trials["correct"].tolist() == [0, 1, 1]  # match positions 2, 1, 3
    assert trials["n_touches"].tolist() == [3, 2, 2]
    touches = read_table(beh / "sub-01_ses-01_task-fabric4afc_events.tsv")
    assert [touches[touches["trial"] == n]["object"].tolist() for n in (1, 2, 3)] == [
        [0, 1, 2], [3, 4], [0, 3]]
    assert set(touches["source"]) == {"live"}
    for n, rt in zip(trials["trial"], trials["response_time"], strict=True):
        mine = touches[touches["trial"] == n]
        assert mine["onset"].is_monotonic_increasing and (mine["duration"] > 0).all()
        # touches follow one another and end by the answer
        ends = (mine["onset"] + mine["duration"]).tolist()
        assert all(e <= o + 2e-6 for e, o in zip(ends[:-1], mine["onset"].tolist()[1:],
                                                  strict=True))
        assert ends[-1] <= rt + 2e-6
    side = read_sidecar(beh / "sub-01_ses-01_task-fabric4afc_beh.tsv")
    assert [(h["trial"], h["kind"], h["response"]) for h in side["Responses"]] == [
        (1, "confirm", 2), (1, "correct", 4), (2, "confirm", 1), (3, "confirm", 3)]
    (aborted,) = side["AbortedAttempts"]
    assert (aborted["trial"], aborted["attempt"], aborted["reason"]) == (3, 1, "interrupted")
    assert [t["object"] for t in aborted["touches"]] == [2]
    assert side["Screening"]["passed"] is True

    names = {p.stem.split("-", 1)[1] for p in shots.rglob("*.png")}
    assert {"screening", "screening-reason", "screening-override", "setup", "running",
            "running-touch", "response", "response-chosen", "correcting", "paused", "quitting",
            "done"} <= names
    # the resumed session's first setup screen says that trial 3 is a rerun
    assert any(p.stem.endswith("-setup-rerun") for p in (shots / "resumed").glob("*.png"))
    assert not any(p.stem.endswith("-setup-rerun") for p in (shots / "first").glob("*.png"))
    # the session's data folder is a BIDS dataset the validator accepts (.ci/run installs it)
    assert (data / "participants.tsv").read_text().splitlines()[1] == "sub-01\thuman\tpassed"
    validator = find_validator()
    if validator is None:
        warnings.warn(MISSING, stacklevel=1)
    else:
        report = validate(data, validator)
        found = issue_summary(report)
        assert found["errors"] == {}, describe(report)
        assert "CUSTOM_COLUMN_WITHOUT_DESCRIPTION" not in found["warnings"], describe(report)


SLACK = 0.001  # X server times are whole milliseconds, truncated
BOUND = 0.020  # the issue's bound on a key time's error


def check_sent(got: list[tuple[str, float, str]], names: list[str], before: float,
               after: float, spaced: bool = True, timed: bool = True) -> list[float]:
    """The presses ``got`` are ``names`` in order, each inside the send call (if ``timed``).

    Keys sent at least 1 ms apart (``spaced``) must have increasing times; keys
    sent in one go (xdotool's ``--delay 0``) may share a millisecond. Keys
    stamped when the window handles them (not ``timed``) are late by however
    long the window was busy: only their order is checked.
    """
    assert [g[0] for g in got] == [n.lower() for n in names], got
    times = [g[1] for g in got]
    if spaced:
        assert all(a < b for a, b in itertools.pairwise(times)), times
    else:
        assert times == sorted(times), times
    for key, t, _ in got if timed else []:
        assert before - SLACK <= t <= after + SLACK, (
            f"{key} logged at {t - before:+.4f} s from its xdotool call's start "
            f"(the call took {after - before:.4f} s)")
    return times


MANY = [DesignRow("01", i, i, "F01", "F02", "F01", "F03", "F04", 2) for i in range(1, 9)]


@pytest.mark.parametrize("key_times", ["x-server", "dispatch"])
def test_keys_typed_fast_are_all_logged_in_order_with_their_send_times(display, tmp_path,
                                                                       key_times):
    """Every key kept, whichever timestamps; only X server times are held to the send time."""
    design = write_table(tmp_path / "design.tsv", MANY, DESIGN)
    data = tmp_path / "data"
    log = data / "sub-01" / "ses-01" / "beh" / "sub-01_ses-01_task-fabric4afc_log.jsonl"
    s = Session(display, ["-p", "01", "--design", str(design), "--data", str(data),
                          "--screening-passed", "--key-times", key_times], log, wait=False)
    timed = key_times == "x-server"

    def send_and_check(names: list[str], delay_ms: int) -> list[tuple[str, float, str]]:
        before, after, n = s.send(*names, delay_ms=delay_ms)
        got = s.wait_presses(n + len(names))[n:]
        check_sent(got, names, before, after, spaced=delay_ms >= 1 and timed, timed=timed)
        return got

    # the moment the window shows, while PsychoPy is still setting it up (no title yet):
    # keys 1 ms apart, for the setup screen
    got = send_and_check(["b", "d", "e", "f"], 1)
    assert {g[2] for g in got} == {"key"}  # meaningless on the setup screen, logged anyway
    send_and_check(["space"], 0)
    got = send_and_check(["1", "2", "3", "4"], 1)  # running: four touches
    assert [g[2] for g in got] == ["touch"] * 4
    send_and_check(["a"], 0)
    got = send_and_check(["1", "2", "3", "4"], 1)  # response: four choices
    assert [g[2] for g in got] == ["select"] * 4
    # the issue's sequence at 30 ms: confirm (records rewritten), then the next trial's keys
    got = send_and_check(["Return", "space", "1", "2"], 30)
    assert [g[2] for g in got] == ["confirm", "trial_start", "touch", "touch"]
    got = send_and_check(["a", "2", "Return", "space", "1", "2"], 30)
    assert [g[2] for g in got] == ["answer", "select", "confirm", "trial_start", "touch",
                                   "touch"]

    # a key 40 ms after Enter keeps its own time though the records are being rewritten
    send_and_check(["a", "3"], 0)
    b_ret, a_ret, n = s.send("Return")
    while time.monotonic() < b_ret + 0.040:
        pass  # the send schedule, not a wait for the window
    b_key, a_key, _ = s.send("space")
    got = s.wait_presses(n + 2)[n:]
    assert [g[2] for g in got] == ["confirm", "trial_start"]
    # the keyboard line says which timestamps the log holds
    assert [e["timestamps"] for e in s.events() if e["event"] == "keyboard"] == [key_times]
    if timed:
        check_sent(got[:1], ["Return"], b_ret, a_ret)
        (t_key,) = check_sent(got[1:], ["space"], b_key, a_key)
        assert t_key - b_key <= max(BOUND, a_key - b_key + SLACK)
    s.send("Escape")
    s.send("y")
    out = s.finish()
    assert s.proc.returncode == 0, out
    trials = read_table(data / "sub-01/ses-01/beh/sub-01_ses-01_task-fabric4afc_beh.tsv")
    assert trials["response"].tolist() == [4, 2, 3]  # the last choice before each Enter
    touches = read_table(data / "sub-01/ses-01/beh/sub-01_ses-01_task-fabric4afc_events.tsv")
    assert [touches[touches["trial"] == n]["object"].tolist() for n in (1, 2, 3)] == [
        [1, 2, 3, 4], [1, 2], [1, 2]]


def test_a_kill_during_a_records_rewrite_leaves_no_temp_file_after_resume(display, tmp_path):
    design = write_table(tmp_path / "design.tsv", MANY, DESIGN)
    data = tmp_path / "data"
    beh = data / "sub-01" / "ses-01" / "beh"
    log = beh / "sub-01_ses-01_task-fabric4afc_log.jsonl"
    args = ["-p", "01", "--design", str(design), "--data", str(data), "--screening-passed"]
    s = Session(display, args, log)
    left: list[str] = []
    for _ in range(4):  # a kill that lands just after a rename leaves nothing: try again
        s.key("space", "1", "a", "2")
        subprocess.run(["xdotool", "key", "Return"], env=s.env, check=True, timeout=10)
        # kill the moment a rewrite's temp file exists, or give up when the rewrite is over
        deadline = time.monotonic() + 20
        while True:
            if list(beh.glob(".*.tmp")):
                s.proc.send_signal(signal.SIGKILL)
                s.proc.wait(timeout=10)
                break
            events = s.events()
            confirms = {e["seq"] for e in events if e["event"] == "confirm"}
            if any(e["event"] == "screen_shown" and e["after"] in confirms
                   and e["seq"] == events[-1]["seq"] for e in events[-1:]):
                break  # this rewrite finished unseen; the next trial tries again
            assert time.monotonic() < deadline and s.proc.poll() is None
        if s.proc.poll() is not None:
            left = [p.name for p in beh.glob(".*.tmp")]
            if left:
                break
            s = Session(display, [*args, "--resume"], log)
    assert left, "no kill fell inside a records rewrite"

    s = Session(display, [*args, "--resume"], log)
    s.key("Escape", "y")
    assert s.proc.wait(timeout=30) == 0
    assert not list(beh.glob(".*.tmp"))
    resumed = [e for e in s.events() if e["event"] == "session_resume"][-1]
    assert sorted(resumed["removed_temp_files"]) == sorted(left)
    # the confirm was fsynced before the rewrite began: the killed trial is in the records
    confirmed = sorted({e["trial"] for e in s.events() if e["event"] == "confirm"})
    trials = read_table(beh / "sub-01_ses-01_task-fabric4afc_beh.tsv")
    assert trials["trial"].tolist() == confirmed and set(trials["response"]) == {2}
