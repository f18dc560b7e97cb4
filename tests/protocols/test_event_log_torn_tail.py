"""An event log reopened after a crash mid-write must stay readable."""

from protocols import EventLog, read_event_log


def test_reopening_drops_a_torn_last_line_so_the_next_event_is_not_glued_to_it(tmp_path):
    path = tmp_path / "log.jsonl"
    with EventLog(path) as log:
        log.append({"event": "a"})
    with open(path, "ab") as handle:  # what a kill during write() leaves behind
        handle.write(b'{"seq": 1, "event": "tor')
    with EventLog(path) as log:
        assert log.append({"event": "b"})["seq"] == 1
    assert [e["event"] for e in read_event_log(path)] == ["a", "b"]
    assert path.read_bytes().count(b"\n") == 2
