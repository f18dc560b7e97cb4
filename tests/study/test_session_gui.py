"""End to end: the real PsychoPy window under Xvfb, driven by xdotool key events.

A three-trial session with a changed answer and a correction is killed with
SIGKILL in the middle of trial 3, resumed, and finished. The records must hold
exactly what was keyed. Screenshots of each screen are saved as artefacts
(``$TART_ARTEFACTS/session-screens`` if set, else the test's tmp folder).

Needs PsychoPy, Xvfb and xdotool; skipped cleanly where any is missing. Run
it with the PsychoPy environment::

    PYTHONPATH=$PWD /work/venv-gui/bin/python -m pytest -m gui tests/study
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("psychopy")
if not (shutil.which("Xvfb") and shutil.which("xdotool")):
    pytest.skip("needs Xvfb and xdotool", allow_module_level=True)

from protocols import DESIGN, DesignRow, read_sidecar, read_table, write_table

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

    def __init__(self, display: str, args: list[str], log: Path):
        self.env = {**os.environ, "DISPLAY": display, "PYTHONPATH": str(ROOT)}
        self.log = log
        self.proc = subprocess.Popen([sys.executable, "-m", "tart", "session", *args],
                                     cwd=ROOT, env=self.env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT)
        found = subprocess.run(["xdotool", "search", "--sync", "--name", "TART session",
                                "windowfocus", "--sync", "%1"], env=self.env, timeout=60,
                               capture_output=True)
        assert found.returncode == 0, found.stderr
        time.sleep(0.3)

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
