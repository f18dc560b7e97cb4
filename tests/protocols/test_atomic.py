"""Crash safety: atomic whole-file writes and the fsynced event log."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from protocols import EventLog, RecordError, atomic_write_text, read_event_log


def test_write_replaces_content(tmp_path):
    target = tmp_path / "a.tsv"
    atomic_write_text(target, "old\n")
    atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.tsv"]


def test_failure_before_rename_keeps_old_file(tmp_path, monkeypatch):
    target = tmp_path / "a.tsv"
    atomic_write_text(target, "old\n")

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(target, "new\n")
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["a.tsv"]  # temp file removed


def test_kill_mid_write_leaves_old_file_intact(tmp_path):
    """A process killed (SIGKILL) while writing must not damage the old file."""
    target = tmp_path / "a.tsv"
    atomic_write_text(target, "old\n")
    marker = tmp_path / "writing"
    script = textwrap.dedent(f"""
        import os, pathlib, time
        from protocols import atomic
        real_fsync = os.fsync
        def slow_fsync(fd):
            pathlib.Path({str(marker)!r}).write_text("x")
            time.sleep(60)  # killed here: data written to the temp file, not renamed
        atomic.os.fsync = slow_fsync
        atomic.atomic_write_text({str(target)!r}, "new content " * 100000)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=os.getcwd())
    deadline = time.monotonic() + 30
    while not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert marker.exists(), "writer never reached fsync"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert target.read_text() == "old\n"


def test_event_log_appends_and_numbers_events(tmp_path):
    path = tmp_path / "events.jsonl"
    with EventLog(path) as log:
        log.append({"event": "start"})
        log.append({"event": "key", "key": "3"})
    with EventLog(path) as log:  # reopening continues, never truncates
        log.append({"event": "quit"})
    events = list(read_event_log(path))
    assert [e["seq"] for e in events] == [0, 1, 2]
    assert [e["event"] for e in events] == ["start", "key", "quit"]


def test_torn_last_line_is_ignored(tmp_path):
    path = tmp_path / "events.jsonl"
    with EventLog(path) as log:
        log.append({"event": "start"})
    with open(path, "ab") as handle:
        handle.write(b'{"seq": 1, "event": "ke')  # a crash mid-append
    assert [e["event"] for e in read_event_log(path)] == ["start"]


def test_corrupt_line_inside_the_log_is_an_error(tmp_path):
    path = tmp_path / "events.jsonl"
    path.write_bytes(b'{"seq": 0}\nnot json\n{"seq": 2}\n')
    with pytest.raises(RecordError, match=r"events.jsonl: line 2: not a JSON event"):
        list(read_event_log(path))


def test_written_files_get_ordinary_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        target = atomic_write_text(tmp_path / "a.tsv", "x\n")
        plain = tmp_path / "b.tsv"
        plain.write_text("x\n")
    finally:
        os.umask(old)
    assert target.stat().st_mode & 0o777 == plain.stat().st_mode & 0o777 == 0o644
